"""Edge functions and the top-left fill rule. Read README.md; check with
`shaderlab lab check edges THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def edge_function(ax, ay, bx, by, px, py):
    """E(p) = (b − a) × (p − a) = (bx − ax)(py − ay) − (by − ay)(px − ax): positive when p
    is to the left of the edge a → b (y up). Works on numbers or numpy arrays for p."""
    # TODO
    raise NotImplementedError("edge_function")


def owns_edge(dx, dy):
    """The top-left rule for a counter-clockwise triangle (y up): does the edge running
    (dx, dy) own the pixel centres exactly on it? Returns a bool."""
    # TODO
    raise NotImplementedError("owns_edge")


def coverage(tri, width, height):
    """tri: (3, 2) float vertices (window coordinates, y up, either winding). Returns a
    (height, width) bool image, indexed [j, i], true where pixel (i, j)'s centre
    (i + ½, j + ½) is inside the triangle by the top-left rule. No area: all false."""
    # TODO
    raise NotImplementedError("coverage")
