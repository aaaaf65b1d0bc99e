"""Triangle traversal. Read README.md; check with `shaderlab lab check traversal THIS_FILE`.

Each function returns (pixels, visited): an (N, 2) int array of the covered (i, j), in any
order, and an int, how many pixel centres (or block corners) your traversal tested.
"""

import numpy as np  # noqa: F401  (yours to use)


def bounding_box(tri, width, height):
    """Test every pixel centre in the triangle's bounding box (clamped to the viewport)."""
    # TODO
    raise NotImplementedError("bounding_box")


def scanline(tri, width, height):
    """For each row of the box, intersect the row with the three edges and fill the span."""
    # TODO
    raise NotImplementedError("scanline")


def quadtree(tri, width, height):
    """Split the box into blocks: drop a block outside one edge at all four corners, fill a
    block inside all edges at all four corners, split the others into four."""
    # TODO
    raise NotImplementedError("quadtree")
