"""The geometry exercises: Loop subdivision, QEM edge collapse and the greedy loop, de
Casteljau and de Boor, the Mandelbrot escape time. Expectations from shaderlab.geometry,
shaderlab.curves and reference.fractals."""

from __future__ import annotations

import dataclasses

import numpy as np

from shaderlab import shapes
from shaderlab.curves import bezier, bspline
from shaderlab.fractals import FractalView
from shaderlab.geometry import mesh as meshes
from shaderlab.geometry import qem, quality, simplification, subdivision
from shaderlab.lab.course.model import COURSE, Case, Exercise, Function, Mistake, close, describe, exact
from shaderlab.reference import fractals

# --- Loop subdivision -------------------------------------------------------------------------------------


def _tetrahedron():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    return v, np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])


def _patch(rng):
    v, f = shapes.grid(3, 3)
    return v + rng.normal(scale=0.05, size=v.shape), f


def _mesh_cases(rng, hidden):
    def sphere(kind):
        v, f = shapes.icosphere(1)
        return Case(kind, (v * rng.uniform(0.8, 1.2, (len(v), 1)), f))

    if hidden:
        return [sphere("hidden"), Case("hidden", _patch(rng)), sphere("hidden")]
    return [
        Case("valence 3", _tetrahedron()),
        Case("closed", shapes.icosphere(0)),
        Case("boundary", (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), np.array([[0, 1, 2]]))),
        Case("boundary", _patch(rng)),
        sphere("random"),
    ]


def subdivide_expect(vertices, faces):
    return subdivision.loop_subdivide(vertices, faces, 1)


def edge_points_expect(vertices, faces):
    v, _ = subdivide_expect(vertices, faces)
    return meshes.unique_edges(faces)[0], v[len(vertices) :]


def vertex_points_expect(vertices, faces):
    return subdivide_expect(vertices, faces)[0][: len(vertices)]


POINTS = close(1e-9, 1e-9)


def edge_points_judge(answer, expected, args):
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (edges, points): (E, 2) sorted vertex pairs and (E, 3) positions, got {describe(answer)}"
    problem = exact(answer[0], expected[0], args)
    if problem:
        return f"edges: {problem}"
    problem = POINTS(answer[1], expected[1], args)
    return f"points: {problem}" if problem else None


def subdivide_judge(answer, expected, args):
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (vertices, faces), got {describe(answer)}"
    problem = POINTS(answer[0], expected[0], args)
    if problem:
        return f"vertices: {problem}"
    faces, want = answer[1], expected[1]
    if np.shape(faces) != want.shape:
        return f"faces: expected shape {want.shape}, got {np.shape(faces)}"
    rotate = lambda f: {tuple(np.roll(t, -int(np.argmin(t)))) for t in np.asarray(f).tolist()}  # noqa: E731
    if rotate(faces) != rotate(want):
        return "faces: not the four children of each face (with the parent's orientation)"
    return None


def _edge_points_midpoints(vertices, faces):
    edges = meshes.unique_edges(faces)[0]
    return edges, 0.5 * (vertices[edges[:, 0]] + vertices[edges[:, 1]])


def _edge_points_interior_everywhere(vertices, faces):
    """The interior mask on boundary edges too (their missing opposite vertex ignored)."""
    edges, inverse = meshes.unique_edges(faces)
    opposite = np.roll(faces, -2, axis=1).reshape(-1)
    total = np.zeros((len(edges), 3))
    np.add.at(total, inverse, vertices[opposite])
    return edges, 3 / 8 * (vertices[edges[:, 0]] + vertices[edges[:, 1]]) + 1 / 8 * total


def _vertex_points_warren(vertices, faces):
    return subdivision.loop_subdivide(vertices, faces, 1, weights="warren")[0][: len(vertices)]


def _vertex_points_unmoved(vertices, faces):
    return np.asarray(vertices, float)


def _vertex_points_old_weight_one_minus_u(vertices, faces):
    """An interior vertex kept with weight 1 − u instead of 1 − n·u: the reference's point
    plus (n − 1)·u·p."""
    out = vertex_points_expect(vertices, faces)
    edges, inverse = meshes.unique_edges(faces)
    on_boundary = np.zeros(len(vertices), bool)
    on_boundary[edges[np.bincount(inverse, minlength=len(edges)) == 1].ravel()] = True
    valence = np.bincount(edges.ravel(), minlength=len(vertices))
    for k in np.flatnonzero(~on_boundary & (valence > 0)):
        n = int(valence[k])
        out[k] += (n - 1) * float(subdivision.loop_vertex_weight(n)) * np.asarray(vertices[k], float)
    return out


