"""The Mandelbrot set. Read README.md; check with `shaderlab lab check mandelbrot THIS_FILE`."""

import numpy as np  # noqa: F401  (yours to use)


def escape_time(cx, cy, iterations, radius):
    """cx, cy (H, W) float64: the points c = cx + i·cy. Returns (H, W) integer counts."""
    # TODO
    raise NotImplementedError("escape_time")
