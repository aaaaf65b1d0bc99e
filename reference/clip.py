"""Clipping: Cohen-Sutherland for 2D segments, Sutherland-Hodgman for triangles in
homogeneous clip space.

The polygon clipper computes in float32 with exactly the operations of Mesa's clipper
(plane distance, t = d_out / (d_out − d_in), p = out + t·(in − out)), so clipped vertices
land on the same subpixels as on llvmpipe.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shaderlab.conventions import CLIP_PLANES

# --- Cohen-Sutherland ---------------------------------------------------------------------

INSIDE, LEFT, RIGHT, BOTTOM, TOP = 0, 1, 2, 4, 8


def outcode(x: float, y: float, rect) -> int:
    """The 4-bit region code of (x, y) against rect = (xmin, ymin, xmax, ymax)."""
    xmin, ymin, xmax, ymax = rect
    code = INSIDE
    if x < xmin:
        code |= LEFT
    elif x > xmax:
        code |= RIGHT
    if y < ymin:
        code |= BOTTOM
    elif y > ymax:
        code |= TOP
    return code


def cohen_sutherland(p0, p1, rect):
    """Clip the segment p0–p1 to rect = (xmin, ymin, xmax, ymax).

    Both outcodes 0000: accept. Their AND non-zero: both ends lie beyond one edge, reject.
    Otherwise move an outside end onto the edge its code names and repeat.
    Returns ((x0, y0), (x1, y1)) or None when nothing of the segment is inside.
    """
    xmin, ymin, xmax, ymax = (float(v) for v in rect)
    if xmin > xmax or ymin > ymax:
        raise ValueError(f"rect must be (xmin, ymin, xmax, ymax) with min <= max, got {rect!r}")
    (x0, y0), (x1, y1) = (tuple(float(v) for v in p0), tuple(float(v) for v in p1))
    c0, c1 = outcode(x0, y0, rect), outcode(x1, y1, rect)
    while True:
        if c0 == 0 and c1 == 0:
            return (x0, y0), (x1, y1)
        if c0 & c1:
            return None
        c = c0 or c1
        if c & TOP:
            x, y = x0 + (x1 - x0) * (ymax - y0) / (y1 - y0), ymax
        elif c & BOTTOM:
            x, y = x0 + (x1 - x0) * (ymin - y0) / (y1 - y0), ymin
        elif c & RIGHT:
            x, y = xmax, y0 + (y1 - y0) * (xmax - x0) / (x1 - x0)
        else:
            x, y = xmin, y0 + (y1 - y0) * (xmin - x0) / (x1 - x0)
        if c == c0:
            x0, y0, c0 = x, y, outcode(x, y, rect)
        else:
            x1, y1, c1 = x, y, outcode(x, y, rect)


# --- Sutherland-Hodgman in clip space ------------------------------------------------------


def plane_distances(clip: np.ndarray, planes=CLIP_PLANES) -> np.ndarray:
    """(..., 4) clip coordinates -> (..., P) signed distances a·x + b·y + c·z + d·w to the
    view-volume planes (conventions.CLIP_PLANES, or a depth convention's), inside where
    >= 0, in float32. Each plane has at most two non-zero coefficients of ±1, so every
    distance is one float32 sum of two terms, whatever the order."""
    c = np.asarray(clip, dtype=np.float32)[..., None, :]
    return (c * np.asarray(planes, dtype=np.float32)).sum(axis=-1, dtype=np.float32)


def outcodes(clip: np.ndarray, planes=CLIP_PLANES) -> np.ndarray:
    """A bit mask per vertex: bit k set when the vertex is outside plane k."""
    outside = plane_distances(clip, planes) < 0
    return (outside * (1 << np.arange(len(planes)))).sum(axis=-1)


def clip_polygon(vertices: np.ndarray, weights: np.ndarray, planes_mask: int = 0b111111, planes=CLIP_PLANES):
    """Sutherland-Hodgman: clip a convex polygon, (n, 4) float32 clip coordinates with
    (n, k) attribute weights carried along, against each plane in `planes_mask` in turn.

    Walking the edges (previous → current) of the polygon, a vertex inside the plane
    (distance d >= 0) is kept, and where an edge crosses the plane a new vertex is made,
    interpolated from the end a nearer the plane towards the other end b:
    t = d_a / (d_a − d_b), p = a + t·(b − a). This is Mesa's clipper, float32 throughout.
    Returns the clipped (m, 4) vertices, (m, k) weights and (m,) flags that are true for
    the vertices clipping made; m may be 0.
    """
    verts = [v for v in np.asarray(vertices, dtype=np.float32)]
    wts = [w for w in np.asarray(weights, dtype=np.float32)]
    made = [False] * len(verts)
    for k in range(len(planes)):
        if not planes_mask & (1 << k) or not verts:
            continue
        dist = [plane_distances(v, planes)[k] for v in verts]
        out_v, out_w, out_m = [], [], []
        prev = 0
        for cur in list(range(1, len(verts))) + [0]:  # edges v0→v1, v1→v2, ..., vn→v0, as Mesa walks them
            d_prev, d_cur = dist[prev], dist[cur]
            if d_prev >= 0:
                out_v.append(verts[prev])
                out_w.append(wts[prev])
                out_m.append(made[prev])
            if (d_prev >= 0) != (d_cur >= 0):  # the edge crosses the plane: make a vertex on it
                # Interpolate from the end nearer the plane (on a tie, from the inside one):
                # the shorter step loses less precision.
                i_out, i_in = (cur, prev) if d_cur < 0 else (prev, cur)
                near, far = (i_out, i_in) if -dist[i_out] < dist[i_in] else (i_in, i_out)
                t = np.float32(dist[near] / (dist[near] - dist[far]))
                out_v.append((verts[near] + t * (verts[far] - verts[near])).astype(np.float32))
                out_w.append((wts[near] + t * (wts[far] - wts[near])).astype(np.float32))
                out_m.append(True)
            prev = cur
        verts, wts, made = out_v, out_w, out_m
    if not verts:
        return (
            np.zeros((0, 4), np.float32),
            np.zeros((0, np.asarray(weights).shape[1]), np.float32),
            np.zeros(0, bool),
        )
    return np.array(verts, dtype=np.float32), np.array(wts, dtype=np.float32), np.array(made)


class ClippedTriangles(NamedTuple):
    triangles: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    made: np.ndarray


def clip_triangles(clip: np.ndarray, planes=CLIP_PLANES) -> ClippedTriangles:
    """Clip (T, 3, 4) float32 clip-space triangles to the view volume bounded by `planes`.

    Triangles wholly inside pass through untouched; those wholly outside one plane are
    dropped; the rest are clipped with Sutherland-Hodgman and fanned around the first
    vertex, which Mesa puts last in each fan triangle, (v_k, v_k+1, v_0): the corner
    order matters to the float arithmetic of the depth plane (measured on llvmpipe).

    Returns a ClippedTriangles: triangles (T', 3, 4); source (T',), the index of each one's
    input triangle; weights (T', 3, 3), each output vertex as barycentric weights of its
    source triangle's vertices, for interpolating attributes; made (T', 3), true for the
    vertices that clipping created. Output keeps input order.
    """
    clip = np.asarray(clip, dtype=np.float32)
    codes = outcodes(clip, planes)  # (T, 3)
    any_out = codes[:, 0] | codes[:, 1] | codes[:, 2]
    all_out = codes[:, 0] & codes[:, 1] & codes[:, 2]
    identity = np.eye(3, dtype=np.float32)

    keep = any_out == 0
    straddle = np.flatnonzero((any_out != 0) & (all_out == 0))
    pieces = []  # (source index, triangles, weights), assembled in source order below
    for t in straddle:
        poly, w, made = clip_polygon(clip[t], identity, int(any_out[t]), planes)
        if len(poly) < 3:
            continue
        fan = np.arange(1, len(poly) - 1)
        corners = np.stack([fan, fan + 1, np.zeros_like(fan)], axis=1)  # (v_k, v_k+1, v_0)
        pieces.append((t, poly[corners], w[corners], made[corners]))

    inside = np.flatnonzero(keep)
    sources = [inside] + [np.full(len(p[1]), p[0]) for p in pieces]
    triangles = [clip[inside]] + [p[1] for p in pieces]
    weights = [np.broadcast_to(identity, (len(inside), 3, 3))] + [p[2] for p in pieces]
    made = [np.zeros((len(inside), 3), bool)] + [p[3] for p in pieces]
    source = np.concatenate(sources).astype(np.int64)
    order = np.argsort(source, kind="stable")
    return ClippedTriangles(
        np.concatenate(triangles)[order],
        source[order],
        np.concatenate(weights).astype(np.float32)[order],
        np.concatenate(made)[order],
    )