def _subdivide_middle_reversed(vertices, faces):
    """The middle child listed (ab, ca, bc): turned the other way round from its parent."""
    v, f = subdivide_expect(vertices, faces)
    f = np.array(f)
    middle = (f >= len(vertices)).all(axis=1)
    f[middle] = f[middle][:, ::-1]
    return v, f


def _weight_cases(rng, hidden):
    if hidden:
        return [Case("hidden", (int(n),)) for n in rng.integers(3, 20, 6)]
    return [Case("valence 3", (3,)), Case("regular", (6,))] + [Case("random", (n,)) for n in (4, 5, 7, 12)]


COURSE.register(
    Exercise(
        "loop",
        "Loop subdivision",
        "new edge points and moved old points, boundaries by the cubic B-spline masks, four children per face",
        (
            Function(
                "loop_weight",
                10,
                _weight_cases,
                lambda n: float(subdivision.loop_vertex_weight(n)),
                close(1e-12, 1e-12),
                (
                    Mistake(
                        "Warren's",
                        "this exercise uses Loop's weight u = (1/n)(5/8 − (3/8 + 1/4 cos(2π/n))²), not Warren's 3/(8n)",
                        lambda n: float(subdivision.loop_vertex_weight(n, "warren")),
                    ),
                ),  # noqa: E501
            ),
            Function(
                "edge_points",
                30,
                _mesh_cases,
                edge_points_expect,
                edge_points_judge,
                (
                    Mistake(
                        "midpoints",
                        "an interior edge point is 3/8 (A + B) + 1/8 (C + D), with C and D the vertices opposite the edge; only boundary edges take the midpoint",
                        _edge_points_midpoints,
                    ),  # noqa: E501
                    Mistake(
                        "boundary edges",
                        "an edge with one face is a boundary edge: its new point is the midpoint (A + B)/2",
                        _edge_points_interior_everywhere,
                    ),  # noqa: E501
                ),
            ),
            Function(
                "vertex_points",
                30,
                _mesh_cases,
                vertex_points_expect,
                POINTS,
                (
                    Mistake(
                        "Warren's weights",
                        "use Loop's u(n) for the even vertices, not Warren's 3/(8n)",
                        _vertex_points_warren,
                    ),  # noqa: E501
                    Mistake(
                        "not moved",
                        "the old vertices move too: (1 − n·u) p + u·Σ q_j inside, 3/4 p + 1/8 (b0 + b1) on the boundary",
                        _vertex_points_unmoved,
                    ),  # noqa: E501
                    Mistake(
                        "old weight 1 − u",
                        "an interior vertex keeps 1 − n·u of itself (each of its n neighbours takes u, so the weights add up to 1), not 1 − u",
                        _vertex_points_old_weight_one_minus_u,
                    ),  # noqa: E501
                ),
            ),
            Function(
                "subdivide",
                30,
                _mesh_cases,
                subdivide_expect,
                subdivide_judge,
                (
                    Mistake(
                        "middle child reversed",
                        "list the middle child as (ab, bc, ca), the parent's orientation: (ab, ca, bc) faces the other way",
                        _subdivide_middle_reversed,
                    ),
                ),
            ),
        ),
    )
)

# --- QEM: one collapse, then the greedy loop --------------------------------------------------------------


def _as_matrix(q10):
    rows, cols = np.triu_indices(4)
    m = np.zeros((4, 4))
    m[rows, cols] = q10
    m[cols, rows] = q10
    return m


def _plane_cases(rng, hidden):
    n = 8 if hidden else 5
    cases = (
        [] if hidden else [Case("axis-aligned", (np.array([0.0, 0, 2]), np.array([1.0, 0, 2]), np.array([0.0, 1, 2])))]
    )
    return cases + [Case("hidden" if hidden else "random", tuple(rng.normal(size=(3, 3)))) for _ in range(n)]


def plane_expect(a, b, c):
    return _as_matrix(qem.face_quadrics(np.array([a, b, c]), np.array([[0, 1, 2]]), area_weighted=False)[0])


def _plane_unnormalised(a, b, c):
    n = np.cross(b - a, c - a)
    p = np.append(n, -n @ a)
    return np.outer(p, p)


