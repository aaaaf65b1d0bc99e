"""The exercises, one module each (registered in model.EXERCISES when imported, in the
order a course meets them)."""

from . import transform, phong, gouraud, bilinear, mipmap, shadow, normalmap, flat  # noqa: F401
