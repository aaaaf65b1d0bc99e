import time

import numpy as np
import pytest

from shaderlab.geometry import (
    boundary_edges,
    euler_characteristic,
    face_flip_count,
    is_manifold,
    is_watertight,
    loop_subdivide,
    simplify_qem,
    surface_area,
    surface_distances,
)
from shaderlab.geometry.simplification import METHODS


def fast_simplify(v, f, target):
    import fast_simplification

    vs, fs = fast_simplification.simplify(v.astype(np.float32), f.astype(np.int32), target_count=target)
    return vs.astype(np.float64), fs.astype(np.int64)


def compare_with_fast_simplification(name, v, f, n_samples):
    """Simplify to 10 %, check validity, and return our and fast_simplification's quality."""
    target = len(f) // 10
    t0 = time.perf_counter()
    V, F = simplify_qem(v, f, target_faces=target)
    ours_time = time.perf_counter() - t0
    assert len(F) <= target and len(F) >= target - 2  # a collapse removes one or two faces
    assert is_manifold(F) and is_watertight(F)
    assert euler_characteristic(V, F) == euler_characteristic(v, f)
    assert face_flip_count(v, f, V, F) == 0
    t0 = time.perf_counter()
    Vr, Fr = fast_simplify(v, f, len(F))  # the same face count
    ref_time = time.perf_counter() - t0
    assert abs(len(Fr) - len(F)) <= 2
    ours = surface_distances(v, f, V, F, n_samples=n_samples, seed=0)
    ref = surface_distances(v, f, Vr, Fr, n_samples=n_samples, seed=0)
    print(f"\n{name}: {len(f)} -> {len(F)} faces (fast_simplification: {len(Fr)})")
    print(f"  {'':22s}{'hausdorff':>12s}{'mean':>12s}{'time s':>9s}{'flips':>7s}")
    print(f"  {'simplify_qem':22s}{ours['hausdorff']:12.6f}{ours['mean']:12.7f}{ours_time:9.2f}{0:7d}")
    print(
        f"  {'fast_simplification':22s}{ref['hausdorff']:12.6f}{ref['mean']:12.7f}{ref_time:9.2f}"
        f"{face_flip_count(v, f, Vr, Fr):7d}"
    )
    return ours, ref


def test_bunny_to_ten_percent(bunny):
    """No worse than fast_simplification on both measures, 3674 -> 366 faces.

    Strict: ours <= theirs on the sampled Hausdorff and the mean distance (50k
    seeded samples per side).  Measured (the batched default): Hausdorff 0.1675 vs
    0.1872, mean 0.02513 vs 0.03015 (the heap loop: 0.1737 / 0.02465).  The win comes
    from unweighted quadrics (which keep the ear tips) and the least-squares refinement
    after the collapses; plain greedy QEM (refine=0) is 0.1852 / 0.03085 here.
    """
    v, f = bunny
    ours, ref = compare_with_fast_simplification("bunny", v, f, n_samples=50000)
    assert ours["mean"] <= ref["mean"]
    assert ours["hausdorff"] <= ref["hausdorff"]


def test_large_mesh_to_ten_percent(bunny):
    """The batched rounds (the default) on the Loop-subdivided bunny x3, 235,136 -> 23,513
    faces (23,512 made): a closed manifold of the input's genus without flips, no further from the input
    than the heap loop (the definition) measured on the same mesh with the same samples,
    Hausdorff 0.004649 and mean 0.0004904 (its run takes 25-60 s here, too long for the
    suite; benchmarks/geometry.py runs both, and fast_simplification, at 0.01004 /
    0.00087 twice as far, so that these bounds imply its).  Measured here: 0.004444 /
    0.0004809 (one fit iteration, `LARGE_INPUT`)."""
    v, f = loop_subdivide(*bunny, iterations=3)
    assert len(f) == 235136
    t0 = time.perf_counter()
    target = len(f) // 10
    V, F = simplify_qem(v, f, target_faces=target)
    seconds = time.perf_counter() - t0
    assert target - 2 <= len(F) <= target  # a collapse removes one or two faces
    assert is_manifold(F) and is_watertight(F)
    assert euler_characteristic(V, F) == euler_characteristic(v, f)
    assert face_flip_count(v, f, V, F) == 0
    ours = surface_distances(v, f, V, F, n_samples=20000, seed=0)
    print(
        f"\nbunny x3 (Loop): {len(f)} -> {len(F)} faces in {seconds:.1f} s: "
        f"Hausdorff {ours['hausdorff']:.6f}, mean {ours['mean']:.7f}"
    )
    assert ours["hausdorff"] <= 0.004649
    assert ours["mean"] <= 0.0004904


