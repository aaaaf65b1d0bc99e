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
                ),
            ),
            Function("subdivide", 30, _mesh_cases, subdivide_expect, subdivide_judge),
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


def _collapse_judge(answer, expected, args):
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (position, cost), got {describe(answer)}"
    got = np.concatenate([np.ravel(answer[0]), np.ravel(answer[1])])
    return close(1e-6, 1e-9)(got, expected, args)


def _collapse_as_flat(q, pu, pv):
    e = _collapse_midpoint(q, pu, pv)
    return e[:3], e[3]


def _simplify_cases(rng, hidden):
    def sphere(kind, target):
        v, f = shapes.icosphere(1)
        return Case(kind, (v * rng.uniform(0.9, 1.1, (len(v), 1)), f, target))

    if hidden:
        return [sphere("hidden", 30)]
    return [sphere("random", 50), sphere("random", 24)]


def simplify_expect(vertices, faces, target):
    v, f = simplification.simplify_qem(vertices, faces, target)
    return quality.mean_surface_distance(vertices, faces, v, f, n_samples=4000)


def simplify_judge(answer, expected, args):
    """At most `target` faces (and at least half of it: the greedy loop stops there), a
    valid mesh, and a mean surface distance to the input within 2× the reference's plus
    1e-3 (a greedy loop with other tie-breaks or checks makes another, equally good mesh)."""
    vertices, faces, target = args
    if not isinstance(answer, tuple) or len(answer) != 2:
        return f"return (vertices, faces), got {describe(answer)}"
    v, f = answer
    if f.ndim != 2 or f.shape[1] != 3 or f.dtype.kind not in "iu" or v.ndim != 2 or v.shape[1] != 3:
        return f"expected (V, 3) vertices and (F, 3) integer faces, got {v.shape} and {f.shape}"
    if not target // 2 <= len(f) <= target:
        return f"{len(f)} faces: expected at most {target} (and at least {target // 2})"
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        return "a face refers to a vertex that does not exist"
    if (meshes.face_areas(v, f) <= 1e-12).any():
        return "some faces have no area (a collapse left a degenerate face)"
    error = quality.mean_surface_distance(vertices, faces, v, f, n_samples=4000)
    if error > 2 * expected + 1e-3:
        return f"mean distance to the input {error:.4g}, more than 2× the reference's {expected:.4g} + 1e-3"
    return None


def _simplify_shortest_edges(vertices, faces, target):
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
                ),  # noqa: E501
            ),
            Function("simplify", 35, _simplify_cases, simplify_expect, simplify_judge),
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
                ),
            ),
        ),
    )
)
