"""Mesa softpipe's triangle arithmetic, modelled: the `softpipe` conventions profile.

softpipe does not snap vertices to a subpixel grid and has no edge functions. It sorts
each triangle's vertices by window y and walks its rows in float32: on every row whose
centre lies in [y_min, y_max) it computes where the left and right edges cross the row's
centre and fills the pixels between, the left end excluded and the right one included.
Depth is a float32 plane through the same sorted vertices, anchored at the pixel origin,
evaluated at the lower-left pixel of each 2×2 quad and stepped to the other three, then
converted to 24 bits by truncation. Every operation below is one float32 operation of
softpipe's, in its order; measured on the 1,000 random triangles of the raster parity
tests, coverage and stored depth are bit-equal at every pixel
(`python benchmarks/conventions.py`).

Coordinates are GL window coordinates (y up), as in raster.py; softpipe's rows are the
framebuffer's rows, which for an FBO are GL's.
"""

from __future__ import annotations

import numpy as np

F = np.float32
HALF = F(0.5)  # the pixel-centre offset softpipe adds (GL's half-pixel centres)


def _sorted(window: np.ndarray) -> np.ndarray:
    """(T, 3, 3) -> the corners as softpipe sorts them, bottom to top: (vmin, vmid, vmax),
    with its own comparisons, so that ties break as they do there."""
    y0, y1, y2 = window[:, 0, 1], window[:, 1, 1], window[:, 2, 1]
    order = np.select(
        [(y0 <= y1) & (y1 <= y2), (y0 <= y1) & (y2 <= y0), y0 <= y1, y0 <= y2, y2 <= y1], [0, 1, 2, 3, 4], 5
    )
    table = np.array([[0, 1, 2], [2, 0, 1], [0, 2, 1], [1, 0, 2], [2, 1, 0], [1, 2, 0]])
    return np.take_along_axis(window, table[order][..., None], axis=1).astype(F)


def _setup(window: np.ndarray):
    """The sorted corners, the three edges (dx, dy) and 1/area, as softpipe computes them."""
    v = _sorted(window)
    vmin, vmid, vmax = v[:, 0], v[:, 1], v[:, 2]
    bot, maj, top = vmid[:, :2] - vmin[:, :2], vmax[:, :2] - vmin[:, :2], vmax[:, :2] - vmid[:, :2]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        area = maj[:, 0] * bot[:, 1] - bot[:, 0] * maj[:, 1]
        one_over_area = F(1) / area
    return v, bot, maj, top, one_over_area


def setup(window: np.ndarray):
    """(T, 3, 3) window coordinates in draw order -> (drawn, front) (T,) bool: softpipe
    drops a triangle whose 1/area is not finite; it is front-facing (counter-clockwise
    in GL window space) when the determinant of (v0 − v2, v1 − v2) is positive."""
    w = window.astype(F)
    _, _, _, _, one_over_area = _setup(w)
    e, f = w[:, 0, :2] - w[:, 2, :2], w[:, 1, :2] - w[:, 2, :2]
    det = e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]
    return np.isfinite(one_over_area), det > 0


def first_row(y):
    """The first pixel row at or above y (offset by the pixel centre): a centre exactly on a
    bottom edge is drawn, one exactly on a top edge is not (softpipe's rule for horizontal edges)."""
    return np.ceil(y)


def _edge(d, x0, y0, y_end):
    """An edge from (x0, y0) (already offset by the pixel centre) rising by d = (dx, dy):
    its first row sy, its number of rows up to y_end, its dx/dy and its x on row sy."""
    sy = first_row(y0)
    lines = (first_row(y_end) - sy).astype(np.int64)  # softpipe: ceil(y_end − sy), the same for integer sy
    with np.errstate(divide="ignore", invalid="ignore"):
        dxdy = np.where(d[:, 1] != 0, d[:, 0] / np.where(d[:, 1] != 0, d[:, 1], F(1)), F(0)).astype(F)
    return {"sy": sy, "lines": lines, "dxdy": dxdy, "sx": x0 + (sy - y0) * dxdy}


