import numpy as np
import pytest

from shaderlab.geometry import (
    contains,
    evaluate_on_grid,
    grid_points,
    loop_subdivide,
    marching_cubes,
    mesh_sdf,
    ray_parity_inside,
    sdf_box,
    sdf_capsule,
    sdf_difference,
    sdf_intersection,
    sdf_plane,
    sdf_smooth_difference,
    sdf_smooth_intersection,
    sdf_smooth_union,
    sdf_sphere,
    sdf_torus,
    sdf_union,
    winding_number,
)


def test_primitives_at_known_points():
    p = np.array([[0, 0, 0], [2, 0, 0], [0, 0, 3]], dtype=float)
    assert np.allclose(sdf_sphere((0, 0, 0), 1)(p), [-1, 1, 2])
    assert np.allclose(sdf_box((0, 0, 0), (1, 1, 1))(p), [-1, 1, 2])
    assert np.isclose(sdf_box((0, 0, 0), (1, 1, 1))(np.array([[2.0, 2.0, 1.0]]))[0], np.sqrt(2))
    assert np.allclose(sdf_plane((0, 0, 2), 1.0)(p), [-1, -1, 2])
    assert np.allclose(sdf_capsule((0, 0, -1), (0, 0, 1), 0.5)(p), [-0.5, 1.5, 1.5])
    torus = sdf_torus((0, 0, 0), 1.0, 0.25)
    assert np.allclose(torus(np.array([[1.0, 0, 0], [0, 0, 0], [0, 1.5, 0]])), [-0.25, 0.75, 0.25])


def test_csg_and_smooth_variants():
    a, b = sdf_sphere((-0.5, 0, 0), 1.0), sdf_sphere((0.5, 0, 0), 1.0)
    p = np.random.default_rng(0).uniform(-2, 2, (1000, 3))
    da, db = a(p), b(p)
    assert np.allclose(sdf_union(a, b)(p), np.minimum(da, db))
    assert np.allclose(sdf_intersection(a, b)(p), np.maximum(da, db))
    assert np.allclose(sdf_difference(a, b)(p), np.maximum(da, -db))
    k = 0.2
    su, si, sd = sdf_smooth_union(a, b, k)(p), sdf_smooth_intersection(a, b, k)(p), sdf_smooth_difference(a, b, k)(p)
    # smooth min lies below min by at most k/4, equals it where |da - db| >= k
    assert np.all(su <= np.minimum(da, db) + 1e-12) and np.all(su >= np.minimum(da, db) - k / 4 - 1e-12)
    far = np.abs(da - db) >= k
    assert np.allclose(su[far], np.minimum(da, db)[far])
    assert np.all(si >= np.maximum(da, db) - 1e-12) and np.all(si <= np.maximum(da, db) + k / 4 + 1e-12)
    assert np.all(sd >= np.maximum(da, -db) - 1e-12)
    assert np.allclose(sdf_smooth_union(a, b, 1e-9)(p), np.minimum(da, db))
    with pytest.raises(ValueError):
        sdf_smooth_union(a, b, 0.0)


def test_grid_batches_do_not_change_values():
    shape = (9, 7, 5)
    f = sdf_union(sdf_torus((0, 0, 0), 0.5, 0.2), sdf_box((0.3, 0, 0), (0.2, 0.3, 0.4)))
    small, spacing = evaluate_on_grid(f, (-1, -1, -1), (1, 1, 1), shape, batch_size=7)
    big, _ = evaluate_on_grid(f, (-1, -1, -1), (1, 1, 1), shape, batch_size=10**6)
    direct = f(grid_points((-1, -1, -1), (1, 1, 1), shape)).reshape(shape)
    assert np.array_equal(small, big) and np.allclose(small, direct)
    assert np.allclose(spacing, [2 / 8, 2 / 6, 2 / 4])


def test_winding_number_and_parity_agree_on_bunny(bunny):
    v, f = bunny
    rng = np.random.default_rng(2)
    lo, hi = v.min(axis=0), v.max(axis=0)
    p = rng.uniform(lo - 0.1, hi + 0.1, (400, 3))
    w = winding_number(v, f, p)
    assert np.abs(w - np.round(w)).max() < 1e-6  # closed mesh: 0 or 1
    assert set(np.round(w).astype(int)) == {0, 1}
    assert np.array_equal(w > 0.5, ray_parity_inside(v, f, p))
    assert np.array_equal(contains(v, f, p), contains(v, f, p, method="parity"))


def test_mesh_sdf_of_a_sphere_mesh(ico):
    v, f = loop_subdivide(*ico, iterations=3)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)  # vertices on the unit sphere
    p = np.random.default_rng(5).uniform(-1.5, 1.5, (500, 3))
    exact = np.linalg.norm(p, axis=1) - 1.0
    for sign in ("winding", "parity"):
        d = mesh_sdf(v, f, p, sign=sign)
        assert np.abs(d - exact).max() < 0.01  # chordal error of the 1280-face sphere
        assert np.array_equal(d < 0, winding_number(v, f, p) > 0.5)


def test_mesh_sdf_round_trip_through_marching_cubes(ico):
    # sample the SDF of a closed mesh on a grid and re-extract the surface
    v, f = loop_subdivide(*ico, iterations=2)
    v = 0.8 * v / np.linalg.norm(v, axis=1, keepdims=True)
    values, spacing = evaluate_on_grid(lambda p: mesh_sdf(v, f, p), (-1, -1, -1), (1, 1, 1), (24, 24, 24))
    mv, mf = marching_cubes(values, 0.0, spacing=spacing, origin=(-1, -1, -1))
    assert np.abs(np.linalg.norm(mv, axis=1) - 0.8).max() < np.linalg.norm(spacing)
