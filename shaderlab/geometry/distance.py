"""Exact point-to-triangle distances, vectorised, with kd-tree culling for meshes."""

from __future__ import annotations

import numpy as np

from shaderlab.extras import require
from shaderlab.geometry.mesh import validate_mesh

cKDTree = require("scipy.spatial", "geometry").cKDTree

__all__ = [
    "closest_point_on_triangles",
    "point_triangle_distance",
    "closest_point_on_mesh",
    "ClosestPoints",
    "ClosestPointsNearVertex",
]


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def closest_point_on_triangles(points, a, b, c):
    """Closest point on triangle (a_i, b_i, c_i) to points_i, all arrays (M, 3).

    Ericson, *Real-Time Collision Detection*, 5.1.5: classify the point into
    the Voronoi regions of the vertices, edges and face of the triangle, in
    that order; the first region that applies gives the answer, computed only
    for the points in that region.
    """
    p = np.asarray(points, dtype=np.float64)
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp = p - b
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    cp = p - c
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    regions = (
        (d1 <= 0) & (d2 <= 0),  # vertex A
        (d3 >= 0) & (d4 <= d3),  # vertex B
        (d6 >= 0) & (d5 <= d6),  # vertex C
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),  # edge AB
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),  # edge AC
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),  # edge BC
    )
    region = np.select(regions, np.arange(len(regions)), len(regions))  # the first that applies; 6: the face

    def rows(x, s):  # x[s] for (M, 3) x: numpy 2's take gathers rows several times faster
        return x.take(s, axis=0)

    result = np.empty_like(p)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k, value in enumerate(
            (
                lambda s: rows(a, s),
                lambda s: rows(b, s),
                lambda s: rows(c, s),
                lambda s: rows(a, s) + (d1[s] / (d1[s] - d3[s]))[:, None] * rows(ab, s),
                lambda s: rows(a, s) + (d2[s] / (d2[s] - d6[s]))[:, None] * rows(ac, s),
                lambda s: (
                    rows(b, s) + ((d4[s] - d3[s]) / ((d4[s] - d3[s]) + (d5[s] - d6[s])))[:, None] * rows(c - b, s)
                ),
                # the face: barycentric (u, v, w) = (va, vb, vc) / (va + vb + vc)
                lambda s: (
                    rows(a, s)
                    + (vb[s] / (va[s] + vb[s] + vc[s]))[:, None] * rows(ab, s)
                    + (vc[s] / (va[s] + vb[s] + vc[s]))[:, None] * rows(ac, s)
                ),
            )
        ):
            s = np.flatnonzero(region == k)
            if len(s):
                result[s] = value(s)
    # degenerate (zero-area) triangles fall through with denom == 0: use the nearest vertex
    bad = (region == len(regions)) & ~np.isfinite(result).all(axis=1)
    if bad.any():
        candidates = np.stack([a[bad], b[bad], c[bad]], axis=1)
        d = np.linalg.norm(candidates - p[bad, None], axis=2)
        result[bad] = candidates[np.arange(bad.sum()), d.argmin(axis=1)]
    return result


def point_triangle_distance(points, a, b, c):
    """Euclidean distance from points_i to triangle (a_i, b_i, c_i)."""
    q = closest_point_on_triangles(points, a, b, c)
    return np.linalg.norm(np.asarray(points, float) - q, axis=1)


def _sub_triangle_centroids(m):
    """Barycentric centroids of the m^2 sub-triangles of a regular m-fold split."""
    rows = []
    for i in range(m):
        for j in range(m - i):
            rows.append(((i + 1 / 3) / m, (j + 1 / 3) / m))  # upward sub-triangle
            if i + j < m - 1:
                rows.append(((i + 2 / 3) / m, (j + 2 / 3) / m))  # downward sub-triangle
    uv = np.array(rows)
    return np.column_stack([1.0 - uv.sum(axis=1), uv])


COVER_BUDGET = 16
"""Cover points per triangle, on average, at most (plus 1024 in all)."""


