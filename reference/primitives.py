"""Lines and points: the rules GL gives for one-pixel-wide lines and square points, the
rules drivers follow instead, and the meshes that draw polylines, point clouds and
wireframe overlays.

A mesh is drawn as triangles, lines or points (`Mesh.primitive`, a name in
registry.PRIMITIVES). Lines and points go through the same stages as triangles: the
vertex transform, clipping in clip space against the view volume (CLIP_PLANES), the
viewport transform, rasterization, the z-buffer. Only rasterization differs, and how it
differs is a field of the conventions profile:

- `line_rasterization`: "diamond_exit" is the GL specification's rule (a pixel is lit
  when the segment leaves its diamond |x − x_c| + |y − y_c| < ½), decided exactly;
  "llvmpipe" is Mesa's parallelogram with its float32 end-point tests; "bresenham" is
  softpipe's Bresenham from truncated end points. Each also says how depth and the
  attributes vary along the line.
- `point_rasterization`: "square" (the specification), "llvmpipe", "softpipe".
- `polygon_offset`: glPolygonOffset on triangles, which a wireframe overlay needs so that
  its lines win the depth test against the surface they lie on.

Coordinates are GL window coordinates (y up). Snapped coordinates are integers in
1/SUBPIXEL pixel with the pixel centre removed, as in raster.py: the centre of pixel
(i, j) is the integer point (SUBPIXEL·i, SUBPIXEL·j).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from shaderlab.conventions import CLIP_PLANES, DEPTH_MAX, EDGE_AMBIGUITY_SUBPIXELS, PIXEL_CENTER, SUBPIXEL, RuleTable
from shaderlab.reference.clip import outcodes, plane_distances
from shaderlab.reference.raster import Fragments, depth_units_by, fma32, snap

f32 = np.float32
HALF = SUBPIXEL // 2
"""The diamond's radius in the L1 norm, and half the parallelogram's height: ½ pixel."""


# --- The vocabulary: how a mesh is drawn ------------------------------------------------------------


# --- Clipping in clip space -------------------------------------------------------------------------


class ClippedSegments(NamedTuple):
    """segments (S, 2, 4) float32 clip coordinates that survive clipping, in input order;
    source (S,) the input segment of each; weights (S, 2, 2) each end as weights of its
    input segment's two vertices; made (S, 2) true for the ends that clipping moved."""

    segments: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    made: np.ndarray


