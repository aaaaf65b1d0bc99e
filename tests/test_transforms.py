import numpy as np
import pytest

from shaderlab import transforms as T


def test_homogeneous_points_and_vectors():
    m = T.translate(1, 2, 3)
    assert np.allclose(T.point([1, 1, 1]), [1, 1, 1, 1])
    assert np.allclose(m @ T.point([1, 1, 1]), [2, 3, 4, 1])
    assert np.allclose(m @ T.vector([1, 1, 1]), [1, 1, 1, 0])  # directions ignore translation
    assert np.allclose(T.to_cartesian([2, 4, 6, 2]), [1, 2, 3])


def test_known_matrices():
    assert np.allclose(T.rotate_z(90) @ T.point([1, 0, 0]), [0, 1, 0, 1])
    assert np.allclose(T.rotate_x(90) @ T.point([0, 1, 0]), [0, 0, 1, 1])
    assert np.allclose(T.rotate_y(90) @ T.point([0, 0, 1]), [1, 0, 0, 1])
    assert np.allclose(T.rotate((1, 1, 1), 120) @ T.point([1, 0, 0]), [0, 1, 0, 1])  # cycles the axes
    assert np.allclose(T.scale(2, 3, 4) @ T.point([1, 1, 1]), [2, 3, 4, 1])
    assert np.allclose(T.shear(xy=2) @ T.point([0, 1, 0]), [2, 1, 0, 1])
    assert np.allclose(T.compose(T.translate(1, 0, 0), T.scale(2)) @ T.point([1, 0, 0]), [3, 0, 0, 1])


def test_rotation_is_orthonormal_and_inverse_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(20):
        r = T.rotate(rng.normal(size=3), rng.uniform(-360, 360))
        assert np.allclose(r[:3, :3] @ r[:3, :3].T, np.eye(3))
        assert np.isclose(np.linalg.det(r[:3, :3]), 1)
        m = T.compose(T.translate(*rng.normal(size=3)), r, T.scale(*rng.uniform(0.5, 2, 3)), T.shear(xy=0.3, zx=-0.2))
        assert np.allclose(np.linalg.inv(m) @ m, np.eye(4))
        p = rng.normal(size=(5, 3))
        assert np.allclose(T.transform_points(np.linalg.inv(m), T.transform_points(m, p)), p)


def test_look_at_is_orthonormal_and_puts_target_on_the_minus_z_axis():
    v = T.look_at(eye=(3, 2, 5), target=(0, 1, 0))
    assert np.allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3))
    assert np.allclose(v @ T.point([3, 2, 5]), [0, 0, 0, 1])
    t = v @ T.point([0, 1, 0])
    assert np.allclose(t[:2], 0) and t[2] < 0
    with pytest.raises(ValueError, match="parallel"):
        T.look_at(eye=(0, 5, 0), target=(0, 0, 0), up=(0, 1, 0))


@pytest.mark.parametrize(
    "projection",
    [T.perspective(60, 1.5, 0.5, 20), T.frustum(-0.3, 0.5, -0.2, 0.4, 0.5, 20), T.orthographic(-2, 3, -1, 4, 0.5, 20)],
)
def test_near_maps_to_minus_one_and_far_to_plus_one(projection):
    near, far = 0.5, 20
    assert np.isclose(T.transform_points(projection, [[0.1, 0.1, -near]])[0, 2], -1)
    assert np.isclose(T.transform_points(projection, [[0.1, 0.1, -far]])[0, 2], 1)


def test_frustum_corners_map_to_the_ndc_square():
    p = T.frustum(-0.3, 0.5, -0.2, 0.4, 0.5, 20)
    assert np.allclose(T.transform_points(p, [[-0.3, -0.2, -0.5], [0.5, 0.4, -0.5]])[:, :2], [[-1, -1], [1, 1]])
    f = T.perspective(90, 2.0, 1, 10)
    assert np.allclose(T.transform_points(f, [[2, 1, -1]])[0, :2], [1, 1])


def test_viewport():
    v = T.viewport(0, 0, 640, 480)
    assert np.allclose(v @ [-1, -1, -1, 1], [0, 0, 0, 1])
    assert np.allclose(v @ [1, 1, 1, 1], [640, 480, 1, 1])


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="near < far"):
        T.perspective(45, 1, 0, 10)
    with pytest.raises(ValueError, match="zero vector"):
        T.rotate((0, 0, 0), 10)
    with pytest.raises(ValueError, match="fov_y"):
        T.perspective(180, 1, 0.1, 10)


def test_sequential_float32_matches_correct_rounding_closely():
    rng = np.random.default_rng(1)
    m = rng.normal(size=(4, 4))
    p = rng.normal(size=(1000, 3))
    a = T.clip_coordinates(m, p, "correctly_rounded")
    b = T.clip_coordinates(m, p, "sequential_float32")
    assert a.dtype == b.dtype == np.float32
    assert np.allclose(a, b, rtol=1e-5, atol=1e-5)
    assert (a != b).any()  # they are different arithmetic, which is why profiles exist