def _plane_offset_sign(a, b, c):
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n)
    p = np.append(n, n @ a)
    return np.outer(p, p)


def _collapse_cases(rng, hidden):
    def random(kind):
        planes = [plane_expect(*rng.normal(size=(3, 3))) for _ in range(int(rng.integers(3, 7)))]
        return Case(kind, (sum(planes), rng.normal(size=3), rng.normal(size=3)))

    if hidden:
        return [random("hidden") for _ in range(6)]
    flat = plane_expect(np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0]))  # one plane: singular A
    edge = flat + plane_expect(np.array([0.0, 0, 0]), np.array([0.0, 0, 1]), np.array([0.0, 1, 0]))  # a crease line
    return [
        Case("singular", (flat, np.array([0.0, 0, 1]), np.array([1.0, 0, -1]))),
        Case("singular", (edge, np.array([0.5, 0.2, 0.1]), np.array([0.9, 0.4, -0.3]))),
        # the edge parallel to the one plane: the cost is the same all along it, the midpoint is kept
        Case("singular", (flat, np.array([0.0, 0, 0.5]), np.array([1.0, 2, 0.5]))),
    ] + [random("random") for _ in range(4)]


def collapse_expect(q, pu, pv):
    q10 = np.asarray(q)[np.triu_indices(4)]
    point = qem.optimal_point(q10)
    if point is None:
        point = qem.best_on_segment(q10, pu, pv)
    return np.array([*point, qem.quadric_error(q10, *point)])


def _collapse_midpoint(q, pu, pv):
    q10 = np.asarray(q)[np.triu_indices(4)]
    point = (np.asarray(pu) + np.asarray(pv)) / 2
    return np.array([*point, qem.quadric_error(q10, *point)])


def _collapse_on_segment(q, pu, pv):
    """The fallback always: the best point of the edge, even where A x = −b has a solution."""
    q10 = np.asarray(q)[np.triu_indices(4)]
    point = qem.best_on_segment(q10, pu, pv)
    return np.asarray(point), qem.quadric_error(q10, *point)


def _collapse_cost_at_w0(q, pu, pv):
    """The right position, its cost computed with v = (x, 0): the plane offsets left out."""
    e = collapse_expect(q, pu, pv)
    v = np.append(e[:3], 0.0)
    return e[:3], v @ np.asarray(q) @ v


def _collapse_judge(answer, expected, args):
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (position, cost), got {describe(answer)}"
    if isinstance(expected, tuple):  # a mistake's (position, cost), matched against the answer for its hint
        expected = np.concatenate([np.ravel(expected[0]), np.ravel(expected[1])])
    got = np.concatenate([np.ravel(answer[0]), np.ravel(answer[1])])
    return close(1e-6, 1e-9)(got, expected, args)


def _collapse_as_flat(q, pu, pv):
    e = _collapse_midpoint(q, pu, pv)
    return e[:3], e[3]


GREEDY = "greedy order"
"""The case class whose mesh must be the greedy loop's own: a few collapses of a jittered
sphere, where no two edges cost the same, so that each step's cheapest edge is one edge
and the loop the README describes makes one mesh (in any vertex numbering)."""


def _simplify_cases(rng, hidden):
    def sphere(kind, target):
        v, f = shapes.icosphere(1)  # 80 faces
        # each face's corners turned round by a random step (its orientation kept), so that
        # every edge comes first in some face: a loop that misses one corner's edge misses edges
        f = np.array([np.roll(t, k) for t, k in zip(f, rng.integers(0, 3, len(f)))])
        # the greedy cases tell the parent (not the child) to expect the mesh itself
        return Case(kind, (v * rng.uniform(0.9, 1.1, (len(v), 1)), f, target), GREEDY if kind == GREEDY else None)

    if hidden:
        return [sphere("hidden", 30), sphere(GREEDY, 56), sphere(GREEDY, 44)]
    return [sphere("random", 50), sphere("random", 24), sphere(GREEDY, 60), sphere(GREEDY, 40)]


def simplify_expect(vertices, faces, target, greedy=None):
    if greedy:  # the textbook loop's own mesh
        return _simplify_replayed()(vertices, faces, target)
    v, f = simplification.simplify_qem(vertices, faces, target)
    return quality.mean_surface_distance(vertices, faces, v, f, n_samples=4000)


