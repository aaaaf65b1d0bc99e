"""The exercises, one module each (registered in model.EXERCISES when imported, in the
order a course meets them)."""

from shaderlab.lab.exercises import bilinear, flat, gouraud, mipmap, normalmap, phong, shadow, transform  # noqa: F401