@pytest.mark.parametrize("method", METHODS)
def test_both_methods_on_the_bunny(bunny, method):
    """Both ways of collapsing give a valid mesh at the target, close to each other.
    Measured (50k samples): heap 0.1737 / 0.02465, batched 0.1675 / 0.02513 (Hausdorff /
    mean); each stays under fast_simplification's 0.1872 / 0.03015."""
    v, f = bunny
    V, F = simplify_qem(v, f, target_faces=366, method=method)
    assert 364 <= len(F) <= 366 and is_watertight(F) and face_flip_count(v, f, V, F) == 0
    d = surface_distances(v, f, V, F, n_samples=50000, seed=0)
    assert d["hausdorff"] <= 0.1872 and d["mean"] <= 0.03015


def test_batched_rounds_keep_their_collapses_independent(bunny):
    """Every round's collapses are at least two edges apart, so each passes the heap's
    checks on the mesh as it is: no round may take two edges that share a neighbour."""
    from shaderlab.geometry.batched_collapse import BatchedCollapse
    from shaderlab.geometry.qem import vertex_quadrics

    v, f = bunny
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    b = BatchedCollapse(v, f, vertex_quadrics(v, f, False), normals, True, 0.2)
    taken = []
    original_apply = b.apply

    def apply(survivor, removed, p):
        neighbours = [set() for _ in range(len(v))]
        for a, c, d in b.faces:
            neighbours[a] |= {c, d}
            neighbours[c] |= {a, d}
            neighbours[d] |= {a, c}
        ends = list(zip(survivor.tolist(), removed.tolist()))
        near = [set(x) | neighbours[x[0]] | neighbours[x[1]] for x in ends]
        for k, (_x, _y) in enumerate(ends):
            for m in range(k + 1, len(ends)):
                assert not {ends[m][0], ends[m][1]} & near[k], "two collapses of one round touch"
        taken.append(len(ends))
        original_apply(survivor, removed, p)

    b.apply = apply
    b.run(1000, None)
    assert len(b.faces) <= 1000 and len(taken) > 3 and max(taken) > 50


def test_batched_edges_carried_over_are_the_meshs_edges(bunny_half):
    """The edge list that the rounds carry over (renamed through each merge, collapsed
    edges dropped, the two edges of each collapsed face folded into one, costs renewed
    at the survivors) is, after every round, exactly the edges of the faces left, with
    the costs computed afresh: on the half bunny, so that boundary edges (which
    preserve_boundary forbids) are among them."""
    from shaderlab.geometry import unique_edges
    from shaderlab.geometry.batched_collapse import BatchedCollapse
    from shaderlab.geometry.qem import vertex_quadrics

    v, f = bunny_half
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    b = BatchedCollapse(v, f, vertex_quadrics(v, f, False), normals, True, 0.2)
    rounds, target = 0, len(f) // 10
    while len(b.faces) > target:
        made, exhausted = b.round(target, None, 1.0)
        rounds += 1
        edges, _ = unique_edges(b.faces)
        order = np.argsort(b.u * b.n + b.v)
        assert (b.u < b.v).all()
        assert np.array_equal(np.column_stack([b.u, b.v])[order], edges)
        cost, allowed = b.costs(np.arange(len(b.u)))
        assert np.array_equal(b.cost, cost) and np.array_equal(b.allowed, allowed)
        if not made:
            break
    assert rounds > 5 and len(b.faces) <= target + 2 and not b.allowed.all()


def test_progress_bar_and_method_names(bunny, capsys):
    v, f = bunny
    simplify_qem(v, f, target_faces=1000, progress=True, refine=1)
    err = capsys.readouterr().err
    assert "simplify_qem 3674 -> 1000 faces" in err and "fitting to the input" in err
    simplify_qem(v, f, target_faces=1000, progress=False, refine=0)
    assert capsys.readouterr().err == ""
    with pytest.raises(ValueError, match="method must be one of 'batched', 'heap'"):
        simplify_qem(v, f, method="fast")


