"""The rasterization exercises: lines, edge functions and the fill rule, traversals, the
z-buffer, barycentric interpolation. Every expected value comes from shaderlab.reference.

Pixel conventions (the READMEs say them too): GL window coordinates, y up; pixel (i, j)
has its centre at (i + ½, j + ½); an image is indexed [j, i], row 0 at the bottom.
Triangle vertices lie on the 1/256-pixel grid, so float64 edge functions are exact.
"""

from __future__ import annotations

import numpy as np

from shaderlab.conventions import DEPTH_MAX, SUBPIXEL
from shaderlab.lab.course.model import COURSE, Case, Exercise, Function, Mistake, close, exact, pixel_set
from shaderlab.reference import lines, primitives, raster

# --- lines --------------------------------------------------------------------------------------


def _segment_cases(rng, hidden):
    if hidden:
        return [Case("hidden", tuple(int(v) for v in rng.integers(-20, 40, 4))) for _ in range(12)]
    fixed = [
        Case("shallow", (0, 0, 9, 4)),
        Case("shallow", (12, 7, 1, 3)),  # right to left
        Case("steep", (3, 1, 6, 14)),
        Case("steep", (8, 15, 2, 0)),  # downward
        Case("axis", (4, 2, 4, 11)),  # vertical
        Case("axis", (9, 5, 0, 5)),  # horizontal, right to left
        Case("axis", (3, 3, 3, 3)),  # one point
        Case("ties", (0, 0, 6, 3)),  # passes half-way between pixels
        Case("ties", (0, 0, -6, -3)),
        Case("diagonal", (0, 0, 7, -7)),
    ]
    return fixed + [Case("random", tuple(int(v) for v in rng.integers(-20, 40, 4))) for _ in range(6)]


def _dda_round_half_even(x0, y0, x1, y1):
    steps = max(abs(x1 - x0), abs(y1 - y0))
    if steps == 0:
        return np.array([[x0, y0]])
    k = np.arange(steps + 1)
    return np.stack([np.rint(x0 + k * (x1 - x0) / steps), np.rint(y0 + k * (y1 - y0) / steps)], 1).astype(int)


def _dda_truncated(x0, y0, x1, y1):
    steps = max(abs(x1 - x0), abs(y1 - y0))
    if steps == 0:
        return np.array([[x0, y0]])
    k = np.arange(steps + 1)
    return np.stack([np.trunc(x0 + k * (x1 - x0) / steps), np.trunc(y0 + k * (y1 - y0) / steps)], 1).astype(int)


def _first_octant_only(algorithm):
    """The algorithm written for 0 <= slope <= 1 only: steps x by +1 from the left end."""

    def wrong(x0, y0, x1, y1):
        if x1 < x0:
            x0, y0, x1, y1 = x1, y1, x0, y0
        if x0 == x1:
            return np.array([[x0, y0]])
        return np.array([[x, int(np.floor(y0 + (x - x0) * (y1 - y0) / (x1 - x0) + 0.5))] for x in range(x0, x1 + 1)])

    return wrong


def _step_on_ties(x0, y0, x1, y1):
    """Bresenham stepping when the error reaches one half (>=) instead of passing it."""
    steep = abs(y1 - y0) > abs(x1 - x0)
    a, b = (abs(y1 - y0), abs(x1 - x0)) if not steep else (abs(x1 - x0), abs(y1 - y0))
    major, minor = (x0, y0) if not steep else (y0, x0)
    sm = (1 if x1 >= x0 else -1) if not steep else (1 if y1 >= y0 else -1)
    sn = (1 if y1 >= y0 else -1) if not steep else (1 if x1 >= x0 else -1)
    out, error = [], 0
    for _ in range(b + 1):
        out.append((major, minor) if not steep else (minor, major))
        error += a
        if 2 * error >= b:
            minor, error = minor + sn, error - b
        major += sm
    return np.array(out)


def _line_function(name, reference, mistakes):
    return Function(name, 20, _segment_cases, reference, exact, mistakes)


OCTANT_HINT = (
    "only the first octant works: swap the roles of x and y when |dy| > |dx|, and step by −1 "
    "where the line runs left or down (never swap the end points: the pixels go from start to end)"
)