def same_surface(v1, f1, v2, f2, tol: float = 1e-6) -> str | None:
    """None where the two meshes have the same triangles at the same places (within `tol`,
    each triangle's corners in the same turn, in any vertex numbering and face order), else
    what differs."""
    if len(f1) != len(f2):
        return f"{len(f1)} faces, not {len(f2)}"
    if not len(f1):
        return None
    a, b = v1[f1], v2[f2]  # (F, 3 corners, 3)
    turns = [b[:, [0, 1, 2]], b[:, [1, 2, 0]], b[:, [2, 0, 1]]]
    gap = np.min([np.abs(a[:, None] - t[None]).max(axis=(2, 3)) for t in turns], axis=0)
    nearest = gap.argmin(axis=1)
    unmatched = np.flatnonzero(gap[np.arange(len(a)), nearest] > tol)
    if len(unmatched):
        return f"{len(unmatched)} of {len(a)} triangles are not the expected mesh's, e.g. corners {np.round(a[unmatched[0]], 4).tolist()}"
    if len(set(nearest.tolist())) != len(a):
        return "some triangles are repeated where the expected mesh has others"
    return None


def simplify_judge(answer, expected, args):
    """A valid mesh of `target` faces or one fewer (each collapse on a closed mesh removes
    the edge's two faces, and the loop stops at the first count at or below the target),
    with a mean surface distance to the input within 2× the reference's plus 1e-3 (another
    tie-break or check late in the loop makes another, equally good mesh); in the greedy
    cases, and against a mistake's mesh, the very mesh expected."""
    vertices, faces, target = args
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (vertices, faces), got {describe(answer)}"
    v, f = answer
    if f.ndim != 2 or f.shape[1] != 3 or f.dtype.kind not in "iu" or v.ndim != 2 or v.shape[1] != 3:
        return f"expected (V, 3) vertices and (F, 3) integer faces, got {v.shape} and {f.shape}"
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        return "a face refers to a vertex that does not exist"
    if isinstance(expected, tuple):
        problem = same_surface(v.astype(float), f, np.asarray(expected[0], float), np.asarray(expected[1]))
        return (
            None
            if problem is None
            else f"after {(len(faces) - target) // 2} collapses, not the greedy loop's mesh: {problem}"
        )
    if not target - 1 <= len(f) <= target:
        return f"{len(f)} faces: the loop stops at the first count at or below {target} ({target} or {target - 1} here)"
    if (meshes.face_areas(v, f) <= 1e-12).any():
        return "some faces have no area (a collapse left a degenerate face)"
    error = quality.mean_surface_distance(vertices, faces, v, f, n_samples=4000)
    if error > 2 * expected + 1e-3:
        return f"mean distance to the input {error:.4g}, more than 2× the reference's {expected:.4g} + 1e-3"
    return None


ALL_EDGES = ((0, 1), (1, 2), (2, 0))


def _simplify_replayed(costliest=False, merged=True, corners=ALL_EDGES):
    """The greedy loop as the starter lays it out (edges in the order a set of them gives,
    the first of equal costs kept), right or with one mistake: the costliest edge collapsed
    instead of the cheapest, the removed vertex's quadric not added to the kept one's, or
    only some of each face's edges (`corners`) made candidates."""

    def wrong(vertices, faces, target, greedy=None):
        v = np.array(vertices, float)
        f = [tuple(t) for t in np.asarray(faces).tolist()]
        quadrics = np.zeros((len(v), 4, 4))
        for a, b, c in f:
            quadrics[[a, b, c]] += plane_expect(v[a], v[b], v[c])
        while len(f) > target:
            edges = {(min(t[i], t[j]), max(t[i], t[j])) for t in f for i, j in corners}
            best = None
            for a, b in edges:
                e = collapse_expect(quadrics[a] + quadrics[b], v[a], v[b])
                if best is None or (e[3] > best[0] if costliest else e[3] < best[0]):
                    best = (e[3], a, b, e[:3])
            _, a, b, x = best
            v[a] = x
            if merged:
                quadrics[a] += quadrics[b]
            f = [t for t in (tuple(a if i == b else i for i in t) for t in f) if len(set(t)) == 3]
        used = sorted({i for t in f for i in t})
        remap = {old: new for new, old in enumerate(used)}
        return v[used], np.array([[remap[i] for i in t] for t in f])

    return wrong


