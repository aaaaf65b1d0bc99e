"""View-volume clipping in homogeneous coordinates. Read README.md; check with
`shaderlab lab check clipping THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def plane_distances(vertices):
    """(n, 4) clip coordinates -> (n, 6) signed distances to the planes, in this order:
    w − x, w + x, w − y, w + y, w + z (near), w − z (far). Inside where >= 0."""
    # TODO
    raise NotImplementedError("plane_distances")


def clip_triangle(vertices):
    """Sutherland–Hodgman: clip the (3, 4) clip-space triangle against the six planes,
    before the divide by w. Returns the polygon (m, 4), m = 0 when nothing is inside."""
    # TODO
    raise NotImplementedError("clip_triangle")
