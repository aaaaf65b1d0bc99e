"""Loop subdivision. Read README.md; check with `shaderlab lab check loop THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def loop_weight(n):
    """Loop's neighbour weight u(n) for an interior vertex of valence n."""
    # TODO
    raise NotImplementedError("loop_weight")


def edge_points(vertices, faces):
    """The new ("odd") vertices: (edges (E, 2), points (E, 3)), one per unique edge, the
    edges as sorted pairs (lo < hi) in lexicographic order."""
    # TODO
    raise NotImplementedError("edge_points")


def vertex_points(vertices, faces):
    """The old ("even") vertices, moved: (N, 3)."""
    # TODO
    raise NotImplementedError("vertex_points")


def subdivide(vertices, faces):
    """One level: (vertices, faces) with the N moved old vertices first, then the edge
    points in edge order; four children per face, the parent's orientation kept."""
    # TODO
    raise NotImplementedError("subdivide")
