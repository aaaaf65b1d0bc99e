"""Homogeneous coordinates and the matrices of the graphics pipeline.

OpenGL conventions throughout: column vectors (p' = M·p), right-handed eye space with the
camera looking down −z, normalised device coordinates in [−1, 1]³. Angles are in degrees.
Every function returns a float64 array; compose with `@` or `compose`.
"""

from __future__ import annotations

import numpy as np

from shaderlab.conventions import RuleTable


def _vec3(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be three finite numbers, got {v!r}")
    return a


# --- Homogeneous coordinates -------------------------------------------------------------


def point(p) -> np.ndarray:
    """A point (x, y, z) as homogeneous coordinates (x, y, z, 1); works on (..., 3) arrays."""
    p = np.asarray(p, dtype=np.float64)
    return np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)


def vector(v) -> np.ndarray:
    """A direction (x, y, z) as (x, y, z, 0): translations do not move it."""
    v = np.asarray(v, dtype=np.float64)
    return np.concatenate([v, np.zeros(v.shape[:-1] + (1,))], axis=-1)


def to_cartesian(h) -> np.ndarray:
    """(x, y, z, w) -> (x/w, y/w, z/w): the perspective divide."""
    h = np.asarray(h, dtype=np.float64)
    return h[..., :3] / h[..., 3:4]


def transform_points(matrix, points) -> np.ndarray:
    """Apply a 4×4 matrix to (N, 3) points, with the divide by w."""
    return to_cartesian(point(points) @ np.asarray(matrix, dtype=np.float64).T)


def transform_vectors(matrix, vectors) -> np.ndarray:
    """Apply a 4×4 matrix to (N, 3) directions (w = 0)."""
    return (vector(vectors) @ np.asarray(matrix, dtype=np.float64).T)[..., :3]


def normal_matrix(matrix) -> np.ndarray:
    """The 3×3 matrix that transforms normals: the inverse transpose of the linear part."""
    return np.linalg.inv(np.asarray(matrix, dtype=np.float64)[:3, :3]).T


# --- Affine transforms -------------------------------------------------------------------


def identity() -> np.ndarray:
    return np.eye(4)


