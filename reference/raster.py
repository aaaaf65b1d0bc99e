"""Triangle rasterization: window transform, subpixel snapping, integer edge functions with
the fill rule, three traversal strategies, and the z-buffer.

Coordinates here are GL window coordinates (y up, row 0 at the bottom). After snapping,
vertex coordinates are integers in 1/256 pixel with the pixel-centre offset removed, so
the centre of pixel (i, j) is the integer point (256·i, 256·j).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shaderlab.comparison import derived_depth_bound, derived_line_depth_bound, derived_point_depth_bound
from shaderlab.conventions import (
    DEFAULT_PROFILE,
    DEPTH_AMBIGUITY_UNITS,
    DEPTH_CONVENTION,
    DEPTH_CONVENTIONS,
    DEPTH_MAX,
    EDGE_AMBIGUITY_SUBPIXELS,
    FILL_RULE,
    FILL_RULES,
    PIXEL_CENTER,
    SUBPIXEL,
    SUBPIXEL_BITS,
    Profile,
    RuleTable,
    get_profile,
)
from shaderlab.reference import softpipe
from shaderlab.reference.twins import twin
from shaderlab.registry import TRAVERSALS

MAX_CANDIDATES = 1 << 15
"""Pixels tested at once by the bounding-box traversal: bounds its memory (~3 MB) and keeps
each batch's arrays in cache."""

BATCH = 1 << 15
"""Fragments that travel through depth interpolation and the z-buffer at once: the frame's
memory is its per-pixel buffers plus one batch, whatever the size and the overdraw. A
fragment's temporaries (float64 barycentrics, the derived depth bound) take a few hundred
bytes: batches of 2^18 made a 1024² bunny pass peak at 149 MiB, these at 43 MiB, and run
faster, in cache (benchmarks/reference_memory.py)."""

TILE = 32
"""Large bounding boxes are cut into tiles of at most TILE × TILE pixels."""


# --- Window transform and snapping -----------------------------------------------------------


def window_coordinates(
    clip: np.ndarray, width: int, height: int, method: str = "exact", depth_convention: str = DEPTH_CONVENTION
) -> np.ndarray:
    """(..., 4) clip coordinates -> (..., 3) window coordinates (float32):
    x_w = x_ndc·W/2 + W/2, y_w = y_ndc·H/2 + H/2, z_w = z_ndc·s + o, x_ndc = x/w, with the
    depth convention's (s, o): (½, ½) for GL's default, (1, 0) with z_ndc in [0, 1]; in the
    arithmetic `method` names (WINDOW_ARITHMETIC): "exact", "fused" or "separate"."""
    clip = np.asarray(clip, dtype=np.float32)
    z_scale, z_offset = DEPTH_CONVENTIONS[depth_convention].window_z
    scale = np.array([width / 2, height / 2, z_scale], dtype=np.float32)
    offset = np.array([width / 2, height / 2, z_offset], dtype=np.float32)
    arithmetic = WINDOW_ARITHMETIC.get(method)
    if arithmetic is None:
        raise ValueError(f"unknown viewport arithmetic {method!r}; choose one of {', '.join(WINDOW_ARITHMETIC)}")
    with np.errstate(divide="ignore", invalid="ignore"):  # w = 0 only behind the eye, never drawn
        return arithmetic(clip, scale, offset)


