"""Built-in meshes as (positions, faces) arrays, counter-clockwise seen from outside.

Every parameter that sets how much is made is bounded (the MAX_ constants), so that a
scene file's `subdivisions = 20` is refused at once, with the key and the limit, rather
than allocating until numpy fails with an error that names neither."""

from __future__ import annotations

import math

import numpy as np

MAX_SUBDIVISIONS = 8
"""icosphere: 20·4^8 = 1,310,720 faces."""
MAX_GRID_SIDE = 2048
"""grid: nx and ny each; 2048² squares are 8,388,608 triangles."""
MAX_FAN_SEGMENTS = 1_000_000


def check_count(value, name: str, low: int, high: int, where: str, constant: str = "") -> int:
    """`value` as an int after checking it is an integer (not a bool, not a float) in
    low..high; the ValueError names `where`, the parameter and the limit."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        limit = f" ({constant})" if constant else ""
        raise ValueError(f"{where}: {name} must be an integer in {low}..{high:,}{limit}, got {value!r}")
    return int(value)


def check_length(value, name: str, where: str, positive: bool = True) -> float:
    """`value` as a finite float (> 0 when `positive`); the ValueError names the parameter."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where}: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0):
        raise ValueError(f"{where}: {name} must be a finite number{' > 0' if positive else ''}, got {value!r}")
    return value


def icosphere(subdivisions: int = 2, radius: float = 1.0):
    """A sphere from an icosahedron whose faces are split into four `subdivisions` times,
    new vertices pushed onto the sphere. 20·4^s faces, closed; s in 0..MAX_SUBDIVISIONS."""
    subdivisions = check_count(subdivisions, "subdivisions", 0, MAX_SUBDIVISIONS, "icosphere", "MAX_SUBDIVISIONS")
    radius = check_length(radius, "radius", "icosphere")
    t = (1 + 5**0.5) / 2
    v = np.array(
        [
            [-1, t, 0],
            [1, t, 0],
            [-1, -t, 0],
            [1, -t, 0],
            [0, -1, t],
            [0, 1, t],
            [0, -1, -t],
            [0, 1, -t],
            [t, 0, -1],
            [t, 0, 1],
            [-t, 0, -1],
            [-t, 0, 1],
        ],
        float,
    )
    f = np.array(
        [
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ]
    )
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = v[unique].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m = inverse.reshape(3, -1).T + len(v)  # midpoints of edges (01, 12, 20) per face
        v = np.concatenate([v, mid])
        a, b, c = f.T
        m01, m12, m20 = m.T
        f = np.concatenate(
            [
                np.stack([a, m01, m20], 1),
                np.stack([b, m12, m01], 1),
                np.stack([c, m20, m12], 1),
                np.stack([m01, m12, m20], 1),
            ]
        )
    return v * radius, f


def cube(size: float = 1.0):
    """An axis-aligned cube centred at the origin with 24 vertices (hard edges: each face
    has its own four) and 12 triangles."""
    size = check_length(size, "size", "cube")
    h = size / 2
    positions: list[np.ndarray] = []
    faces: list[list[int]] = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.roll(n, 1) if sign > 0 else np.roll(n, 2)  # u × v = n: counter-clockwise from outside
            u = np.abs(u)
            v = np.cross(n, u)
            base = len(positions)
            positions += [h * (n - u - v), h * (n + u - v), h * (n + u + v), h * (n - u + v)]
            faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(positions), np.array(faces)


def grid(nx: int = 16, ny: int = 16, size: float = 2.0):
    """A flat nx × ny grid of squares (two triangles each) in the z = 0 plane, facing +z;
    nx and ny in 1..MAX_GRID_SIDE."""
    nx = check_count(nx, "nx", 1, MAX_GRID_SIDE, "grid", "MAX_GRID_SIDE")
    ny = check_count(ny, "ny", 1, MAX_GRID_SIDE, "grid", "MAX_GRID_SIDE")
    size = check_length(size, "size", "grid")
    xs, ys = np.linspace(-size / 2, size / 2, nx + 1), np.linspace(-size / 2, size / 2, ny + 1)
    X, Y = np.meshgrid(xs, ys)
    positions = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    b, c, d = a + 1, a + nx + 2, a + nx + 1
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return positions, faces


