"""Quadric error metric simplification. Read README.md; check with
`shaderlab lab check qem THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def plane_quadric(a, b, c):
    """The fundamental quadric K = p pᵀ (4, 4) of the plane through points a, b, c."""
    # TODO
    raise NotImplementedError("plane_quadric")


def collapse(q, pu, pv):
    """Collapsing edge (pu, pv) with summed quadric q (4, 4): (position (3,), cost)."""
    # TODO
    raise NotImplementedError("collapse")


def simplify(vertices, faces, target):
    """Collapse the cheapest edge until at most `target` faces remain: (vertices, faces)."""
    # TODO
    raise NotImplementedError("simplify")