def window_exact(clip: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """(x/w)·scale + offset computed in float64, rounded once to float32."""
    c = clip.astype(np.float64)
    return (c[..., :3] / c[..., 3:4] * scale + offset).astype(np.float32)


def _ndc(clip: np.ndarray) -> np.ndarray:
    """x·(1/w) in float32, as Mesa divides."""
    return clip[..., :3] * (np.float32(1) / clip[..., 3])[..., None]


def window_fused(clip: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """ndc = x·(1/w) in float32, then ndc·scale + offset as one fused multiply-add
    (llvmpipe's vertex stage)."""
    return fma32(_ndc(clip), scale, offset)


def window_separate(clip: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """ndc = x·(1/w), then a float32 multiply and a float32 add (llvmpipe's clipper, for
    the vertices clipping creates; softpipe for every vertex)."""
    return _ndc(clip) * scale + offset


WINDOW_ARITHMETIC = {"exact": window_exact, "fused": window_fused, "separate": window_separate}
"""The arithmetics of the viewport transform that the profiles' rules combine
(VIEWPORT_TRANSFORMS), f(clip, scale, offset) -> window coordinates."""


def viewport_exact(clip, made, width, height, depth_convention=DEPTH_CONVENTION) -> np.ndarray:
    """The specification's formula, correctly rounded, for every vertex."""
    return window_coordinates(clip, width, height, "exact", depth_convention)


def viewport_separate(clip, made, width, height, depth_convention=DEPTH_CONVENTION) -> np.ndarray:
    """Mesa's draw module without LLVM (softpipe): the separate form for every vertex."""
    return window_coordinates(clip, width, height, "separate", depth_convention)


def viewport_llvmpipe(clip, made, width, height, depth_convention=DEPTH_CONVENTION) -> np.ndarray:
    """llvmpipe: fused for the vertices straight from a vertex shader, separate for those
    `made` (...,) marks, which its clipper made or a geometry shader emitted."""
    made = np.broadcast_to(np.asarray(made, bool), np.shape(clip)[:-1])
    if not made.any():
        return window_coordinates(clip, width, height, "fused", depth_convention)
    separate = window_coordinates(clip, width, height, "separate", depth_convention)
    if made.all():
        return separate
    return np.where(made[..., None], separate, window_coordinates(clip, width, height, "fused", depth_convention))


VIEWPORT_TRANSFORMS = RuleTable(
    "viewport_transform", {"exact": viewport_exact, "llvmpipe": viewport_llvmpipe, "separate": viewport_separate}
)
"""conventions.Profile.viewport_transform: f(clip (..., 4), made (...,), width, height,
depth convention) -> window coordinates (..., 3) float32."""


def snap(window_xy: np.ndarray, subpixel_bits: int = SUBPIXEL_BITS) -> np.ndarray:
    """Window x or y -> integer subpixels of the reference's 1/256 grid: (v − 0.5) rounded
    to the nearest multiple of 2^−bits pixel (ties to even, in float32), so a coarser
    grid's points are every 2^(8 − bits)-th point of this one."""
    v = np.asarray(window_xy, dtype=np.float32) - np.float32(PIXEL_CENTER)
    step = 1 << (SUBPIXEL_BITS - subpixel_bits)
    return np.rint(v * np.float32(1 << subpixel_bits)).astype(np.int64) * step


def exact_corners(window: np.ndarray, alternatives, made: np.ndarray, subpixel_bits: int) -> np.ndarray:
    """(T, 3) bool: corners that every conformant arithmetic puts on the same grid point:
    not made by the clipper, the same window x and y under each of `alternatives` (window
    coordinates from the other vertex and viewport transforms), and exactly on the
    2^−bits grid, so that no rounding in a driver's snapping can move them."""
    # Vertices behind the eye or near w = 0 (clipped anyway) would not fit the integer grid.
    finite = (np.abs(window[..., 0]) < 2.0**40) & (np.abs(window[..., 1]) < 2.0**40)
    x, y = np.where(finite, window[..., 0], 0), np.where(finite, window[..., 1], 0)
    same = finite & ~made & np.all([(a[..., 0] == x) & (a[..., 1] == y) for a in alternatives], axis=0)
    on_grid = (snap(x, subpixel_bits) == (x.astype(np.float64) - PIXEL_CENTER) * SUBPIXEL) & (
        snap(y, subpixel_bits) == (y.astype(np.float64) - PIXEL_CENTER) * SUBPIXEL
    )
    return same & on_grid


# --- Triangle setup: edge functions and the fill rule ---------------------------------------------


@dataclass
class Triangles:
    """Triangles ready to rasterize, made counter-clockwise.

    x, y (T, 3): snapped vertex coordinates. Edge k runs between the two vertices other
    than k, so that E_k(p) = A_k·p_x + B_k·p_y + C_k is twice the area of the triangle
    (p, next, next-next) and E_k / ΣE is the barycentric weight of vertex k.
    bias (T, 3): 1 where the fill rule excludes pixel centres exactly on edge k, else 0,
    so that a centre is inside when E_k − bias_k >= 0 for every k.
    window (T, 3, 3): the unsnapped window coordinates (float32); attributes and depth are
    interpolated on the plane through these, as drivers do, not through the snapped ones.
    order (T,): each triangle's index in the list given to `setup_triangles`, its place in
    the draw order. slots (T, 3): which input vertex each corner is (corners 1 and 2 swap
    for clockwise input). front (T,): counter-clockwise in window space as given.
    edge_length (T, 3): |(A_k, B_k)|, so that E_k / edge_length_k is the distance to edge k
    in subpixels.
    exact_edge (T, 3): edge k is axis-aligned between two exact corners (`exact_corners`),
    so no ambiguity band surrounds it. unsure (T,): the edge functions do not describe
    the triangle the driver draws (softpipe draws it, but at 1/256 pixel it has no area or
    the other orientation), so every pixel of it is ambiguous.
    """

    x: np.ndarray
    y: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    bias: np.ndarray
    window: np.ndarray
    order: np.ndarray
    slots: np.ndarray
    front: np.ndarray
    edge_length: np.ndarray
    exact_edge: np.ndarray
    unsure: np.ndarray

    def __len__(self):
        return len(self.order)

    @property
    def input_window(self) -> np.ndarray:
        """The window coordinates with the corners in their input order (undoing the swap)."""
        return np.take_along_axis(self.window, np.argsort(self.slots, axis=1)[..., None], axis=1)

    def edge_values(self, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """E_k of triangles t at the centres of pixels (i, j): (..., 3) int64."""
        px, py = (i * SUBPIXEL)[..., None], (j * SUBPIXEL)[..., None]
        return self.A[t] * px + self.B[t] * py + self.C[t]


def signed_area2(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Twice the signed area of (T, 3) integer triangles: positive counter-clockwise."""
    return (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])


def edge_owned(dx: np.ndarray, dy: np.ndarray, fill_rule: str = FILL_RULE) -> np.ndarray:
    """The fill rule (conventions.FILL_RULES) for a counter-clockwise triangle in y-up
    window space: whether an edge running (dx, dy) owns the pixel centres exactly on it.
    "top-left": it runs downward, or is horizontal running right (the triangle's left
    and bottom edges)."""
    return FILL_RULES[fill_rule].owns(dx, dy)


def setup_triangles(
    window: np.ndarray,
    cull_back_faces: bool = False,
    profile: str | Profile = DEFAULT_PROFILE,
    exact: np.ndarray | None = None,
) -> Triangles:
    """(T, 3, 3) window coordinates -> Triangles, snapped to the profile's subpixel bits
    with its fill rule. Zero-area triangles (after snapping) produce no pixels, as in GL,
    and are dropped; so are clockwise ones when culling. Under softpipe_scanline coverage
    the driver's own float32 setup decides which triangles are drawn and which face front
    (`softpipe.setup`), and the edge functions (at 1/256 pixel) only serve the ambiguity
    band. exact (T, 3): the corners `exact_corners` found exact (none if omitted)."""
    profile = get_profile(profile)
    return setup_by(
        window, cull_back_faces, COVERAGES[profile.coverage], profile.subpixel_bits, profile.fill_rule, exact
    )


def setup_by(
    window: np.ndarray,
    cull_back_faces: bool,
    coverage: Coverage,
    subpixel_bits: int,
    fill_rule: str,
    exact: np.ndarray | None = None,
) -> Triangles:
    """`setup_triangles` by a coverage rule's implementation (COVERAGES), the subpixel bits
    and the fill rule, as a pass's RasterState holds them."""
    bits = coverage.grid_bits(subpixel_bits)
    x, y = snap(window[..., 0], bits), snap(window[..., 1], bits)
    area = signed_area2(x, y)
    drawn, front = coverage.orientation(window, area)
    keep = drawn & (front | (not cull_back_faces))
    order = np.flatnonzero(keep)
    x, y, front, area = x[keep], y[keep], front[keep], area[keep]
    window = window[keep].astype(np.float32)
    exact = np.zeros((len(order), 3), bool) if exact is None else np.asarray(exact, bool)[keep]
    slots = np.where(front[:, None], [0, 1, 2], [0, 2, 1])  # clockwise: swap corners 1 and 2
    x, y = np.take_along_axis(x, slots, axis=1), np.take_along_axis(y, slots, axis=1)
    window = np.take_along_axis(window, slots[..., None], axis=1)
    exact = np.take_along_axis(exact, slots, axis=1)

    nxt, nxt2 = [1, 2, 0], [2, 0, 1]
    xa, ya, xb, yb = x[:, nxt], y[:, nxt], x[:, nxt2], y[:, nxt2]  # edge k: a → b
    A, B = -(yb - ya), xb - xa
    C = -(A * xa + B * ya)
    bias = (~edge_owned(xb - xa, yb - ya, fill_rule)).astype(np.int64)
    exact_edge = exact[:, nxt] & exact[:, nxt2] & ((xa == xb) | (ya == yb))
    unsure = (area == 0) | ((area > 0) != front)
    return Triangles(
        x=x,
        y=y,
        A=A,
        B=B,
        C=C,
        bias=bias,
        window=window,
        order=order,
        slots=slots,
        front=front,
        edge_length=np.hypot(A, B),
        exact_edge=exact_edge,
        unsure=unsure,
    )


def pixel_bounds(tris: Triangles, width: int, height: int, margin: float = 0.0):
    """Inclusive pixel index ranges (i0, i1, j0, j1) whose centres can lie within `margin`
    subpixels of each triangle, clamped to the viewport (empty where i0 > i1)."""
    m = int(np.ceil(margin))
    x, y = tris.x.T, tris.y.T
    i0 = np.maximum(-((-(np.minimum(np.minimum(x[0], x[1]), x[2]) - m)) // SUBPIXEL), 0)  # ceil division
    i1 = np.minimum((np.maximum(np.maximum(x[0], x[1]), x[2]) + m) // SUBPIXEL, width - 1)
    j0 = np.maximum(-((-(np.minimum(np.minimum(y[0], y[1]), y[2]) - m)) // SUBPIXEL), 0)
    j1 = np.minimum((np.maximum(np.maximum(y[0], y[1]), y[2]) + m) // SUBPIXEL, height - 1)
    return i0, i1, j0, j1


@dataclass
class Fragments:
    """Pixels produced by rasterization: triangle t (an index into Triangles) at pixel
    (i, j). `covered` is false for fragments that only lie in the ambiguity band."""

    t: np.ndarray
    i: np.ndarray
    j: np.ndarray
    covered: np.ndarray
    near_edge: np.ndarray

    def __len__(self):
        return len(self.t)

    def select(self, which) -> Fragments:
        return Fragments(*(getattr(self, f)[which] for f in ("t", "i", "j", "covered", "near_edge")))

    def slice(self, start: int, stop: int) -> Fragments:
        return self.select(slice(start, stop))

    @staticmethod
    def concatenate(parts) -> Fragments:
        parts = list(parts)
        if not parts:
            z = np.zeros(0, np.int64)
            return Fragments(z, z, z, z.astype(bool), z.astype(bool))
        if len(parts) == 1:
            return parts[0]
        return Fragments(
            *(np.concatenate([getattr(p, f) for p in parts]) for f in ("t", "i", "j", "covered", "near_edge"))
        )


# --- Traversal 1: bounding box ------------------------------------------------------------------


def near_edge(tris: Triangles, t, i, j, band: float) -> np.ndarray:
    """Whether the centres of pixels (i, j) lie in the ambiguity band of triangles t: inside
    the triangle grown by `band` subpixels, and within `band` of one of its edges (every
    pixel of an `unsure` triangle). The fragments' near_edge, for the traversals that find
    only the covered ones."""
    if band <= 0:
        return np.zeros(np.shape(t), bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = tris.edge_values(t, i, j) / tris.edge_length[t]  # signed distance to each edge, in subpixels
    b = np.where(tris.exact_edge[t], 0.0, band)  # exact axis-aligned edges: the fill rule decides
    within = np.all(dist > -b, axis=-1)
    return within & (np.any(np.abs(dist) < b, axis=-1) | tris.unsure[t])


def traverse_bounding_box(tris: Triangles, width: int, height: int, band: float = 0.0) -> Fragments:
    """Test every pixel centre in each triangle's bounding box against its three edges.
    With band > 0 the fragments also include pixels whose centres lie within `band`
    subpixels outside the triangle (covered = False). All fragments at once; see
    `bounding_box_batches` for the same fragments in batches."""
    return Fragments.concatenate(bounding_box_batches(tris, width, height, band))


def bounding_box_batches(tris: Triangles, width: int, height: int, band: float = 0.0):
    """The bounding-box traversal, as batches of Fragments.

    Large bounding boxes are cut into tiles of at most TILE × TILE pixels; tiles of the same
    padded (power-of-two) size are tested together, at most MAX_CANDIDATES pixels at a time.
    E is linear, so across a tile whose lower-left pixel is (x0, y0) it steps by A·256 per
    pixel in x and B·256 in y: E(x0 + di, y0 + dj) = E(x0, y0) + A·256·di + B·256·dj, in
    integers, exactly the value `edge_values` gives at that centre."""
    i0, i1, j0, j1 = pixel_bounds(tris, width, height, band)
    nx = np.maximum(i1 - i0 + 1, 0)
    ny = np.maximum(j1 - j0 + 1, 0)
    tiles_x, tiles_y = -(-nx // TILE), -(-ny // TILE)
    count = tiles_x * tiles_y
    t = np.repeat(np.arange(len(tris)), count)
    k = np.arange(len(t)) - np.repeat(np.cumsum(count) - count, count)  # tile index within its triangle
    tx, ty = k % np.repeat(tiles_x, count), k // np.repeat(tiles_x, count)
    x0, y0 = i0[t] + tx * TILE, j0[t] + ty * TILE
    w = np.minimum(i1[t] - x0 + 1, TILE)
    h = np.minimum(j1[t] - y0 + 1, TILE)
    pad_w = 1 << np.ceil(np.log2(np.maximum(w, 1))).astype(np.int64)
    pad_h = 1 << np.ceil(np.log2(np.maximum(h, 1))).astype(np.int64)

    for bucket in np.unique(pad_w * 4096 + pad_h):
        pw, ph = int(bucket // 4096), int(bucket % 4096)
        members = np.flatnonzero((pad_w == pw) & (pad_h == ph))
        per_batch = max(MAX_CANDIDATES // (pw * ph), 1)
        di, dj = np.arange(pw), np.arange(ph)[:, None]
        for start in range(0, len(members), per_batch):
            m = members[start : start + per_batch]
            tm, xm, ym = t[m], x0[m], y0[m]
            A, B = tris.A[tm].T[..., None, None], tris.B[tm].T[..., None, None]  # (3, M, 1, 1)
            corner = tris.edge_values(tm, xm, ym).T[..., None, None]  # E at (x0, y0)
            e = corner + A * (SUBPIXEL * di) + B * (SUBPIXEL * dj)  # (3, M, ph, pw)
            inside = (di < w[m, None, None]) & (dj < h[m, None, None])
            bias = tris.bias[tm].T[..., None, None]
            covered = (e[0] >= bias[0]) & (e[1] >= bias[1]) & (e[2] >= bias[2])
            if band > 0:
                with np.errstate(divide="ignore", invalid="ignore"):
                    dist = e / tris.edge_length[tm].T[..., None, None]  # signed distance to each edge, in subpixels
                # exact axis-aligned edges have no band: the fill rule alone decides their centres
                b = np.where(tris.exact_edge[tm].T, 0.0, band)[..., None, None]
                within = (dist[0] > -b[0]) & (dist[1] > -b[1]) & (dist[2] > -b[2])
                near = within & (
                    (np.abs(dist[0]) < b[0])
                    | (np.abs(dist[1]) < b[1])
                    | (np.abs(dist[2]) < b[2])
                    | tris.unsure[tm][:, None, None]
                )
                keep = inside & (within | covered)
            else:
                near, keep = np.zeros_like(covered), inside & covered
            n, yy, xx = np.nonzero(keep)
            yield Fragments(tm[n], xm[n] + xx, ym[n] + yy, covered[n, yy, xx], near[n, yy, xx])


# --- Traversal 2: scanline ----------------------------------------------------------------------


def traverse_scanline(tris: Triangles, width: int, height: int) -> Fragments:
    """For each pixel row, intersect the row with the three edges to get the span of
    covered centres, then fill the span. Exact: each edge's bound on i is an integer
    division of its edge function."""
    i0, i1, j0, j1 = pixel_bounds(tris, width, height)
    rows = np.maximum(j1 - j0 + 1, 0)
    t = np.repeat(np.arange(len(tris)), rows)
    j = j0[t] + np.arange(len(t)) - np.repeat(np.cumsum(rows) - rows, rows)
    lo, hi = i0[t].copy(), i1[t].copy()
    for k in range(3):
        a = tris.A[t, k] * SUBPIXEL  # E = a·i + K along the row
        K = tris.B[t, k] * (j * SUBPIXEL) + tris.C[t, k] - tris.bias[t, k]
        pos, neg = a > 0, a < 0
        lo[pos] = np.maximum(lo[pos], -(K[pos] // a[pos]))  # i >= ceil(−K / a)
        hi[neg] = np.minimum(hi[neg], K[neg] // -a[neg])  # i <= floor(K / −a)
        hi[(a == 0) & (K < 0)] = -1  # the row misses this half-plane
    span = np.maximum(hi - lo + 1, 0)
    ft = np.repeat(t, span)
    fi = np.repeat(lo, span) + np.arange(len(ft)) - np.repeat(np.cumsum(span) - span, span)
    fj = np.repeat(j, span)
    covered = np.ones(len(ft), bool)
    return Fragments(ft, fi, fj, covered, np.zeros(len(ft), bool))


# --- Traversal 3: quadtree ----------------------------------------------------------------------


def traverse_quadtree(tris: Triangles, width: int, height: int) -> Fragments:
    """Recursive subdivision of each bounding box: a block is discarded when one edge is
    negative at all four corner centres (E is linear, so it is then negative everywhere
    in the block), filled whole when every edge is non-negative at all four corners,
    and otherwise split into four. One level of the tree is processed at a time."""
    i0, i1, j0, j1 = pixel_bounds(tris, width, height)
    ok = (i0 <= i1) & (j0 <= j1)
    t = np.flatnonzero(ok)
    size = 1 << np.ceil(np.log2(np.maximum(np.maximum(i1 - i0, j1 - j0)[t] + 1, 1))).astype(np.int64)
    bx, by = i0[t], j0[t]
    parts = []
    while len(t):
        ex, ey = np.minimum(bx + size - 1, i1[t]), np.minimum(by + size - 1, j1[t])  # clamp to bbox
        corners = [tris.edge_values(t, ci, cj) - tris.bias[t] for ci, cj in ((bx, by), (ex, by), (bx, ey), (ex, ey))]
        lo = np.minimum(np.minimum(corners[0], corners[1]), np.minimum(corners[2], corners[3]))
        hi = np.maximum(np.maximum(corners[0], corners[1]), np.maximum(corners[2], corners[3]))
        outside = np.any(hi < 0, axis=1)
        full = ~outside & np.all(lo >= 0, axis=1)
        if full.any():
            parts.append(_block_pixels(t[full], bx[full], by[full], ex[full], ey[full]))
        split = ~outside & ~full & (size > 1)
        t, bx, by, half = t[split], bx[split], by[split], size[split] // 2
        t = np.repeat(t, 4)
        bx = np.repeat(bx, 4) + np.tile([0, 1, 0, 1], len(half)) * np.repeat(half, 4)
        by = np.repeat(by, 4) + np.tile([0, 0, 1, 1], len(half)) * np.repeat(half, 4)
        size = np.repeat(half, 4)
        inside = (bx <= i1[t]) & (by <= j1[t])
        t, bx, by, size = t[inside], bx[inside], by[inside], size[inside]
    return Fragments.concatenate(parts)


def _block_pixels(t, bx, by, ex, ey) -> Fragments:
    """All pixels of the blocks [bx, ex] × [by, ey] (inclusive), as covered fragments."""
    w, h = ex - bx + 1, ey - by + 1
    n = w * h
    ft = np.repeat(t, n)
    k = np.arange(len(ft)) - np.repeat(np.cumsum(n) - n, n)
    fi = np.repeat(bx, n) + k % np.repeat(w, n)
    fj = np.repeat(by, n) + k // np.repeat(w, n)
    ones = np.ones(len(ft), bool)
    return Fragments(ft, fi, fj, ones, ~ones)


def rasterize(
    tris: Triangles,
    width: int,
    height: int,
    traversal: str = "bbox",
    band: float = EDGE_AMBIGUITY_SUBPIXELS,
    coverage: str = "edge_functions",
) -> Fragments:
    """Covered fragments from the chosen traversal (or, under softpipe_scanline coverage,
    from `softpipe.rasterize`), plus (with band > 0) the uncovered fragments within `band`
    subpixels of an edge, which the ambiguity mask needs."""
    return Fragments.concatenate(fragment_batches(tris, width, height, traversal, band, coverage))


def fragment_batches(
    tris: Triangles,
    width: int,
    height: int,
    traversal: str = "bbox",
    band: float = EDGE_AMBIGUITY_SUBPIXELS,
    coverage: str = "edge_functions",
):
    """The fragments of `rasterize`, in batches of at most about BATCH, by the coverage rule
    (COVERAGES)."""
    yield from COVERAGES[coverage].batches(tris, width, height, traversal, band)


def edge_function_batches(tris: Triangles, width: int, height: int, traversal: str, band: float):
    """The traversal's covered fragments and (band > 0) the band's: the bounding-box
    traversal streams its tiles, the others are cut into batches after traversal."""
    if traversal == "bbox":  # finds the band's fragments in the same pass
        yield from _rebatch(bounding_box_batches(tris, width, height, band))
        return
    covered = twin(TRAVERSALS[traversal].traverse, sys.modules[__name__])(tris, width, height)
    for start in range(0, len(covered), BATCH):
        part = covered.slice(start, start + BATCH)
        part.near_edge = near_edge(tris, part.t, part.i, part.j, band)
        yield part
    if band > 0:
        for ring in _rebatch(bounding_box_batches(tris, width, height, band)):
            yield ring.select(~ring.covered)


def softpipe_batches(tris: Triangles, width: int, height: int, traversal: str, band: float):
    """softpipe's covered pixels (`softpipe.rasterize`, whatever the traversal), then the
    band's other fragments (those the bounding-box traversal finds within `band` of an edge
    that softpipe does not cover)."""
    t, i, j = softpipe.rasterize(tris.input_window, width, height)
    none = np.zeros(len(t), bool)
    covered = Fragments(t, i, j, ~none, none)
    for start in range(0, len(covered), BATCH):
        part = covered.slice(start, start + BATCH)
        part.near_edge = near_edge(tris, part.t, part.i, part.j, band)
        yield part
    if band > 0:
        drawn = np.sort(t * (width * height) + j * width + i)
        for ring in _rebatch(bounding_box_batches(tris, width, height, band)):
            key = ring.t * (width * height) + ring.j * width + ring.i
            found = np.minimum(np.searchsorted(drawn, key), max(len(drawn) - 1, 0))
            inside = (drawn[found] == key) if len(drawn) else np.zeros(len(key), bool)
            ring = ring.select(~inside)
            ring.covered = np.zeros(len(ring), bool)
            yield ring


def snapped_orientation(window: np.ndarray, area: np.ndarray):
    """(drawn, front) from the snapped triangle: it has area, and it is counter-clockwise."""
    return area != 0, area > 0


def softpipe_orientation(window: np.ndarray, area: np.ndarray):
    """(drawn, front) as softpipe's float32 setup decides them (`softpipe.setup`)."""
    return softpipe.setup(window)


def profile_grid(subpixel_bits: int) -> int:
    """Edge functions on the profile's own subpixel grid."""
    return subpixel_bits


def reference_grid(subpixel_bits: int) -> int:
    """Edge functions on the reference's 1/256 grid, whatever the profile's."""
    return SUBPIXEL_BITS


@dataclass(frozen=True)
class Coverage:
    """A coverage rule (conventions.Profile.coverage) as the stages call it.

    grid_bits(subpixel_bits) -> the bits vertices are snapped to for the edge functions;
    orientation(window (T, 3, 3), snapped area (T,)) -> (drawn, front), which triangles are
    drawn and which face front; batches(tris, width, height, traversal, band) -> the
    covered fragments and the band's, in batches."""

    grid_bits: Callable
    orientation: Callable
    batches: Callable


COVERAGES = RuleTable(
    "coverage",
    {
        # vertices snapped to the profile's subpixel bits, integer edge functions, the fill rule
        "edge_functions": Coverage(profile_grid, snapped_orientation, edge_function_batches),
        # softpipe's float32 scanline setup decides; the edge functions, at 1/256 pixel, serve the band
        "softpipe_scanline": Coverage(reference_grid, softpipe_orientation, softpipe_batches),
    },
)


def _rebatch(batches):
    """Join consecutive small batches into ones of about BATCH fragments."""
    pending, size = [], 0
    for part in batches:
        pending.append(part)
        size += len(part)
        if size >= BATCH:
            yield Fragments.concatenate(pending)
            pending, size = [], 0
    if pending:
        yield Fragments.concatenate(pending)


# --- Interpolation --------------------------------------------------------------------------------


def barycentrics(tris: Triangles, frags: Fragments) -> np.ndarray:
    """Screen-space barycentric weights (N, 3) of each fragment's pixel centre with respect
    to the unsnapped triangle: λ_k = area(p, next, next-next) / area(triangle), in float64.
    Where the unsnapped triangle has (nearly) no area, the snapped one's exact edge
    functions are used instead."""
    v = tris.window[frags.t].astype(np.float64)  # (N, 3, 3)
    px = frags.i + PIXEL_CENTER
    py = frags.j + PIXEL_CENTER
    a, b = v[:, [1, 2, 0]], v[:, [2, 0, 1]]
    e = (b[..., 0] - a[..., 0]) * (py[:, None] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (px[:, None] - a[..., 0])
    total = e.sum(axis=1, keepdims=True)
    flat = np.abs(total[:, 0]) < 1e-9
    if flat.any():
        e[flat] = tris.edge_values(frags.t[flat], frags.i[flat], frags.j[flat])
        total[flat] = e[flat].sum(axis=1, keepdims=True)
    return e / total


def perspective_correct(screen_weights: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Perspective-correct weights from screen-space ones: b_k = (λ_k / w_k) / Σ(λ_j / w_j),
    where w_k are the clip-space w of the three vertices."""
    q = screen_weights / w
    return q / q.sum(axis=-1, keepdims=True)


def fragment_depth(
    tris: Triangles, frags: Fragments, method: str = "barycentric", rounding: str = "nearest", offset=None
) -> np.ndarray:
    """Window depth of each fragment as the stored 24-bit integers (see `depth_units`),
    interpolated by the rule `method` names (DEPTH_INTERPOLATIONS). offset (N,): a polygon
    offset per fragment (primitives.polygon_offset), added to the interpolated depth
    before it is clamped and stored (in float32 after plane_fma)."""
    return depth_units_by(DEPTH_INTERPOLATIONS[method](tris, frags), DEPTH_ROUNDINGS[rounding], offset)


def depth_units_by(z, round_to_integer: Callable = np.rint, offset=None) -> np.ndarray:
    """Interpolated window depths in [0, 1] -> the stored integers: z·(2²⁴−1) in float32,
    rounded by round_to_integer (a DEPTH_ROUNDINGS entry), with a polygon offset per
    fragment added to z first, in the precision of z."""
    if offset is not None:
        z = z + np.asarray(offset, z.dtype)
    z = np.clip(np.asarray(z, dtype=np.float32), 0, 1) * np.float32(DEPTH_MAX)
    return round_to_integer(z).astype(np.int64)


def depth_barycentric(tris: Triangles, frags: Fragments) -> np.ndarray:
    """z = Σ λ_k z_k with the float64 barycentrics of the unsnapped triangle: depth linear
    in window space, as the specification says."""
    return (barycentrics(tris, frags) * tris.window[frags.t, :, 2]).sum(axis=1)


def depth_plane_fma(tris: Triangles, frags: Fragments) -> np.ndarray:
    """llvmpipe's arithmetic: its float32 plane (`depth_plane_llvmpipe`) evaluated with two
    fused multiply-adds, clamped to 1."""
    a0, dzdx, dzdy = depth_plane_llvmpipe(tris)
    i, j = frags.i.astype(np.float32), frags.j.astype(np.float32)
    return np.minimum(fma32(dzdy[frags.t], j, fma32(dzdx[frags.t], i, a0[frags.t])), np.float32(1))


def depth_plane_softpipe(tris: Triangles, frags: Fragments) -> np.ndarray:
    """softpipe's arithmetic: see `softpipe.fragment_depth`."""
    return softpipe.fragment_depth(tris.input_window, frags.t, frags.i, frags.j)


DEPTH_INTERPOLATIONS = RuleTable(
    "depth_interpolation",
    {"barycentric": depth_barycentric, "plane_fma": depth_plane_fma, "plane_softpipe": depth_plane_softpipe},
)
"""conventions.Profile.depth_interpolation: f(triangles, fragments) -> window depth (N,)."""


def fma32(a, b, c) -> np.ndarray:
    """a·b + c rounded once to float32 (a fused multiply-add; the float32 product is exact
    in float64, so only the final rounding to float32 matters)."""
    return (a.astype(np.float64) * b.astype(np.float64) + c.astype(np.float64)).astype(np.float32)


def depth_plane_llvmpipe(tris: Triangles):
    """The depth plane z(i, j) = a0 + dzdx·i + dzdy·j (pixel indices i, j) as llvmpipe sets
    it up, all in float32 from the unsnapped window coordinates: with v0, v1, v2 in its
    setup order, 1/area = 1 / (dx01·dy20 − dy01·dx20), dzdx = dz01·dy20/area − dz20·dy01/area,
    dzdy = dz20·dx01/area − dz01·dx20/area, a0 = z0 − (dzdx·(x0 − ½) + dzdy·(y0 − ½)).
    Its setup order is (v1, v0, v2) of a counter-clockwise triangle, (v0, v1, v2) of a
    clockwise one. Measured: 13,739 of 13,739 bunny pixels bit-equal, where the
    barycentric form matched 64%."""
    setup_order = np.where(tris.front[:, None], [1, 0, 2], [0, 2, 1])  # undo our swap, then llvmpipe's
    v = np.take_along_axis(tris.window, setup_order[..., None], axis=1).astype(np.float32)
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = (v[:, k].T for k in range(3))
    dx01, dy01, dx20, dy20 = x0 - x1, y0 - y1, x2 - x0, y2 - y0
    with np.errstate(divide="ignore", invalid="ignore"):  # slivers flat in float, not after snapping
        ooa = np.float32(1) / (dx01 * dy20 - dy01 * dx20)
        dz01, dz20 = z0 - z1, z2 - z0
        dzdx = dz01 * (dy20 * ooa) - dz20 * (dy01 * ooa)
        dzdy = dz20 * (dx01 * ooa) - dz01 * (dx20 * ooa)
        half = np.float32(PIXEL_CENTER)
        a0 = z0 - (dzdx * (x0 - half) + dzdy * (y0 - half))
    return a0, dzdx, dzdy


DEPTH_ROUNDINGS = RuleTable("depth_rounding", {"nearest": np.rint, "truncate": np.trunc})
"""conventions.Profile.depth_rounding: to nearest (ties to even), or toward zero."""


def depth_units(z, rounding: str = "nearest") -> np.ndarray:
    """Window depth in [0, 1] -> the stored integers (`depth_units_by`), rounded by the rule
    `rounding` names (DEPTH_ROUNDINGS)."""
    return depth_units_by(z, DEPTH_ROUNDINGS[rounding])


# --- Hidden surfaces: the z-buffer ---------------------------------------------------------------

ORDER_BITS = 32
"""The z-buffer keeps (depth << ORDER_BITS) | (draw order + 1) per pixel: one integer whose
minimum is the GL_LESS survivor (the nearer fragment; on equal depth the earlier one)."""
ORDER_MASK = (1 << ORDER_BITS) - 1


@dataclass
class DepthBuffer:
    """The z-buffer (row-major, y up): per pixel the key (depth << ORDER_BITS) | (order + 1)
    of the nearest fragment so far, the cleared depth with order 0 where none passed.

    GL_LESS on 24-bit integers in draw order is computed without a loop over fragments:
    per pixel the minimum key over covered fragments wins, which is exactly the survivor
    of sequential GL_LESS tests (on equal depth the earlier stays), provided it beats the
    cleared value (a fragment at z = 1 never does: its key is above the clear key). A
    minimum does not depend on the order it is taken in, so fragments may arrive in
    batches, in any order. Under the reversed depth convention (GL_GREATER, cleared to 0)
    the keys hold DEPTH_MAX − depth, for which GL_GREATER is GL_LESS.

    bound: per pixel the derived depth bound of the visible fragment so far, kept when
    fragments bring bounds (profiles with a derived depth bound), else None."""

    key: np.ndarray
    reversed_: bool = False
    bound: np.ndarray | None = None

    @classmethod
    def cleared(cls, width: int, height: int, convention: str = DEPTH_CONVENTION, bounds: bool = False) -> DepthBuffer:
        func = DEPTH_CONVENTIONS[convention].func
        if func not in ("less", "greater"):
            raise ValueError(f"unknown depth function {func!r}")
        reversed_ = func == "greater"
        clear = int(round(DEPTH_CONVENTIONS[convention].clear * DEPTH_MAX))
        key = np.full(width * height, (DEPTH_MAX - clear if reversed_ else clear) << ORDER_BITS, dtype=np.int64)
        return cls(key, reversed_, np.zeros(width * height, np.int32) if bounds else None)

    def ordered(self, depth: np.ndarray) -> np.ndarray:
        """Stored depths -> the order in which GL_LESS on them is this buffer's test."""
        return DEPTH_MAX - depth if self.reversed_ else depth

    def test(self, frags: Fragments, depth: np.ndarray, order: np.ndarray, width: int, bound: np.ndarray | None = None):
        """Depth-test fragments with stored depths `depth`, draw orders `order` and (with a
        derived depth bound) their bounds."""
        c = frags.covered
        pixel, key = frags.j[c] * width + frags.i[c], (self.ordered(depth[c]) << ORDER_BITS) | (order[c] + 1)
        np.minimum.at(self.key, pixel, key)
        if self.bound is not None and bound is not None:  # the fragments that hold their pixel now
            won = self.key[pixel] == key
            self.bound[pixel[won]] = bound[c][won]

    @property
    def depth(self) -> np.ndarray:
        """The stored depth of each pixel (the cleared depth where nothing passed), int32:
        shifted into it in numpy's small buffers, with no int64 copy of the frame."""
        depth = np.right_shift(self.key, ORDER_BITS, out=np.empty(len(self.key), np.int32), casting="unsafe")
        return self.ordered(depth)

    @property
    def order(self) -> np.ndarray:
        """The draw order of each pixel's visible fragment, −1 where none."""
        return self.order_at(slice(None))

    def depth_at(self, pixel) -> np.ndarray:
        """`depth` at the pixels `pixel` picks, with no temporary the size of the frame."""
        return self.ordered(self.key[pixel] >> ORDER_BITS)

    def order_at(self, pixel) -> np.ndarray:
        """`order` at the pixels `pixel` picks."""
        return (self.key[pixel] & ORDER_MASK) - 1


@dataclass(frozen=True)
class DepthBounds:
    """conventions.Profile.depth_bound as the stages call it: whether the z-buffer keeps a
    bound per pixel (per_fragment), and the bound (24-bit units) of each fragment of each
    kind of primitive: triangles(tris, frags, subpixel_bits), lines(window (S, 2, 3), frags,
    subpixel_bits), points(window (P, 3), frags, subpixel_bits) -> (N,) int64, or None."""

    per_fragment: bool
    triangles: Callable
    lines: Callable
    points: Callable


def derived_triangle_bounds(tris: Triangles, frags: Fragments, subpixel_bits: int) -> np.ndarray:
    """compare.derived_depth_bound of each triangle fragment, from its own triangle."""
    return derived_depth_bound(
        tris.window[frags.t],
        barycentrics(tris, frags),
        frags.i + PIXEL_CENTER,
        frags.j + PIXEL_CENTER,
        subpixel_bits,
    )


def derived_line_bounds(window: np.ndarray, frags: Fragments, subpixel_bits: int) -> np.ndarray:
    return derived_line_depth_bound(window[frags.t], subpixel_bits)


def derived_point_bounds(window: np.ndarray, frags: Fragments, subpixel_bits: int) -> np.ndarray:
    return derived_point_depth_bound(window[frags.t])


def no_bounds(*_) -> None:
    """The profile reproduces the driver's depth arithmetic: compare allows one unit."""
    return None


DEPTH_BOUNDS = RuleTable(
    "depth_bound",
    {
        "derived": DepthBounds(True, derived_triangle_bounds, derived_line_bounds, derived_point_bounds),
        "one_unit": DepthBounds(False, no_bounds, no_bounds, no_bounds),
    },
)


def depth_test(
    frags: Fragments, depth: np.ndarray, order: np.ndarray, width: int, height: int, convention: str = DEPTH_CONVENTION
) -> DepthBuffer:
    """The z-buffer after all `frags` (see DepthBuffer)."""
    zbuffer = DepthBuffer.cleared(width, height, convention)
    zbuffer.test(frags, depth, order, width)
    return zbuffer


@dataclass
class Rivals:
    """Fragments that may decide a pixel's ambiguity, gathered batch by batch while the
    z-buffer fills: each covered or near-edge fragment within DEPTH_AMBIGUITY_UNITS of the
    pixel's depth so far (depths only fall, so no other can be a rival in the end). Under a
    derived depth bound, within its own bound plus that of the pixel's visible fragment so
    far (a later winner with a larger bound could have counted a rival dropped before it)."""

    pixel: np.ndarray
    order: np.ndarray
    depth: np.ndarray
    covered: np.ndarray
    near_edge: np.ndarray
    bound: np.ndarray

    @classmethod
    def of(
        cls,
        frags: Fragments,
        depth: np.ndarray,
        order: np.ndarray,
        zbuffer: DepthBuffer,
        width: int,
        bound: np.ndarray | None = None,
    ):
        pixel = frags.j * width + frags.i
        bound = np.zeros(len(frags), np.int64) if bound is None else bound
        margin = _margin(bound, zbuffer.bound[pixel] if zbuffer.bound is not None else 0)
        keep = (frags.covered | frags.near_edge) & (
            zbuffer.ordered(depth) <= (zbuffer.key[pixel] >> ORDER_BITS) + margin
        )
        # kept to the end of the pass, so in the smallest types that hold them (24-bit depths and bounds)
        narrow = (order[keep].astype(np.int32), depth[keep].astype(np.int32))
        return cls(pixel[keep], *narrow, frags.covered[keep], frags.near_edge[keep], bound[keep].astype(np.int32))

    @classmethod
    def concatenate(cls, parts) -> Rivals:
        parts = list(parts)
        if not parts:
            z = np.zeros(0, np.int64)
            return cls(z, z, z, z.astype(bool), z.astype(bool), z)
        fields = ("pixel", "order", "depth", "covered", "near_edge", "bound")
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in fields))


def _margin(rival_bound, winner_bound):
    """How close in depth a rival must come to the visible fragment to make its pixel
    ambiguous: DEPTH_AMBIGUITY_UNITS, or the two fragments' derived bounds added."""
    return np.maximum(rival_bound + winner_bound, DEPTH_AMBIGUITY_UNITS)


def ambiguity(rivals: Rivals, zbuffer: DepthBuffer, width: int, height: int) -> np.ndarray:
    """Pixels whose outcome a legal difference in rounding could change (row-major, y up):
    the visible fragment lies within the edge band, or another fragment (covered, or
    within the band outside its triangle) is within DEPTH_AMBIGUITY_UNITS of the visible
    depth (or of the cleared depth, where nothing is visible); under a derived depth bound,
    within the two fragments' bounds added."""
    visible = rivals.covered & (zbuffer.order_at(rivals.pixel) == rivals.order)  # a triangle draws a pixel once
    ambiguous = np.zeros(width * height, bool)
    ambiguous[rivals.pixel[visible & rivals.near_edge]] = True
    winner_bound = zbuffer.bound[rivals.pixel] if zbuffer.bound is not None else 0
    rival = ~visible & (
        zbuffer.ordered(rivals.depth)
        <= zbuffer.ordered(zbuffer.depth_at(rivals.pixel)) + _margin(rivals.bound, winner_bound)
    )
    ambiguous[rivals.pixel[rival]] = True
    return ambiguous
