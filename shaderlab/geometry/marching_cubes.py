"""Watertight marching cubes with a case table generated from first principles.

Conventions
-----------
* ``values[i, j, k]`` is the field at the point ``(i, j, k) * spacing``
  (the same convention as ``skimage.measure.marching_cubes``).
* A grid point is *inside* when ``value < level`` and *outside* otherwise, so
  for a signed distance function (negative inside) the surface encloses the
  solid and its triangle normals point towards increasing field value
  (outwards): a closed surface has positive signed volume.

How the 256-case table is built (once, at import, by :func:`build_case_table`)
-----------------------------------------------------------------------------
1. On each of the six cube faces the crossing points (mid-points of the face
   edges whose two corners differ) are joined by segments.  An ambiguous face
   (inside corners on one diagonal) always gets two segments that cut off the
   two *inside* corners.  This rule depends on the four face corners only, so
   the two cubes sharing a face draw the same segments: no cracks.
2. Each segment is directed so that, seen from outside the cube, the inside
   corners are on its right.  The directed segments then chain into closed
   loops around the inside region (each crossed cube edge has one incoming
   and one outgoing segment).
3. Each loop is triangulated with diagonals that never join two points lying
   on a common cube face, so every edge shared between cubes is a face segment
   used by exactly one triangle on each side: the welded output is a closed,
   consistently oriented 2-manifold away from the grid border.

Evaluation is vectorised over cells: compute the 8-bit case index of every
cell, look up its triangles (as cube-edge numbers), convert cube edges to
global grid-edge ids, and weld: one output vertex per crossed grid edge,
placed by linear interpolation ``p = a + t (b - a)``, ``t = (level - f(a)) / (f(b) - f(a))``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["marching_cubes", "build_case_table", "CUBE_EDGES"]

# corner c of a cell sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1)
CORNER_OFFSETS = np.array([[c & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)])

# the 12 cube edges as (corner a, corner b, axis) with b = a + unit step along axis
CUBE_EDGES = [(a, a | (1 << axis), axis) for axis in range(3) for a in range(8) if not a & (1 << axis)]
_EDGE_INDEX = {frozenset((a, b)): e for e, (a, b, _) in enumerate(CUBE_EDGES)}


def _cube_faces():
    """Six faces as (outward normal, four corners in cyclic order)."""
    faces = []
    for k in range(3):
        p, q = (k + 1) % 3, (k + 2) % 3
        for side in (0, 1):
            normal = np.zeros(3)
            normal[k] = 2 * side - 1
            ring = []
            for bp, bq in ((0, 0), (1, 0), (1, 1), (0, 1)):
                ring.append((side << k) | (bp << p) | (bq << q))
            faces.append((normal, ring))
    return faces


_CUBE_FACES = _cube_faces()
_EDGE_MIDPOINTS = np.array([(CORNER_OFFSETS[a] + CORNER_OFFSETS[b]) / 2.0 for a, b, _ in CUBE_EDGES])
# the two cube faces each cube edge lies on
_EDGE_ON_FACES = [{fi for fi, (_, ring) in enumerate(_CUBE_FACES) if a in ring and b in ring} for a, b, _ in CUBE_EDGES]


def _face_segments(case, normal, ring):
    """Directed segments (edge_from, edge_to) on one cube face for a case index."""
    inside = [bool(case >> c & 1) for c in ring]
    crossing = [i for i in range(4) if inside[i] != inside[(i + 1) % 4]]
    face_edge = [_EDGE_INDEX[frozenset((ring[i], ring[(i + 1) % 4]))] for i in range(4)]
    pairs = []  # (edge, edge, test corner that must lie on the right)
    if len(crossing) == 2:
        test = ring[inside.index(True)]
        pairs.append((face_edge[crossing[0]], face_edge[crossing[1]], test))
    elif len(crossing) == 4:
        # ambiguous face: cut off each inside corner separately
        for i in range(4):
            if inside[i]:
                pairs.append((face_edge[(i - 1) % 4], face_edge[i], ring[i]))
    segments = []
    for e0, e1, test in pairs:
        p, q, c = _EDGE_MIDPOINTS[e0], _EDGE_MIDPOINTS[e1], CORNER_OFFSETS[test]
        # seen from outside, inside corner on the right: ((q - p) x (c - p)) . n < 0
        if np.dot(np.cross(q - p, c - p), normal) < 0:
            segments.append((e0, e1))
        else:
            segments.append((e1, e0))
    return segments


def _loops(segments):
    """Chain directed segments into closed loops of cube-edge numbers."""
    successor = {}
    for e0, e1 in segments:
        assert e0 not in successor, "two segments leave the same edge"
        successor[e0] = e1
    assert sorted(successor) == sorted(successor.values()), "open chain of segments"
    loops, seen = [], set()
    for start in sorted(successor):
        if start in seen:
            continue
        loop, e = [], start
        while e not in seen:
            seen.add(e)
            loop.append(e)
            e = successor[e]
        loops.append(loop)
    return loops


def _share_face(e0, e1):
    return bool(_EDGE_ON_FACES[e0] & _EDGE_ON_FACES[e1])


def _triangulate_loop(loop):
    """Triangles (kept in loop order) whose diagonals never lie on a cube face."""
    if len(loop) == 3:
        return [tuple(loop)]
    # the triangle on side (loop[0], loop[1]) has apex loop[k]; recurse on both sides
    for k in range(2, len(loop)):
        left, right = loop[1 : k + 1], [loop[0]] + loop[k:]
        diagonals = []
        if len(left) > 2:
            diagonals.append((loop[1], loop[k]))
        if len(right) > 2:
            diagonals.append((loop[k], loop[0]))
        if any(_share_face(a, b) for a, b in diagonals):
            continue
        tris_left = _triangulate_loop(left) if len(left) > 2 else []
        tris_right = _triangulate_loop(right) if len(right) > 2 else []
        if tris_left is None or tris_right is None:
            continue
        return [(loop[0], loop[1], loop[k])] + tris_left + tris_right
    return None


def build_case_table():
    """(256, T, 3) cube-edge triangles padded with -1, and (256,) triangle counts."""
    per_case = []
    for case in range(256):
        segments = []
        for normal, ring in _CUBE_FACES:
            segments += _face_segments(case, normal, ring)
        triangles = []
        for loop in _loops(segments):
            tris = _triangulate_loop(loop)
            if tris is None:
                raise RuntimeError(f"no face-free triangulation for case {case}, loop {loop}")
            triangles += tris
        per_case.append(triangles)
    width = max(len(t) for t in per_case)
    table = np.full((256, width, 3), -1, dtype=np.int64)
    counts = np.zeros(256, dtype=np.int64)
    for case, tris in enumerate(per_case):
        counts[case] = len(tris)
        if tris:
            table[case, : len(tris)] = tris
    return table, counts


TRIANGLE_TABLE, TRIANGLE_COUNT = build_case_table()
assert (TRIANGLE_COUNT[1:255] > 0).all() and TRIANGLE_COUNT[0] == TRIANGLE_COUNT[255] == 0


def _case_indices(inside):
    """8-bit case index per cell: bit c set when corner c is inside."""
    nx, ny, nz = inside.shape
    bits = inside.view(np.uint8)  # bool is stored as one byte 0 / 1
    case = np.zeros((nx - 1, ny - 1, nz - 1), dtype=np.uint8)
    shifted = np.empty_like(case)
    for c, (dx, dy, dz) in enumerate(CORNER_OFFSETS):
        corner = bits[dx : nx - 1 + dx, dy : ny - 1 + dy, dz : nz - 1 + dz]
        np.left_shift(corner, np.uint8(c), out=shifted)
        np.bitwise_or(case, shifted, out=case)
    return case


def _edge_grid_shapes(shape):
    """Shapes of the arrays of grid edges along x, y and z, and their id offsets."""
    nx, ny, nz = shape
    shapes = [(nx - 1, ny, nz), (nx, ny - 1, nz), (nx, ny, nz - 1)]
    sizes = [int(np.prod(s)) for s in shapes]
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return shapes, offsets


def _cell_edge_ids(cells, shape):
    """(M, 12) global grid-edge ids of the 12 edges of each cell (i, j, k)."""
    shapes, offsets = _edge_grid_shapes(shape)
    ids = np.empty((len(cells), 12), dtype=np.int64)
    for e, (a, _, axis) in enumerate(CUBE_EDGES):
        base = cells + CORNER_OFFSETS[a]
        ids[:, e] = offsets[axis] + np.ravel_multi_index(base.T, shapes[axis])
    return ids


def _edge_vertices(edge_ids, values, level, spacing, origin):
    """Position of the crossing on each global grid edge (linear interpolation)."""
    shapes, offsets = _edge_grid_shapes(values.shape)
    axis = np.searchsorted(offsets, edge_ids, side="right") - 1
    points = np.empty((len(edge_ids), 3))
    for ax in range(3):
        sel = axis == ax
        a = np.stack(np.unravel_index(edge_ids[sel] - offsets[ax], shapes[ax]), axis=1)
        b = a.copy()
        b[:, ax] += 1
        fa = values[a[:, 0], a[:, 1], a[:, 2]]
        fb = values[b[:, 0], b[:, 1], b[:, 2]]
        # t = (level - f(a)) / (f(b) - f(a)); f(a), f(b) straddle the level, so f(b) != f(a)
        t = (level - fa) / (fb - fa)
        p = a.astype(np.float64)
        p[:, ax] += t
        points[sel] = p
    return points * spacing + origin


def marching_cubes(values, level=0.0, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """Extract the ``level`` iso-surface of a 3-D scalar field.

    Parameters
    ----------
    values : (nx, ny, nz) array, nx, ny, nz >= 2, finite
    level : iso-value; points with ``value < level`` are inside
    spacing : grid step along each axis
    origin : position of ``values[0, 0, 0]``

    Returns
    -------
    vertices : (V, 3) float64, one per crossed grid edge (welded)
    faces : (F, 3) int64, counter-clockwise seen from the side of larger values

    The surface is closed wherever it does not reach the border of the grid.
    """
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim != 3 or min(vals.shape) < 2:
        raise ValueError(f"values must be a 3-D array with every side >= 2, got shape {vals.shape}")
    if not np.isfinite(vals).all():
        raise ValueError("values contain non-finite entries")
    spacing = np.asarray(spacing, dtype=np.float64).reshape(-1)
    origin = np.asarray(origin, dtype=np.float64).reshape(-1)
    if spacing.shape != (3,) or not (spacing > 0).all():
        raise ValueError(f"spacing must be three positive numbers, got {spacing}")
    if origin.shape != (3,):
        raise ValueError(f"origin must be three numbers, got {origin}")
    level = float(level)

    case = _case_indices(vals < level).reshape(-1)
    # cells with corners on both sides (cases 0 and 255 are the only empty ones)
    active = np.flatnonzero((case != 0) & (case != 255))
    if len(active) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    active_case = case[active]
    counts = TRIANGLE_COUNT[active_case]
    cells = np.stack(np.unravel_index(active, tuple(n - 1 for n in vals.shape)), axis=1)
    edge_ids = _cell_edge_ids(cells, vals.shape)

    # one row per output triangle: its cell (row of edge_ids) and its slot in the case table
    owner = np.repeat(np.arange(len(active)), counts)
    slot = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    local = TRIANGLE_TABLE[active_case[owner], slot]  # (T, 3) cube edges
    global_edges = np.take_along_axis(edge_ids[owner], local, axis=1)

    used, faces = np.unique(global_edges, return_inverse=True)
    vertices = _edge_vertices(used, vals, level, spacing, origin)
    return vertices, faces.reshape(-1, 3).astype(np.int64)
