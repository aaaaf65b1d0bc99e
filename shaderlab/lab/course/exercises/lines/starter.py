"""Line drawing. Read README.md first; check with `shaderlab lab check lines THIS_FILE`.

Pixels are (x, y) integer pairs; return them as an (N, 2) int numpy array.
"""

import numpy as np  # noqa: F401  (yours to use)


def dda(x0, y0, x1, y1):
    """The DDA line from (x0, y0) to (x1, y1), integer end points, any octant.
    Step the major axis by 1 and the minor one by the slope; round with floor(v + 0.5).
    Returns the pixels in order from the start to the end, (N, 2)."""
    # TODO
    raise NotImplementedError("dda")


def midpoint(x0, y0, x1, y1):
    """The midpoint algorithm: decide each minor step by the sign of the implicit line
    function at the midpoint between the two candidates; on a tie (d == 0) do not step."""
    # TODO
    raise NotImplementedError("midpoint")


def bresenham(x0, y0, x1, y1):
    """Bresenham's algorithm with an integer error term; step the minor axis only when
    2·error > Δmajor (strictly). Same pixels as midpoint."""
    # TODO
    raise NotImplementedError("bresenham")


def diamond_exit(x0, y0, x1, y1, width, height):
    """GL's diamond-exit rule for a segment with float end points (window coordinates,
    y up): pixel (i, j) is lit when the segment meets the open diamond
    |x − (i + ½)| + |y − (j + ½)| < ½ and the end point (x1, y1) is not inside that diamond.
    Only pixels with 0 <= i < width and 0 <= j < height. Any order, (N, 2)."""
    # TODO
    raise NotImplementedError("diamond_exit")