def _simplify_shortest_edges(vertices, faces, target, greedy=None):
    """Collapses by edge length at the midpoint instead of by quadric cost."""
    v, f = np.asarray(vertices, float).copy(), np.asarray(faces).copy()
    while len(f) > target:
        edges = meshes.unique_edges(f)[0]
        lengths = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
        a, b = edges[np.argmin(lengths)]
        v[a] = (v[a] + v[b]) / 2
        f[f == b] = a
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    return v, f


COURSE.register(
    Exercise(
        "qem",
        "Quadric error metrics: one edge collapse, then the greedy loop",
        "plane quadrics, the optimal position and its cost, and collapsing the cheapest edge until the target",
        (
            Function(
                "plane_quadric",
                25,
                _plane_cases,
                plane_expect,
                close(1e-9, 1e-12),
                (
                    Mistake(
                        "unit normal",
                        "the plane p = (n, d) needs a unit normal n, so that pᵀv is the distance",
                        _plane_unnormalised,
                    ),
                    Mistake(
                        "offset sign",
                        "the plane's offset is d = −n·a, so that n·v + d = 0 for every point v of the plane",
                        _plane_offset_sign,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "collapse",
                40,
                _collapse_cases,
                collapse_expect,
                _collapse_judge,
                (
                    Mistake(
                        "midpoint",
                        "the best position solves A x = −b (the gradient of vᵀQv is zero); only when A is singular fall back to the best point on the edge",
                        _collapse_as_flat,
                    ),
                    Mistake(
                        "always on the edge",
                        "where A is invertible, the optimal position solves A x = −b, off the edge if need be; the edge's best point is only the fallback",
                        _collapse_on_segment,
                    ),  # noqa: E501
                    Mistake(
                        "cost with w = 0",
                        "the cost is vᵀQv with v = (x, y, z, 1), homogeneous with w = 1",
                        _collapse_cost_at_w0,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "simplify",
                35,
                _simplify_cases,
                simplify_expect,
                simplify_judge,
                (
                    Mistake(
                        "costliest first",
                        "collapse the cheapest edge each time (the smallest cost), not the costliest",
                        _simplify_replayed(costliest=True),
                    ),
                    Mistake(
                        "quadrics not merged",
                        "after collapsing (a, b) into a, add b's quadric to a's: the merged vertex answers for both vertices' planes",
                        _simplify_replayed(merged=False),
                    ),  # noqa: E501
                    Mistake(
                        "an edge per face left out",
                        "every edge of every face is a candidate: (t0, t1), (t1, t2) and (t2, t0), the closing edge too",
                        _simplify_replayed(corners=ALL_EDGES[:2]),
                    ),  # noqa: E501
                    Mistake(
                        "shortest edge",
                        "collapse the edge of least quadric cost, vᵀ(Q₁ + Q₂)v at its best position, not the shortest edge at its midpoint",
                        _simplify_shortest_edges,
                    ),  # noqa: E501
                ),
            ),
        ),
        time_limit=60.0,
    )
)

# --- curves: de Casteljau and de Boor ----------------------------------------------------------------------


def _bezier_cases(rng, hidden):
    def case(kind, degree, dim):
        return Case(kind, (rng.normal(size=(degree + 1, dim)), np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 10)])))

    if hidden:
        return [case("hidden", int(rng.integers(1, 7)), int(rng.integers(2, 4))) for _ in range(6)]
    return [case("line", 1, 2), case("cubic", 3, 2), case("cubic", 3, 3), case("high degree", 6, 3)]


def _bezier_wrong_order(control, t):
    return bezier.de_casteljau(control, 1 - np.asarray(t))


def _bspline_cases(rng, hidden):
    def case(kind, count, degree, uniform=True):
        knots = bspline.open_uniform_knots(count, degree)
        if not uniform:
            inner = np.sort(rng.uniform(0, 1, count - degree - 1))
            knots = np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])
        t = np.concatenate([[0.0, 1.0], knots[degree + 1 : count], rng.uniform(0, 1, 8)])  # the ends and the knots
        return Case(kind, (rng.normal(size=(count, 2)), knots, degree, t))

    if hidden:
        return [case("hidden", int(rng.integers(5, 9)), int(rng.integers(1, 4)), bool(k % 2)) for k in range(6)]
    return [
        case("linear", 4, 1),
        case("cubic", 7, 3),
        case("non-uniform", 8, 3, uniform=False),
        case("quadratic", 5, 2),
    ]


