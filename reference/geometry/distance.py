"""Exact point-to-triangle distances, vectorised, with kd-tree culling for meshes."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .mesh import validate_mesh

__all__ = ["closest_point_on_triangles", "point_triangle_distance", "closest_point_on_mesh"]


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def closest_point_on_triangles(points, a, b, c):
    """Closest point on triangle (a_i, b_i, c_i) to points_i, all arrays (M, 3).

    Ericson, *Real-Time Collision Detection*, 5.1.5: classify the point into
    the Voronoi regions of the vertices, edges and face of the triangle, in
    that order; the first region that applies gives the answer.
    """
    p = np.asarray(points, dtype=np.float64)
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp = p - b
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    cp = p - c
    d5, d6 = _dot(ab, cp), _dot(ac, cp)

    result = np.empty_like(p)
    done = np.zeros(len(p), dtype=bool)

    def assign(mask, value):
        sel = mask & ~done
        result[sel] = value[sel] if np.ndim(value) == 2 else value
        done[sel] = True

    with np.errstate(divide="ignore", invalid="ignore"):
        assign((d1 <= 0) & (d2 <= 0), a)  # vertex region A
        assign((d3 >= 0) & (d4 <= d3), b)  # vertex region B
        assign((d6 >= 0) & (d5 <= d6), c)  # vertex region C
        vc = d1 * d4 - d3 * d2
        t_ab = d1 / (d1 - d3)
        assign((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + t_ab[:, None] * ab)  # edge AB
        vb = d5 * d2 - d1 * d6
        t_ac = d2 / (d2 - d6)
        assign((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + t_ac[:, None] * ac)  # edge AC
        va = d3 * d6 - d5 * d4
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        assign((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + t_bc[:, None] * (c - b))  # edge BC
        # face region: barycentric (u, v, w) = (va, vb, vc) / (va + vb + vc)
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        face = a + v[:, None] * ab + w[:, None] * ac
    rest = ~done
    if rest.any():
        result[rest] = face[rest]
        # degenerate (zero-area) triangles fall through with denom == 0: use the nearest vertex
        bad = rest & ~np.isfinite(result).all(axis=1)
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


def _cover_points(a, b, c):
    """Points on the triangles, with owners, so each triangle lies within r_cover of its points.

    A triangle whose centroid-to-corner radius r exceeds r_cover (the median
    radius) is split regularly into m^2 pieces, m = ceil(r / r_cover), and
    represented by the piece centroids (piece radius r / m <= r_cover).
    """
    centroid = (a + b + c) / 3.0
    radius = np.sqrt(np.max([((x - centroid) ** 2).sum(axis=1) for x in (a, b, c)], axis=0))
    r_cover = float(np.median(radius))
    if not r_cover > 0:
        r_cover = float(radius.max()) or 1.0
    m = np.maximum(1, np.ceil(radius / r_cover - 1e-12)).astype(np.int64)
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


def closest_point_on_mesh(vertices, faces, points, k_start=16, batch_size=200000):
    """Exact closest points on a triangle mesh.

    Every triangle is represented by one or more points on it such that the
    whole triangle lies within ``r_cover`` of them (large triangles are split,
    see :func:`_cover_points`).  Candidate triangles for a query point are the
    owners of its ``k`` nearest representative points (scipy cKDTree); the
    exact point-to-triangle distance is computed for each candidate.  The
    answer is certified exact when the best candidate distance ``d`` satisfies
    ``d <= d_k - r_cover`` (``d_k``: distance to the k-th representative),
    because every other triangle is at least that far away.  Uncertified
    points are retried with 4x more candidates, ending with all triangles.

    Returns ``(distances, closest_points, face_index)``.
    """
    v, f = validate_mesh(vertices, faces)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (M, 3), got {p.shape}")
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cover, owner, r_cover = _cover_points(a, b, c)
    tree = cKDTree(cover)
    n_faces, n_cover = len(f), len(cover)

    distance = np.full(len(p), np.inf)
    closest = np.zeros_like(p)
    face_index = np.full(len(p), -1, dtype=np.int64)
    todo = np.arange(len(p))
    k = min(k_start, n_cover)
    while len(todo):
        exhaustive = k >= n_cover
        step = max(1, batch_size // k)
        still = []
        for start in range(0, len(todo), step):
            idx = todo[start : start + step]
            if exhaustive:  # every triangle is a candidate
                cand = np.broadcast_to(np.arange(n_faces), (len(idx), n_faces))
                dk = np.full((len(idx), 1), np.inf)
            else:
                dk, nearest = tree.query(p[idx], k=k)
                dk, cand = dk.reshape(len(idx), -1), owner[nearest.reshape(len(idx), -1)]
            rep = np.repeat(idx, cand.shape[1])
            flat = cand.reshape(-1)
            q = closest_point_on_triangles(p[rep], a[flat], b[flat], c[flat])
            d = np.linalg.norm(p[rep] - q, axis=1).reshape(len(idx), -1)
            best = d.argmin(axis=1)
            rows = np.arange(len(idx))
            distance[idx] = d[rows, best]
            closest[idx] = q.reshape(len(idx), -1, 3)[rows, best]
            face_index[idx] = cand[rows, best]
            if not exhaustive:
                certified = d[rows, best] <= dk[:, -1] - r_cover
                still.append(idx[~certified])
        todo = np.concatenate(still) if still else np.zeros(0, dtype=np.int64)
        k = min(4 * k, n_cover)
    return distance, closest, face_index