def _cover_points(a, b, c):
    """Points on the triangles, with owners, so each triangle lies within r_cover of its points.

    A triangle whose centroid-to-corner radius r exceeds r_cover (the median
    radius) is split regularly into m^2 pieces, m = ceil(r / r_cover), and
    represented by the piece centroids (piece radius r / m <= r_cover). Where a
    few triangles are far larger than the median (a ground quad beside a fine
    model, a wild vertex) r_cover doubles until the pieces number at most
    COVER_BUDGET per triangle: the answers stay exact, the queries test more
    candidates, and the memory stays bounded.
    """
    centroid = (a + b + c) / 3.0
    radius = np.sqrt(np.max([((x - centroid) ** 2).sum(axis=1) for x in (a, b, c)], axis=0))
    r_cover = float(np.median(radius))
    if not r_cover > 0:
        r_cover = float(radius.max()) or 1.0
    while True:
        m = np.maximum(1, np.ceil(radius / r_cover - 1e-12)).astype(np.int64)
        if (m.astype(np.float64) ** 2).sum() <= COVER_BUDGET * len(m) + 1024:
            break
        r_cover *= 2.0
    points, owners = [centroid[m == 1]], [np.flatnonzero(m == 1)]
    for level in np.unique(m[m > 1]):
        tri = np.flatnonzero(m == level)
        bary = _sub_triangle_centroids(int(level))  # (P, 3)
        pts = (
            bary[None, :, 0, None] * a[tri, None]
            + bary[None, :, 1, None] * b[tri, None]
            + bary[None, :, 2, None] * c[tri, None]
        )
        points.append(pts.reshape(-1, 3))
        owners.append(np.repeat(tri, len(bary)))
    return np.vstack(points), np.concatenate(owners), r_cover


