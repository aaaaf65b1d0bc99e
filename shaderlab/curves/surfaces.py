"""Tensor-product surfaces in float64: Bézier and B-spline patches, their partial
derivatives and normals. Control nets are (m + 1, n + 1, d) arrays indexed [i, j], i
along u and j along v:

    S(u, v) = Σ_i Σ_j B_i(u) B_j(v) P_ij          (B: Bernstein or B-spline basis functions)
    n(u, v) = S_u × S_v / |S_u × S_v|

u and v are arrays of one shape (pairs of parameters); results have that shape + (d,).
The GPU evaluates bicubic Bézier patches only (patches.py, the float32 twin of the
tessellation shaders): a B-spline surface becomes Bézier patches by knot insertion and
a patch of lower degree by degree elevation, both exact (to_bezier_patches, to_bicubic).
"""

from __future__ import annotations

import numpy as np

from shaderlab.curves._checks import parameters
from shaderlab.curves.bezier import bernstein_basis, elevate_degree
from shaderlab.curves.bspline import basis_functions, check_knots, derivative, to_bezier


def control_net(control, name: str = "control net") -> np.ndarray:
    """A control net as float64 (m + 1, n + 1, d), finite."""
    p = np.asarray(control, dtype=np.float64)
    if p.ndim != 3 or min(p.shape) < 1:
        raise ValueError(f"{name} must have shape (m + 1, n + 1, d), got {np.shape(control)}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite")
    return p


def _pairs(u, v):
    u, v = parameters(u, "u"), parameters(v, "v")
    if u.shape != v.shape:
        raise ValueError(f"u and v must have one shape (pairs of parameters), got {u.shape} and {v.shape}")
    return u, v


def tensor_product(basis_u: np.ndarray, basis_v: np.ndarray, control: np.ndarray) -> np.ndarray:
    """Σ_i Σ_j a_i b_j P_ij for each row of the basis values a (…, m + 1), b (…, n + 1)."""
    return np.einsum("...i,...j,ijd->...d", basis_u, basis_v, control)


# --- Bézier patches ----------------------------------------------------------------------------


def bezier_surface(control, u, v) -> np.ndarray:
    """S(u, v) of a Bézier patch of degree (m, n)."""
    p = control_net(control)
    u, v = _pairs(u, v)
    return tensor_product(bernstein_basis(p.shape[0] - 1, u), bernstein_basis(p.shape[1] - 1, v), p)


def bezier_surface_derivatives(control, u, v):
    """(S_u, S_v): the partial derivatives, each a Bézier patch of one degree less in its
    direction with control points m (P_i+1,j − P_ij) (respectively n (P_i,j+1 − P_ij))."""
    p = control_net(control)
    u, v = _pairs(u, v)
    m, n = p.shape[0] - 1, p.shape[1] - 1
    du = m * np.diff(p, axis=0) if m else np.zeros_like(p)
    dv = n * np.diff(p, axis=1) if n else np.zeros_like(p)
    su = tensor_product(bernstein_basis(du.shape[0] - 1, u), bernstein_basis(n, v), du)
    sv = tensor_product(bernstein_basis(m, u), bernstein_basis(dv.shape[1] - 1, v), dv)
    return su, sv


def unit_normals(su: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """S_u × S_v normalised; NaN where the cross product vanishes (a degenerate point)."""
    n = np.cross(su, sv)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / length


def bezier_surface_normals(control, u, v) -> np.ndarray:
    return unit_normals(*bezier_surface_derivatives(control, u, v))


def to_bicubic(control) -> np.ndarray:
    """A Bézier patch of degree at most 3 in each direction as a bicubic one (4, 4, d), by
    degree elevation along u, then along v."""
    p = control_net(control)
    if max(p.shape[:2]) > 4:
        raise ValueError(
            f"to_bicubic: a patch of degree {p.shape[0] - 1}×{p.shape[1] - 1} has no bicubic "
            f"form; the GPU evaluates degree 3 at most"
        )
    m1, n1, d = p.shape
    p = elevate_degree(p.reshape(m1, n1 * d), 4 - m1).reshape(4, n1, d)
    p = elevate_degree(p.transpose(1, 0, 2).reshape(n1, 4 * d), 4 - n1).reshape(4, 4, d)
    return p.transpose(1, 0, 2)


# --- B-spline surfaces -------------------------------------------------------------------------


def bspline_surface(control, knots_u, knots_v, degree_u: int, degree_v: int, u, v) -> np.ndarray:
    """S(u, v) = Σ_i Σ_j N_i,p(u) N_j,q(v) P_ij."""
    p = control_net(control)
    ku = check_knots(knots_u, p.shape[0], degree_u)
    kv = check_knots(knots_v, p.shape[1], degree_v)
    u, v = _pairs(u, v)
    return tensor_product(basis_functions(ku, degree_u, u), basis_functions(kv, degree_v, v), p)


def bspline_surface_derivatives(control, knots_u, knots_v, degree_u: int, degree_v: int, u, v):
    """(S_u, S_v) by differentiating the control net along each direction
    (derivative on each row or column)."""
    p = control_net(control)
    m1, n1, d = p.shape
    cu, ku, pu = derivative(p.reshape(m1, n1 * d), knots_u, degree_u)
    cv, kv, pv = derivative(p.transpose(1, 0, 2).reshape(n1, m1 * d), knots_v, degree_v)
    su = bspline_surface(cu.reshape(-1, n1, d), ku, knots_v, pu, degree_v, u, v)
    sv = bspline_surface(cv.reshape(-1, m1, d).transpose(1, 0, 2), knots_u, kv, degree_u, pv, u, v)
    return su, sv


def bspline_surface_normals(control, knots_u, knots_v, degree_u: int, degree_v: int, u, v) -> np.ndarray:
    return unit_normals(*bspline_surface_derivatives(control, knots_u, knots_v, degree_u, degree_v, u, v))


def to_bezier_patches(control, knots_u, knots_v, degree_u: int, degree_v: int) -> np.ndarray:
    """The B-spline surface's polynomial pieces as Bézier patches, (count, p + 1, q + 1, d),
    in order of their u span, then v span: to_bezier along u on every column of
    the net, then along v on every row of the result."""
    p = control_net(control)
    m1, n1, d = p.shape
    along_u = to_bezier(p.reshape(m1, n1 * d), knots_u, degree_u)  # (Su, p + 1, n1·d)
    su = along_u.shape[0]
    rows = along_u.reshape(su * (degree_u + 1), n1, d).transpose(1, 0, 2).reshape(n1, -1)
    along_v = to_bezier(rows, knots_v, degree_v)  # (Sv, q + 1, Su·(p + 1)·d)
    sv = along_v.shape[0]
    patches = along_v.reshape(sv, degree_v + 1, su, degree_u + 1, d)
    return patches.transpose(2, 0, 3, 1, 4).reshape(su * sv, degree_u + 1, degree_v + 1, d)
