"""Interpolating cubics: Hermite segments (end points and end tangents), piecewise Hermite
splines through points with given tangents, and Catmull-Rom splines, whose tangents come
from the neighbouring points.

A Hermite segment on [0, 1]:  C(s) = h00(s) p0 + h10(s) m0 + h01(s) p1 + h11(s) m1 with
h00 = 2s³ − 3s² + 1, h10 = s³ − 2s² + s, h01 = −2s³ + 3s², h11 = s³ − s².

Catmull-Rom is defined by the Barry–Goldman pyramid of linear interpolations over the knots
u_0 … u_n−1 (u_i+1 − u_i = |p_i+1 − p_i|^α: α = 0 uniform, ½ centripetal, 1 chordal);
between p_i and p_i+1 it is the Hermite segment with the tangents

    m_i = (p_i − p_i−1)/(u_i − u_i−1) − (p_i+1 − p_i−1)/(u_i+1 − u_i−1) + (p_i+1 − p_i)/(u_i+1 − u_i)

((p_i+1 − p_i−1)/2 when uniform). At the two ends the one-sided difference is used.
"""

from __future__ import annotations

import numpy as np

from shaderlab.curves._checks import control_points, parameters


def hermite_basis(s) -> np.ndarray:
    """(h00, h10, h01, h11) at s: shape s.shape + (4,)."""
    s = parameters(s, "s")
    s2, s3 = s * s, s * s * s
    return np.stack([2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2], axis=-1)


def hermite(p0, m0, p1, m1, s) -> np.ndarray:
    """One Hermite segment on s in [0, 1] from p0 (tangent m0) to p1 (tangent m1)."""
    h = hermite_basis(s)
    ends = np.stack([np.asarray(v, dtype=np.float64) for v in (p0, m0, p1, m1)])
    return h @ ends


def hermite_spline(points, tangents, t, knots=None) -> np.ndarray:
    """The C¹ piecewise cubic through points (n, d) with derivatives tangents (n, d) at
    increasing knots (default 0, 1, …, n − 1), at parameter values t in [u_0, u_n−1].
    On [u_i, u_i+1], with h = u_i+1 − u_i and s = (t − u_i)/h:
    C = h00 p_i + h·h10 m_i + h01 p_i+1 + h·h11 m_i+1."""
    p = control_points(points, "points", minimum=2)
    m = control_points(tangents, "tangents", minimum=2)
    if m.shape != p.shape:
        raise ValueError(f"hermite_spline: tangents must have the points' shape {p.shape}, got {m.shape}")
    u = np.arange(len(p), dtype=np.float64) if knots is None else parameters(knots, "knots")
    if u.shape != (len(p),) or np.any(np.diff(u) <= 0):
        raise ValueError(f"hermite_spline: knots must be {len(p)} increasing values")
    t = parameters(t)
    if np.any((t < u[0]) | (t > u[-1])):
        raise ValueError(f"hermite_spline: t must lie in [{u[0]}, {u[-1]}]")
    i = np.clip(np.searchsorted(u, t, side="right") - 1, 0, len(u) - 2)
    h = u[i + 1] - u[i]
    b = hermite_basis((t - u[i]) / h)
    return (
        b[..., 0:1] * p[i]
        + (b[..., 1] * h)[..., None] * m[i]
        + b[..., 2:3] * p[i + 1]
        + (b[..., 3] * h)[..., None] * m[i + 1]
    )


def catmull_rom_knots(points, alpha: float = 0.0) -> np.ndarray:
    """u_0 = 0, u_i+1 = u_i + |p_i+1 − p_i|^α."""
    p = control_points(points, "points", minimum=2)
    if not 0 <= alpha <= 1:
        raise ValueError(f"catmull_rom: alpha must be in [0, 1] (0 uniform, 0.5 centripetal, 1 chordal), got {alpha}")
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    if np.any(step == 0):
        raise ValueError("catmull_rom: consecutive points coincide; remove duplicates")
    return np.concatenate([[0.0], np.cumsum(step**alpha)])


def catmull_rom_tangents(points, knots) -> np.ndarray:
    """The Catmull-Rom tangents m_i (module docstring), one-sided at the ends."""
    p = control_points(points, "points", minimum=2)
    u = np.asarray(knots, dtype=np.float64)
    m = np.empty_like(p)
    m[0] = (p[1] - p[0]) / (u[1] - u[0])
    m[-1] = (p[-1] - p[-2]) / (u[-1] - u[-2])
    if len(p) > 2:
        before = (p[1:-1] - p[:-2]) / (u[1:-1] - u[:-2])[:, None]
        across = (p[2:] - p[:-2]) / (u[2:] - u[:-2])[:, None]
        after = (p[2:] - p[1:-1]) / (u[2:] - u[1:-1])[:, None]
        m[1:-1] = before - across + after
    return m


def catmull_rom(points, t, alpha: float = 0.0) -> np.ndarray:
    """The Catmull-Rom spline through `points` at t in [0, u_n−1] (catmull_rom_knots:
    [0, n − 1] when uniform)."""
    u = catmull_rom_knots(points, alpha)
    return hermite_spline(points, catmull_rom_tangents(points, u), t, u)


def barry_goldman(p0, p1, p2, p3, u, t) -> np.ndarray:
    """The Catmull-Rom segment between p1 and p2 by its definition, the Barry–Goldman
    pyramid: three linear interpolations over (u0, u1, u2, u3), two over their pairs, one
    last between u1 and u2; t in [u1, u2]."""
    u0, u1, u2, u3 = (float(x) for x in u)
    t = parameters(t)[..., None]
    p0, p1, p2, p3 = (np.asarray(v, dtype=np.float64) for v in (p0, p1, p2, p3))

    def lerp(a, b, ua, ub):
        return ((ub - t) * a + (t - ua) * b) / (ub - ua)

    a1, a2, a3 = lerp(p0, p1, u0, u1), lerp(p1, p2, u1, u2), lerp(p2, p3, u2, u3)
    b1, b2 = lerp(a1, a2, u0, u2), lerp(a2, a3, u1, u3)
    return lerp(b1, b2, u1, u2)