class ClosestPoints:
    """Exact closest points on one triangle mesh, for any number of queries.

    Every triangle is represented by one or more points on it such that the
    whole triangle lies within ``r_cover`` of them (large triangles are split,
    see :func:`_cover_points`), and the points go into a kd-tree (scipy
    cKDTree), built once here.  Candidate triangles for a query point are the
    owners of its ``k`` nearest representative points; the exact
    point-to-triangle distance is computed once for each distinct candidate.
    The answer is certified exact when the best candidate distance ``d``
    satisfies ``d <= d_k - r_cover`` (``d_k``: distance to the k-th
    representative), because every other triangle is at least that far away.
    Uncertified points are retried with 4x more candidates, ending with all
    triangles.
    """

    def __init__(self, vertices, faces):
        v, f = validate_mesh(vertices, faces)
        self.a, self.b, self.c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        cover, self.owner, self.r_cover = _cover_points(self.a, self.b, self.c)
        self.tree = cKDTree(cover)
        self.n_faces, self.n_cover = len(f), len(cover)

    def query(self, points, k_start=16, batch_size=32768, certified=True):
        """``(distances, closest_points, face_index)`` of each point (M, 3).  With
        ``certified=False`` only the first ``k_start`` candidates are tried: the nearest
        of them, which is the closest point wherever the certificate holds (80% of the
        input vertices of the 235k bunny against its 10% simplification at k = 16)."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points must have shape (M, 3), got {p.shape}")
        distance = np.full(len(p), np.inf)
        closest = np.zeros_like(p)
        face_index = np.full(len(p), -1, dtype=np.int64)
        todo = np.arange(len(p))
        k = min(k_start, self.n_cover)
        while len(todo):
            exhaustive = k >= self.n_cover
            step = max(1, batch_size // k)
            still = []
            for start in range(0, len(todo), step):
                idx = todo[start : start + step]
                if exhaustive:  # every triangle is a candidate
                    cand = np.broadcast_to(np.arange(self.n_faces), (len(idx), self.n_faces))
                    dk = np.full((len(idx), 1), np.inf)
                else:
                    dk, nearest = self.tree.query(p[idx], k=k)
                    dk, cand = dk.reshape(len(idx), -1), self.owner[nearest.reshape(len(idx), -1)]
                d, q = self._candidates(p, idx, cand)
                best = d.argmin(axis=1)
                rows = np.arange(len(idx))
                distance[idx] = d[rows, best]
                closest[idx] = q[rows, best]
                face_index[idx] = cand[rows, best]
                if not exhaustive and certified:
                    sure = d[rows, best] <= dk[:, -1] - self.r_cover
                    still.append(idx[~sure])
            todo = np.concatenate(still) if still else np.zeros(0, dtype=np.int64)
            k = min(4 * k, self.n_cover)
        return distance, closest, face_index

    def _candidates(self, p, idx, cand):
        """Distances (B, k) and closest points (B, k, 3) of points p[idx] to their candidate
        triangles, each distinct (point, triangle) pair computed once; a repeat keeps
        distance inf, so the first occurrence wins ties as before."""
        order = np.argsort(cand, axis=1, kind="stable")
        ranked = np.take_along_axis(cand, order, axis=1)
        first = np.ones(cand.shape, bool)
        first[:, 1:] = ranked[:, 1:] != ranked[:, :-1]
        np.put_along_axis(first, order, first.copy(), axis=1)
        row, col = np.nonzero(first)
        flat = cand[row, col]
        pr = p.take(idx[row], axis=0)  # rows gathered by take, as in ClosestPointsNearVertex
        closest = closest_point_on_triangles(pr, *(x.take(flat, axis=0) for x in (self.a, self.b, self.c)))
        q = np.zeros(cand.shape + (3,))
        q[row, col] = closest
        d = np.full(cand.shape, np.inf)
        d[row, col] = np.linalg.norm(pr - closest, axis=1)
        return d, q


class ClosestPointsNearVertex:
    """Closest points among the triangles around the nearest vertex of a mesh: the exact
    closest point wherever it lies on one of them, which is where the triangles are small
    against the distance between their vertices and the query; an approximation for
    points near a finely tessellated surface (the input of a simplification) that costs
    one nearest-vertex query and a fan of point-triangle tests."""

    def __init__(self, vertices, faces):
        self.v, self.f = validate_mesh(vertices, faces)
        corners = self.f.ravel()
        order = np.argsort(corners)
        self.fan = order // 3  # faces, grouped by vertex
        self.start = np.concatenate([[0], np.cumsum(np.bincount(corners, minlength=len(self.v)))])
        self.corners = [self.v.take(self.f[:, k], axis=0) for k in range(3)]  # of every face
        self.tree = cKDTree(self.v, balanced_tree=False)  # built in 2/3 of the time, queried as fast

    def query(self, points):
        """``(distances, closest_points, face_index)`` of each point (M, 3)."""
        p = np.asarray(points, dtype=np.float64)
        _, nearest = self.tree.query(p)
        size = self.start[nearest + 1] - self.start[nearest]
        first = np.cumsum(size) - size
        row = np.repeat(np.arange(len(p)), size)
        face = self.fan[np.repeat(self.start[nearest], size) + np.arange(size.sum()) - np.repeat(first, size)]
        # rows gathered by take: several times faster than fancy indexing in numpy 2
        pr = p.take(row, axis=0)
        q = closest_point_on_triangles(pr, *(corner.take(face, axis=0) for corner in self.corners))
        d = np.linalg.norm(pr - q, axis=1)
        best = first + _argmin_per_group(d, first, size)
        return d[best], q.take(best, axis=0), face[best]


def _argmin_per_group(values, first, size):
    """Index within each group (consecutive runs starting at `first`, non-empty) of its minimum."""
    low = np.minimum.reduceat(values, first)
    hit = values == np.repeat(low, size)
    position = np.arange(len(values)) - np.repeat(first, size)
    return np.minimum.reduceat(np.where(hit, position, len(values)), first)


def closest_point_on_mesh(vertices, faces, points, k_start=16, batch_size=32768):
    """Exact closest points on a triangle mesh: ``(distances, closest_points,
    face_index)``.  One query of a :class:`ClosestPoints` index; build the index
    once to query the same mesh repeatedly."""
    return ClosestPoints(vertices, faces).query(points, k_start, batch_size)
