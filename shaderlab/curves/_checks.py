"""Argument checks shared by the curve modules: control points and parameter values."""

from __future__ import annotations

import numpy as np


def control_points(control, name: str = "control points", minimum: int = 1) -> np.ndarray:
    """Control points as a float64 (n, d) array: at least `minimum` finite points."""
    p = np.asarray(control, dtype=np.float64)
    if p.ndim == 1:
        p = p[:, None]  # scalar-valued curves: one coordinate per point
    if p.ndim != 2 or p.shape[1] == 0:
        raise ValueError(f"{name} must have shape (n, d), got {np.shape(control)}")
    if len(p) < minimum:
        raise ValueError(f"{name}: this curve needs at least {minimum}, got {len(p)}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite")
    return p


def parameters(t, name: str = "t") -> np.ndarray:
    """Parameter values as a finite float64 array of any shape (a scalar becomes 0-d)."""
    a = np.asarray(t, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a
