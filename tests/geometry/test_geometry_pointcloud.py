import numpy as np
import pytest

from shaderlab.geometry import (
    PointCloud,
    closest_point_on_mesh,
    face_normals,
    load_point_cloud,
    sample_points,
    save_point_cloud,
)


def test_samples_lie_on_surface_with_face_normals(bunny):
    v, f = bunny
    cloud = sample_points(v, f, 2000, seed=1)
    assert len(cloud) == 2000 and cloud.points.shape == (2000, 3)
    d, _, _ = closest_point_on_mesh(v, f, cloud.points)
    assert d.max() < 1e-9
    assert np.allclose(cloud.normals, face_normals(v, f)[cloud.face_index])
    again = sample_points(v, f, 2000, seed=1)
    assert np.array_equal(cloud.points, again.points)
    assert not np.array_equal(cloud.points, sample_points(v, f, 2000, seed=2).points)


def test_area_weighting():
    # two triangles with areas 1/2 and 3/2: expect a 1:3 split of the samples
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 0, 0], [13, 0, 0], [10, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    cloud = sample_points(v, f, 40000, seed=0)
    share = np.mean(cloud.face_index == 1)
    assert abs(share - 0.75) < 0.01  # binomial sd ~ 0.002
    # uniform inside a triangle: mean of the samples is the centroid
    inside = cloud.points[cloud.face_index == 1]
    assert np.allclose(inside.mean(axis=0), v[3:].mean(axis=0), atol=0.02)


def test_colours_are_interpolated():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2]])
    # colour = position gives colour == point
    cloud = sample_points(v, f, 500, seed=3, vertex_colors=v.copy())
    assert np.allclose(cloud.colors, cloud.points)
    face_coloured = sample_points(v, f, 10, seed=3, face_colors=[[0.2, 0.4, 0.6]])
    assert np.allclose(face_coloured.colors, [0.2, 0.4, 0.6])
    with pytest.raises(ValueError, match="one row per vertex"):
        sample_points(v, f, 10, vertex_colors=np.zeros((2, 3)))


def test_ply_round_trip(tmp_path, bunny):
    v, f = bunny
    rng = np.random.default_rng(0)
    cloud = sample_points(v, f, 300, seed=4, vertex_colors=rng.random((len(v), 3)))
    path = tmp_path / "cloud.ply"
    save_point_cloud(path, cloud)
    back = load_point_cloud(path)
    assert len(back) == 300
    assert np.allclose(back.points, cloud.points, atol=1e-5)  # float32 in the file
    assert np.allclose(back.normals, cloud.normals, atol=1e-6)
    assert np.allclose(back.colors[:, :3], cloud.colors, atol=1 / 255)
    plain = PointCloud(points=cloud.points)
    save_point_cloud(tmp_path / "plain.ply", plain, encoding="ascii")
    back = load_point_cloud(tmp_path / "plain.ply")
    assert back.normals is None and np.allclose(back.points, plain.points, atol=1e-5)
    with pytest.raises(ValueError, match="binary"):
        save_point_cloud(tmp_path / "n.ply", cloud, encoding="ascii")


def test_point_cloud_validation():
    with pytest.raises(ValueError, match="normals"):
        PointCloud(points=np.zeros((3, 3)), normals=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="colors"):
        PointCloud(points=np.zeros((3, 3)), colors=np.full((3, 3), 2.0))
    with pytest.raises(ValueError, match="non-finite"):
        PointCloud(points=np.array([[0, 0, np.nan]]))
