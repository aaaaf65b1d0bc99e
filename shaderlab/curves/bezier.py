"""Bézier curves of any degree n, from n + 1 control points P_0 … P_n:

    C(t) = Σ_i B_i,n(t) P_i,   B_i,n(t) = C(n, i) t^i (1 − t)^(n − i),   t in [0, 1].

Two evaluators that must agree: de Casteljau's repeated linear interpolation (stable, the
geometric construction) and the Bernstein sum. Around them: subdivision (the two halves'
control polygons are the edges of de Casteljau's triangle), degree elevation and
derivatives (the hodograph, a Bézier curve of degree n − 1).

Everything is vectorised over parameter values: `t` of any shape gives points of shape
t.shape + (d,). Control points are (n + 1, d) arrays (a 1-D array is a scalar curve).
"""

from __future__ import annotations

from math import comb

import numpy as np

from shaderlab.curves._checks import control_points, parameters


def bernstein(n: int, i: int, t) -> np.ndarray:
    """B_i,n(t) = C(n, i) t^i (1 − t)^(n − i); zero for i outside 0..n."""
    t = parameters(t)
    if not 0 <= i <= n:
        return np.zeros_like(t)
    return comb(n, i) * t**i * (1 - t) ** (n - i)


def bernstein_basis(n: int, t) -> np.ndarray:
    """All n + 1 Bernstein polynomials of degree n at t: shape t.shape + (n + 1,)."""
    t = parameters(t)
    return np.stack([bernstein(n, i, t) for i in range(n + 1)], axis=-1)


def bezier_bernstein(control, t) -> np.ndarray:
    """C(t) by the Bernstein sum Σ_i B_i,n(t) P_i."""
    p = control_points(control)
    return bernstein_basis(len(p) - 1, t) @ p


def de_casteljau(control, t) -> np.ndarray:
    """C(t) by de Casteljau: replace the polygon by the points (1 − t) P_i + t P_i+1 until
    one point is left."""
    p = control_points(control)
    t = parameters(t)[..., None, None]
    points = np.broadcast_to(p, t.shape[:-2] + p.shape)
    while points.shape[-2] > 1:
        points = (1 - t) * points[..., :-1, :] + t * points[..., 1:, :]
    return points[..., 0, :]


def de_casteljau_triangle(control, t: float) -> list:
    """Every level of de Casteljau's construction at one t: level 0 is the control
    polygon, level n the single point C(t)."""
    p = control_points(control)
    t = float(parameters(t))
    levels = [p]
    while len(levels[-1]) > 1:
        q = levels[-1]
        levels.append((1 - t) * q[:-1] + t * q[1:])
    return levels


def subdivide(control, t: float = 0.5):
    """Split the curve at t into two Bézier curves of the same degree: (left, right),
    left covering [0, t] and right [t, 1] (each reparametrised to [0, 1]). Their control
    points are the first and the last points of de Casteljau's levels."""
    levels = de_casteljau_triangle(control, t)
    left = np.array([level[0] for level in levels])
    right = np.array([level[-1] for level in reversed(levels)])
    return left, right


def elevate_degree(control, times: int = 1) -> np.ndarray:
    """The same curve as a Bézier curve of degree n + times: each step makes
    Q_i = (i / (n + 1)) P_i−1 + (1 − i / (n + 1)) P_i for i = 0 … n + 1."""
    p = control_points(control)
    if times < 0:
        raise ValueError(f"elevate_degree: times must be >= 0, got {times}")
    for _ in range(times):
        n = len(p) - 1
        a = (np.arange(n + 2) / (n + 1))[:, None]
        padded_before = np.vstack([p[:1] * 0, p])  # P_−1 (weight 0 at i = 0)
        padded_after = np.vstack([p, p[:1] * 0])  # P_n+1 (weight 0 at i = n + 1)
        p = a * padded_before + (1 - a) * padded_after
    return p


def derivative_control_points(control) -> np.ndarray:
    """The hodograph: C'(t) is the Bézier curve of degree n − 1 with control points
    n (P_i+1 − P_i). A single point (degree 0) has the zero derivative."""
    p = control_points(control)
    if len(p) == 1:
        return np.zeros_like(p)
    return (len(p) - 1) * np.diff(p, axis=0)


def bezier_derivative(control, t, order: int = 1) -> np.ndarray:
    """The order-th derivative d^k C / dt^k at t."""
    if order < 0:
        raise ValueError(f"bezier_derivative: order must be >= 0, got {order}")
    p = control_points(control)
    for _ in range(order):
        p = derivative_control_points(p)
    return de_casteljau(p, t)
