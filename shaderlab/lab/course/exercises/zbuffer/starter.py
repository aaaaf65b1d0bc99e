"""The z-buffer. Read README.md; check with `shaderlab lab check zbuffer THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)

FAR = (1 << 24) - 1  # the far plane in a 24-bit depth buffer


def zbuffer_gl(i, j, z, width, height):
    """Fragments k = 0, 1, ... in draw order at pixels (i[k], j[k]) with integer depths z[k].
    GL's convention: cleared to FAR, a fragment passes when z < stored (GL_LESS).
    Returns (depth, index): (height, width) int arrays indexed [j, i]: the stored depth and
    the number k of the visible fragment, −1 where none passed."""
    # TODO
    raise NotImplementedError("zbuffer_gl")


def zbuffer_course(i, j, z, width, height):
    """The course's convention: larger z is nearer; cleared to the minimum, 0; a fragment
    passes when z > stored. Returns (depth, index) as zbuffer_gl does."""
    # TODO
    raise NotImplementedError("zbuffer_course")
