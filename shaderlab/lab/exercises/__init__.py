"""The exercises, one module each (registered in model.EXERCISES when imported, in the
order a course meets them)."""

from shaderlab.lab.exercises import transform, phong, gouraud, bilinear, mipmap, shadow, normalmap, flat  # noqa: F401
