"""The clipping exercises: Cohen–Sutherland for 2D segments, and Sutherland–Hodgman in
homogeneous clip space against w (reference.clip)."""

from __future__ import annotations

import numpy as np

from shaderlab.conventions import CLIP_PLANES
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
    # NaN (a division by zero) is never in an expectation, so equal_nan only lets a hint's
    # model, which divides the same way, match such an answer
    if not np.allclose(got, want, rtol=1e-9, atol=1e-9, equal_nan=True):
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


def _replayed(accept_one_inside=False, top_at_ymin=False, reject_both_outside=False, end_taken_as_inside=False):
    """Cohen–Sutherland as the starter lays it out, with one mistake: accepting when one end
    is inside, the top crossing's x computed at ymin, rejecting whenever both ends are
    outside (`c0 and c1`), or a moved end taken as inside without recomputing its code."""

    @np.errstate(divide="ignore", invalid="ignore")
    def wrong(p0, p1, rect):
        xmin, ymin, xmax, ymax = rect
        # numpy floats, as the arrays a student is handed give: a division by zero is a NaN
        (x0, y0), (x1, y1) = np.asarray(p0, np.float64), np.asarray(p1, np.float64)
        c0, c1 = clip.outcode(x0, y0, rect), clip.outcode(x1, y1, rect)
        for _ in range(8):  # each pass moves one end onto an edge: at most four per end
            if (c0 == 0 or c1 == 0) if accept_one_inside else (c0 == 0 and c1 == 0):
                return (x0, y0), (x1, y1)
            if (c0 and c1) if reject_both_outside else (c0 & c1):
                return None
            c = c0 or c1
            if c & clip.TOP:
                x, y = x0 + (x1 - x0) * ((ymin if top_at_ymin else ymax) - y0) / (y1 - y0), ymax
            elif c & clip.BOTTOM:
                x, y = x0 + (x1 - x0) * (ymin - y0) / (y1 - y0), ymin
            elif c & clip.RIGHT:
                x, y = xmax, y0 + (y1 - y0) * (xmax - x0) / (x1 - x0)
            else:
                x, y = xmin, y0 + (y1 - y0) * (xmin - x0) / (x1 - x0)
            if c == c0:
                x0, y0, c0 = x, y, 0 if end_taken_as_inside else clip.outcode(x, y, rect)
            else:
                x1, y1, c1 = x, y, clip.outcode(x, y, rect)
        raise RuntimeError("the mistaken loop does not end on this case")

    return wrong


def _outcode_bottom_as_top(x, y, rect):
    code = clip.outcode(x, y, rect)
    return code & ~clip.BOTTOM | clip.TOP if code & clip.BOTTOM else code


COURSE.register(
    Exercise(
        "cohen_sutherland",
        "Cohen–Sutherland line clipping",
        "region codes, trivial accept and reject, and moving an end onto the edge its code names",
        (
            Function(
                "outcode",
                30,
                _outcode_cases,
                outcode_expect,
                exact,
                (
                    Mistake(
                        "bottom as top",
                        "below the rectangle (y < ymin) is BOTTOM (4); TOP (8) is above it (y > ymax)",
                        _outcode_bottom_as_top,
                    ),
                ),
            ),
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
                    Mistake(
                        "accept with one end inside",
                        "accept only when both ends are inside (c0 == 0 and c1 == 0): with one end inside, the other must still be clipped",
                        _replayed(accept_one_inside=True),
                    ),  # noqa: E501
                    Mistake(
                        "top crossing at ymin",
                        "the crossing with the top edge is at y = ymax: x = x0 + (x1 − x0)(ymax − y0)/(y1 − y0), each edge with its own y",
                        _replayed(top_at_ymin=True),
                    ),  # noqa: E501
                    Mistake(
                        "logical and",
                        "reject when the codes share a bit, c0 & c1 (bitwise): `c0 and c1` rejects every segment with both ends outside, even one that crosses the rectangle",
                        _replayed(reject_both_outside=True),
                    ),  # noqa: E501
                    Mistake(
                        "code not recomputed",
                        "after moving an end onto an edge, recompute its code with outcode: it may still be outside another edge",
                        _replayed(end_taken_as_inside=True),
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


def _sutherland_hodgman(on_plane_kept=True, t_from_b=False, exits_only=False, near_at_z0=False):
    """Sutherland–Hodgman as the starter lays it out, with one mistake: a vertex on a plane
    dropped (d > 0), the crossing's t measured from the wrong end, only the crossings out of
    the volume added, or the near plane at z = 0 instead of z = −w."""

    def wrong(vertices):
        planes = _planes(near_at_z0)
        polygon = [np.asarray(v, np.float64) for v in vertices]
        for plane in planes:
            out = []
            for k in range(len(polygon)):
                a, b = polygon[k - 1], polygon[k]
                da, db = a @ plane, b @ plane
                if (da >= 0 and db < 0) if exits_only else ((da >= 0) != (db >= 0)):
                    t = db / (db - da) if t_from_b else da / (da - db)
                    out.append(a + t * (b - a))
                if db >= 0 if on_plane_kept else db > 0:
                    out.append(b)
            polygon = out
        return np.array(polygon).reshape(-1, 4)

    return wrong


def _planes(near_at_z0=False):
    """The six planes as rows p with p·v >= 0 inside (conventions.CLIP_PLANES); row 4 is the near one."""
    planes = np.array(CLIP_PLANES, np.float64)
    if near_at_z0:
        planes[4] = (0, 0, 1, 0)
    return planes


def _distances_near_at_z0(vertices):
    return np.asarray(vertices, np.float64) @ _planes(near_at_z0=True).T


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
            Function(
                "plane_distances",
                20,
                _distance_cases,
                plane_expect,
                close(1e-6, 1e-6),
                (
                    Mistake(
                        "near plane at z = 0",
                        "the near plane is z >= −w: its distance is z + w, like every plane's ±coordinate + w",
                        _distances_near_at_z0,
                    ),
                ),
            ),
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
                    Mistake(
                        "vertex on a plane dropped",
                        "a vertex exactly on a plane (distance 0) is inside: keep it when d >= 0",
                        _sutherland_hodgman(on_plane_kept=False),
                    ),
                    Mistake(
                        "t from the wrong end",
                        "the crossing of edge a → b is at t = d_a / (d_a − d_b), measured from a",
                        _sutherland_hodgman(t_from_b=True),
                    ),
                    Mistake(
                        "exits only",
                        "add the crossing point for an edge entering the volume too, not only for one leaving it: whenever d_a and d_b differ in sign",
                        _sutherland_hodgman(exits_only=True),
                    ),  # noqa: E501
                    Mistake(
                        "near plane at z = 0",
                        "the near plane is z >= −w (distance z + w), not z >= 0",
                        _sutherland_hodgman(near_at_z0=True),
                    ),
                ),
            ),
        ),
    )
)