def fan(segments: int = 24, radius: float = 1.0, centre=(0.0, 0.0)):
    """A disc of `segments` triangles (3..MAX_FAN_SEGMENTS) sharing the centre vertex, in the z = 0 plane."""
    segments = check_count(segments, "segments", 3, MAX_FAN_SEGMENTS, "fan", "MAX_FAN_SEGMENTS")
    radius = check_length(radius, "radius", "fan")
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    rim = np.stack(
        [centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles), np.zeros(segments)], axis=1
    )
    positions = np.concatenate([[[centre[0], centre[1], 0.0]], rim])
    k = np.arange(segments)
    faces = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], axis=1)
    return positions, faces


def _centred(positions, centre):
    p = np.asarray(positions, dtype=np.float64)
    c = (p.min(axis=0) + p.max(axis=0)) / 2 if centre is None else np.asarray(centre, dtype=np.float64)
    return p - c


def planar_uvs(positions, axis: int = 2) -> np.ndarray:
    """Project onto the plane normal to `axis` (0, 1, 2 = x, y, z); the bounding
    rectangle maps to [0, 1]²."""
    p = np.asarray(positions, dtype=np.float64)
    a, b = [k for k in range(3) if k != axis]
    uv = p[:, [a, b]]
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    return (uv - lo) / np.where(hi > lo, hi - lo, 1.0)


def spherical_uvs(positions, centre=None) -> np.ndarray:
    """Longitude and latitude about `centre` (default: the bounding-box centre), y up:
    u = ½ + atan2(x, z)/2π, v = ½ + asin(y/r)/π."""
    p = _centred(positions, centre)
    r = np.maximum(np.linalg.norm(p, axis=1), 1e-12)
    return np.column_stack(
        [0.5 + np.arctan2(p[:, 0], p[:, 2]) / (2 * np.pi), 0.5 + np.arcsin(np.clip(p[:, 1] / r, -1, 1)) / np.pi]
    )


def cylindrical_uvs(positions, centre=None) -> np.ndarray:
    """Angle about the y axis through `centre`, and height scaled to [0, 1]:
    u = ½ + atan2(x, z)/2π, v = (y − y_min)/(y_max − y_min)."""
    p = _centred(positions, centre)
    y = p[:, 1]
    span = y.max() - y.min()
    return np.column_stack(
        [0.5 + np.arctan2(p[:, 0], p[:, 2]) / (2 * np.pi), (y - y.min()) / (span if span > 0 else 1.0)]
    )


def _points3(points, where: str) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3) or not len(p):
        raise ValueError(f"{where}: points must be (N, 2) or (N, 3) with N > 0, got shape {p.shape}")
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def polyline(points, closed: bool = False, **mesh_fields):
    """A Mesh drawing the polyline through `points` ((N, 2) in the z = 0 plane, or
    (N, 3)) as N − 1 segments (N if closed), one pixel wide; other Mesh fields as
    keywords (material, model, name, ...)."""
    from shaderlab.scene import Mesh

    p = _points3(points, "polyline")
    if len(p) < 2:
        raise ValueError(f"polyline: needs at least 2 points, got {len(p)}")
    k = np.arange(len(p))
    lines = np.column_stack([k, (k + 1) % len(p)]) if closed else np.column_stack([k[:-1], k[1:]])
    lines = lines[(p[lines[:, 0]] != p[lines[:, 1]]).any(axis=1)]  # repeated points draw nothing
    return Mesh(
        positions=p,
        faces=np.zeros((0, 3), np.int32),
        primitive="lines",
        lines=lines,
        **{"name": "polyline", **mesh_fields},
    )


def polylines(parts, **mesh_fields):
    """One Mesh drawing several polylines (a list of (N_k, 2|3) arrays, e.g. an L-system's
    branches), each open."""
    from shaderlab.scene import Mesh

    parts = [_points3(p, "polylines") for p in parts]
    if not parts:
        raise ValueError("polylines: no polylines given")
    offsets = np.cumsum([0] + [len(p) for p in parts])
    p = np.concatenate(parts)
    lines = np.concatenate(
        [
            np.column_stack([np.arange(a, b - 1), np.arange(a + 1, b)])
            for a, b in zip(offsets[:-1], offsets[1:])
            if b - a >= 2
        ]
        or [np.zeros((0, 2), int)]
    )
    lines = lines[(p[lines[:, 0]] != p[lines[:, 1]]).any(axis=1)]
    return Mesh(
        positions=p,
        faces=np.zeros((0, 3), np.int32),
        primitive="lines",
        lines=lines,
        **{"name": "polylines", **mesh_fields},
    )