def _diamond_cases(rng, hidden):
    def random_segment(kind, n):
        ends = np.round(rng.uniform(-2, 26, (n, 4)) * 256) / 256
        return [Case(kind, tuple(float(v) for v in e) + (24, 20)) for e in ends]

    if hidden:
        return random_segment("hidden", 10)
    fixed = [
        Case("shallow", (1.2, 2.7, 15.9, 8.1, 24, 20)),
        Case("steep", (3.5, 0.25, 6.75, 17.5, 24, 20)),
        Case("axis", (4.5, 1.0, 4.5, 12.0, 24, 20)),  # vertical through the centres
        Case("axis", (0.0, 6.5, 20.0, 6.5, 24, 20)),  # horizontal through the centres
        Case("ends", (2.5, 2.5, 9.5, 2.5, 24, 20)),  # ends on pixel centres: the last is not lit
        Case("ends", (9.5, 4.5, 2.5, 4.5, 24, 20)),  # the same, the other way
        Case("clipped", (-3.0, -1.0, 30.0, 25.0, 24, 20)),  # beyond the viewport
    ]
    return fixed + random_segment("random", 5)


def diamond_expect(x0, y0, x1, y1, width, height):
    """GL's diamond-exit pixels of one segment (reference.primitives.diamond_exit), and the
    pixels whose diamond boundary it passes within half a subpixel of (not judged)."""
    window = np.array([[[x0, y0, 0.0], [x1, y1, 0.0]]], np.float32)
    candidates = primitives.line_candidates(window, width, height)
    covered, near = primitives.diamond_exit(window, candidates, 0.5)
    pixels = np.stack([candidates.i, candidates.j], 1)
    return pixels[covered & ~near], {tuple(p) for p in pixels[near]}


def diamond_judge(answer, expected, args):
    pixels, ignored = expected
    return pixel_set(answer, pixels, args, ignored)


def _diamond_includes_end(x0, y0, x1, y1, width, height):
    """Lights the pixel whose diamond holds the end point too."""
    pixels, _ = diamond_expect(x0, y0, x1, y1, width, height)
    i, j = int(np.floor(x1)), int(np.floor(y1))
    inside = abs(x1 - i - 0.5) + abs(y1 - j - 0.5) < 0.5 and 0 <= i < width and 0 <= j < height
    return np.concatenate([pixels, [[i, j]]]) if inside and [i, j] not in pixels.tolist() else pixels


COURSE.register(
    Exercise(
        "lines",
        "Line drawing: DDA, midpoint, Bresenham, and GL's diamond-exit rule",
        "integer end points in every octant; then the rule GL lines follow",
        (
            _line_function(
                "dda",
                lines.dda,
                (
                    Mistake(
                        "round half to even",
                        "round with floor(v + 0.5), not round()/np.rint (which rounds halves to even)",
                        _dda_round_half_even,
                    ),  # noqa: E501
                    Mistake(
                        "truncated",
                        "int() truncates toward zero: round to the nearest pixel with floor(v + 0.5)",
                        _dda_truncated,
                    ),
                    Mistake("first octant only", OCTANT_HINT, _first_octant_only("dda")),
                ),
            ),
            _line_function(
                "midpoint",
                lines.midpoint,
                (
                    Mistake(
                        "step on ties",
                        "take the minor step only when d > 0: on a tie (d = 0) keep the current pixel",
                        _step_on_ties,
                    ),
                    Mistake("first octant only", OCTANT_HINT, _first_octant_only("midpoint")),
                ),
            ),  # noqa: E501
            _line_function(
                "bresenham",
                lines.bresenham,
                (
                    Mistake(
                        "step on ties",
                        "step the minor axis only when 2·error > Δmajor (strictly): on a tie keep the current pixel",
                        _step_on_ties,
                    ),
                    Mistake("first octant only", OCTANT_HINT, _first_octant_only("bresenham")),
                ),
            ),  # noqa: E501
            Function(
                "diamond_exit",
                40,
                _diamond_cases,
                diamond_expect,
                diamond_judge,
                (
                    Mistake(
                        "end included",
                        "GL leaves out the pixel whose diamond holds the end point (x1, y1): the segment must exit the diamond",
                        _diamond_includes_end,
                    ),
                ),  # noqa: E501
            ),
        ),
    )
)

# --- edge functions and the fill rule ----------------------------------------------------------------


def _grid(v):
    return np.round(np.asarray(v, np.float64) * SUBPIXEL) / SUBPIXEL


