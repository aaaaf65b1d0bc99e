"""Reading mesh files through trimesh, with errors that name the file (and, for OBJ, the
line) instead of a bare IndexError from deep inside a parser."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

FORMATS = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")


class MeshFileError(ValueError):
    """A mesh file that cannot be read; the message names the file and what is wrong."""


@dataclass
class MeshData:
    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    uvs: np.ndarray | None


def read_mesh(path) -> MeshData:
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"mesh file not found: {path}")
    ext = os.path.splitext(path)[1].lower()
    if ext not in FORMATS:
        raise MeshFileError(f"{path}: unsupported mesh format {ext or '(no extension)'!r}; "
                            f"shaderlab reads {', '.join(FORMATS)}")
    if ext == ".obj":
        problem = find_obj_problem(path)
        if problem:
            raise MeshFileError(problem)
    try:
        import trimesh

        scene = trimesh.load(path, force="scene", process=False)
        parts = scene.dump() if hasattr(scene, "dump") else [scene]
    except Exception as exc:  # trimesh raises many unrelated types for a bad file
        raise MeshFileError(f"{path}: not a readable {ext[1:].upper()} mesh ({type(exc).__name__}: {exc})") from exc
    parts = [p for p in parts if hasattr(p, "faces") and len(p.faces)]
    if not parts:
        raise MeshFileError(f"{path}: the file holds no triangles")

    positions, faces, normals, uvs, offset = [], [], [], [], 0
    for part in parts:
        v = np.asarray(part.vertices, dtype=np.float64)
        positions.append(v)
        faces.append(np.asarray(part.faces, dtype=np.int64) + offset)
        offset += len(v)
        cached = part._cache.cache.get("vertex_normals")  # only normals the file itself supplied
        normals.append(None if cached is None else np.asarray(cached, dtype=np.float64))
        uv = getattr(getattr(part, "visual", None), "uv", None)
        uvs.append(None if uv is None or len(uv) != len(v) else np.asarray(uv, dtype=np.float64))
    positions = np.concatenate(positions)
    bad = ~np.all(np.isfinite(positions), axis=1)
    if bad.any():
        raise MeshFileError(f"{path}: vertex {int(np.flatnonzero(bad)[0])} is NaN or infinite "
                            f"({int(bad.sum())} such vertices)")
    return MeshData(
        positions=positions,
        faces=np.concatenate(faces),
        normals=None if any(n is None for n in normals) else np.concatenate(normals),
        uvs=None if any(u is None for u in uvs) else np.concatenate(uvs),
    )


def find_obj_problem(path: str) -> str | None:
    """The first malformed line of an OBJ file, as a message naming the file and line:
    vertices that are not three finite numbers, face indices that are not integers or
    point outside the vertices defined so far (OBJ indices are 1-based; negative ones
    count back from the last vertex)."""
    vertex_count = 0
    with open(path, "r", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            where = f"{path}:{number}"
            if words[0] == "v":
                try:
                    xyz = [float(w) for w in words[1:4]]
                except ValueError:
                    return f"{where}: vertex is not numeric: {line.strip()!r}"
                if len(xyz) < 3:
                    return f"{where}: vertex needs three coordinates: {line.strip()!r}"
                if not all(math.isfinite(c) for c in xyz):
                    return f"{where}: vertex is NaN or infinite: {line.strip()!r}"
                vertex_count += 1
            elif words[0] == "f":
                if len(words) < 4:
                    return f"{where}: a face needs at least three vertices: {line.strip()!r}"
                for w in words[1:]:
                    try:
                        index = int(w.split("/")[0])
                    except ValueError:
                        return f"{where}: face index {w!r} is not an integer"
                    resolved = index - 1 if index > 0 else vertex_count + index
                    if index == 0 or not 0 <= resolved < vertex_count:
                        return (f"{where}: face index {index} is out of range (1..{vertex_count} "
                                f"or -1..-{vertex_count} with {vertex_count} vertices defined so far)")
    if vertex_count == 0:
        return f"{path}: no vertices ('v' lines) in this OBJ file"
    return None
