"""Quality measures between two meshes: sampled Hausdorff / mean distance, face flips.

Distances are *exact point-to-triangle* distances (kd-tree culled, see
:func:`reference.geometry.distance.closest_point_on_mesh`) from area-weighted
random samples of one surface to the other surface, in both directions.
"""

from __future__ import annotations

import numpy as np

from shaderlab.geometry.distance import closest_point_on_mesh
from shaderlab.geometry.mesh import face_normals, validate_mesh
from shaderlab.geometry.pointcloud import sample_surface

__all__ = ["surface_distances", "hausdorff_distance", "mean_surface_distance", "face_flip_count"]


def _one_way(va, fa, vb, fb, n_samples, seed, include_vertices):
    points, _, _ = sample_surface(va, fa, n_samples, seed)
    d_samples, _, _ = closest_point_on_mesh(vb, fb, points)
    d_max = d_samples.max() if len(d_samples) else 0.0
    if include_vertices:
        used = np.unique(fa)
        d_vertices, _, _ = closest_point_on_mesh(vb, fb, va[used])
        d_max = max(d_max, d_vertices.max())
    return float(d_max), float(d_samples.mean())


def surface_distances(vertices_a, faces_a, vertices_b, faces_b, n_samples=20000, seed=0, include_vertices=True):
    """Two-sided sampled distances between surfaces A and B.

    ``n_samples`` area-weighted points are drawn on each surface (seeded) and
    their exact distance to the other surface computed.  Returns a dict with

    * ``hausdorff``: max(max_a d(a, B), max_b d(b, A)), where the maxima also run
      over the mesh vertices when ``include_vertices`` (where errors peak);
    * ``mean``: (mean_a d(a, B) + mean_b d(b, A)) / 2 over the area-weighted samples;
    * ``a_to_b`` / ``b_to_a``: (max, mean) for each direction.
    """
    va, fa = validate_mesh(vertices_a, faces_a)
    vb, fb = validate_mesh(vertices_b, faces_b)
    n_samples = int(n_samples)
    if n_samples < 1:
        raise ValueError("n_samples must be positive")
    ab = _one_way(va, fa, vb, fb, n_samples, seed, include_vertices)
    ba = _one_way(vb, fb, va, fa, n_samples, None if seed is None else seed + 1, include_vertices)
    return {
        "hausdorff": max(ab[0], ba[0]),
        "mean": 0.5 * (ab[1] + ba[1]),
        "a_to_b": ab,
        "b_to_a": ba,
    }


def hausdorff_distance(vertices_a, faces_a, vertices_b, faces_b, n_samples=20000, seed=0):
    """Sampled two-sided Hausdorff distance (see :func:`surface_distances`)."""
    return surface_distances(vertices_a, faces_a, vertices_b, faces_b, n_samples, seed)["hausdorff"]


def mean_surface_distance(vertices_a, faces_a, vertices_b, faces_b, n_samples=20000, seed=0):
    """Sampled two-sided mean surface distance (see :func:`surface_distances`)."""
    return surface_distances(vertices_a, faces_a, vertices_b, faces_b, n_samples, seed)["mean"]


def face_flip_count(original_vertices, original_faces, vertices, faces):
    """Number of faces of (vertices, faces) that are flipped relative to the original.

    Definition: take the centroid of each face of the new mesh, find the
    closest point on the original surface (exact) and the original face that
    contains it; the face is flipped when its unit normal n and that original
    face's normal n0 satisfy n . n0 < 0.  Degenerate (zero-area) new faces
    count as flipped.
    """
    vo, fo = validate_mesh(original_vertices, original_faces)
    v, f = validate_mesh(vertices, faces)
    centroid = v[f].mean(axis=1)
    _, _, nearest = closest_point_on_mesh(vo, fo, centroid)
    n_new = face_normals(v, f)
    n_old = face_normals(vo, fo)[nearest]
    dot = np.einsum("ij,ij->i", n_new, n_old)
    degenerate = ~(np.linalg.norm(n_new, axis=1) > 0)
    return int(((dot < 0) | degenerate).sum())
