"""Barycentric interpolation. Read README.md; check with
`shaderlab lab check barycentric THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def barycentric(tri, i, j):
    """Screen-space weights (N, 3) of the centres of pixels (i[k], j[k]), (i + ½, j + ½),
    with respect to tri's three (3, 2) window-space vertices, in the input order."""
    # TODO
    raise NotImplementedError("barycentric")


def perspective_correct(weights, w):
    """(N, 3) screen-space weights and the vertices' clip w (3,) -> perspective-correct
    weights (N, 3) that add up to 1."""
    # TODO
    raise NotImplementedError("perspective_correct")


def interpolate(tri, w, attributes, i, j):
    """Attributes (3, k) of the vertices, interpolated perspective-correct at pixel
    centres (i, j): (N, k)."""
    # TODO
    raise NotImplementedError("interpolate")
