"""Bézier and B-spline curves. Read README.md; check with `shaderlab lab check curves THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def de_casteljau(control, t):
    """The Bézier curve of control points (n + 1, d) at parameters t (M,): (M, d)."""
    # TODO
    raise NotImplementedError("de_casteljau")


def de_boor(control, knots, degree, t):
    """The B-spline of control points (n + 1, d), a clamped knot vector and a degree, at
    parameters t (M,) in [knots[degree], knots[-degree-1]]: (M, d)."""
    # TODO
    raise NotImplementedError("de_boor")
