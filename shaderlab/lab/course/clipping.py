"""The clipping exercises: Cohen–Sutherland for 2D segments, and Sutherland–Hodgman in
homogeneous clip space against w (reference.clip)."""

from __future__ import annotations

import numpy as np

from shaderlab.lab.course.model import COURSE, Case, Exercise, Function, Mistake, close, describe, exact
from shaderlab.reference import clip

RECT = (2.0, 1.0, 12.0, 9.0)

# --- Cohen–Sutherland -----------------------------------------------------------------------------------


def _outcode_cases(rng, hidden):
    if hidden:
        return [Case("hidden", tuple(float(v) for v in rng.uniform(-5, 20, 2)) + (RECT,)) for _ in range(12)]
    points = {"inside": [(5, 5)], "edge": [(2, 5), (12, 9), (7, 1)], "outside": [(0, 5), (15, 5), (5, -2), (5, 11)]}
    points["corner regions"] = [(0, 0), (15, 12), (0, 12), (15, -3)]
    cases = [Case(k, (float(x), float(y), RECT)) for k, ps in points.items() for x, y in ps]
    return cases + [Case("random", tuple(float(v) for v in rng.uniform(-5, 20, 2)) + (RECT,)) for _ in range(6)]


def outcode_expect(x, y, rect):
    return clip.outcode(x, y, tuple(rect))


def _segment_cases(rng, hidden):
    def random(kind, n):
        return [Case(kind, (rng.uniform(-6, 20, 2), rng.uniform(-6, 20, 2), RECT)) for _ in range(n)]

    if hidden:
        return random("hidden", 12)
    fixed = {
        "inside": [((3, 2), (11, 8))],
        "rejected": [((-3, 0), (-1, 12)), ((0, 10), (14, 12))],  # both beyond one edge
        "crossing": [((0, 5), (7, 5)), ((5, -4), (9, 12)), ((-4, -6), (18, 16))],
        "vertical": [((6, -3), (6, 14)), ((6, 14), (6, 4))],
        "horizontal": [((-5, 3), (20, 3))],
        "corner miss": [((0, 6), (6, 12)), ((10, 11), (15, 6))],  # outside, but not trivially
    }
    cases = [Case(k, (np.array(a, float), np.array(b, float), RECT)) for k, segs in fixed.items() for a, b in segs]
    return cases + random("random", 6)


def segment_expect(p0, p1, rect):
    return clip.cohen_sutherland(p0, p1, tuple(rect))


def segment_judge(answer, expected, args):
    if expected is None:
        return None if answer is None else f"nothing of the segment is inside: return None, not {describe(answer)}"
    if answer is None:
        return f"part of the segment is inside: expected {expected}, got None"
    if not isinstance(answer, tuple) or len(answer) != 2 or any(np.shape(q) != (2,) for q in answer):
        return f"return ((x0, y0), (x1, y1)), got {describe(answer)}"
    got, want = np.array(answer, float), np.array(expected, float)
    if not np.allclose(got, want, rtol=1e-9, atol=1e-9):
        return f"expected {np.round(want, 6).tolist()} (the end nearer p0 first), got {np.round(got, 6).tolist()}"
    return None


def _clip_only_one_end(p0, p1, rect):
    """Moves only the first outside end onto an edge, then accepts."""
    xmin, ymin, xmax, ymax = rect
    (x0, y0), (x1, y1) = (tuple(float(v) for v in p0), tuple(float(v) for v in p1))
    c0, c1 = clip.outcode(x0, y0, rect), clip.outcode(x1, y1, rect)
    if c0 & c1:
        return None
    result = clip.cohen_sutherland(p0, p1, rect)
    if result is None or (c0 == 0 and c1 == 0):
        return result
    if c0 and c1:  # both ends outside: the student only moved p0
        return result[0], (x1, y1)
    return result


def _no_reject(p0, p1, rect):
    """Never rejects: a segment that misses the rectangle comes back clamped to it."""
    result = clip.cohen_sutherland(p0, p1, rect)
    if result is not None:
        return result
    xmin, ymin, xmax, ymax = rect
    return tuple((min(max(p[0], xmin), xmax), min(max(p[1], ymin), ymax)) for p in (p0, p1))


