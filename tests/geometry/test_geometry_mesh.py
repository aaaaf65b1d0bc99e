import numpy as np
import pytest
from geometry_meshes import grid_mesh

from shaderlab.geometry import (
    boundary_edges,
    boundary_vertices,
    check_manifold,
    edge_faces,
    euler_characteristic,
    face_areas,
    is_consistently_oriented,
    is_manifold,
    is_watertight,
    loop_subdivide,
    marching_cubes,
    sample_points,
    signed_volume,
    simplify_qem,
    surface_distances,
    unique_edges,
    validate_mesh,
    vertex_fan_counts,
    vertex_one_rings,
)

TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_tetrahedron_adjacency():
    edges, inverse = unique_edges(TETRA_F)
    assert edges.tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    assert np.array_equal(
        np.sort(edges[inverse], axis=1), np.sort(np.stack([TETRA_F, np.roll(TETRA_F, -1, 1)], 2).reshape(-1, 2), axis=1)
    )
    e, ef = edge_faces(TETRA_F)
    assert (ef >= 0).all()
    for (a, b), (f0, f1) in zip(e, ef):
        assert {a, b} <= set(TETRA_F[f0]) and {a, b} <= set(TETRA_F[f1]) and f0 != f1
    indptr, indices = vertex_one_rings(TETRA_F)
    assert indices[indptr[0] : indptr[1]].tolist() == [1, 2, 3]
    assert is_watertight(TETRA_F) and euler_characteristic(TETRA_V, TETRA_F) == 2
    assert np.isclose(signed_volume(TETRA_V, TETRA_F), 1 / 6)
    assert boundary_edges(TETRA_F).shape == (0, 2)


def test_open_grid_boundary():
    v, f = grid_mesh(3)
    assert len(boundary_edges(f)) == 12
    mask = boundary_vertices(f)
    assert mask.sum() == 12 and not mask[5] and not mask[6]
    _, ef = edge_faces(f)
    assert (ef[:, 1] == -1).sum() == 12
    assert is_manifold(f) and not is_watertight(f) and euler_characteristic(v, f) == 1
    assert np.isclose(face_areas(v, f).sum(), 9.0)


def test_non_manifold_detection():
    bowtie = np.array([[0, 1, 2], [0, 3, 4]])
    assert vertex_fan_counts(bowtie).tolist() == [2, 1, 1, 1, 1]
    with pytest.raises(ValueError, match="vertex 0"):
        check_manifold(bowtie)
    fin = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match=r"edge \(0, 1\)"):
        check_manifold(fin)
    assert not is_manifold(fin)
    flipped = TETRA_F.copy()
    flipped[0] = flipped[0, ::-1]
    assert not is_consistently_oriented(flipped) and not is_watertight(flipped)


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (TETRA_V, TETRA_F + 1, "outside"),
        (TETRA_V, -TETRA_F - 1, "outside"),
        (np.vstack([TETRA_V[:3], [np.nan, 0, 0]]), TETRA_F, "non-finite"),
        (np.vstack([TETRA_V[:3], [np.inf, 0, 0]]), TETRA_F, "non-finite"),
        (TETRA_V[:, :2], TETRA_F, r"shape \(N, 3\)"),
        (TETRA_V, TETRA_F[:, :2], r"shape \(F, 3\)"),
        (TETRA_V, TETRA_F.astype(float), "integer"),
        (TETRA_V, np.zeros((0, 3), dtype=int), "empty"),
        (TETRA_V, np.array([[0, 0, 1]]), "repeat"),
    ],
)
def test_validation_messages(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        validate_mesh(vertices, faces)
    for algorithm in (loop_subdivide, simplify_qem, lambda v, f: sample_points(v, f, 10)):
        with pytest.raises(ValueError, match=message):
            algorithm(vertices, faces)


def test_callers_arrays_are_never_modified(bunny):
    v, f = bunny
    v = v.copy()
    f = f.copy()
    v.setflags(write=False)
    f.setflags(write=False)  # any in-place write would raise
    loop_subdivide(v, f)
    simplify_qem(v, f, target_faces=3000)
    sample_points(v, f, 100, seed=0)
    surface_distances(v, f, v, f, n_samples=100)
    values = np.linspace(-1, 1, 5 * 5 * 5).reshape(5, 5, 5)
    values.setflags(write=False)
    marching_cubes(values)
    validated_v, validated_f = validate_mesh(v, f)
    assert validated_v is not v and validated_f is not f
