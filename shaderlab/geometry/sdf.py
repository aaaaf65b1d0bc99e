"""Implicit surfaces: signed distance functions (negative inside), CSG, grids, mesh SDF.

A signed distance function here is a callable ``sdf(points) -> (M,)`` taking
an (M, 3) array.  The primitive constructors return such callables; the CSG
operators combine them.  Formulas follow Inigo Quilez's distance-function notes.
"""

from __future__ import annotations

import numpy as np

from shaderlab.geometry.distance import closest_point_on_mesh
from shaderlab.geometry.mesh import validate_mesh

__all__ = [
    "sdf_sphere",
    "sdf_box",
    "sdf_torus",
    "sdf_plane",
    "sdf_capsule",
    "sdf_union",
    "sdf_intersection",
    "sdf_difference",
    "sdf_smooth_union",
    "sdf_smooth_intersection",
    "sdf_smooth_difference",
    "grid_points",
    "evaluate_on_grid",
    "winding_number",
    "ray_parity_inside",
    "contains",
    "mesh_sdf",
]


def _points(points):
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (M, 3), got {p.shape}")
    return p


def _vec3(x, name):
    v = np.asarray(x, dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise ValueError(f"{name} must be three finite numbers, got {x!r}")
    return v


def _positive(x, name):
    x = float(x)
    if not (x > 0 and np.isfinite(x)):
        raise ValueError(f"{name} must be a positive number, got {x!r}")
    return x


# --------------------------------------------------------------------------
# primitives
# --------------------------------------------------------------------------


def sdf_sphere(center=(0.0, 0.0, 0.0), radius=1.0):
    """Sphere: |p - c| - r."""
    c, r = _vec3(center, "center"), _positive(radius, "radius")
    return lambda points: np.linalg.norm(_points(points) - c, axis=1) - r


def sdf_box(center=(0.0, 0.0, 0.0), half_extents=(1.0, 1.0, 1.0)):
    """Axis-aligned box: q = |p - c| - h;  |max(q, 0)| + min(max(q_x, q_y, q_z), 0)."""
    c, h = _vec3(center, "center"), _vec3(half_extents, "half_extents")
    if not (h > 0).all():
        raise ValueError(f"half_extents must be positive, got {half_extents!r}")

    def box(points):
        q = np.abs(_points(points) - c) - h
        return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)

    return box


def sdf_torus(center=(0.0, 0.0, 0.0), major_radius=1.0, minor_radius=0.25):
    """Torus around the z axis: |(|p_xy| - R, p_z)| - r."""
    c = _vec3(center, "center")
    big, small = _positive(major_radius, "major_radius"), _positive(minor_radius, "minor_radius")

    def torus(points):
        p = _points(points) - c
        ring = np.hypot(p[:, 0], p[:, 1]) - big
        return np.hypot(ring, p[:, 2]) - small

    return torus


def sdf_plane(normal=(0.0, 0.0, 1.0), offset=0.0):
    """Half-space n . p <= offset (n normalised): n . p - offset."""
    n = _vec3(normal, "normal")
    length = np.linalg.norm(n)
    if length == 0:
        raise ValueError("normal must be non-zero")
    n = n / length
    d = float(offset)
    return lambda points: _points(points) @ n - d


def sdf_capsule(a=(0.0, 0.0, -0.5), b=(0.0, 0.0, 0.5), radius=0.25):
    """Capsule around segment ab: |p - a - h (b - a)| - r, h = clamp((p-a).(b-a) / |b-a|^2, 0, 1)."""
    a, b, r = _vec3(a, "a"), _vec3(b, "b"), _positive(radius, "radius")
    ab = b - a
    length2 = float(ab @ ab)

    def capsule(points):
        ap = _points(points) - a
        h = np.clip(ap @ ab / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(ap))
        return np.linalg.norm(ap - h[:, None] * ab, axis=1) - r

    return capsule


# --------------------------------------------------------------------------
# constructive solid geometry
# --------------------------------------------------------------------------


def sdf_union(*sdfs):
    """min(d1, d2, ...) (exact outside, a bound inside)."""
    return lambda points: np.min([f(points) for f in sdfs], axis=0)


def sdf_intersection(*sdfs):
    """max(d1, d2, ...)."""
    return lambda points: np.max([f(points) for f in sdfs], axis=0)


def sdf_difference(first, second):
    """first minus second: max(d1, -d2)."""
    return lambda points: np.maximum(first(points), -second(points))


def _smooth_min(d1, d2, k):
    # polynomial smooth minimum: h = clamp(1/2 + (d2 - d1) / (2k), 0, 1); mix(d2, d1, h) - k h (1 - h)
    h = np.clip(0.5 + 0.5 * (d2 - d1) / k, 0.0, 1.0)
    return d2 + (d1 - d2) * h - k * h * (1.0 - h)


def sdf_smooth_union(first, second, k=0.1):
    """Smooth union with blend radius k (k -> 0 gives min)."""
    k = _positive(k, "k")
    return lambda points: _smooth_min(first(points), second(points), k)


def sdf_smooth_intersection(first, second, k=0.1):
    """Smooth intersection: -smin(-d1, -d2, k)."""
    k = _positive(k, "k")
    return lambda points: -_smooth_min(-first(points), -second(points), k)


def sdf_smooth_difference(first, second, k=0.1):
    """Smooth difference: -smin(-d1, d2, k)."""
    k = _positive(k, "k")
    return lambda points: -_smooth_min(-first(points), second(points), k)


# --------------------------------------------------------------------------
# grids
# --------------------------------------------------------------------------