def _spans(t, left, right, lines, width, height):
    """The rows [sy, sy + lines) of one half-triangle per t, clipped to the framebuffer,
    with their spans [trunc(sx + y·dxdy)) from each side: (t, i, j) of the pixels."""
    sy = left["sy"].astype(np.int64)
    start = np.maximum(sy, 0) - sy
    finish = np.minimum(sy + lines, height) - sy
    rows = np.maximum(finish - start, 0)
    k = np.repeat(np.arange(len(t)), rows)
    y = (np.repeat(start, rows) + np.arange(len(k)) - np.repeat(np.cumsum(rows) - rows, rows)).astype(F)
    lo = np.maximum(np.trunc(left["sx"][k] + y * left["dxdy"][k]).astype(np.int64), 0)
    hi = np.minimum(np.trunc(right["sx"][k] + y * right["dxdy"][k]).astype(np.int64), width)
    span = np.maximum(hi - lo, 0)
    fk = np.repeat(k, span)
    i = np.repeat(lo, span) + np.arange(len(fk)) - np.repeat(np.cumsum(span) - span, span)
    j = np.repeat(sy[k] + y.astype(np.int64), span)
    return t[fk], i, j


def rasterize(window: np.ndarray, width: int, height: int):
    """Covered pixels of (T, 3, 3) triangles (window coordinates, corners in draw order,
    each drawn by softpipe): (t, i, j) int64 arrays, t indexing the triangles."""
    v, bot_d, maj_d, top_d, one_over_area = _setup(window)
    t = np.arange(len(v))
    if not len(t):
        z = np.zeros(0, np.int64)
        return z, z, z
    x_min, x_mid = v[:, 0, 0] + HALF, v[:, 1, 0] + HALF
    y_min, y_mid, y_max = v[:, 0, 1] - HALF, v[:, 1, 1] - HALF, v[:, 2, 1] - HALF
    maj = _edge(maj_d, x_min, y_min, y_max)
    top = _edge(top_d, x_mid, y_mid, y_max)
    bot = _edge(bot_d, x_min, y_min, y_mid)
    maj_left = one_over_area < 0  # the major edge is on the left

    def pick(a, b):
        return {key: np.where(maj_left, a[key], b[key]) for key in a}

    parts = [_spans(t, pick(maj, bot), pick(bot, maj), bot["lines"], width, height)]
    # the major edge carries on into the upper half from where the lower half left it
    maj = dict(maj, sx=maj["sx"] + bot["lines"].astype(F) * maj["dxdy"], sy=maj["sy"] + bot["lines"].astype(F))
    parts.append(_spans(t, pick(maj, top), pick(top, maj), top["lines"], width, height))
    return tuple(np.concatenate([p[n] for p in parts]) for n in range(3))


def depth_plane(window: np.ndarray):
    """Per triangle (a0, dzdx, dzdy), float32: softpipe's plane z = a0 + dzdx·x + dzdy·y
    over pixel indices, through the y-sorted vertices, with
    dzdx = (bot.dy·Δz_maj − Δz_bot·maj.dy)/area, dzdy = (maj.dx·Δz_bot − Δz_maj·bot.dx)/area,
    a0 = z_min − (dzdx·(x_min − ½) + dzdy·(y_min − ½))."""
    v, bot, maj, _, one_over_area = _setup(window)
    z_min, z_mid, z_max = v[:, 0, 2], v[:, 1, 2], v[:, 2, 2]
    d_bot, d_maj = z_mid - z_min, z_max - z_min
    with np.errstate(invalid="ignore", over="ignore"):
        dzdx = (bot[:, 1] * d_maj - d_bot * maj[:, 1]) * one_over_area
        dzdy = (maj[:, 0] * d_bot - d_maj * bot[:, 0]) * one_over_area
        a0 = z_min - (dzdx * (v[:, 0, 0] - HALF) + dzdy * (v[:, 0, 1] - HALF))
    return a0, dzdx, dzdy


def fragment_depth(window: np.ndarray, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Window depth (float32, clamped to [0, 1]) of triangle t at pixel (i, j): the plane at
    the quad's lower-left pixel (i & ~1, j & ~1), then + dzdx on odd columns and + dzdy on
    odd rows, in that order, as softpipe steps across a 2×2 quad."""
    a0, dzdx, dzdy = depth_plane(window)
    a0, dzdx, dzdy = a0[t], dzdx[t], dzdy[t]
    with np.errstate(invalid="ignore", over="ignore"):
        z = (a0 + dzdx * (i & ~1).astype(F)) + dzdy * (j & ~1).astype(F)
        z = np.where(i & 1, z + dzdx, z)
        z = np.where(j & 1, z + dzdy, z)
    return np.clip(np.nan_to_num(z, nan=1.0), F(0), F(1)).astype(F)