def _de_boor_open_end(control, knots, degree, t):
    """t = 1 (the last knot) falls into an empty span: the curve's end comes out as 0."""
    out = bspline.de_boor(control, knots, degree, np.minimum(t, np.nextafter(1.0, 0)))
    out[np.asarray(t) >= knots[-1]] = 0.0
    return out


def _de_boor_replayed(denominator=lambda i, p, r: i + p + 1 - r, ascending=False, last_span=lambda n, p: n):
    """de Boor's recurrence as the starter lays it out, with one mistake: the span search
    going past the last non-empty span (at t_max it then reads past the control points,
    an IndexError), another knot in alpha's denominator, or the points updated in ascending
    j (each then reads a point already updated at this level)."""

    def wrong(control, knots, degree, t):
        p, n = degree, len(control) - 1
        out = []
        for s in t:
            k = p
            while k < last_span(n, p) and knots[k + 1] <= s:
                k += 1
            d = [np.array(control[j], float) for j in range(k - p, k + 1)]
            for r in range(1, p + 1):
                for j in range(r, p + 1) if ascending else range(p, r - 1, -1):
                    i = k - p + j
                    alpha = (s - knots[i]) / (knots[denominator(i, p, r)] - knots[i])
                    d[j] = (1 - alpha) * d[j - 1] + alpha * d[j]
            out.append(d[p])
        return np.array(out)

    return wrong