def _grid_axes(lower, upper, shape):
    lo, hi = _vec3(lower, "lower"), _vec3(upper, "upper")
    shape = tuple(int(s) for s in shape)
    if len(shape) != 3 or min(shape) < 2:
        raise ValueError(f"shape must be three integers >= 2, got {shape}")
    if not (hi > lo).all():
        raise ValueError(f"upper must exceed lower on every axis, got {lo} and {hi}")
    axes = [np.linspace(lo[i], hi[i], shape[i]) for i in range(3)]
    spacing = (hi - lo) / (np.array(shape) - 1)
    return axes, spacing, shape


def grid_points(lower, upper, shape):
    """(nx*ny*nz, 3) grid point positions in C order (x slowest)."""
    axes, _, _ = _grid_axes(lower, upper, shape)
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def evaluate_on_grid(sdf, lower, upper, shape, batch_size=65536):
    """Sample ``sdf`` on a regular grid, ``batch_size`` points at a time (bounded memory).

    Returns ``(values, spacing)`` with ``values`` of shape ``shape`` where
    ``values[i, j, k] = sdf(lower + (i, j, k) * spacing)``; pass ``spacing`` and
    ``origin=lower`` to :func:`marching_cubes`.
    """
    axes, spacing, shape = _grid_axes(lower, upper, shape)
    batch_size = int(batch_size)
    if batch_size < 1:
        raise ValueError("batch_size must be positive")
    values = np.empty(int(np.prod(shape)))
    for start in range(0, len(values), batch_size):
        flat = np.arange(start, min(start + batch_size, len(values)))
        i, j, k = np.unravel_index(flat, shape)
        points = np.stack([axes[0][i], axes[1][j], axes[2][k]], axis=1)
        values[flat] = sdf(points)
    return values.reshape(shape), spacing


# --------------------------------------------------------------------------
# inside / outside and the signed distance field of a closed mesh
# --------------------------------------------------------------------------


def _batches(n_points, n_faces, budget=500_000):
    step = max(1, budget // max(1, n_faces))
    return range(0, n_points, step), step


def winding_number(vertices, faces, points, batch_budget=500_000):
    """Generalized winding number (Jacobson et al. 2013): w(p) = (1 / 4 pi) sum_f Omega_f(p).

    Solid angle of triangle (a, b, c) seen from p (Van Oosterom & Strackee):
    tan(Omega / 2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|),
    with a, b, c relative to p.  w is 1 inside, 0 outside a closed
    outward-oriented mesh.  O(points x faces) work, done in batches of about
    ``batch_budget`` point-face pairs.
    """
    v, f = validate_mesh(vertices, faces)
    p = _points(points)
    tri = v[f]  # (F, 3, 3)
    w = np.empty(len(p))
    starts, step = _batches(len(p), len(f), batch_budget)
    for s in starts:
        rel = tri[None, :, :, :] - p[s : s + step, None, None, :]  # (B, F, 3, 3)
        a, b, c = rel[:, :, 0], rel[:, :, 1], rel[:, :, 2]
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        numerator = np.einsum("bfi,bfi->bf", a, np.cross(b, c))
        denominator = (
            la * lb * lc
            + np.einsum("bfi,bfi->bf", a, b) * lc
            + np.einsum("bfi,bfi->bf", b, c) * la
            + np.einsum("bfi,bfi->bf", c, a) * lb
        )
        w[s : s + step] = 2.0 * np.arctan2(numerator, denominator).sum(axis=1) / (4.0 * np.pi)
    return w


def ray_parity_inside(vertices, faces, points, direction=(0.5377, 0.2343, 0.8099), batch_budget=1_000_000):
    """Inside test by the parity of ray crossings (Moller-Trumbore), ray from p along ``direction``.

    A fixed, irrational-looking direction makes hitting an edge exactly unlikely.
    """
    v, f = validate_mesh(vertices, faces)
    p = _points(points)
    d = _vec3(direction, "direction")
    d = d / np.linalg.norm(d)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)  # (F, 3)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-300
    inv_det = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    inside = np.empty(len(p), dtype=bool)
    starts, step = _batches(len(p), len(f), batch_budget)
    for s in starts:
        sv = p[s : s + step, None, :] - a[None]  # (B, F, 3)
        u = np.einsum("bfi,fi->bf", sv, h) * inv_det
        q = np.cross(sv, e1[None])
        vv = (q @ d) * inv_det
        t = np.einsum("bfi,fi->bf", q, e2) * inv_det
        hit = ok & (u >= 0) & (vv >= 0) & (u + vv <= 1) & (t > 0)
        inside[s : s + step] = hit.sum(axis=1) % 2 == 1
    return inside


def contains(vertices, faces, points, method="winding"):
    """Boolean inside test for a closed mesh: winding number > 1/2, or ray parity."""
    if method == "winding":
        return winding_number(vertices, faces, points) > 0.5
    if method == "parity":
        return ray_parity_inside(vertices, faces, points)
    raise ValueError(f'method must be "winding" or "parity", got {method!r}')


def mesh_sdf(vertices, faces, points, sign="winding"):
    """Signed distance from points to a closed mesh, negative inside.

    |d| is the exact point-to-triangle distance (kd-tree culled, see
    :func:`closest_point_on_mesh`); the sign comes from the generalized
    winding number (``sign="winding"``, robust to small holes) or ray parity
    (``sign="parity"``).
    """
    distance, _, _ = closest_point_on_mesh(vertices, faces, _points(points))
    inside = contains(vertices, faces, points, method=sign)
    return np.where(inside, -distance, distance)
