import numpy as np
from geometry_meshes import icosahedron

from shaderlab.geometry import (
    face_flip_count,
    hausdorff_distance,
    loop_subdivide,
    mean_surface_distance,
    simplify_qem,
    surface_distances,
)


def unit_sphere(levels=3):
    v, f = loop_subdivide(*icosahedron(), iterations=levels)
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


def test_identical_meshes_have_zero_distance(bunny):
    v, f = bunny
    d = surface_distances(v, f, v, f, n_samples=2000)
    assert d["hausdorff"] < 1e-12 and d["mean"] < 1e-12


def test_offset_spheres():
    v, f = unit_sphere()
    # concentric spheres of radius 1 and 1.1: every distance is about 0.1
    big = 1.1 * v
    h = hausdorff_distance(v, f, big, f, n_samples=5000)
    m = mean_surface_distance(v, f, big, f, n_samples=5000)
    assert 0.09 < m < 0.101 and 0.099 < h < 0.101
    # a translated copy: Hausdorff equals the shift along the shift axis (vertices included)
    shifted = v + [0.25, 0, 0]
    assert abs(hausdorff_distance(v, f, shifted, f, n_samples=5000) - 0.25) < 0.01


def test_one_sided_distances_differ():
    # a small patch of a sphere is close to the sphere; the sphere is far from the patch
    v, f = unit_sphere(2)
    patch = f[(v[f].mean(axis=1)[:, 2] > 0.9)]
    d = surface_distances(v, patch, v, f, n_samples=3000)
    assert d["a_to_b"][0] < 1e-9 and d["b_to_a"][0] > 1.5


def test_face_flip_count_detects_flips(bunny):
    v, f = bunny
    V, F = simplify_qem(v, f, target_faces=1500)
    assert face_flip_count(v, f, V, F) == 0
    flipped = F.copy()
    flipped[[3, 30, 300]] = flipped[[3, 30, 300]][:, ::-1]
    assert face_flip_count(v, f, V, flipped) == 3
    assert face_flip_count(v, f, v, f[:, ::-1]) == len(f)


def test_a_few_huge_triangles_keep_the_distances_exact_and_the_memory_bounded():
    """One triangle 10⁴ times the others' size (a ground quad beside a fine model, or a
    submission's wild vertex) once split into (10⁴)² cover points: 24 GB in a lab grader.
    Now the cover radius grows instead; the distances stay exact (against all triangles)."""
    from shaderlab.geometry.distance import COVER_BUDGET, ClosestPoints, point_triangle_distance

    v, f = unit_sphere(2)
    far = len(v)
    v = np.vstack([v, [[1e4, 0, 0], [0, 1e4, 0]]])
    f = np.vstack([f, [[0, far, far + 1]]])
    index = ClosestPoints(v, f)
    assert index.n_cover <= COVER_BUDGET * len(f) + 1024
    points = np.random.default_rng(3).normal(size=(500, 3)) * [1, 1, 1]
    points[:100] *= 3000  # some near the huge triangle
    d, _, _ = index.query(points)
    a, b, c = (v[f[:, k]] for k in range(3))
    brute = np.array([point_triangle_distance(np.repeat(p[None], len(f), 0), a, b, c).min() for p in points])
    np.testing.assert_allclose(d, brute, rtol=1e-9, atol=1e-9)