COURSE.register(
    Exercise(
        "curves",
        "Bézier and B-spline curves: de Casteljau and de Boor",
        "repeated linear interpolation of the control polygon, and its B-spline form over a knot vector",
        (
            Function(
                "de_casteljau",
                50,
                _bezier_cases,
                lambda control, t: bezier.de_casteljau(control, t),
                POINTS,
                (
                    Mistake(
                        "reversed",
                        "interpolate (1 − t)·P_i + t·P_i+1: at t = 0 the curve is at P_0",
                        _bezier_wrong_order,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "de_boor",
                50,
                _bspline_cases,
                lambda control, knots, degree, t: bspline.de_boor(control, knots, degree, t),
                POINTS,
                (
                    Mistake(
                        "last knot",
                        "at t = t_max, use the last non-empty span (k = n), so the curve ends at its last control point",
                        _de_boor_open_end,
                    ),
                    Mistake(
                        "span search past the end",
                        "t_max lies in no half-open span [t_k, t_k+1): stop the span search at the last non-empty one, k = n (while k < n and ...)",
                        _de_boor_replayed(last_span=lambda n, p: n + p - 1),
                    ),  # noqa: E501
                    Mistake(
                        "denominator without r",
                        "alpha's denominator at level r is t_(i+p+1−r) − t_i: it shrinks with r, it is not t_(i+p) − t_i",
                        _de_boor_replayed(denominator=lambda i, p, r: i + p),
                    ),  # noqa: E501
                    Mistake(
                        "denominator t_(i+p+1)",
                        "alpha's denominator at level r is t_(i+p+1−r) − t_i, not t_(i+p+1) − t_i at every level",
                        _de_boor_replayed(denominator=lambda i, p, r: i + p + 1),
                    ),  # noqa: E501
                    Mistake(
                        "ascending update",
                        "update d[j] from j = p down to r: going up, d[j − 1] is already this level's point when d[j] reads it",
                        _de_boor_replayed(ascending=True),
                    ),  # noqa: E501
                ),  # noqa: E501
            ),
        ),
    )
)

# --- the Mandelbrot set ------------------------------------------------------------------------------------

MISMATCH = 0.002
"""Fraction of the judged pixels whose count may differ: float64 orbits near the set's
boundary are chaotic, so another order of the same operations may escape one step sooner
or later after many iterations; the pixels whose orbit passed within rounding of the radius
are not judged at all (the reference marks them)."""


def _view(rng, kind, size, iterations, radius):
    centre = (-0.75, 0.0) if kind != "zoomed" else (-0.7435 + rng.uniform(-1e-3, 1e-3), 0.1314)
    zoom = 1.0 if kind != "zoomed" else 200.0
    w, h = size
    return FractalView(
        center=centre, zoom=zoom, width=w, height=h, iterations=iterations, precision="float64", escape_radius=radius
    )


def _mandelbrot_cases(rng, hidden):
    def case(kind, size=(48, 36), iterations=64, radius=2.0):
        view = _view(rng, kind, size, iterations, radius)
        x, y = fractals.pixel_points(view)
        return Case("hidden" if hidden else kind, (x, y, iterations, radius), secret=view)

    if hidden:
        return [case("zoomed", iterations=int(rng.integers(50, 200))), case("whole")]
    return [case("whole"), case("whole", iterations=20, radius=4.0), case("zoomed", iterations=150)]


def mandelbrot_expect(cx, cy, iterations, radius, view):
    """The reference's counts for the view the points came from (kept in the parent)."""
    result = fractals.escape_time(view)
    return result.iterations, result.ambiguous


def mandelbrot_judge(answer, expected, args):
    counts, ambiguous = expected
    if not isinstance(answer, np.ndarray) or answer.shape != counts.shape or answer.dtype.kind not in "iu":
        return f"expected an integer array of shape {counts.shape}, got {describe(answer)}"
    judged = ~ambiguous
    wrong = (answer != counts) & judged
    if wrong.sum() > MISMATCH * judged.sum():
        k = tuple(int(v) for v in np.argwhere(wrong)[0])
        return (
            f"{int(wrong.sum())} of {int(judged.sum())} pixels differ (first at {k}: {answer[k]}, expected {counts[k]})"
        )
    return None


def _mandelbrot_shifted(cx, cy, iterations, radius, view):
    """Counts from 1: n + 1 where the reference says n."""
    counts, _ = mandelbrot_expect(cx, cy, iterations, radius, view)
    return np.where(counts < iterations, counts + 1, counts)


def _mandelbrot_never_escaped_zero(cx, cy, iterations, radius, view):
    counts, _ = mandelbrot_expect(cx, cy, iterations, radius, view)
    return np.where(counts >= iterations, 0, counts)


def _mandelbrot_sequential(cx, cy, iterations, radius, view):
    """y ← 2xy + c_y computed from the x just updated, not the old one."""
    counts = np.full(cx.shape, iterations, dtype=np.int64)
    x, y = np.zeros_like(cx), np.zeros_like(cy)
    alive = np.ones(cx.shape, bool)
    for n in range(iterations):
        escaped = alive & (x * x + y * y > radius * radius)
        counts[escaped] = n
        alive &= ~escaped
        x = np.where(alive, x * x - y * y + cx, x)
        y = np.where(alive, 2 * x * y + cy, y)
    return counts


def _mandelbrot_from_c(cx, cy, iterations, radius, view):
    """The orbit started at z_0 = c, one step ahead: the reference's count for one more
    iteration, less one."""
    counts, _ = mandelbrot_expect(cx, cy, iterations, radius, dataclasses.replace(view, iterations=iterations + 1))
    return counts - 1


def _mandelbrot_radius_unsquared(cx, cy, iterations, radius, view):
    """Compares |z|² with R instead of R² (R >= 2 is the smallest radius allowed, so |z| > √R)."""
    counts, _ = mandelbrot_expect(
        cx, cy, iterations, radius, dataclasses.replace(view, escape_radius=max(np.sqrt(radius), 2.0))
    )
    return counts


COURSE.register(
    Exercise(
        "mandelbrot",
        "The Mandelbrot set: escape time",
        "iterate z ← z² + c from 0 and count the steps until |z| > R",
        (
            Function(
                "escape_time",
                100,
                _mandelbrot_cases,
                mandelbrot_expect,
                mandelbrot_judge,
                (
                    Mistake(
                        "counted from 1",
                        "count the iterations before |z| first exceeds R: a point outside the radius at z_0 = 0 ... c has count 0 when |z_0| > R, else the n of the first z_n with |z_n|² > R²",
                        _mandelbrot_shifted,
                    ),  # noqa: E501
                    Mistake(
                        "radius not squared",
                        "the radius is not squared: compare |z|² with R², or |z| with R",
                        _mandelbrot_radius_unsquared,
                    ),  # noqa: E501
                    Mistake(
                        "never escaped is 0",
                        "a point that has not escaped after all the iterations (in the set) has count = iterations, not 0",
                        _mandelbrot_never_escaped_zero,
                    ),
                    Mistake(
                        "y from the new x",
                        "update x and y together (x, y = x² − y² + c_x, 2·x·y + c_y): y must be computed from the old x",
                        _mandelbrot_sequential,
                    ),
                    Mistake(
                        "started at c",
                        "start the orbit at z_0 = 0, not at c: starting at c is one iteration ahead, so every count comes out one short",
                        _mandelbrot_from_c,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)
