import numpy as np
import pytest
import trimesh
from geometry_meshes import grid_mesh
from scipy.spatial import cKDTree

from shaderlab.geometry import (
    boundary_edges,
    boundary_vertices,
    euler_characteristic,
    face_normals,
    is_manifold,
    is_watertight,
    loop_subdivide,
    loop_vertex_weight,
    signed_volume,
    unique_edges,
    vertex_one_rings,
)


def _face_keys(faces):
    """Faces as rotation-normalised tuples (orientation kept): smallest index first."""
    f = np.asarray(faces)
    shift = f.argmin(axis=1)
    rolled = np.stack([np.roll(row, -s) for row, s in zip(f, shift)])
    return set(map(tuple, rolled.tolist()))


@pytest.mark.parametrize("name", ["ico", "bunny"])
@pytest.mark.parametrize("levels", [1, 2])
def test_closed_mesh_stays_closed_manifold(name, levels, request):
    v, f = request.getfixturevalue(name)
    V, F = loop_subdivide(v, f, iterations=levels)
    assert len(F) == len(f) * 4**levels
    assert V.dtype == np.float64 and F.dtype == np.int64
    assert is_watertight(F) and is_manifold(F)
    assert euler_characteristic(V, F) == euler_characteristic(v, f) == 2
    if levels == 1:  # V' = V + E
        assert len(V) == len(v) + len(unique_edges(f)[0])
    assert signed_volume(V, F) > 0  # outward orientation preserved


@pytest.mark.parametrize("name", ["ico", "bunny"])
def test_matches_trimesh_loop_weights(name, request):
    # trimesh.remesh.subdivide_loop uses Loop's original
    # beta = (40 - (2 cos(2 pi / k) + 3)^2) / (64 k) == (1/k)(5/8 - (3/8 + cos(2 pi/k)/4)^2)
    v, f = request.getfixturevalue(name)
    V, F = loop_subdivide(v, f, iterations=2, weights="loop")
    Vt, Ft = trimesh.remesh.subdivide_loop(v, f, iterations=2)
    assert V.shape == Vt.shape and F.shape == Ft.shape
    dist, match = cKDTree(Vt).query(V)
    assert dist.max() < 1e-9
    assert len(np.unique(match)) == len(V)  # a bijection between the vertex sets
    assert _face_keys(match[F]) == _face_keys(Ft)


def test_warren_weights_differ_from_trimesh_and_follow_formula(ico):
    v, f = ico
    V, _ = loop_subdivide(v, f, weights="warren")
    Vt, _ = trimesh.remesh.subdivide_loop(v, f, iterations=1)
    assert np.abs(V[: len(v)] - Vt[: len(v)]).max() > 1e-6
    # icosahedron: valence 5, Warren u = 3 / (8 n)
    indptr, indices = vertex_one_rings(f)
    u = 3.0 / 40.0
    expected = (1 - 5 * u) * v[0] + u * v[indices[indptr[0] : indptr[1]]].sum(axis=0)
    assert np.allclose(V[0], expected, atol=1e-12)


def test_vertex_weight_values():
    n = np.array([3, 4, 5, 6, 7])
    loop = loop_vertex_weight(n, "loop")
    assert np.allclose(loop, (5 / 8 - (3 / 8 + np.cos(2 * np.pi / n) / 4) ** 2) / n)
    assert np.isclose(loop[3], 1 / 16)  # regular valence 6: u = 1/16
    warren = loop_vertex_weight(n, "warren")
    assert np.isclose(warren[0], 3 / 16) and np.allclose(warren[1:], 3 / (8 * n[1:]))


