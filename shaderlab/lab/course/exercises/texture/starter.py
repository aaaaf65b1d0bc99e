"""Texture filtering and mipmaps. Read README.md; check with
`shaderlab lab check texture THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def bilinear(texels, u, v):
    """texels (H, W, 4) uint8, row 0 at v = 0; u, v (N,) -> (N, 4) floats in [0, 1],
    bilinear with repeat wrap."""
    # TODO
    raise NotImplementedError("bilinear")


def mip_chain(texels):
    """The mip pyramid of (H, W, 4) uint8 texels down to 1×1, as a tuple of uint8 levels."""
    # TODO
    raise NotImplementedError("mip_chain")


def level_of_detail(dudx, dvdx, dudy, dvdy, width, height):
    """λ = log2 ρ per pixel, ρ the longer side of the pixel's footprint in texels."""
    # TODO
    raise NotImplementedError("level_of_detail")


def trilinear(texels, u, v, lod):
    """GL_LINEAR_MIPMAP_LINEAR at (u, v) with level of detail lod (N,): (N, 4)."""
    # TODO
    raise NotImplementedError("trilinear")
