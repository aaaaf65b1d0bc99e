"""NURBS: non-uniform rational B-splines. Each control point P_i carries a weight w_i > 0:

    C(t) = Σ_i N_i,p(t) w_i P_i / Σ_i N_i,p(t) w_i

which is an ordinary B-spline in homogeneous coordinates (w_i P_i, w_i) followed by the
division by the last coordinate: that is how it is evaluated here (de Boor on the
homogeneous points). Rational quadratics give exact conics; `circle` is the classic
nine-point circle, whose every point lies at the radius to rounding.
"""

from __future__ import annotations

import numpy as np

from shaderlab.curves._checks import control_points
from shaderlab.curves.bspline import check_knots, de_boor


def nurbs(control, weights, knots, degree: int, t) -> np.ndarray:
    """C(t) of the NURBS curve: control (n, d), weights (n,) positive, knots as for a B-spline."""
    p = control_points(control, minimum=degree + 1)
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (len(p),) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"nurbs: weights must be {len(p)} finite positive numbers, got {np.shape(weights)}")
    knots = check_knots(knots, len(p), degree)
    homogeneous = de_boor(np.column_stack([p * w[:, None], w]), knots, degree, t)
    return homogeneous[..., :-1] / homogeneous[..., -1:]


def circle(radius: float = 1.0, center=(0.0, 0.0)):
    """The full circle as a degree-2 NURBS: the eight corners and edge midpoints of the
    circumscribed square (and the first again), weights 1 at the midpoints and √2/2 at the
    corners, knots 0, 0, 0, ¼, ¼, ½, ½, ¾, ¾, 1, 1, 1 (a quarter circle per span).
    Returns (control (9, 2), weights (9,), knots (12,), degree 2)."""
    if not np.isfinite(radius) or radius <= 0:
        raise ValueError(f"circle: radius must be a positive number, got {radius!r}")
    square = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    control = np.asarray(center, dtype=np.float64) + radius * square
    weights = np.where(np.arange(9) % 2 == 1, np.sqrt(0.5), 1.0)
    knots = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], float)
    return control, weights, knots, 2