@pytest.mark.parametrize("method", METHODS)
def test_boundary_is_kept_exactly(bunny_half, method):
    v, f = bunny_half
    V, F = simplify_qem(v, f, target_faces=len(f) // 10, preserve_boundary=True, method=method)
    assert is_manifold(F) and len(F) <= len(f) // 10 + 2
    assert face_flip_count(v, f, V, F) == 0

    def boundary_segments(vertices, faces):
        return {tuple(sorted(map(tuple, vertices[e].round(12).tolist()))) for e in boundary_edges(faces)}

    assert boundary_segments(V, F) == boundary_segments(v, f)
    assert euler_characteristic(V, F) == euler_characteristic(v, f) == 1
    # without the constraint the boundary is simplified too
    V2, F2 = simplify_qem(v, f, target_faces=len(f) // 10, preserve_boundary=False, method=method)
    assert is_manifold(F2) and len(boundary_edges(F2)) < len(boundary_edges(f))
    assert euler_characteristic(V2, F2) == 1


@pytest.mark.parametrize("method", METHODS)
def test_max_error_stops_early(bunny, method):
    v, f = bunny
    V1, F1 = simplify_qem(v, f, max_error=1e-4, method=method)
    V2, F2 = simplify_qem(v, f, max_error=1e-2, method=method)
    assert len(f) > len(F1) > len(F2)
    d1 = surface_distances(v, f, V1, F1, n_samples=5000)["mean"]
    d2 = surface_distances(v, f, V2, F2, n_samples=5000)["mean"]
    assert d1 < d2
    # a target face count and a max error together: whichever comes first
    V3, F3 = simplify_qem(v, f, target_faces=100, max_error=1e-4, method=method)
    assert len(F3) == len(F1)
    V4, F4 = simplify_qem(v, f, target_faces=3000, max_error=1e-2, method=method)
    assert len(F4) == 3000


@pytest.mark.parametrize("method", METHODS)
def test_flat_grid_has_singular_quadrics(method):
    # every quadric of a plane is rank one: the fallback positions are used and the plane is kept;
    # with the boundary preserved, the square keeps its area exactly
    from geometry_meshes import grid_mesh

    v, f = grid_mesh(12)
    for preserve in (True, False):
        V, F = simplify_qem(v, f, target_faces=60, preserve_boundary=preserve, method=method)
        assert is_manifold(F) and np.allclose(V[:, 2], 0.0)
        assert face_flip_count(v, f, V, F) == 0
        if preserve:
            assert len(F) <= 60
            assert np.isclose(surface_area(V, F), 144.0)


def test_refuses_non_manifold_and_bad_arguments(bunny):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match=r"edge \(0, 1\)"):
        simplify_qem(v, f)
    bv, bf = bunny
    with pytest.raises(ValueError, match="target_faces"):
        simplify_qem(bv, bf, target_faces=-5)
    with pytest.raises(ValueError, match="max_error"):
        simplify_qem(bv, bf, max_error=-1.0)
    V, F = simplify_qem(bv, bf)  # default: half the faces
    assert len(F) <= len(bf) // 2


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", ["bunny", "torus"])
def test_collapsing_all_the_way_stops_at_a_valid_closed_mesh(bunny, method, shape):
    """Asked for no faces at all, the link condition and the three-neighbour rule stop the
    collapses at a small closed manifold of the input's genus: the bunny at a tetrahedron,
    a torus (Euler characteristic 0) before its hole closes."""
    from shaderlab.geometry import evaluate_on_grid, marching_cubes, sdf_torus

    if shape == "bunny":
        v, f = bunny
    else:
        values, spacing = evaluate_on_grid(sdf_torus((0, 0, 0), 0.6, 0.25), (-1, -1, -1), (1, 1, 1), (40, 40, 40))
        v, f = marching_cubes(values, 0.0, spacing=spacing)
    V, F = simplify_qem(v, f, target_faces=0, method=method, refine=0)
    assert len(F) < 60
    assert is_manifold(F) and is_watertight(F)
    assert euler_characteristic(V, F) == euler_characteristic(v, f) == (2 if shape == "bunny" else 0)


def test_fit_solver_matches_a_direct_solve(monkeypatch):
    """The fit's conjugate gradients solve its damped normal equations as a direct solve
    does: on a system of the same kind (the normal matrix of rows tying points to
    triangles' corners, weighted, damped by 1e-2 of its mean diagonal; three right-hand
    sides at once), within 1e-9 of the solution's size, from zero and from a start far from
    it, without falling back to the direct solve; and that fallback, forced by allowing no
    iteration, gives the same x."""
    scipy_sparse = pytest.importorskip("scipy.sparse")
    from geometry_meshes import grid_mesh
    from scipy.sparse.linalg import spsolve

    from shaderlab.geometry import simplification
    from shaderlab.geometry.simplification import _solve_spd

    direct = simplification.splu
    v, f = grid_mesh(20)
    rng = np.random.default_rng(1)
    rows = np.repeat(np.arange(len(f)), 3)
    a = scipy_sparse.csr_matrix((rng.random(3 * len(f)), (rows, f.ravel())), shape=(len(f), len(v)))
    normal = (a.T @ scipy_sparse.diags(rng.random(len(f)) + 0.1) @ a).tocsr()
    system = (normal + 1e-2 * normal.diagonal().mean() * scipy_sparse.identity(len(v))).tocsr()
    b = rng.normal(size=(len(v), 3))
    exact = np.column_stack([spsolve(system.tocsc(), b[:, j]) for j in range(3)])
    size = np.abs(exact).max()

    def no_fallback(*args, **kwargs):
        raise AssertionError("conjugate gradients did not converge")

    monkeypatch.setattr(simplification, "splu", no_fallback)
    assert np.abs(_solve_spd(system, b, np.zeros_like(b)) - exact).max() <= 1e-9 * size
    assert np.abs(_solve_spd(system, b, exact + 10 * size) - exact).max() <= 1e-9 * size
    monkeypatch.setattr(simplification, "splu", direct)
    assert np.abs(_solve_spd(system, b, np.zeros_like(b), max_iterations=0) - exact).max() <= 1e-9 * size


@pytest.mark.parametrize("mesh", ["half bunny", "flat grid"])
def test_batched_costs_are_the_heaps(bunny_half, mesh):
    """`qem.collapse_targets` (the batched rounds' costs, over coordinate-by-coordinate
    arrays) gives, edge by edge, the heap's `collapse_target`: the same survivor, removed
    vertex, refusal, cost and position, after the heap's first 200 collapses (quadrics
    summed, positions moved).  Between the two meshes all three branches are met: a
    boundary end pinned and well-conditioned quadrics solved (the half bunny), singular
    ones minimised on the segment (the flat grid).  Bounds: 1e-12 of the quadrics' scale
    for the cost and of the mesh's for the position (the same formulas in the same order;
    a transposed array or a swapped end is off by far more)."""
    from geometry_meshes import grid_mesh

    from shaderlab.geometry.mesh import unique_edges
    from shaderlab.geometry.qem import CONDITION, collapse_targets
    from shaderlab.geometry.simplification import _Simplifier

    v, f = bunny_half if mesh == "half bunny" else grid_mesh(20)
    heap = _Simplifier(v, f, True, False, 0.2)
    heap.run(len(f) - 400, None)
    faces = np.array([face for face, alive in zip(heap.faces, heap.face_alive) if alive])
    edges, _ = unique_edges(faces)
    pos, quadric, boundary = np.array(heap.pos), np.array(heap.quadric), np.array(heap.boundary)
    cost, p, survivor, removed, allowed = collapse_targets(
        np.ascontiguousarray(pos.T), np.ascontiguousarray(quadric.T), boundary, edges[:, 0], edges[:, 1], True
    )
    scale, size = np.abs(quadric).max(), np.abs(v).max()
    branches = set()
    for k, (a, b) in enumerate(edges.tolist()):
        target = heap.collapse_target(a, b)
        assert allowed[k] == (target is not None), (a, b)
        if target is None:
            continue
        want_cost, want_p, want_survivor, want_removed = target
        assert (survivor[k], removed[k]) == (want_survivor, want_removed), (a, b)
        assert abs(cost[k] - max(want_cost, 0.0)) <= 1e-12 * scale, (a, b, cost[k], want_cost)
        assert np.abs(p[:, k] - want_p).max() <= 1e-12 * size, (a, b, p[:, k], want_p)
        a11, a12, a13, _, a22, a23, _, a33, _, _ = quadric[a] + quadric[b]
        det = a11 * (a22 * a33 - a23 * a23) + a12 * (a13 * a23 - a12 * a33) + a13 * (a12 * a23 - a13 * a22)
        solved = det > CONDITION * (a11 + a22 + a33) ** 3
        branches.add("pinned" if boundary[a] or boundary[b] else "solved" if solved else "segment")
    assert not allowed.all()  # both ends on the boundary: refused
    assert branches >= ({"pinned", "solved"} if mesh == "half bunny" else {"pinned", "segment"})
