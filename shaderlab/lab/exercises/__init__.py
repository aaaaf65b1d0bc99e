"""The exercises, one module each (registered in model.EXERCISES when imported, in the
order a course meets them)."""

from shaderlab.lab.exercises import (  # noqa: F401
    bilinear,
    flat,
    gouraud,
    mipmap,
    normalmap,
    phong,
    reflect,
    shadow,
    transform,
)