def test_interior_masks_directly(bunny):
    v, f = bunny
    V, _ = loop_subdivide(v, f)
    edges, inverse = unique_edges(f)
    n = len(v)
    # odd vertex of the edge of half-edge (a, b) in face (a, b, c); the twin face gives d
    he_of_edge = {}
    for h, e in enumerate(inverse):
        he_of_edge.setdefault(e, []).append(h)
    for e in [0, 17, 500, len(edges) - 1]:
        h1, h2 = he_of_edge[e]
        c = f[h1 // 3][(h1 % 3 + 2) % 3]
        d = f[h2 // 3][(h2 % 3 + 2) % 3]
        a, b = edges[e]
        assert np.allclose(V[n + e], 3 / 8 * (v[a] + v[b]) + 1 / 8 * (v[c] + v[d]), atol=1e-12)
    # even vertex: (1 - n u) p + u sum
    indptr, indices = vertex_one_rings(f)
    for i in [0, 100, 1838]:
        ring = indices[indptr[i] : indptr[i + 1]]
        k = len(ring)
        u = (5 / 8 - (3 / 8 + np.cos(2 * np.pi / k) / 4) ** 2) / k
        assert np.allclose(V[i], (1 - k * u) * v[i] + u * v[ring].sum(axis=0), atol=1e-12)


def _boundary_neighbours(faces):
    nb = {}
    for a, b in boundary_edges(faces):
        nb.setdefault(a, []).append(b)
        nb.setdefault(b, []).append(a)
    return nb


@pytest.mark.parametrize("mesh", ["grid", "half_bunny"])
def test_boundary_is_cubic_bspline(mesh, bunny_half):
    v, f = grid_mesh(6, noise=0.2) if mesh == "grid" else bunny_half
    V, F = loop_subdivide(v, f)
    assert is_manifold(F) and not is_watertight(F)
    assert euler_characteristic(V, F) == euler_characteristic(v, f)
    edges, _ = unique_edges(f)
    n = len(v)
    nb = _boundary_neighbours(f)
    assert all(len(x) == 2 for x in nb.values())
    # old boundary vertices: 3/4 p + 1/8 (b0 + b1)
    for i, (b0, b1) in nb.items():
        assert np.allclose(V[i], 0.75 * v[i] + 0.125 * (v[b0] + v[b1]), atol=1e-12)
    # boundary edges: plain midpoints
    bset = set(map(tuple, boundary_edges(f).tolist()))
    is_b = np.array([tuple(e) in bset for e in edges.tolist()])
    assert np.allclose(V[n:][is_b], 0.5 * (v[edges[is_b, 0]] + v[edges[is_b, 1]]), atol=1e-12)
    # the new boundary is the old one refined: 2x as many boundary edges
    assert len(boundary_edges(F)) == 2 * len(bset)
    assert boundary_vertices(F).sum() == 2 * boundary_vertices(f).sum()


def test_boundary_curve_matches_bspline_subdivision_of_polygon():
    # a closed boundary polygon refined twice equals cubic B-spline subdivision of the polygon
    v, f = grid_mesh(4, noise=0.3, seed=3)
    V, F = loop_subdivide(v, f, iterations=2)

    def boundary_loop(vertices, faces):
        nb = _boundary_neighbours(faces)
        start = min(nb)
        loop, prev, cur = [start], None, start
        while True:
            nxt = [x for x in nb[cur] if x != prev][0] if prev is not None else nb[cur][0]
            if nxt == start:
                break
            loop.append(nxt)
            prev, cur = cur, nxt
        return vertices[loop]

    poly = boundary_loop(v, f)
    for _ in range(2):  # Chaikin-style cubic B-spline rules on a closed polygon
        prev, nxt = np.roll(poly, 1, axis=0), np.roll(poly, -1, axis=0)
        even = 0.75 * poly + 0.125 * (prev + nxt)
        odd = 0.5 * (poly + nxt)
        poly = np.stack([even, odd], axis=1).reshape(-1, 3)
    got = boundary_loop(V, F)
    dist, _ = cKDTree(got).query(poly)
    assert len(got) == len(poly) and dist.max() < 1e-12


def test_orientation_of_children_follows_parent(bunny):
    v, f = bunny
    V, F = loop_subdivide(v, f)
    parent = np.repeat(np.arange(len(f)), 4)
    # at the control points (before smoothing) each child is coplanar with its parent;
    # after smoothing the normals still agree in sign on this smooth mesh
    dots = np.einsum("ij,ij->i", face_normals(V, F), face_normals(v, f)[parent])
    assert (dots > 0).mean() > 0.99
    assert signed_volume(V, F) > 0


def test_non_manifold_edge_is_refused():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match=r"edge \(0, 1\).*3 faces"):
        loop_subdivide(v, f)


def test_non_manifold_vertex_is_refused():
    # two triangles touching at vertex 0 only (a bow-tie)
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    with pytest.raises(ValueError, match=r"vertex 0"):
        loop_subdivide(v, f)


def test_inputs_untouched_and_validated(bunny):
    v, f = bunny
    v0, f0 = v.copy(), f.copy()
    loop_subdivide(v, f, 1)
    assert np.array_equal(v, v0) and np.array_equal(f, f0)
    with pytest.raises(ValueError, match="weights"):
        loop_subdivide(v, f, weights="catmull")
    with pytest.raises(ValueError, match="iterations"):
        loop_subdivide(v, f, iterations=-1)
    assert np.array_equal(loop_subdivide(v, f, iterations=0)[0], v)