COURSE.register(
    Exercise(
        "cohen_sutherland",
        "Cohen–Sutherland line clipping",
        "region codes, trivial accept and reject, and moving an end onto the edge its code names",
        (
            Function("outcode", 30, _outcode_cases, outcode_expect, exact),
            Function(
                "clip_segment",
                70,
                _segment_cases,
                segment_expect,
                segment_judge,
                (
                    Mistake(
                        "one end only",
                        "when both ends are outside, keep going: clip one end, recompute its code, and repeat until both codes are 0 or they share a bit",
                        _clip_only_one_end,
                    ),  # noqa: E501
                    Mistake(
                        "no reject",
                        "a segment whose ends are outside (even in different regions) may still miss the rectangle: when the codes share a bit, return None",
                        _no_reject,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)

# --- homogeneous view-volume clipping ------------------------------------------------------------------------


def _clip_cases(rng, hidden):
    def random(kind, n):
        out = []
        for _ in range(n):
            v = np.concatenate([rng.uniform(-2, 2, (3, 3)), rng.uniform(-0.5, 2, (3, 1))], 1)
            out.append(Case(kind, (v,)))
        return out

    if hidden:
        return random("hidden", 10)
    fixed = {
        "inside": [[[-0.5, -0.5, 0.0, 1.0], [0.5, -0.5, 0.2, 1.0], [0.0, 0.5, 0.4, 1.0]]],
        "one plane": [[[-0.5, -0.5, 0.0, 1.0], [1.8, -0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]]],
        "near plane": [  # across z = −w, one vertex behind the eye (w < 0)
            [[-0.5, -0.5, 0.5, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, -1.5, -0.8]],
            [[-0.5, -0.5, -2.0, 1.0], [0.5, -0.5, 0.5, 1.0], [0.0, 0.5, 0.3, 0.6]],
        ],
        "behind the eye": [[[0.2, 0.1, -0.5, -1.0], [0.4, 0.3, -0.5, -1.0], [0.3, 0.6, -0.4, -0.9]]],
        "outside": [[[1.5, 0.0, 0.0, 1.0], [2.5, 0.5, 0.0, 1.0], [1.8, 0.9, 0.0, 1.0]]],
        "on a plane": [[[1.0, 0.0, 0.0, 1.0], [-0.5, -0.5, 0.0, 1.0], [-0.5, 0.5, 0.0, 1.0]]],  # a vertex on x = w
        "corner": [[[-3.0, -3.0, 0.0, 1.0], [3.0, -3.0, 0.0, 1.0], [0.0, 3.0, 0.0, 1.0]]],  # larger than the volume
    }
    cases = [Case(k, (np.array(v, float),)) for k, vs in fixed.items() for v in vs]
    return cases + random("random", 6)


def clip_expect(vertices):
    polygon, _, _ = clip.clip_polygon(np.asarray(vertices, np.float32), np.eye(3, dtype=np.float32))
    return polygon.astype(np.float64)


def _without_repeats(polygon, tol):
    kept = []
    for p in polygon:
        if not kept or np.max(np.abs(p - kept[-1])) > tol:
            kept.append(p)
    while len(kept) > 1 and np.max(np.abs(kept[0] - kept[-1])) <= tol:
        kept.pop()
    return np.array(kept).reshape(-1, 4)


def polygon_judge(answer, expected, args):
    """The same polygon, as a cyclic sequence of vertices (any starting vertex, the input's
    orientation), within float32 rounding: |Δ| <= 1e-5 + 1e-5·|v| (the reference is float32)."""
    if not isinstance(answer, np.ndarray) or (answer.size and (answer.ndim != 2 or answer.shape[1] != 4)):
        return f"return the clipped polygon as an (M, 4) array of clip coordinates, got {describe(answer)}"
    tol = 1e-5 * (1 + float(np.abs(expected).max(initial=1)))
    got, want = _without_repeats(answer.astype(np.float64), tol), _without_repeats(expected, tol)
    if len(want) < 3:
        return (
            None if len(got) < 3 else f"nothing is inside the view volume; expected no polygon, got {len(got)} vertices"
        )
    if len(got) != len(want):
        return f"expected a polygon of {len(want)} vertices, got {len(got)}"
    for shift in range(len(want)):
        if np.allclose(np.roll(got, shift, axis=0), want, rtol=1e-5, atol=tol):
            return None
    return "the vertices differ (compared in order around the polygon, from any start)"


def _divide_first(vertices):
    """Divides by w first and clips in NDC: a vertex behind the eye (w < 0) lands in front."""
    v = np.asarray(vertices, np.float64)
    ndc = np.concatenate([v[:, :3] / v[:, 3:], np.ones((3, 1))], 1)
    return clip_expect(ndc)


def _near_only(vertices):
    """Clips against the near plane only."""
    polygon, _, _ = clip.clip_polygon(np.asarray(vertices, np.float32), np.eye(3, dtype=np.float32), 0b010000)
    return polygon.astype(np.float64)


def plane_expect(vertices):
    return clip.plane_distances(np.asarray(vertices, np.float32)).astype(np.float64)


def _distance_cases(rng, hidden):
    n = 8 if hidden else 5
    return [Case("hidden" if hidden else "random", (rng.uniform(-3, 3, (6, 4)),)) for _ in range(n)]


COURSE.register(
    Exercise(
        "clipping",
        "View-volume clipping of triangles in homogeneous coordinates",
        "Sutherland–Hodgman against the six planes −w <= x, y, z <= w, before the divide",
        (
            Function("plane_distances", 20, _distance_cases, plane_expect, close(1e-6, 1e-6)),
            Function(
                "clip_triangle",
                80,
                _clip_cases,
                clip_expect,
                polygon_judge,
                (
                    Mistake(
                        "divide first",
                        "clip in clip space, before dividing by w: a vertex behind the eye (w < 0) divides into the wrong place",
                        _divide_first,
                    ),  # noqa: E501
                    Mistake(
                        "near plane only",
                        "clip against all six planes (x, y and z against ±w), not only the near plane",
                        _near_only,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)
