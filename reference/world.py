"""The scene in world space, as the reference's stages read it: every mesh's vertices
transformed, their primitives' vertex indices and materials concatenated."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shaderlab import transforms
from shaderlab.derived import mesh_tangents
from shaderlab.reference import shading
from shaderlab.registry import PRIMITIVES
from shaderlab.scene import Scene

MATERIAL_SCALARS = ("ka", "kd", "ks", "shininess", "reflectivity", "transmission", "ior")


@dataclass
class WorldGeometry:
    """All meshes in world space, concatenated: positions and unit normals (V, 3) float64,
    uvs (V, 2) (zeros for meshes without), tangents (V, 4) (xyz in world space, w the
    handedness), faces (P, 3) indices into them, one row per primitive of any kind
    (PrimitiveKind.corners: a segment (a, b, b), a point (v, v, v); scene-wide primitive
    ids index the rows), and per-primitive material arrays."""

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    faces: np.ndarray
    material: dict

    @classmethod
    def of(cls, scene: Scene) -> WorldGeometry:
        positions, normals, uvs, tangents, faces, offset = [], [], [], [], [], 0
        material: dict[str, list[np.ndarray]] = {k: [] for k in ("color", "alpha") + MATERIAL_SCALARS}
        for mesh in scene.meshes:
            positions.append(transforms.transform_points(mesh.model, mesh.positions))
            normals.append(shading.normalize(mesh.normals.astype(np.float64) @ transforms.normal_matrix(mesh.model).T))
            uvs.append(np.zeros((len(mesh.positions), 2)) if mesh.uvs is None else mesh.uvs.astype(np.float64))
            # tangents only matter under a normal map; skip the work for every other mesh
            t = (
                mesh_tangents(mesh).astype(np.float64)
                if mesh.material.normal_map
                else np.zeros((len(mesh.positions), 4))
            )
            tangents.append(np.column_stack([transforms.transform_vectors(mesh.model, t[:, :3]), t[:, 3]]))
            faces.append(np.asarray(PRIMITIVES[mesh.primitive].corners(mesh), np.int64) + offset)
            offset += len(mesh.positions)
            m, n = mesh.material, mesh.primitive_count
            material["color"].append(np.tile(m.color[:3], (n, 1)))
            material["alpha"].append(np.full(n, m.color[3]))
            for k in MATERIAL_SCALARS:
                material[k].append(np.full(n, getattr(m, k)))
        return cls(
            np.concatenate(positions),
            np.concatenate(normals),
            np.concatenate(uvs),
            np.concatenate(tangents),
            np.concatenate(faces),
            {k: np.concatenate(v) for k, v in material.items()},
        )
