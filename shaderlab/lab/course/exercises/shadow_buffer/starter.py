"""The shadow-buffer test. Read README.md; check with `shaderlab lab check shadow_buffer THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def shadow_coordinates(matrix, positions, resolution):
    """The light's projection·view (4, 4) and world positions (N, 3) -> (N, 3): texel x, y
    in [0, resolution) and window depth z in [0, 1]."""
    # TODO
    raise NotImplementedError("shadow_coordinates")


def lit(depth, x, y, z, bias):
    """depth (R, R) 24-bit integers, row 0 at the bottom; points at texel coordinates
    (x, y) with depth z -> (N,) 1.0 where lit, 0.0 where in shadow."""
    # TODO
    raise NotImplementedError("lit")