def translate(tx: float, ty: float, tz: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (tx, ty, tz)
    return m


def scale(sx: float, sy: float | None = None, sz: float | None = None) -> np.ndarray:
    """Scale along the axes; one argument scales uniformly."""
    sy = sx if sy is None else sy
    sz = sx if sz is None else sz
    return np.diag([sx, sy, sz, 1.0])


def rotate(axis, degrees: float) -> np.ndarray:
    """Rotation by `degrees` about `axis` (right-handed), by Rodrigues' formula:
    R = cos θ·I + sin θ·[k]× + (1 − cos θ)·k kᵀ."""
    k = _vec3(axis, "axis")
    length = np.linalg.norm(k)
    if length == 0:
        raise ValueError("rotation axis must not be the zero vector")
    k = k / length
    theta = np.radians(degrees)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    m = np.eye(4)
    m[:3, :3] = np.cos(theta) * np.eye(3) + np.sin(theta) * cross + (1 - np.cos(theta)) * np.outer(k, k)
    return m


def rotate_x(degrees: float) -> np.ndarray:
    return rotate((1, 0, 0), degrees)


def rotate_y(degrees: float) -> np.ndarray:
    return rotate((0, 1, 0), degrees)


def rotate_z(degrees: float) -> np.ndarray:
    return rotate((0, 0, 1), degrees)


def shear(
    xy: float = 0.0, xz: float = 0.0, yx: float = 0.0, yz: float = 0.0, zx: float = 0.0, zy: float = 0.0
) -> np.ndarray:
    """Shear: x' = x + xy·y + xz·z, y' = y + yx·x + yz·z, z' = z + zx·x + zy·y."""
    m = np.eye(4)
    m[0, 1], m[0, 2] = xy, xz
    m[1, 0], m[1, 2] = yx, yz
    m[2, 0], m[2, 1] = zx, zy
    return m


def compose(*matrices) -> np.ndarray:
    """compose(A, B, C) = A·B·C: C is applied first."""
    result = np.eye(4)
    for m in matrices:
        result = result @ np.asarray(m, dtype=np.float64)
    return result


# --- Camera ------------------------------------------------------------------------------


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The view matrix of a camera at `eye` looking at `target`: the rows of its rotation
    are the camera's right (u), up (v) and backward (w) axes, then −eye is translated."""
    eye, target, up = _vec3(eye, "eye"), _vec3(target, "target"), _vec3(up, "up")
    w = eye - target
    if np.linalg.norm(w) == 0:
        raise ValueError("look_at: eye and target are the same point")
    w = w / np.linalg.norm(w)
    u = np.cross(up, w)
    if np.linalg.norm(u) < 1e-12:
        raise ValueError("look_at: the up vector is parallel to the viewing direction; pick another up")
    u = u / np.linalg.norm(u)
    v = np.cross(w, u)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = u, v, w
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def frustum(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """glFrustum: the near rectangle [l, r]×[b, t] at z = −near maps to the NDC square;
    z = −near maps to −1 and z = −far to +1."""
    if not (0 < near < far):
        raise ValueError(f"perspective needs 0 < near < far, got near={near}, far={far}")
    if right == left or top == bottom:
        raise ValueError("frustum: left/right and bottom/top must differ")
    m = np.zeros((4, 4))
    m[0, 0] = 2 * near / (right - left)
    m[0, 2] = (right + left) / (right - left)
    m[1, 1] = 2 * near / (top - bottom)
    m[1, 2] = (top + bottom) / (top - bottom)
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective: vertical field of view `fov_y` degrees, aspect = width / height."""
    if not (0 < fov_y < 180):
        raise ValueError(f"fov_y must be between 0 and 180 degrees, got {fov_y}")
    if aspect <= 0:
        raise ValueError(f"aspect must be positive, got {aspect}")
    top = near * np.tan(np.radians(fov_y) / 2)
    return frustum(-top * aspect, top * aspect, -top, top, near, far)


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """glOrtho: the box [l, r]×[b, t]×[−near, −far] maps to the NDC cube."""
    if right == left or top == bottom or far == near:
        raise ValueError("orthographic: left/right, bottom/top and near/far must differ")
    m = np.eye(4)
    m[0, 0] = 2 / (right - left)
    m[1, 1] = 2 / (top - bottom)
    m[2, 2] = -2 / (far - near)
    m[:3, 3] = (-(right + left) / (right - left), -(top + bottom) / (top - bottom), -(far + near) / (far - near))
    return m


def viewport(x: float, y: float, width: float, height: float) -> np.ndarray:
    """NDC to window coordinates: x_w = (x_ndc + 1)·W/2 + x, likewise y; z_w = z_ndc/2 + 1/2."""
    m = np.eye(4)
    m[0, 0], m[0, 3] = width / 2, x + width / 2
    m[1, 1], m[1, 3] = height / 2, y + height / 2
    m[2, 2], m[2, 3] = 0.5, 0.5
    return m


# --- The vertex stage ----------------------------------------------------------------------


def clip_correctly_rounded(mvp, positions) -> np.ndarray:
    """mvp·(x, y, z, 1) of the float32 matrix and positions, each clip coordinate the exact
    dot product (float64 holds the float32 products and their sum closely enough), rounded
    once to float32."""
    m, p = np.asarray(mvp, dtype=np.float32), np.asarray(positions, dtype=np.float32)
    return (point(p) @ m.astype(np.float64).T).astype(np.float32)


def clip_sequential_float32(mvp, positions) -> np.ndarray:
    """mvp·(x, y, z, 1) as ((c0·x + c1·y) + c2·z) + c3 over the matrix columns, every
    product and sum rounded to float32, no fused multiply-add (llvmpipe, softpipe)."""
    m, p = np.asarray(mvp, dtype=np.float32), np.asarray(positions, dtype=np.float32)
    acc = m[:, 0] * p[:, 0:1]
    acc = acc + m[:, 1] * p[:, 1:2]
    acc = acc + m[:, 2] * p[:, 2:3]
    return acc + m[:, 3]


VERTEX_TRANSFORMS = RuleTable(
    "vertex_transform", {"correctly_rounded": clip_correctly_rounded, "sequential_float32": clip_sequential_float32}
)
"""conventions.Profile.vertex_transform: how ``mat4 * vec4`` is evaluated, f(mvp (4, 4),
positions (N, 3)) -> (N, 4) float32, both taken as float32."""


def clip_coordinates(mvp, positions, method: str = "correctly_rounded") -> np.ndarray:
    """Clip coordinates mvp·(x, y, z, 1) of (N, 3) positions, as (N, 4) float32, by the
    vertex transform `method` (VERTEX_TRANSFORMS, `conventions.Profile.vertex_transform`):
    the float32 result depends on how the product is evaluated."""
    return VERTEX_TRANSFORMS[method](mvp, positions)