def _triangle_cases(rng, hidden, size=(20, 16)):
    w, h = size

    def random_triangles(kind, n):
        return [Case(kind, (_grid(rng.uniform(-2, max(w, h) + 2, (3, 2))), w, h)) for _ in range(n)]

    if hidden:
        return random_triangles("hidden", 10)
    quad = np.array([[2.5, 2.5], [14.5, 2.5], [14.5, 10.5], [2.5, 10.5]])  # corners on pixel centres
    fixed = [
        Case("simple", (np.array([[1.0, 1.0], [17.0, 3.0], [6.0, 14.0]]), w, h)),
        Case("clockwise", (np.array([[1.0, 1.0], [6.0, 14.0], [17.0, 3.0]]), w, h)),
        Case("shared edge", (quad[[0, 1, 2]], w, h)),  # the diagonal runs through pixel centres
        Case("shared edge", (quad[[0, 2, 3]], w, h)),
        Case("shared edge", (np.array([[4.5, 1.5], [4.5, 13.5], [12.0, 7.25]]), w, h)),  # vertical edge on centres
        Case("shared edge", (np.array([[4.5, 13.5], [4.5, 1.5], [0.25, 6.0]]), w, h)),  # its neighbour
        Case("degenerate", (np.array([[1.0, 1.0], [9.0, 5.0], [17.0, 9.0]]), w, h)),  # collinear: no pixels
        Case("sliver", (np.array([[0.5, 0.5], [19.5, 15.0], [19.5, 15.5]]), w, h)),
        Case("outside", (np.array([[-5.0, 2.0], [30.0, 4.0], [8.0, 40.0]]), w, h)),  # larger than the viewport
    ]
    return fixed + random_triangles("random", 5)


def coverage_expect(tri, width, height):
    """The reference's covered pixels: setup_triangles (snapping, top-left rule) and the
    bounding-box traversal, as an image [j, i]."""
    window = np.concatenate([np.asarray(tri, np.float32), np.zeros((3, 1), np.float32)], 1)[None]
    tris = raster.setup_triangles(window)
    frags = raster.traverse_bounding_box(tris, width, height)
    image = np.zeros((height, width), bool)
    image[frags.j[frags.covered], frags.i[frags.covered]] = True
    return image


def _coverage_rule(tri, width, height, on_edge):
    """The pixel centres inside the triangle made counter-clockwise, a centre exactly on an
    edge counting when on_edge(dx, dy) says so for that edge: the fill rule's mistakes."""
    v = np.asarray(tri, np.float64)
    area = (v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1]) - (v[2, 0] - v[0, 0]) * (v[1, 1] - v[0, 1])
    if area == 0:
        return np.zeros((height, width), bool)
    if area < 0:
        v = v[[0, 2, 1]]
    jj, ii = np.mgrid[0:height, 0:width] + 0.5
    image = np.ones((height, width), bool)
    for (x0, y0), (x1, y1) in zip(v, np.roll(v, -1, axis=0)):
        e = (x1 - x0) * (jj - y0) - (y1 - y0) * (ii - x0)
        image &= (e > 0) | ((e == 0) & bool(on_edge(x1 - x0, y1 - y0)))
    return image


def _coverage_inclusive(tri, width, height):
    """Every centre on an edge counts as inside (E >= 0 for all edges, no fill rule)."""
    return _coverage_rule(tri, width, height, lambda dx, dy: True)


def _coverage_exclusive(tri, width, height):
    """Every centre on an edge counts as outside (E > 0 for all edges)."""
    return _coverage_rule(tri, width, height, lambda dx, dy: False)


def _coverage_at_corners(tri, width, height):
    """Sampled at (i, j) instead of the centre: the centres of the triangle moved by +½."""
    return coverage_expect(np.asarray(tri, np.float64) + 0.5, width, height)


def _coverage_clockwise_empty(tri, width, height):
    """No counter-clockwise fix: inside a clockwise triangle every edge function is negative."""
    (ax, ay), (bx, by), (cx, cy) = np.asarray(tri, np.float64)
    if (bx - ax) * (cy - ay) - (cx - ax) * (by - ay) < 0:
        return np.zeros((height, width), bool)
    return coverage_expect(tri, width, height)


def _edge_cases(rng, hidden):
    n = 12 if hidden else 8
    kind = "hidden" if hidden else "random"
    cases = [] if hidden else [Case("on the edge", (0, 0, 10, 5, 4, 2)), Case("on the edge", (3, 3, 3, 9, 3, 5))]
    return cases + [Case(kind, tuple(int(v) for v in rng.integers(-300, 300, 6))) for _ in range(n)]