def point_cloud(points, colors=None, size: float = 1.0, normals=None, **mesh_fields):
    """A Mesh drawing `points` ((N, 2) or (N, 3), or a geometry.PointCloud with its
    normals and colours) as squares of `size` pixels. colors: (N, 3) or (N, 4) per point
    (floats in [0, 1] or uint8), carried by a palette texture sampled nearest at each
    point's own texel: every shading mode multiplies the material colour (white by
    default) by it, as by any texture; 8 bits per channel. normals (N, 3): for the lit
    modes (default (0, 0, 1))."""
    from shaderlab.scene import Material, Mesh, Texture

    if hasattr(points, "points"):  # a geometry.PointCloud
        cloud = points
        points = cloud.points
        colors = cloud.colors if colors is None else colors
        normals = cloud.normals if normals is None else normals
    p = _points3(points, "point_cloud")
    fields = {"name": "points", "normals": normals, **mesh_fields}
    if colors is None:
        return Mesh(positions=p, faces=np.zeros((0, 3), np.int32), primitive="points", point_size=size, **fields)
    colors = np.asarray(colors)
    if colors.shape not in ((len(p), 3), (len(p), 4)):
        raise ValueError(f"point_cloud: colors must be ({len(p)}, 3) or ({len(p)}, 4), got shape {colors.shape}")
    w = int(np.ceil(np.sqrt(len(p))))
    h = -(-len(p) // w)
    palette = np.zeros((h * w, colors.shape[1]), colors.dtype)
    palette[: len(p)] = colors
    image = palette.reshape(h, w, -1)[::-1]  # row 0 of an image is its top: v = 1
    k = np.arange(len(p))
    uvs = np.column_stack([(k % w + 0.5) / w, (k // w + 0.5) / h])
    base = fields.pop("material", Material(color=(1.0, 1.0, 1.0)))
    material = Material(
        **{
            **{f: getattr(base, f) for f in ("color", "ka", "kd", "ks", "shininess")},
            "texture": Texture(image, filter="nearest", wrap="clamp", name="point colours"),
        }
    )
    return Mesh(
        positions=p,
        faces=np.zeros((0, 3), np.int32),
        uvs=uvs,
        material=material,
        primitive="points",
        point_size=size,
        **fields,
    )


def plane_camera(points, aspect: float = 1.0, margin: float = 0.04):
    """A camera for figures in the z = 0 plane: looking down −z, an orthographic
    projection that frames `points` ((N, 2) or (N, 3), or a list of such arrays), centred,
    with `margin` of the frame's height around them."""
    from shaderlab.scene import Camera
    from shaderlab.transforms import orthographic

    p = np.concatenate([_points3(q, "plane_camera") for q in (points if isinstance(points, list) else [points])])
    lo, hi = p[:, :2].min(axis=0), p[:, :2].max(axis=0)
    centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-9)
    half_h = max(half[1], half[0] / aspect) * (1 + 2 * margin)
    half_w = half_h * aspect
    depth = max(float(np.abs(p[:, 2]).max()), 1.0) * 2
    view = np.eye(4)
    view[:2, 3] = -centre
    return Camera(view=view, projection=orthographic(-half_w, half_w, -half_h, half_h, -depth, depth))


WIREFRAME_OFFSET = (1.0, 1.0)
"""The depth offset (factor, units) `wireframe_overlay` gives the surface: one slope and
one r behind, which is what lets the lines on it win the depth test everywhere on
llvmpipe (a line's depth, interpolated along it, and the triangle's plane at the same
pixel differ by up to the slope times half a pixel)."""


def wireframe_overlay(mesh, color=(0.0, 0.0, 0.0), shading: str | None = "unlit", offset=WIREFRAME_OFFSET):
    """(surface, wire): the mesh pushed back by a polygon offset, and its edges as lines
    in `color` drawn with `shading` (unlit by default: the wire's colour, whatever the
    lights). Put both in the scene, surface first."""
    from shaderlab.scene import Material

    source = mesh.as_mesh() if hasattr(mesh, "as_mesh") else mesh
    surface = mesh.with_(depth_offset=tuple(offset))
    wire = source.with_(
        primitive="lines",
        lines=None,
        material=Material(color=color, ks=0.0),
        shading=shading,
        name=f"{mesh.name} wireframe",
    )
    return surface, wire
