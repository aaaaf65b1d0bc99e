"""Point clouds with per-point attributes, surface sampling, and PLY input/output."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shaderlab.extras import require
from shaderlab.geometry.mesh import face_areas, face_normals, validate_mesh, validate_vertices
from shaderlab.io.atomic import atomic_write

__all__ = ["PointCloud", "sample_points", "sample_surface", "save_point_cloud", "load_point_cloud"]


@dataclass(frozen=True)
class PointCloud:
    """Points (M, 3) float64 with optional unit normals (M, 3) and colours (M, C) in [0, 1].

    ``face_index`` records the mesh face each sampled point came from (or None).
    """

    points: np.ndarray
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    face_index: np.ndarray | None = None

    def __post_init__(self):
        points = validate_vertices(self.points, "points")
        object.__setattr__(self, "points", points)
        m = len(points)
        if self.normals is not None:
            normals = validate_vertices(self.normals, "normals")
            if len(normals) != m:
                raise ValueError(f"normals has {len(normals)} rows for {m} points")
            object.__setattr__(self, "normals", normals)
        if self.colors is not None:
            colors = np.array(self.colors, dtype=np.float64, copy=True)
            if colors.ndim != 2 or len(colors) != m or colors.shape[1] not in (3, 4):
                raise ValueError(f"colors must have shape ({m}, 3) or ({m}, 4), got {colors.shape}")
            if not np.isfinite(colors).all() or colors.min() < 0 or colors.max() > 1:
                raise ValueError("colors must be finite and within [0, 1]")
            object.__setattr__(self, "colors", colors)
        if self.face_index is not None:
            fi = np.array(self.face_index, dtype=np.int64, copy=True).reshape(-1)
            if len(fi) != m:
                raise ValueError(f"face_index has {len(fi)} entries for {m} points")
            object.__setattr__(self, "face_index", fi)

    def __len__(self):
        return len(self.points)


def sample_surface(vertices, faces, count, seed=None):
    """Area-weighted uniform samples on a triangle mesh.

    A face is chosen with probability area / total area, then a point inside
    it by the square-root rule: p = (1 - sqrt(r1)) A + sqrt(r1)(1 - r2) B + sqrt(r1) r2 C.
    Returns ``(points, face_index, barycentric)``.
    """
    v, f = validate_mesh(vertices, faces)
    count = int(count)
    if count < 0:
        raise ValueError("count must be non-negative")
    area = face_areas(v, f)
    total = area.sum()
    if not total > 0:
        raise ValueError("mesh has zero surface area")
    rng = np.random.default_rng(seed)
    face_index = rng.choice(len(f), size=count, p=area / total)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    bary = np.stack([1.0 - s, s * (1.0 - r2), s * r2], axis=1)
    tri = v[f[face_index]]  # (count, 3, 3)
    points = np.einsum("ij,ijk->ik", bary, tri)
    return points, face_index, bary


def sample_points(vertices, faces, count, seed=None, vertex_colors=None, face_colors=None):
    """Sample a :class:`PointCloud` from a mesh surface (area-weighted, seeded rng).

    Normals are the unit normals of the sampled faces.  Colours, when given,
    are interpolated barycentrically from ``vertex_colors`` (N, 3|4) or copied
    from ``face_colors`` (F, 3|4); values in [0, 1].
    """
    v, f = validate_mesh(vertices, faces)
    if vertex_colors is not None and face_colors is not None:
        raise ValueError("give vertex_colors or face_colors, not both")
    points, face_index, bary = sample_surface(v, f, count, seed)
    normals = face_normals(v, f)[face_index]
    colors = None
    if vertex_colors is not None:
        vc = np.asarray(vertex_colors, dtype=np.float64)
        if vc.ndim != 2 or len(vc) != len(v):
            raise ValueError(f"vertex_colors must have one row per vertex ({len(v)}), got {vc.shape}")
        colors = np.einsum("ij,ijk->ik", bary, vc[f[face_index]])
    elif face_colors is not None:
        fc = np.asarray(face_colors, dtype=np.float64)
        if fc.ndim != 2 or len(fc) != len(f):
            raise ValueError(f"face_colors must have one row per face ({len(f)}), got {fc.shape}")
        colors = fc[face_index]
    return PointCloud(points=points, normals=normals, colors=colors, face_index=face_index)


def save_point_cloud(path, cloud, encoding="binary"):
    """Write a PointCloud as PLY through trimesh: float32 x/y/z and nx/ny/nz, uint8 RGBA colours."""
    trimesh = require("trimesh", "geometry")

    colors = None
    if cloud.colors is not None:
        c = cloud.colors
        if c.shape[1] == 3:
            c = np.hstack([c, np.ones((len(c), 1))])
        colors = np.round(c * 255).astype(np.uint8)
    if cloud.normals is None:
        carrier = trimesh.PointCloud(cloud.points, colors=colors)
        data = trimesh.exchange.ply.export_ply(carrier, encoding=encoding)
    else:
        if encoding == "ascii":
            # trimesh's ASCII writer fails on the empty face element a normal-carrying export needs
            raise ValueError("point clouds with normals can only be saved with encoding='binary'")
        # a face-less Trimesh exports as a PLY vertex element with nx/ny/nz and red/green/blue/alpha
        carrier = trimesh.Trimesh(
            vertices=cloud.points,
            faces=np.zeros((0, 3), dtype=np.int64),
            vertex_normals=cloud.normals,
            vertex_colors=colors,
            process=False,
        )
        data = trimesh.exchange.ply.export_ply(carrier, encoding=encoding, vertex_normal=True)
    atomic_write(path, lambda f: f.write(data))  # all or nothing


def load_point_cloud(path):
    """Read a PLY point cloud (positions, optional nx/ny/nz normals and colours) through trimesh."""
    trimesh = require("trimesh", "geometry")

    loaded = trimesh.load(path, process=False)
    points = np.asarray(loaded.vertices, dtype=np.float64)
    raw = loaded.metadata.get("_ply_raw", {}).get("vertex", {}).get("data")
    # binary PLY gives a structured array, ASCII PLY a dict of columns
    names = set() if raw is None else set(raw.dtype.names if hasattr(raw, "dtype") else raw.keys())
    normals = None
    if {"nx", "ny", "nz"} <= names:
        normals = np.column_stack([np.ravel(raw[n]) for n in ("nx", "ny", "nz")]).astype(np.float64)
    colors = None
    if {"red", "green", "blue"} <= names:
        channels = ["red", "green", "blue"] + (["alpha"] if "alpha" in names else [])
        colors = np.column_stack([np.ravel(raw[n]) for n in channels]).astype(np.float64) / 255.0
    return PointCloud(points=points, normals=normals, colors=colors)
