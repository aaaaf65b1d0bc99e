"""The quadric error metric of Garland & Heckbert (1997), shared by the two ways of
collapsing edges in ``simplification.py`` (one at a time from a heap, the definition) and
``batched_collapse.py`` (rounds of independent collapses, the fast path).

A quadric Q = [[A, b], [b^T, c]] measures the sum of squared distances v^T Q v of a point
v = (x, y, z, 1) to a set of planes.  Each function here is written once for scalars (the
heap loop) and, where the fast path needs it, once over arrays with the same formulas in
the same order, so that both paths compute the same costs and positions.
"""

from __future__ import annotations

import numpy as np

from shaderlab.geometry.mesh import face_areas, face_normals

# Q is stored as its 10 distinct entries: (a11, a12, a13, b1, a22, a23, b2, a33, b3, c)
CONDITION = 1e-6
# a new face whose edges at the moved vertex have |cos| above this is a needle: refuse
NEEDLE_COS = 0.9999


def face_quadrics(vertices, faces, area_weighted=True, normals=None):
    """(F, 10) fundamental quadrics K = w p p^T of the face planes p = (n, d); ``normals``:
    the faces' unit normals (`mesh.face_normals`), when already at hand."""
    normal = face_normals(vertices, faces) if normals is None else normals
    d = -np.einsum("ij,ij->i", normal, vertices.take(faces[:, 0], axis=0))
    plane = np.column_stack([normal, d])  # (F, 4)
    if area_weighted:
        area = face_areas(vertices, faces)
        weight = area / area.mean() if area.mean() > 0 else np.ones(len(faces))
    else:
        weight = np.ones(len(faces))
    rows, cols = np.triu_indices(4)
    return weight[:, None] * plane[:, rows] * plane[:, cols]


def vertex_quadrics(vertices, faces, area_weighted=True, normals=None):
    """(N, 10) vertex quadrics: sum of the quadrics of the faces around each vertex."""
    k = face_quadrics(vertices, faces, area_weighted, normals)
    # corner by corner, face by face: the order of np.add.at over the three corners
    at = faces.T.ravel()
    return np.column_stack([np.bincount(at, np.tile(k[:, j], 3), len(vertices)) for j in range(10)])


def quadric_error(q, x, y, z):
    """v^T Q v for v = (x, y, z, 1)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, c = q
    return (
        a11 * x * x
        + 2 * a12 * x * y
        + 2 * a13 * x * z
        + 2 * b1 * x
        + a22 * y * y
        + 2 * a23 * y * z
        + 2 * b2 * y
        + a33 * z * z
        + 2 * b3 * z
        + c
    )


def optimal_point(q):
    """Solve A x = -b by Cramer's rule; None when A is ill-conditioned."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    det = a11 * c11 + a12 * c12 + a13 * c13
    trace = a11 + a22 + a33
    if not det > CONDITION * trace * trace * trace:
        return None
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    # x = -A^{-1} b with A^{-1} = adj(A) / det (A symmetric)
    x = -(c11 * b1 + c12 * b2 + c13 * b3) / det
    y = -(c12 * b1 + c22 * b2 + c23 * b3) / det
    z = -(c13 * b1 + c23 * b2 + c33 * b3) / det
    return (x, y, z)


def best_on_segment(q, pu, pv):
    """Minimiser of v^T Q v on the segment [pu, pv] (closed form; the quadric is convex)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    dx, dy, dz = pv[0] - pu[0], pv[1] - pu[1], pv[2] - pu[2]
    # gradient / 2 at pu: A pu + b, and curvature along d: d^T A d
    gx = a11 * pu[0] + a12 * pu[1] + a13 * pu[2] + b1
    gy = a12 * pu[0] + a22 * pu[1] + a23 * pu[2] + b2
    gz = a13 * pu[0] + a23 * pu[1] + a33 * pu[2] + b3
    slope = gx * dx + gy * dy + gz * dz
    curvature = a11 * dx * dx + a22 * dy * dy + a33 * dz * dz + 2 * (a12 * dx * dy + a13 * dx * dz + a23 * dy * dz)
    if curvature > 0:
        t = min(1.0, max(0.0, -slope / curvature))
    else:  # flat along the edge: the cost is linear (or constant) in t
        t = 0.5 if slope == 0 else (0.0 if slope > 0 else 1.0)
    return (pu[0] + t * dx, pu[1] + t * dy, pu[2] + t * dz)


def optimal_points(q):
    """`optimal_point` over (10, K) quadrics (entry by entry, one row per entry): (3, K)
    positions and (K,) whether A was well-conditioned (columns where it is not hold no
    meaningful position)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    det = a11 * c11 + a12 * c12 + a13 * c13
    trace = a11 + a22 + a33
    ok = det > CONDITION * trace * trace * trace
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    with np.errstate(divide="ignore", invalid="ignore"):
        x = -(c11 * b1 + c12 * b2 + c13 * b3) / det
        y = -(c12 * b1 + c22 * b2 + c23 * b3) / det
        z = -(c13 * b1 + c23 * b2 + c33 * b3) / det
    return np.array([x, y, z]), ok


def best_on_segments(q, pu, pv):
    """`best_on_segment` over (10, K) quadrics and (3, K) segment ends: (3, K)."""
    a11, a12, a13, b1, a22, a23, b2, a33, b3, _ = q
    dx, dy, dz = pv - pu
    ux, uy, uz = pu
    gx = a11 * ux + a12 * uy + a13 * uz + b1
    gy = a12 * ux + a22 * uy + a23 * uz + b2
    gz = a13 * ux + a23 * uy + a33 * uz + b3
    slope = gx * dx + gy * dy + gz * dz
    curvature = a11 * dx * dx + a22 * dy * dy + a33 * dz * dz + 2 * (a12 * dx * dy + a13 * dx * dz + a23 * dy * dz)
    with np.errstate(divide="ignore", invalid="ignore"):
        flat = np.where(slope == 0, 0.5, np.where(slope > 0, 0.0, 1.0))
        t = np.where(curvature > 0, np.minimum(1.0, np.maximum(0.0, -slope / curvature)), flat)
    return np.array([ux + t * dx, uy + t * dy, uz + t * dz])


def collapse_targets(positions, quadrics, boundary, u, v, preserve_boundary):
    """The heap's `collapse_target` over arrays of edges (u, v): (cost, position, survivor,
    removed, allowed), allowed false where preserve_boundary forbids the collapse.

    Stored coordinate by coordinate, entry by entry: positions (3, N), quadrics (10, N),
    and the positions returned (3, K), so that every formula reads and writes whole
    contiguous rows instead of strided columns of (K, 3) and (K, 10) rows."""
    allowed = np.ones(len(u), bool)
    pinned = np.zeros(len(u), bool)  # one end on the boundary: it stays in place
    if preserve_boundary:
        bu, bv = boundary[u], boundary[v]
        allowed = ~(bu & bv)
        u, v = np.where(bv, v, u), np.where(bv, u, v)  # the boundary vertex survives
        pinned = bu | bv
    q = quadrics.take(u, axis=1) + quadrics.take(v, axis=1)
    p, solved = optimal_points(q)
    pu = positions.take(u, axis=1)
    # the segment minimiser for every edge: cheaper than selecting the ill-conditioned ones,
    # which are most of them on a smooth surface (92% of the 235k bunny's edges)
    p = np.where(solved & ~pinned, p, best_on_segments(q, pu, positions.take(v, axis=1)))
    p[:, pinned] = pu[:, pinned]
    cost = np.maximum(quadric_error(q, *p), 0.0)
    return cost, p, u, v, allowed
