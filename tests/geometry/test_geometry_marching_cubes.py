import numpy as np
import pytest

from shaderlab.geometry import (
    euler_characteristic,
    evaluate_on_grid,
    is_manifold,
    is_watertight,
    marching_cubes,
    sdf_box,
    sdf_sphere,
    sdf_torus,
    signed_volume,
    surface_area,
)
from shaderlab.geometry.marching_cubes import TRIANGLE_COUNT, TRIANGLE_TABLE


def sphere_grid(n, radius=0.8):
    values, spacing = evaluate_on_grid(sdf_sphere((0, 0, 0), radius), (-1, -1, -1), (1, 1, 1), (n, n, n))
    return values, spacing


@pytest.mark.parametrize("n", [32, 128])
def test_sphere_is_closed_outward_and_accurate(n):
    r = 0.8
    values, spacing = sphere_grid(n, r)
    v, f = marching_cubes(values, 0.0, spacing=spacing, origin=(-1, -1, -1))
    assert is_watertight(f) and is_manifold(f)
    assert euler_characteristic(v, f) == 2
    assert signed_volume(v, f) > 0  # outward normals (towards increasing field)
    voxel_diagonal = np.linalg.norm(spacing)
    radial_error = np.abs(np.linalg.norm(v, axis=1) - r)
    assert radial_error.max() < voxel_diagonal
    area = surface_area(v, f)
    print(
        f"\nsphere {n}^3: {len(f)} faces, area error {area / (4 * np.pi * r * r) - 1:+.5f}, "
        f"max radial error {radial_error.max() / voxel_diagonal:.4f} voxel diagonals"
    )
    if n == 128:
        assert abs(area / (4 * np.pi * r * r) - 1) < 0.01
        assert abs(signed_volume(v, f) / (4 / 3 * np.pi * r**3) - 1) < 0.01


def test_agrees_with_skimage():
    from skimage.measure import marching_cubes as sk_marching_cubes

    values, spacing = sphere_grid(48)
    v, f = marching_cubes(values, 0.0, spacing=spacing)
    vs, fs, _, _ = sk_marching_cubes(values, 0.0, spacing=tuple(spacing))
    # both place one vertex per crossed grid edge by linear interpolation
    assert len(v) == len(vs)
    from scipy.spatial import cKDTree

    assert cKDTree(vs).query(v)[0].max() < 1e-6
    assert abs(surface_area(v, f) / surface_area(vs, fs) - 1) < 1e-3


def test_torus_and_level_and_spacing():
    torus = sdf_torus((0, 0, 0), 0.6, 0.25)
    values, spacing = evaluate_on_grid(torus, (-1, -1, -0.5), (1, 1, 0.5), (64, 64, 33))
    v, f = marching_cubes(values, 0.0, spacing=spacing, origin=(-1, -1, -0.5))
    assert is_watertight(f) and euler_characteristic(v, f) == 0
    assert signed_volume(v, f) > 0
    # a level other than zero: the offset surface of a box
    box = sdf_box((0, 0, 0), (0.5, 0.4, 0.3))
    values, spacing = evaluate_on_grid(box, (-1, -1, -1), (1, 1, 1), (41, 41, 41))
    v, f = marching_cubes(values, -0.1, spacing=spacing, origin=(-1, -1, -1))
    assert is_watertight(f) and euler_characteristic(v, f) == 2
    assert np.allclose(np.abs(v).max(axis=0), [0.4, 0.3, 0.2], atol=1e-9)


def test_random_fields_are_watertight_manifold():
    # ambiguous faces everywhere: the face rule must still give a crack-free, manifold mesh
    rng = np.random.default_rng(7)
    for _ in range(4):
        values = rng.standard_normal((18, 19, 20))
        for axis in range(3):  # keep the border outside so the surface is closed
            index = [slice(None)] * 3
            index[axis] = [0, -1]
            values[tuple(index)] = 1.0
        v, f = marching_cubes(values)
        assert is_watertight(f) and is_manifold(f)
        assert signed_volume(v, f) > 0


def test_case_table_symmetry():
    assert TRIANGLE_COUNT[0] == TRIANGLE_COUNT[255] == 0
    assert TRIANGLE_COUNT[1] == 1 and TRIANGLE_COUNT.max() <= 5
    # single-corner cases: one triangle cutting the three edges at that corner
    from shaderlab.geometry.marching_cubes import CUBE_EDGES

    for corner in range(8):
        tri = set(TRIANGLE_TABLE[1 << corner, 0].tolist())
        assert tri == {e for e, (a, b, _) in enumerate(CUBE_EDGES) if corner in (a, b)}


def test_inputs_validated_and_untouched():
    values, spacing = sphere_grid(16)
    copy = values.copy()
    marching_cubes(values, 0.0, spacing)
    assert np.array_equal(values, copy)
    with pytest.raises(ValueError, match="3-D"):
        marching_cubes(np.zeros((4, 4)))
    bad = values.copy()
    bad[3, 3, 3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        marching_cubes(bad)
    with pytest.raises(ValueError, match="spacing"):
        marching_cubes(values, 0.0, spacing=(1, -1, 1))
    v, f = marching_cubes(np.ones((5, 5, 5)))
    assert v.shape == (0, 3) and f.shape == (0, 3)