def edge_expect(ax, ay, bx, by, px, py):
    """E(p) = (b − a) × (p − a), twice the signed area of (a, b, p): raster.signed_area2."""
    return int(raster.signed_area2(np.array([[ax, bx, px]]), np.array([[ay, by, py]]))[0])


def _owns_cases(rng, hidden):
    directions = [(1, 0), (-1, 0), (0, 1), (0, -1), (3, 2), (-3, 2), (3, -2), (-3, -2), (0, 5), (7, 0)]
    if hidden:
        return [Case("hidden", tuple(int(v) for v in rng.integers(-9, 10, 2))) for _ in range(8)]
    return [Case("horizontal" if dy == 0 else "vertical" if dx == 0 else "sloped", (dx, dy)) for dx, dy in directions]


def owns_expect(dx, dy):
    return bool(raster.edge_owned(np.array([dx]), np.array([dy]))[0])


def _owns_top_right(dx, dy):
    return bool(dy > 0 or (dy == 0 and dx < 0))


COURSE.register(
    Exercise(
        "edges",
        "Edge functions and the top-left fill rule",
        "which pixel centres a triangle covers, each shared-edge pixel exactly once",
        (
            Function("edge_function", 15, _edge_cases, edge_expect, exact),
            Function(
                "owns_edge",
                25,
                _owns_cases,
                owns_expect,
                exact,
                (
                    Mistake(
                        "top-right",
                        "the top-left rule owns edges running downward (dy < 0), or horizontal edges running right, of a counter-clockwise triangle with y up",
                        _owns_top_right,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "coverage",
                60,
                _triangle_cases,
                coverage_expect,
                exact,
                (
                    Mistake(
                        "no fill rule (>=)",
                        "a centre exactly on an edge belongs to the triangle only when that edge is a top or left edge (owns_edge); with E >= 0 everywhere a shared edge's pixels are drawn twice",
                        _coverage_inclusive,
                    ),  # noqa: E501
                    Mistake(
                        "no fill rule (>)",
                        "a centre exactly on an edge belongs to the triangle when that edge is a top or left edge (owns_edge); with E > 0 everywhere a shared edge's pixels are drawn by neither triangle",
                        _coverage_exclusive,
                    ),  # noqa: E501
                    Mistake(
                        "pixel corner",
                        "test each pixel at its centre (i + ½, j + ½), not at its corner (i, j)",
                        _coverage_at_corners,
                    ),
                    Mistake(
                        "clockwise",
                        "a clockwise triangle has negative edge functions inside: swap two vertices when the area is negative",
                        _coverage_clockwise_empty,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)

# --- traversals ---------------------------------------------------------------------------------------


def _traversal_cases(rng, hidden):
    w, h = 40, 32
    if hidden:
        return [Case("hidden", (_grid(rng.uniform(-2, 42, (3, 2))), w, h)) for _ in range(8)]
    fixed = [
        Case("simple", (np.array([[2.0, 3.0], [30.0, 6.0], [12.0, 28.0]]), w, h)),
        Case("clockwise", (np.array([[2.0, 3.0], [12.0, 28.0], [30.0, 6.0]]), w, h)),
        Case("shared edge", (np.array([[2.5, 2.5], [34.5, 2.5], [34.5, 26.5]]), w, h)),
        Case("shared edge", (np.array([[2.5, 2.5], [34.5, 26.5], [2.5, 26.5]]), w, h)),
        Case("sliver", (np.array([[0.5, 0.5], [39.5, 31.0], [39.0, 31.5]]), w, h)),  # thin: its box is the frame
        Case("outside", (np.array([[-20.0, 1.0], [70.0, 4.0], [16.0, 60.0]]), w, h)),
        Case("degenerate", (np.array([[1.0, 1.0], [9.0, 5.0], [17.0, 9.0]]), w, h)),
        # the smallest areas (twice the signed area ±1) are triangles all the same
        Case("tiny", (np.array([[5.25, 7.25], [6.25, 7.25], [5.25, 8.25]]), w, h)),
        Case("tiny", (np.array([[5.25, 7.25], [5.25, 8.25], [6.25, 7.25]]), w, h)),
    ]
    return fixed + [Case("random", (_grid(rng.uniform(-2, 42, (3, 2))), w, h)) for _ in range(4)]


def traversal_expect(tri, width, height):
    image = coverage_expect(tri, width, height)
    j, i = np.nonzero(image)
    i0, i1, j0, j1 = _box(tri, width, height)
    return np.stack([i, j], 1), max(i1 - i0 + 1, 0) * max(j1 - j0 + 1, 0)


def _box(tri, width, height):
    """The first and last pixel columns and rows whose centres the triangle's bounding box
    holds, within the viewport."""
    x, y = np.asarray(tri)[:, 0], np.asarray(tri)[:, 1]
    i0, i1 = max(int(np.ceil(x.min() - 0.5)), 0), min(int(np.floor(x.max() - 0.5)), width - 1)
    j0, j1 = max(int(np.ceil(y.min() - 0.5)), 0), min(int(np.floor(y.max() - 0.5)), height - 1)
    return i0, i1, j0, j1


def _traversal_judge(visits):
    """Same pixels as the reference, and a visit count that `visits(visited, box, frame,
    flat)` accepts (None) or says why not: the point of a traversal. `box` is the
    expectation's count of centres in the box (a mistake's own count when a hint is
    matched), `flat` whether the triangle has no area."""

    def judge(answer, expected, args):
        pixels, box = expected
        tri, width, height = args
        if not isinstance(answer, tuple) or len(answer) != 2:
            return "return (pixels, visited): an (N, 2) array of (i, j) and the number of pixel centres tested"
        found, visited = answer
        problem = pixel_set(found, pixels, args)
        if problem:
            return problem
        if visited.ndim != 0 or visited.dtype.kind not in "iu":
            return f"visited must be one integer, got {visited!r}"
        (ax, ay), (bx, by), (cx, cy) = np.asarray(tri, np.float64)
        flat = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) == 0
        return visits(int(visited), box, width * height, flat)

    return judge


def _box_visits(visited, box, frame, flat):
    """The bounding box tests every centre of its box (a triangle with no area may be
    skipped at once: 0)."""
    if visited == box or (flat and visited == 0):
        return None
    return f"visited {visited}: the bounding box tests each of its {box} pixel centres" + (", or none" if flat else "")


def _fewer_visits(visited, box, frame, flat):
    # a thin sliver across the frame has the whole frame as its box: only a traversal that
    # skips the empty part visits fewer
    if 0 <= visited < frame:
        return None
    return f"visited {visited}: expected fewer than a full-frame scan of the {frame} pixel centres"


def _full_frame(tri, width, height):
    pixels, _ = traversal_expect(tri, width, height)
    return pixels, width * height


def _box_last_left_out(tri, width, height):
    """range(j0, j1) and range(i0, i1): the box's last row and column are never tested."""
    pixels, _ = traversal_expect(tri, width, height)
    i0, i1, j0, j1 = _box(tri, width, height)
    keep = (pixels[:, 0] < i1) & (pixels[:, 1] < j1)
    return pixels[keep], max(i1 - i0, 0) * max(j1 - j0, 0)


def _span_end_left_out(tri, width, height):
    """range(lo, hi) for a row's span [lo, hi]: the last pixel of every row is missing."""
    pixels, _ = traversal_expect(tri, width, height)
    last = {}
    for i, j in pixels.tolist():
        last[j] = max(last.get(j, i), i)
    kept = np.array([p for p in pixels.tolist() if last[p[1]] != p[0]], int).reshape(-1, 2)
    return kept, len(kept)


def _right_edges_inclusive(tri, width, height):
    """The scanline's right end (an edge running up, dy > 0) taken even where the edge is
    not owned: a centre on a right edge counts."""
    image = _coverage_rule(tri, width, height, lambda dx, dy: owns_expect(dx, dy) or dy > 0)
    j, i = np.nonzero(image)
    return np.stack([i, j], 1), len(i)


def _quadtree_owned_rejected(tri, width, height):
    """The quadtree with a block rejected when all its corners have E <= 0 for one edge,
    the owned edges included: a block whose corners lie on an owned edge loses its pixels."""
    v = np.asarray(tri, np.float64)
    if (v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1]) - (v[2, 0] - v[0, 0]) * (v[1, 1] - v[0, 1]) < 0:
        v = v[[0, 2, 1]]
    edges = list(zip(v, np.roll(v, -1, axis=0)))
    i0, i1, j0, j1 = _box(v, width, height)
    out: list = []
    size = 1
    while size < max(i1 - i0, j1 - j0) + 1:
        size *= 2
    stack = [(i0, j0, size)] if i0 <= i1 and j0 <= j1 else []
    while stack:
        bx, by, s = stack.pop()
        if bx > i1 or by > j1:
            continue
        ex, ey = min(bx + s - 1, i1), min(by + s - 1, j1)
        corners = [(bx, by), (ex, by), (bx, ey), (ex, ey)]
        outside, full = False, True
        for (x0, y0), (x1, y1) in edges:
            owned = owns_expect(x1 - x0, y1 - y0)
            es = [(x1 - x0) * (cj + 0.5 - y0) - (y1 - y0) * (ci + 0.5 - x0) for ci, cj in corners]
            outside |= all(e <= 0 for e in es)
            full &= all(e > 0 or (e == 0 and owned) for e in es)
        if outside:
            continue
        if full:
            out += [(i, j) for j in range(by, ey + 1) for i in range(bx, ex + 1)]
        elif s > 1:
            h = s // 2
            stack += [(bx, by, h), (bx + h, by, h), (bx, by + h, h), (bx + h, by + h, h)]
    return np.array(out, int).reshape(-1, 2), len(out)


COURSE.register(
    Exercise(
        "traversal",
        "Triangle traversal: bounding box, scanline, quadtree",
        "the same pixels as the edge-function test, while testing fewer centres than a full-frame scan",
        (
            Function(
                "bounding_box",
                30,
                _traversal_cases,
                traversal_expect,
                _traversal_judge(_box_visits),
                (
                    Mistake(
                        "full frame",
                        "test only the pixel centres inside the triangle's bounding box (clamped to the viewport), not the whole frame",
                        _full_frame,
                    ),
                    Mistake(
                        "last row and column",
                        "the box runs from i0 to i1 and j0 to j1 inclusive: range(i0, i1 + 1), range(j0, j1 + 1)",
                        _box_last_left_out,
                    ),
                ),
            ),  # noqa: E501
            Function(
                "scanline",
                35,
                _traversal_cases,
                traversal_expect,
                _traversal_judge(_fewer_visits),
                (
                    Mistake(
                        "span end",
                        "a row's span [lo, hi] includes its last pixel: range(lo, hi + 1)",
                        _span_end_left_out,
                    ),
                    Mistake(
                        "right edges",
                        "a centre exactly on a right edge (one running up) is not the triangle's: the fill rule applies at both ends of the span",
                        _right_edges_inclusive,
                    ),  # noqa: E501
                ),
            ),
            Function(
                "quadtree",
                35,
                _traversal_cases,
                traversal_expect,
                _traversal_judge(_fewer_visits),
                (
                    Mistake(
                        "owned edges rejected",
                        "a block is outside only when all its corners are outside one edge, a corner on an owned (top-left) edge counting as inside: E < 0, or E = 0 on an edge it does not own",
                        _quadtree_owned_rejected,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)

# --- the z-buffer ----------------------------------------------------------------------------------------


def _fragment_cases(rng, hidden):
    def fragments(kind, n, w, h, ties=False):
        i, j = rng.integers(0, w, n), rng.integers(0, h, n)
        z = rng.integers(0, 1 << 8 if ties else 1 << 24, n)  # few values: many equal depths
        return Case(kind, (i, j, z, w, h))

    if hidden:
        return [fragments("hidden", int(rng.integers(20, 200)), 8, 6, bool(k % 2)) for k in range(6)]
    return [
        Case("empty", (np.zeros(0, int), np.zeros(0, int), np.zeros(0, int), 4, 3)),
        Case("one pixel", (np.array([1, 1, 1]), np.array([2, 2, 2]), np.array([500, 200, 900]), 4, 3)),
        Case("ties", (np.array([0, 0, 3]), np.array([0, 0, 1]), np.array([77, 77, 5]), 4, 3)),
        Case("far plane", (np.array([2, 2]), np.array([1, 1]), np.array([(1 << 24) - 1, 0]), 4, 3)),
        fragments("random", 60, 8, 6),
        fragments("ties", 120, 8, 6, ties=True),
    ]


def _zbuffer_expect(convention):
    def expect(i, j, z, width, height):
        n = len(i)
        frags = raster.Fragments(np.arange(n), np.asarray(i), np.asarray(j), np.ones(n, bool), np.zeros(n, bool))
        zb = raster.depth_test(frags, np.asarray(z, np.int64), np.arange(n), width, height, convention)
        return zb.depth.reshape(height, width), zb.order.reshape(height, width)

    return expect


def _zbuffer_judge(answer, expected, args):
    if not isinstance(answer, tuple) or len(answer) != 2:
        return "return (depth, index): two (height, width) integer arrays"
    for name, a, e in zip(("depth", "index"), answer, expected):
        problem = exact(a, e, args)
        if problem:
            return f"{name}: {problem}"
    return None


def _replayed(convention, ties_replace=False, clear=None, transposed=False):
    """The z-buffer replayed fragment by fragment with one mistake: an equal depth replacing
    (<=, or >= for the course's), another clear value, or the images indexed [i, j] (where
    that leaves the image, the student's code fails too and no hint is drawn from the case)."""

    def wrong(i, j, z, width, height):
        standard = convention == "standard"
        depth = np.full((height, width), (DEPTH_MAX if standard else 0) if clear is None else clear, np.int64)
        index = np.full((height, width), -1, np.int64)
        for k in range(len(i)):
            at = (i[k], j[k]) if transposed else (j[k], i[k])
            nearer = z[k] < depth[at] if standard else z[k] > depth[at]
            if nearer or (ties_replace and z[k] == depth[at]):
                depth[at], index[at] = z[k], k
        return depth, index

    return wrong


def _wrong_convention(convention):
    other = "reversed" if convention == "standard" else "standard"
    return lambda *args: _zbuffer_expect(other)(*args)


COURSE.register(
    Exercise(
        "zbuffer",
        "The z-buffer: GL's convention and the course's",
        "the visible fragment per pixel: GL_LESS cleared to the far plane, and larger-is-nearer cleared to the minimum",
        (
            Function(
                "zbuffer_gl",
                50,
                _fragment_cases,
                _zbuffer_expect("standard"),
                _zbuffer_judge,
                (
                    Mistake(
                        "<= instead of <",
                        "GL_LESS: a fragment passes only when strictly nearer; on an equal depth the earlier fragment stays",
                        _replayed("standard", ties_replace=True),
                    ),  # noqa: E501
                    Mistake(
                        "larger is nearer",
                        "GL's convention keeps the smaller depth (GL_LESS) and clears to the far plane, 2^24 − 1",
                        _wrong_convention("standard"),
                    ),  # noqa: E501
                ),
            ),
            Function(
                "zbuffer_course",
                50,
                _fragment_cases,
                _zbuffer_expect("reversed"),
                _zbuffer_judge,
                (
                    Mistake(
                        ">= instead of >",
                        "a fragment passes only when strictly nearer (larger z); on an equal depth the earlier fragment stays",
                        _replayed("reversed", ties_replace=True),
                    ),  # noqa: E501
                    Mistake(
                        "smaller is nearer",
                        "the course's convention keeps the larger z and clears to the minimum, 0",
                        _wrong_convention("reversed"),
                    ),  # noqa: E501
                    Mistake(
                        "cleared below the minimum",
                        "the course's z-buffer clears to the minimum, 0, not below it: a fragment at z = 0 is not nearer than the clear value and is not drawn",
                        _replayed("reversed", clear=-1),
                    ),  # noqa: E501
                    Mistake(
                        "[i, j]",
                        "an image is indexed [j, i] (row j, column i): depth[j[k], i[k]]",
                        _replayed("reversed", transposed=True),
                    ),
                ),
            ),
        ),
    )
)

# --- barycentric interpolation ----------------------------------------------------------------------------


def _inside_pixels(tri, width, height):
    j, i = np.nonzero(coverage_expect(tri, width, height))
    return i, j


def _barycentric_cases(rng, hidden):
    def case(kind, tri):
        i, j = _inside_pixels(tri, 24, 20)
        return Case(kind, (tri, i, j))

    if hidden:
        return [case("hidden", _grid(rng.uniform(0, 22, (3, 2)))) for _ in range(6)]
    fixed = [
        case("simple", np.array([[1.0, 1.0], [21.0, 4.0], [8.0, 18.0]])),
        case("clockwise", np.array([[1.0, 1.0], [8.0, 18.0], [21.0, 4.0]])),
        case("sliver", np.array([[0.5, 0.5], [23.5, 19.0], [23.0, 19.5]])),
    ]
    return fixed + [case("random", _grid(rng.uniform(0, 22, (3, 2)))) for _ in range(3)]


def barycentric_expect(tri, i, j):
    """The reference's screen-space weights at the centres of pixels (i, j), per input vertex."""
    window = np.concatenate([np.asarray(tri, np.float32), np.zeros((3, 1), np.float32)], 1)[None]
    tris = raster.setup_triangles(window)
    n = len(i)
    if not len(tris):
        return np.zeros((n, 3))
    frags = raster.Fragments(np.zeros(n, int), np.asarray(i), np.asarray(j), np.ones(n, bool), np.zeros(n, bool))
    weights = raster.barycentrics(tris, frags)
    out = np.empty_like(weights)
    out[:, tris.slots[0]] = weights  # corner k of the set-up triangle is input vertex slots[k]
    return out


def _barycentric_at_corners(tri, i, j):
    """Weights at (i, j) instead of the centre: the reference's for the triangle moved by +½."""
    return barycentric_expect(np.asarray(tri, np.float64) + 0.5, i, j)


def _barycentric_reversed(tri, i, j):
    return barycentric_expect(tri, i, j)[:, ::-1]


def _perspective_cases(rng, hidden):
    def case(kind, n):
        weights = rng.dirichlet((1, 1, 1), n)
        return Case(kind, (weights, rng.uniform(0.2, 20.0, 3)))

    if hidden:
        return [case("hidden", 20) for _ in range(6)]
    return [
        Case("equal w", (np.array([[0.2, 0.3, 0.5], [1.0, 0.0, 0.0]]), np.array([2.0, 2.0, 2.0]))),
        Case("corners", (np.eye(3), np.array([0.5, 3.0, 9.0]))),
        case("random", 30),
        case("random", 30),
    ]


def perspective_expect(weights, w):
    return raster.perspective_correct(np.asarray(weights, np.float64), np.asarray(w, np.float64))


def _interpolate_cases(rng, hidden):
    def case(kind):
        tri = _grid(rng.uniform(0, 22, (3, 2)))
        i, j = _inside_pixels(tri, 24, 20)
        return Case(kind, (tri, rng.uniform(0.3, 12.0, 3), rng.uniform(-1, 1, (3, 2)), i, j))

    if hidden:
        return [case("hidden") for _ in range(6)]
    return [case("random") for _ in range(4)]


def interpolate_expect(tri, w, attributes, i, j):
    return perspective_expect(barycentric_expect(tri, i, j), w) @ np.asarray(attributes, np.float64)


def _interpolate_affine(tri, w, attributes, i, j):
    return barycentric_expect(tri, i, j) @ np.asarray(attributes, np.float64)


def _perspective_unnormalised(weights, w):
    return np.asarray(weights) / np.asarray(w)


def _perspective_times_w(weights, w):
    q = np.asarray(weights) * np.asarray(w)
    return q / q.sum(axis=1, keepdims=True)


COURSE.register(
    Exercise(
        "barycentric",
        "Barycentric coordinates and perspective-correct interpolation",
        "screen-space weights from edge functions, then corrected by 1/w",
        (
            Function(
                "barycentric",
                35,
                _barycentric_cases,
                barycentric_expect,
                close(1e-9, 1e-9),
                (
                    Mistake(
                        "pixel corner",
                        "evaluate the weights at the pixel's centre (i + ½, j + ½), not its corner (i, j)",
                        _barycentric_at_corners,
                    ),
                    Mistake(
                        "vertex order",
                        "weight k belongs to vertex k: the weight of a is the edge function of the edge opposite a (b → c) over the area",
                        _barycentric_reversed,
                    ),  # noqa: E501
                ),
            ),
            Function(
                "perspective_correct",
                30,
                _perspective_cases,
                perspective_expect,
                close(1e-9, 1e-12),
                (
                    Mistake(
                        "not renormalised",
                        "after dividing each weight by its vertex's w, divide by their sum so that the weights add up to 1",
                        _perspective_unnormalised,
                    ),
                    Mistake(
                        "times w",
                        "the screen-space weights are divided by w (they interpolate 1/w linearly), not multiplied",
                        _perspective_times_w,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "interpolate",
                35,
                _interpolate_cases,
                interpolate_expect,
                close(1e-9, 1e-9),
                (
                    Mistake(
                        "affine",
                        "interpolating with the screen-space weights is affine texture mapping: correct them by 1/w first (perspective_correct)",
                        _interpolate_affine,
                    ),
                ),  # noqa: E501
            ),
        ),
    )
)