def clip_segments(clip: np.ndarray, planes=CLIP_PLANES) -> ClippedSegments:
    """Clip (S, 2, 4) segments to the view volume (`planes`: CLIP_PLANES, or a depth
    convention's), as Mesa's clipper does (Liang-Barsky):
    over the planes either end is outside, in their order, t₀ grows to the largest
    d₀ / (d₀ − d₁) where the start is outside (d₀ < 0) and t₁ to the largest d₁ / (d₁ − d₀)
    where the end is; a segment with t₀ + t₁ >= 1, or with both ends outside one plane, is
    dropped; the start moves to p₀ + t₀·(p₁ − p₀), the end to p₁ + t₁·(p₀ − p₁). All in
    float32, so the new ends land on the same subpixels as on the GPU."""
    clip = np.asarray(clip, dtype=np.float32).reshape(-1, 2, 4)
    d0, d1 = plane_distances(clip[:, 0], planes), plane_distances(clip[:, 1], planes)
    codes = outcodes(clip, planes)
    either, both = codes[:, 0] | codes[:, 1], codes[:, 0] & codes[:, 1]
    t0 = np.zeros(len(clip), np.float32)
    t1 = np.zeros(len(clip), np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(d0.shape[1]):
            active = (either >> k) & 1 == 1
            out1, out0 = active & (d1[:, k] < 0), active & (d0[:, k] < 0)
            t1 = np.where(out1, np.maximum(t1, d1[:, k] / (d1[:, k] - d0[:, k])), t1)
            t0 = np.where(out0, np.maximum(t0, d0[:, k] / (d0[:, k] - d1[:, k])), t0)
    finite = np.isfinite(clip).all(axis=(1, 2))
    keep = finite & (both == 0) & ((either == 0) | (t0 + t1 < 1))
    source = np.flatnonzero(keep)
    a, b, t0, t1 = clip[keep, 0], clip[keep, 1], t0[keep, None], t1[keep, None]
    made = np.stack([codes[keep, 0] != 0, codes[keep, 1] != 0], axis=1)
    start = np.where(made[:, :1], a + t0 * (b - a), a).astype(np.float32)
    end = np.where(made[:, 1:], b + t1 * (a - b), b).astype(np.float32)
    one, zero = np.float32(1), np.float32(0)
    w_start = np.where(
        made[:, :1], np.column_stack([one + t0[:, 0] * (zero - one), zero + t0[:, 0] * (one - zero)]), [[1, 0]]
    )
    w_end = np.where(
        made[:, 1:], np.column_stack([zero + t1[:, 0] * (one - zero), one + t1[:, 0] * (zero - one)]), [[0, 1]]
    )
    return ClippedSegments(
        np.stack([start, end], axis=1), source, np.stack([w_start, w_end], axis=1).astype(np.float32), made
    )


def points_inside(clip: np.ndarray, planes=CLIP_PLANES) -> np.ndarray:
    """(P,) true for points whose vertex is inside every plane of the view volume
    (`planes`): a point is drawn whole or not at all, however large (measured on llvmpipe,
    conventions)."""
    clip = np.asarray(clip, dtype=np.float32)
    return (outcodes(clip, planes) == 0) & np.isfinite(clip).all(axis=1)


# --- Lines: candidates --------------------------------------------------------------------------------


@dataclass
class Candidates:
    """Pixels (i, j) near segment s: for each column (x-major) or row (y-major) the
    segment's bounding box reaches, with a pixel of margin, the three pixels nearest the
    line across it. Every rule lights only pixels among them."""

    s: np.ndarray
    i: np.ndarray
    j: np.ndarray


def line_candidates(window: np.ndarray, width: int, height: int) -> Candidates:
    a, b = window[:, 0, :2].astype(np.float64), window[:, 1, :2].astype(np.float64)
    d = b - a
    x_major = np.abs(d[:, 0]) >= np.abs(d[:, 1])
    major = np.where(x_major, 0, 1)
    rows = np.arange(len(a))
    am, bm = a[rows, major], b[rows, major]
    an, dn, dm = a[rows, 1 - major], d[rows, 1 - major], d[rows, major]
    extent = np.where(x_major, width, height)
    lo = np.maximum(np.floor(np.minimum(am, bm)).astype(np.int64) - 1, 0)
    hi = np.minimum(np.floor(np.maximum(am, bm)).astype(np.int64) + 1, extent - 1)
    count = np.where(dm != 0, np.maximum(hi - lo + 1, 0), 0)
    s = np.repeat(rows, count)
    k = lo[s] + np.arange(len(s)) - np.repeat(np.cumsum(count) - count, count)
    with np.errstate(divide="ignore", invalid="ignore"):
        across = an[s] + (k + PIXEL_CENTER - am[s]) * (dn[s] / dm[s])
    centre = np.floor(np.nan_to_num(across, nan=0.0, posinf=0.0, neginf=0.0)).astype(np.int64)
    s, k = np.repeat(s, 3), np.repeat(k, 3)
    n = np.repeat(centre, 3) + np.tile([-1, 0, 1], len(centre))
    xm = x_major[s]
    i, j = np.where(xm, k, n), np.where(xm, n, k)
    inside = (i >= 0) & (i < width) & (j >= 0) & (j < height)
    return Candidates(s[inside], i[inside], j[inside])


# --- Lines: the diamond-exit rule (the specification) ----------------------------------------------


def _lex_negative(a, b, c):
    """a + b·ε + c·ε² < 0 for an infinitesimal ε > 0."""
    return (a < 0) | ((a == 0) & ((b < 0) | ((b == 0) & (c < 0))))


def _in_diamond(u, v):
    """The point (u, v) − (ε, ε²), relative to a pixel centre in subpixels, lies in the open
    diamond |x| + |y| < HALF: |u − ε| = |u| − sgn(u)·ε (ε when u = 0), likewise in y with
    ε², and the sum compared with HALF first by its constant, then its ε term."""
    s = np.abs(u) + np.abs(v)
    return (s < HALF) | ((s == HALF) & (u > 0))


def _kink_in_diamond(k0, k1, k2, radius):
    """|k0 + k1·ε + k2·ε²| < radius, lexicographically in ε."""
    return _lex_negative(k0 - radius, k1, k2) & _lex_negative(-(k0 + radius), -k1, -k2)


def diamond_exit(window: np.ndarray, c: Candidates, band: float):
    """(covered, near) of the candidates by GL's rule. With the end points snapped to
    A, B (subpixels) and perturbed by (−ε, −ε²), pixel C is lit when the segment meets C's
    open diamond and B does not lie in it. Moving the centre by +(ε, ε²) instead, the
    L1 distance from C to the segment is smallest at A, at B, or where the segment
    crosses the centre's vertical (x = c_x + ε) or horizontal (y = c_y + ε²): the segment
    meets the diamond when one of these four points lies in it. Each test is exact:
    integer arithmetic, with the ε terms compared lexicographically.

    near: the segment passes within `band` subpixels (L1) of the diamond's boundary, or B
    lies within `band` of it, so that another legal snapping could change the answer."""
    ax, ay = snap(window[c.s, 0, 0]), snap(window[c.s, 0, 1])
    bx, by = snap(window[c.s, 1, 0]), snap(window[c.s, 1, 1])
    cx, cy = c.i * SUBPIXEL, c.j * SUBPIXEL
    dx, dy = bx - ax, by - ay
    in_a, in_b = _in_diamond(ax - cx, ay - cy), _in_diamond(bx - cx, by - cy)
    # the crossing of x = c_x + ε, at parameter (c_x − a_x + ε)/dx in [0, 1], scaled by |dx|
    on_x = np.where(dx > 0, (ax <= cx) & (cx < bx), (bx <= cx) & (cx < ax)) & (dx != 0)
    sx = np.sign(dx)
    in_x = on_x & _kink_in_diamond(sx * ((ay - cy) * dx + (cx - ax) * dy), sx * dy, -sx * dx, HALF * np.abs(dx))
    on_y = np.where(dy > 0, (ay <= cy) & (cy < by), (by <= cy) & (cy < ay)) & (dy != 0)
    sy = np.sign(dy)
    in_y = on_y & _kink_in_diamond(sy * ((ax - cx) * dy + (cy - ay) * dx), -sy * dy, sy * dx, HALF * np.abs(dy))
    covered = (in_a | in_x | in_y) & ~in_b
    near = np.zeros_like(covered)
    if band > 0:
        distance = segment_l1_distance(ax, ay, bx, by, cx, cy)
        near = (np.abs(distance - HALF) < band) | (np.abs(np.abs(bx - cx) + np.abs(by - cy) - HALF) < band)
    return covered, near


def segment_l1_distance(ax, ay, bx, by, cx, cy) -> np.ndarray:
    """The smallest |x − c_x| + |y − c_y| over the segment A–B (float64): at an end, or
    where the segment crosses the centre's vertical or horizontal."""
    ax, ay, bx, by, cx, cy = (np.asarray(v, np.float64) for v in (ax, ay, bx, by, cx, cy))
    dx, dy = bx - ax, by - ay
    best = np.minimum(np.abs(ax - cx) + np.abs(ay - cy), np.abs(bx - cx) + np.abs(by - cy))
    with np.errstate(divide="ignore", invalid="ignore"):
        for t, other in (
            ((cx - ax) / dx, lambda t: np.abs(ay + t * dy - cy)),
            ((cy - ay) / dy, lambda t: np.abs(ax + t * dx - cx)),
        ):
            ok = np.isfinite(t) & (t >= 0) & (t <= 1)
            best = np.where(ok, np.minimum(best, np.where(ok, other(np.where(ok, t, 0)), np.inf)), best)
    return best


# --- Lines: llvmpipe's parallelogram ---------------------------------------------------------------


def snap_half_away(v) -> np.ndarray:
    """v·SUBPIXEL rounded half away from zero, in float32 (Mesa's util_iround: the
    product plus or minus ½, truncated), as llvmpipe snaps line and point corners."""
    p = np.asarray(v, np.float32) * f32(SUBPIXEL)
    return np.where(p >= 0, np.trunc(p + f32(0.5)), np.trunc(p - f32(0.5))).astype(np.int64)


@dataclass
class Quads:
    """llvmpipe's parallelograms: corners x, y (S, 4) in subpixels; the four edge
    functions E_k(p) = c_k − dcdx_k·p_x + dcdy_k·p_y, positive inside (the fill rule
    folded into c); valid (S,) false for segments of zero length."""

    x: np.ndarray
    y: np.ndarray
    dcdx: np.ndarray
    dcdy: np.ndarray
    c: np.ndarray
    valid: np.ndarray


def llvmpipe_quads(window: np.ndarray) -> Quads:
    """Mesa's line setup (lp_setup_line.c), vectorised, every step in float32.

    The start pixel is drawn when the start lies in its diamond, or (outside it) when the
    line leaves through the diamond's far side: a float32 test on the end point's
    fraction (x − ⌊x⌋ − ½, without the pixel-centre offset). The end pixel likewise, not
    drawn when the end lies in its diamond. Where the parallelogram would draw
    otherwise, its end is moved by half a pixel along the line. The parallelogram is the
    segment grown by ½ pixel each way along the minor axis, its corners snapped half away
    from zero; its edges keep the triangles' fill rule (bottom-left, as triangles have)."""
    v1, v2 = window[:, 0, :2].astype(np.float32), window[:, 1, :2].astype(np.float32)
    x1, y1, x2, y2 = v1[:, 0], v1[:, 1], v2[:, 0], v2[:, 1]
    dx, dy = x1 - x2, y1 - y2
    valid = (dx * dx + dy * dy) != 0
    half = f32(0.5)
    x1d, y1d = (x1 - np.floor(x1)) - half, (y1 - np.floor(y1)) - half
    x2d, y2d = (x2 - np.floor(x2)) - half, (y2 - np.floor(y2)) - half

    def frac(v):
        return v - np.floor(v)

    x_major = np.abs(dx) >= np.abs(dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(x_major, dy / dx, dx / dy).astype(np.float32)  # dy/dx or dx/dy
    slope = np.where(valid, slope, f32(0))  # zero length: drawn by nothing
    # Work in (major, minor) coordinates: for a y-major line swap the roles of x and y.
    md1, nd1 = np.where(x_major, x1d, y1d), np.where(x_major, y1d, x1d)
    md2, nd2 = np.where(x_major, x2d, y2d), np.where(x_major, y2d, x2d)
    dmaj, dmin = np.where(x_major, dx, dy), np.where(x_major, dy, dx)
    n1, n2 = np.where(x_major, y1, x1), np.where(x_major, y2, x2)
    nd2 = np.where((nd2 == -0.5) & (dmin < 0), half, nd2)

    def sign(v):
        return v >= 0

    # the diamond tests of the start and the end, as Mesa writes them for each major axis
    inside1 = (np.abs(x1d) + np.abs(y1d)) < half
    inter1 = frac(n1) + md1 * slope
    inter1 = (inter1 < 1) & (inter1 > 0)
    draw_start = inside1 | np.where(
        x_major,
        ~(sign(md1) == sign(-dmaj)) & ((sign(-nd1) != sign(dmin)) | inter1),
        ~(sign(-md1) == sign(dmaj)) & ((sign(nd1) != sign(-dmin)) | inter1),
    )
    inside2 = (np.abs(x2d) + np.abs(y2d)) < half
    inter2 = frac(n2) + md2 * slope
    draw_end = ~inside2 & np.where(
        x_major,
        (sign(md2) == sign(-dmaj)) & ((sign(-nd2) == sign(dmin)) | ((inter2 < 1) & (inter2 > 0))),
        (sign(-md2) == sign(dmaj)) & ((sign(nd2) == sign(-dmin)) | ((inter2 < 1) & (inter2 >= 0))),
    )
    # what the parallelogram draws without moving its ends
    will_start = np.where(x_major, sign(-x1d) != sign(dx), sign(y1d) == sign(dy))
    will_end = np.where(x_major, (sign(x2d) == sign(-dx)) | (x2d == 0), (sign(-y2d) == sign(dy)) | (y2d == 0))
    # the rectangle runs from the end with the larger major coordinate (x-major) or the
    # smaller one (y-major); Mesa swaps the vertices so, and moves them by ±½ major
    swap = np.where(x_major, dx < 0, dy > 0)
    sgn = np.where(x_major, f32(1), f32(-1))  # +½ towards the far end for x-major, −½ for y-major
    fix_start, fix_end = will_start != draw_start, will_end != draw_end
    off_start = np.where(fix_start, np.where(swap, -md1 - sgn * half, -md1 + sgn * half), f32(0)).astype(np.float32)
    off_end = np.where(fix_end, np.where(swap, -md2 - sgn * half, -md2 + sgn * half), f32(0)).astype(np.float32)
    # offsets of the quad's first corner pair (Mesa's v1 after the swap) and its second
    o1_major = np.where(swap, off_end, off_start)
    o2_major = np.where(swap, off_start, off_end)
    o1_minor, o2_minor = (o1_major * slope).astype(np.float32), (o2_major * slope).astype(np.float32)
    p1 = np.where(swap[:, None], v2, v1)
    p2 = np.where(swap[:, None], v1, v2)
    ox1, oy1 = np.where(x_major, o1_major, o1_minor), np.where(x_major, o1_minor, o1_major)
    ox2, oy2 = np.where(x_major, o2_major, o2_minor), np.where(x_major, o2_minor, o2_major)
    xa, ya = snap_half_away((p1[:, 0] + ox1) - half), snap_half_away((p1[:, 1] + oy1) - half)
    xb, yb = snap_half_away((p2[:, 0] + ox2) - half), snap_half_away((p2[:, 1] + oy2) - half)
    w = HALF
    xm = x_major[:, None]
    X = np.where(xm, np.stack([xa, xb, xb, xa], 1), np.stack([xa - w, xb - w, xb + w, xa + w], 1))
    Y = np.where(xm, np.stack([ya - w, yb - w, yb + w, ya + w], 1), np.stack([ya, yb, yb, ya], 1))
    nxt = [1, 2, 3, 0]
    dcdy, dcdx = X - X[:, nxt], Y - Y[:, nxt]
    c = dcdx * X - dcdy * Y
    c = c + ((dcdx < 0) | ((dcdx == 0) & (dcdy > 0)))  # edges that own the centres on them
    return Quads(X, Y, dcdx, dcdy, c, valid)


def quad_coverage(quads: Quads, c: Candidates, band: float):
    """(covered, near) of the candidates: inside all four edges; near when an edge passes
    within `band` subpixels of the centre."""
    px, py = (c.i * SUBPIXEL)[:, None], (c.j * SUBPIXEL)[:, None]
    e = quads.c[c.s] - quads.dcdx[c.s] * px + quads.dcdy[c.s] * py
    covered = np.all(e > 0, axis=1) & quads.valid[c.s]
    near = np.zeros_like(covered)
    if band > 0:
        with np.errstate(divide="ignore", invalid="ignore"):  # zero-length segments: not valid anyway
            dist = (e - 0.5) / np.hypot(quads.dcdx[c.s], quads.dcdy[c.s])
        near = quads.valid[c.s] & np.all(dist > -band, axis=1) & np.any(np.abs(dist) < band, axis=1)
    return covered, near


# --- Lines: softpipe's Bresenham -------------------------------------------------------------------


def bresenham_pixels(window: np.ndarray, width: int, height: int, band: float) -> Fragments:
    """softpipe's lines: both ends truncated to integers (x₀, y₀), (x₁, y₁), then
    Bresenham's algorithm from the first, stepping the minor axis where the error term is
    >= 0 (on ties too), for max(|Δx|, |Δy|) pixels: the last one is not drawn; the axis
    with the strictly larger |Δ| is the major one. Pixel k's minor coordinate is
    ⌊(2k·|Δminor| + |Δmajor|) / (2|Δmajor|)⌋ steps from the start. Near (ambiguous):
    ties, and ends within `band` subpixels of a pixel boundary (truncation could go the
    other way); at a tie the pixel not taken is returned too, uncovered."""
    x0, y0 = np.trunc(window[:, 0, 0]).astype(np.int64), np.trunc(window[:, 0, 1]).astype(np.int64)
    x1, y1 = np.trunc(window[:, 1, 0]).astype(np.int64), np.trunc(window[:, 1, 1]).astype(np.int64)
    dx, dy = x1 - x0, y1 - y0
    x_major = np.abs(dx) > np.abs(dy)
    dmaj, dmin = np.where(x_major, np.abs(dx), np.abs(dy)), np.where(x_major, np.abs(dy), np.abs(dx))
    smaj = np.where(x_major, np.sign(dx), np.sign(dy))
    smin = np.where(x_major, np.sign(dy), np.sign(dx))
    s = np.repeat(np.arange(len(window)), dmaj)
    k = np.arange(len(s)) - np.repeat(np.cumsum(dmaj) - dmaj, dmaj)
    numerator, denominator = 2 * k * dmin[s] + dmaj[s], 2 * dmaj[s]
    steps = numerator // denominator
    tie = (numerator % denominator == 0) & (k > 0) & (dmin[s] > 0)
    major = np.where(x_major[s], x0[s], y0[s]) + k * smaj[s]
    minor = np.where(x_major[s], y0[s], x0[s]) + steps * smin[s]
    end_frac = np.abs(window[:, :, :2] - np.round(window[:, :, :2])) * SUBPIXEL
    edgy = (end_frac < band).any(axis=(1, 2))[s] if band > 0 else np.zeros(len(s), bool)
    near = tie | edgy
    # the pixel a tie would have given the other way, as an uncovered near fragment
    ts = s[tie]
    alt_major, alt_minor = major[tie], minor[tie] - smin[ts]
    s = np.concatenate([s, ts])
    major, minor = np.concatenate([major, alt_major]), np.concatenate([minor, alt_minor])
    covered = np.concatenate([np.ones(len(near), bool), np.zeros(len(ts), bool)])
    near = np.concatenate([near, np.ones(len(ts), bool)])
    xm = x_major[s]
    i, j = np.where(xm, major, minor), np.where(xm, minor, major)
    inside = (i >= 0) & (i < width) & (j >= 0) & (j < height)
    return Fragments(s[inside], i[inside], j[inside], covered[inside], near[inside])


# --- Lines: rasterization, depth and the attribute parameter -----------------------------------


def rasterize_lines(
    window: np.ndarray, width: int, height: int, rule: str, band: float = EDGE_AMBIGUITY_SUBPIXELS
) -> Fragments:
    """(S, 2, 3) window-space segments -> Fragments (t: the segment) by `rule` (LINE_RULES),
    with the uncovered ones within `band` of being lit (for the ambiguity mask) when band > 0."""
    window = np.asarray(window, dtype=np.float32).reshape(-1, 2, 3)
    return LINE_RULES[rule].rasterize(window, width, height, band)


def diamond_exit_lines(window: np.ndarray, width: int, height: int, band: float) -> Fragments:
    """The specification's rule: the pixels whose diamond the segment leaves (`diamond_exit`)."""
    c = line_candidates(window, width, height)
    return _lit(c, *diamond_exit(window, c, band))


def llvmpipe_lines(window: np.ndarray, width: int, height: int, band: float) -> Fragments:
    """llvmpipe's rule: its parallelogram (`llvmpipe_quads`) filled with edge functions."""
    c = line_candidates(window, width, height)
    return _lit(c, *quad_coverage(llvmpipe_quads(window), c, band))


def bresenham_lines(window: np.ndarray, width: int, height: int, band: float) -> Fragments:
    """softpipe's rule: Bresenham from the truncated end points (`bresenham_pixels`)."""
    frags = bresenham_pixels(window, width, height, band)
    return frags if band > 0 else frags.select(frags.covered)


def _lit(c: Candidates, covered: np.ndarray, near: np.ndarray) -> Fragments:
    """The candidate pixels that are lit or near being lit."""
    keep = covered | near
    return Fragments(c.s[keep], c.i[keep], c.j[keep], covered[keep], near[keep] & True)


def line_depth_plane_llvmpipe(window: np.ndarray):
    """llvmpipe's depth plane for lines, (a0, dzdx, dzdy) with z(i, j) = a0 + dzdx·i +
    dzdy·j: along the major axis only (the wide-line formula), from the first vertex:
    dz/dx = (z₁ − z₂)·Δx(1 + (Δy/Δx)²) / (Δx² + Δy²) for an x-major line (dz/dy = 0),
    a0 = z₁ − dz/dx·(x₁ − ½), all in float32."""
    v = np.asarray(window, dtype=np.float32)
    (x1, y1, z1), (x2, y2, z2) = v[:, 0].T, v[:, 1].T
    dx, dy = x1 - x2, y1 - y2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ooa = f32(1) / (dx * dx + dy * dy)
        x_major = np.abs(dx) >= np.abs(dy)
        slope = np.where(x_major, dy / dx, dx / dy).astype(np.float32)
        stretched = (np.where(x_major, dx, dy) * (f32(1) + slope * slope)).astype(np.float32)
        da = z1 - z2
        along = (da * stretched) * ooa
        dzdx, dzdy = np.where(x_major, along, f32(0) * ooa), np.where(x_major, f32(0) * ooa, along)
        a0 = z1 - (dzdx * (x1 - f32(PIXEL_CENTER)) + dzdy * (y1 - f32(PIXEL_CENTER)))
    return a0.astype(np.float32), dzdx.astype(np.float32), dzdy.astype(np.float32)


def line_parameter(window: np.ndarray, s: np.ndarray, i: np.ndarray, j: np.ndarray, rule: str) -> np.ndarray:
    """t along segment s (0 at its first end, 1 at its second) at the centres of pixels
    (i, j), in float64, as the line rule `rule` varies attributes along it (LINE_RULES)."""
    return along(window, s, i, j, LINE_RULES[rule].parameter)


def along(window: np.ndarray, s, i, j, parameter: Callable) -> np.ndarray:
    """t along segments s at the centres of pixels (i, j) by a line rule's `parameter`
    (LineRule.parameter), in float64."""
    a = window[s, 0, :2].astype(np.float64)
    d = window[s, 1, :2].astype(np.float64) - a
    p = np.column_stack([i + PIXEL_CENTER, j + PIXEL_CENTER]) - a
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.nan_to_num(parameter(p, d))


def projected_parameter(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The projection of the centre p onto the segment d (both from its first end): the
    specification's formula, softpipe's."""
    return (p * d).sum(axis=1) / (d * d).sum(axis=1)


def major_axis_parameter(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    """llvmpipe's: the centre's major coordinate alone."""
    x_major = np.abs(d[:, 0]) >= np.abs(d[:, 1])
    return np.where(x_major, p[:, 0] / d[:, 0], p[:, 1] / d[:, 1])


def line_depth(window: np.ndarray, frags: Fragments, rule: str) -> np.ndarray:
    """The stored 24-bit depth of line fragments by the line rule `rule` (LINE_RULES;
    DEPTH_MAX, never stored, where GL_LESS would fail whatever the buffer holds)."""
    return LINE_RULES[rule].depth(window, frags)


def projected_line_depth(window: np.ndarray, frags: Fragments) -> np.ndarray:
    """The specification's: z interpolated linearly at t, the centre's projection."""
    s = frags.t
    t = along(window, s, frags.i, frags.j, projected_parameter)
    z = window[s, 0, 2].astype(np.float64) * (1 - t) + window[s, 1, 2].astype(np.float64) * t
    return depth_units_by(z)


def llvmpipe_line_depth(window: np.ndarray, frags: Fragments) -> np.ndarray:
    """llvmpipe's: its plane along the major axis (`line_depth_plane_llvmpipe`), two fused
    multiply-adds, rounded to nearest."""
    s = frags.t
    a0, dzdx, dzdy = line_depth_plane_llvmpipe(window)
    z = fma32(dzdy[s], frags.j.astype(np.float32), fma32(dzdx[s], frags.i.astype(np.float32), a0[s]))
    return depth_units_by(np.minimum(z, f32(1)))


def softpipe_depth_units(z) -> np.ndarray:
    """softpipe's conversion to a 24-bit depth: truncated (z·(2²⁴ − 1) in double), and
    a fragment with z < 0 fails the depth test (DEPTH_MAX)."""
    z = np.asarray(z, np.float32)
    units = np.floor(np.minimum(z, f32(1)).astype(np.float64) * DEPTH_MAX).astype(np.int64)
    return np.where(z < 0, DEPTH_MAX, units)


def softpipe_line_depth(window: np.ndarray, frags: Fragments) -> np.ndarray:
    """softpipe's line depth: the plane through the two ends along the segment (dz/dx =
    Δz·Δx / (Δx² + Δy²), likewise y, a0 = z₀ − (dz/dx·(x₀ − ½) + dz/dy·(y₀ − ½))), in
    float32, evaluated at each 2×2 quad's lower-left pixel and stepped by dz/dx, dz/dy."""
    v = np.asarray(window, dtype=np.float32)[frags.t]
    (x0, y0, z0), (x1, y1, z1) = v[:, 0].T, v[:, 1].T
    dx, dy = x1 - x0, y1 - y0
    with np.errstate(divide="ignore", invalid="ignore"):
        ooa = f32(1) / (dx * dx + dy * dy)
        da = z1 - z0
        dzdx, dzdy = (da * dx) * ooa, (da * dy) * ooa
        a0 = z0 - (dzdx * (x0 - f32(PIXEL_CENTER)) + dzdy * (y0 - f32(PIXEL_CENTER)))
        qx, qy = (frags.i & ~1).astype(np.float32), (frags.j & ~1).astype(np.float32)
        z = (a0 + dzdx * qx) + dzdy * qy
        z = np.where(frags.i & 1, z + dzdx, z)
        z = np.where(frags.j & 1, z + dzdy, z)
    return softpipe_depth_units(z)


# --- Points --------------------------------------------------------------------------------------


def point_bounds(window: np.ndarray, size: np.ndarray, rule: str):
    """Each point's square as (x0, x1, y0, y1) in subpixels relative to pixel centres
    (a centre p is inside when x0 <= p < x1, likewise y), float64 or int64, by the point
    rule `rule` (POINT_RULES)."""
    return POINT_RULES[rule].square(window[:, 0], window[:, 1], size)


def square_bounds(x: np.ndarray, y: np.ndarray, size: np.ndarray):
    """The specification's square of side `size` centred on the point, in float64."""
    h = np.asarray(size, np.float64) / 2
    x, y = x.astype(np.float64) - PIXEL_CENTER, y.astype(np.float64) - PIXEL_CENTER
    return (x - h) * SUBPIXEL, (x + h) * SUBPIXEL, (y - h) * SUBPIXEL, (y + h) * SUBPIXEL


def llvmpipe_point_bounds(x: np.ndarray, y: np.ndarray, size: np.ndarray):
    """The square with its corner and side snapped to 1/256 pixel, round half away from
    zero, and a side of at least one pixel."""
    side = np.maximum(SUBPIXEL, snap_half_away(np.asarray(size, np.float32)))
    x0 = snap_half_away(x.astype(np.float32) - f32(PIXEL_CENTER)) - side // 2
    y0 = snap_half_away(y.astype(np.float32) - f32(PIXEL_CENTER)) - side // 2
    return x0, x0 + side, y0, y0 + side


def softpipe_point_bounds(x: np.ndarray, y: np.ndarray, size: np.ndarray):
    """Mesa's draw module: two triangles of the square, moved by (1/8, −1/8) pixel."""
    return square_bounds(x.astype(np.float32) + f32(0.125), y.astype(np.float32) - f32(0.125), size)


def rasterize_points(
    window: np.ndarray, size: np.ndarray, width: int, height: int, rule: str, band: float = EDGE_AMBIGUITY_SUBPIXELS
) -> Fragments:
    """(P, 3) window-space points of sizes (P,) -> Fragments (t: the point): the pixels
    whose centres lie in each point's square by the point rule `rule` (POINT_RULES; left
    and bottom edges included), and, with band > 0, those within `band` subpixels of an
    edge (near)."""
    return POINT_RULES[rule].rasterize(window, size, width, height, band)


def square_fragments(window: np.ndarray, size: np.ndarray, width: int, height: int, square, band: float) -> Fragments:
    """rasterize_points with the rule's square(x, y, size) (PointRule.square)."""
    window = np.asarray(window, dtype=np.float32).reshape(-1, 3)
    size = np.broadcast_to(np.asarray(size, np.float64), (len(window),))
    x0, x1, y0, y1 = square(window[:, 0], window[:, 1], size)
    m = int(np.ceil(band)) + 1
    i0 = np.maximum(np.floor((x0 - m) / SUBPIXEL).astype(np.int64), 0)
    i1 = np.minimum(np.floor((x1 + m) / SUBPIXEL).astype(np.int64), width - 1)
    j0 = np.maximum(np.floor((y0 - m) / SUBPIXEL).astype(np.int64), 0)
    j1 = np.minimum(np.floor((y1 + m) / SUBPIXEL).astype(np.int64), height - 1)
    nx, ny = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
    count = nx * ny
    t = np.repeat(np.arange(len(window)), count)
    k = np.arange(len(t)) - np.repeat(np.cumsum(count) - count, count)
    i, j = i0[t] + k % nx[t], j0[t] + k // nx[t]
    px, py = i * SUBPIXEL, j * SUBPIXEL
    covered = (x0[t] <= px) & (px < x1[t]) & (y0[t] <= py) & (py < y1[t])
    near = np.zeros_like(covered)
    if band > 0:
        gx = np.minimum(np.abs(px - x0[t]), np.abs(px - x1[t]))
        gy = np.minimum(np.abs(py - y0[t]), np.abs(py - y1[t]))
        within = (x0[t] - band < px) & (px < x1[t] + band) & (y0[t] - band < py) & (py < y1[t] + band)
        near = within & ((gx < band) | (gy < band))
    keep = covered | near
    return Fragments(t[keep], i[keep], j[keep], covered[keep], near[keep])


def point_depth(window: np.ndarray, frags: Fragments, rule: str) -> np.ndarray:
    """A point's fragments all have its vertex's window depth, stored as the point rule
    `rule` stores it (POINT_RULES)."""
    return POINT_RULES[rule].depth_units(np.asarray(window, np.float32)[frags.t, 2])


# --- Polygon offset ------------------------------------------------------------------------------


def polygon_offset(tris, factor: np.ndarray, units: np.ndarray, rule: str) -> np.ndarray:
    """glPolygonOffset(factor, units) of each rasterized triangle (raster.Triangles) as
    a window depth to add to its fragments, o = factor·max(|∂z/∂x|, |∂z/∂y|) + units·r,
    by the polygon offset rule `rule` (POLYGON_OFFSETS), which must add it to fragments."""
    add = POLYGON_OFFSETS[rule].fragments
    if add is None:
        adding = ", ".join(name for name, o in POLYGON_OFFSETS.items() if o.fragments is not None)
        raise ValueError(f"polygon offset {rule!r} is not added to fragments; choose one of {adding}")
    return add(tris, np.asarray(factor, np.float64), np.asarray(units, np.float64))


def exact_polygon_offset(tris, factor: np.ndarray, units: np.ndarray) -> np.ndarray:
    """The slopes of the plane through the unsnapped vertices in float64, r one depth unit."""
    v = tris.window.astype(np.float64)
    e, f = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    n = np.cross(e, f)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.nan_to_num(np.maximum(np.abs(n[:, 0] / n[:, 2]), np.abs(n[:, 1] / n[:, 2])))
    return factor * slope + units / DEPTH_MAX


def llvmpipe_polygon_offset(tris, factor: np.ndarray, units: np.ndarray) -> np.ndarray:
    """The slopes from the float32 cross product of the edges in llvmpipe's setup order (as
    raster.depth_plane_llvmpipe), r = 2/(2²⁴ − 1), o = r·units + m·factor in float32 (Mesa
    adds it to the interpolated depth)."""
    order = np.where(tris.front[:, None], [1, 0, 2], [0, 2, 1])
    v = np.take_along_axis(tris.window, order[..., None], axis=1).astype(np.float32)
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = (v[:, k].T for k in range(3))
    dx01, dy01, dz01 = x0 - x1, y0 - y1, z0 - z1
    dx20, dy20, dz20 = x2 - x0, y2 - y0, z2 - z0
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = f32(1) / (dx01 * dy20 - dy01 * dx20)
        dzdx = np.abs((dz20 * dy01 - dy20 * dz01) * inv)
        dzdy = np.abs((dx20 * dz01 - dz20 * dx01) * inv)
    steepest = np.where(dzdx > dzdy, dzdx, dzdy)
    unit = (units * (2 / DEPTH_MAX)).astype(np.float32)
    return (unit + steepest * factor.astype(np.float32)).astype(np.float32)


def offset_vertices(window: np.ndarray, factor: np.ndarray, units: np.ndarray) -> np.ndarray:
    """softpipe's glPolygonOffset (Mesa's draw module, before rasterization): window
    coordinates (T, 3, 3) of triangles in their input order with o = m·factor + units·r
    added to every vertex's z and clamped to [0, 1], in float32; m = max(|∂z/∂x|, |∂z/∂y|)
    from the cross product of the edges from the third vertex, r = 2/(2²⁴ − 1)."""
    v = np.asarray(window, np.float32)
    e, f = v[:, 0] - v[:, 2], v[:, 1] - v[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        det = e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]
        inv = f32(1) / det
        dzdx = np.abs((e[:, 1] * f[:, 2] - e[:, 2] * f[:, 1]) * inv)
        dzdy = np.abs((e[:, 2] * f[:, 0] - e[:, 0] * f[:, 2]) * inv)
    steepest = np.nan_to_num(np.maximum(dzdx, dzdy), nan=0, posinf=0)
    o = (np.asarray(units, np.float64) * (2 / DEPTH_MAX)).astype(np.float32) + steepest * np.asarray(factor, np.float32)
    out = v.copy()
    out[..., 2] = np.clip(v[..., 2] + o.astype(np.float32)[:, None], f32(0), f32(1))
    return out


# --- The rules, by name ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LineRule:
    """A line rule (conventions.Profile.line_rasterization): rasterize(window (S, 2, 3),
    width, height, band) -> Fragments; depth(window, frags) -> the stored depths;
    parameter(p, d) -> t along each segment d at the centres p (both from its first end),
    how attributes vary along it (render.line_barycentrics)."""

    rasterize: Callable
    depth: Callable
    parameter: Callable


LINE_RULES = RuleTable(
    "line_rasterization",
    {
        "diamond_exit": LineRule(diamond_exit_lines, projected_line_depth, projected_parameter),
        "llvmpipe": LineRule(llvmpipe_lines, llvmpipe_line_depth, major_axis_parameter),
        "bresenham": LineRule(bresenham_lines, softpipe_line_depth, projected_parameter),
    },
)


@dataclass(frozen=True)
class PointRule:
    """A point rule (conventions.Profile.point_rasterization): square(x, y, size) -> the
    square (x0, x1, y0, y1) in subpixels relative to pixel centres; depth_units(z) -> the
    stored depths of its window z."""

    square: Callable
    depth_units: Callable

    def rasterize(self, window, size, width: int, height: int, band: float = EDGE_AMBIGUITY_SUBPIXELS) -> Fragments:
        """The fragments of points (P, 3) of sizes (P,) (`rasterize_points`)."""
        return square_fragments(window, size, width, height, self.square, band)


POINT_RULES = RuleTable(
    "point_rasterization",
    {
        "square": PointRule(square_bounds, depth_units_by),
        "llvmpipe": PointRule(llvmpipe_point_bounds, depth_units_by),
        "softpipe": PointRule(softpipe_point_bounds, softpipe_depth_units),
    },
)


@dataclass(frozen=True)
class PolygonOffset:
    """A polygon offset rule (conventions.Profile.polygon_offset): where glPolygonOffset's
    o is added. fragments(tris, factor, units) -> o per rasterized triangle, added to its
    fragments' depth; vertices(window (T, 3, 3), factor, units) -> the window coordinates
    with o added to the vertices' z before rasterization. One of them is None."""

    fragments: Callable | None
    vertices: Callable | None


POLYGON_OFFSETS = RuleTable(
    "polygon_offset",
    {
        "exact": PolygonOffset(exact_polygon_offset, None),
        "llvmpipe": PolygonOffset(llvmpipe_polygon_offset, None),
        "softpipe": PolygonOffset(None, offset_vertices),
    },
)


# --- Meshes made of lines and points ------------------------------------------------------------
