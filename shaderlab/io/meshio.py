"""Reading mesh files, with errors that name the file (and, for OBJ, the line) instead of
a bare IndexError from deep inside a parser.

OBJ and STL are read here, in one pass over the file; PLY, OFF and glTF/GLB through
trimesh, imported only for them (it takes a third of a second to import). Normals and
texture coordinates stored in the file are kept; normals are computed (scene.vertex_normals)
only where the file has none.
"""

from __future__ import annotations

import io
import math
import os
import struct
from dataclasses import dataclass

import numpy as np

from shaderlab.extras import require
from shaderlab.io.files import MAX_FILE_BYTES, BoundedReader, check_regular, open_regular, read_regular

FORMATS = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")


class MeshFileError(ValueError):
    """A mesh file that cannot be read; the message names the file and what is wrong."""


@dataclass
class MeshData:
    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    uvs: np.ndarray | None


def read_mesh(path, max_bytes: int | None = MAX_FILE_BYTES) -> MeshData:
    """The triangles of a mesh file (polygons fanned), all its parts merged into one mesh
    with the file's node transforms applied. Only a regular file of at most `max_bytes`
    bytes is read (io.files: a FIFO, a device or a directory is refused with its path)."""
    path = os.fspath(path)
    check_regular(path, "mesh file", MeshFileError, max_bytes)
    ext = os.path.splitext(path)[1].lower()
    if ext not in FORMATS:
        raise MeshFileError(
            f"{path}: unsupported mesh format {ext or '(no extension)'!r}; shaderlab reads {', '.join(FORMATS)}"
        )
    reader = {".obj": read_obj, ".stl": read_stl}.get(ext, read_with_trimesh)
    data = reader(path, max_bytes=max_bytes)
    if len(data.faces) == 0:
        raise MeshFileError(f"{path}: the file holds no triangles")
    bad = ~np.all(np.isfinite(data.positions), axis=1)
    if bad.any():
        raise MeshFileError(
            f"{path}: vertex {int(np.flatnonzero(bad)[0])} is NaN or infinite ({int(bad.sum())} such vertices)"
        )
    if data.normals is not None and not np.all(np.isfinite(data.normals)):
        raise MeshFileError(f"{path}: the file's vertex normals include NaN or infinite values")
    return data


# --- OBJ ----------------------------------------------------------------------------------------


def _numbers(words, count: int, minimum: int, where: str, what: str, line: str) -> list:
    try:
        values = [float(w) for w in words[:count]]
    except ValueError:
        raise MeshFileError(f"{where}: {what} is not numeric: {line.strip()!r}") from None
    if len(values) < minimum:
        raise MeshFileError(f"{where}: {what} needs {minimum} coordinates: {line.strip()!r}")
    if not all(math.isfinite(c) for c in values):
        raise MeshFileError(f"{where}: {what} is NaN or infinite: {line.strip()!r}")
    return values + [0.0] * (count - len(values))


def _index(word: str, count: int, kind: str, where: str) -> int:
    """A 1-based (or negative, counting back) OBJ index into the `count` elements defined
    so far, as a 0-based one."""
    try:
        index = int(word)
    except ValueError:
        raise MeshFileError(f"{where}: face index {word!r} is not an integer") from None
    resolved = index - 1 if index > 0 else count + index
    if index == 0 or not 0 <= resolved < count:
        raise MeshFileError(
            f"{where}: face index {index} is out of range (1..{count} or -1..-{count} with "
            f"{count} {kind} defined so far)"
        )
    return resolved


def read_obj(path: str, max_bytes: int | None = MAX_FILE_BYTES) -> MeshData:
    """Wavefront OBJ: `v x y z`, `vt u v`, `vn x y z` and `f` with corners `v`, `v/vt`,
    `v//vn` or `v/vt/vn` (1-based, negative counting back); polygons are fanned from their
    first corner; other statements (o, g, s, usemtl, l, ...) are ignored. Where faces
    refer to texture coordinates or normals, each distinct (v, vt, vn) corner becomes a
    vertex; uvs and normals are kept when every corner has one."""
    positions: list[list[float]] = []
    uvs: list[list[float]] = []
    normals: list[list[float]] = []
    corners: list[tuple[tuple[int, int, int], ...]] = []

    def too_long():
        return MeshFileError(f"{path}: holds more than the size limit of {max_bytes:,} bytes for a mesh file")

    raw = BoundedReader(open_regular(path, "mesh file", MeshFileError, max_bytes), max_bytes, too_long)
    with io.TextIOWrapper(io.BufferedReader(raw), encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            words = (line.split("#", 1)[0] if "#" in line else line).split()
            if not words:
                continue
            key = words[0]
            if key == "v":
                positions.append(_numbers(words[1:], 3, 3, f"{path}:{number}", "vertex", line))
            elif key == "vt":
                uvs.append(_numbers(words[1:], 2, 1, f"{path}:{number}", "texture coordinate", line))
            elif key == "vn":
                normals.append(_numbers(words[1:], 3, 3, f"{path}:{number}", "normal", line))
            elif key == "f":
                where = f"{path}:{number}"
                if len(words) < 4:
                    raise MeshFileError(f"{where}: a face needs at least three vertices: {line.strip()!r}")
                polygon: list[tuple[int, int, int]] = []
                for word in words[1:]:
                    parts = word.split("/")
                    if len(parts) > 3:
                        raise MeshFileError(f"{where}: face corner {word!r} is not v, v/vt, v//vn or v/vt/vn")
                    v = _index(parts[0], len(positions), "vertices", where)
                    vt = _index(parts[1], len(uvs), "texture coordinates", where) if len(parts) > 1 and parts[1] else -1
                    vn = _index(parts[2], len(normals), "normals", where) if len(parts) > 2 and parts[2] else -1
                    polygon.append((v, vt, vn))
                corners += [(polygon[0], polygon[k], polygon[k + 1]) for k in range(1, len(polygon) - 1)]
    if not positions:
        raise MeshFileError(f"{path}: no vertices ('v' lines) in this OBJ file")
    if not corners:
        return MeshData(np.asarray(positions, np.float64), np.zeros((0, 3), np.int64), None, None)
    triangles = np.asarray(corners, np.int64)  # (T, 3, 3): v, vt, vn
    has_uv, has_normal = bool((triangles[..., 1] >= 0).all()), bool((triangles[..., 2] >= 0).all())
    points = np.asarray(positions, np.float64)
    if not (has_uv or has_normal):
        return MeshData(points, triangles[..., 0], None, None)
    columns = [0] + [1] * has_uv + [2] * has_normal
    keys = triangles[..., columns].reshape(-1, len(columns))
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    return MeshData(
        positions=points[unique[:, 0]],
        faces=inverse.reshape(-1, 3),
        normals=np.asarray(normals, np.float64)[unique[:, -1]] if has_normal else None,
        uvs=np.asarray(uvs, np.float64)[unique[:, 1]] if has_uv else None,
    )


# --- STL ----------------------------------------------------------------------------------------

STL_HEADER, STL_RECORD = 84, 50


def read_stl(path: str, max_bytes: int | None = MAX_FILE_BYTES) -> MeshData:
    """STL, binary or ASCII. STL stores each triangle's corners separately; corners at
    exactly the same position are merged into one vertex, so that the mesh is connected
    and its normals are smooth (the file's facet normals are per face: not used), and
    facets left with two corners at one point are dropped."""
    data = read_regular(path, "mesh file", MeshFileError, max_bytes)
    binary = _is_binary_stl(data)
    if binary and len(data) < STL_HEADER:
        raise MeshFileError(
            f"{path}: {len(data)} bytes is too short for a binary STL ({STL_HEADER}-byte header) "
            f"and it is not ASCII STL ('solid ... facet ... endsolid')"
        )
    if binary:
        count = struct.unpack_from("<I", data, 80)[0]
        expected = STL_HEADER + STL_RECORD * count
        if len(data) < expected:
            raise MeshFileError(
                f"{path}: binary STL declares {count:,} triangles ({expected:,} bytes) but the file "
                f"has {len(data):,} bytes: it is truncated"
            )
        records = np.frombuffer(
            data,
            dtype=np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")]),
            count=count,
            offset=STL_HEADER,
        )
        triangles = records["corners"].astype(np.float64)
    else:
        triangles = _ascii_stl_triangles(data, path)
    unique, inverse = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
    faces = inverse.reshape(-1, 3)
    # a facet with two corners at one point has no area and covers no pixel: drop it
    proper = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return MeshData(positions=unique, faces=faces[proper], normals=None, uvs=None)


def _is_binary_stl(data: bytes) -> bool:
    """ASCII STL starts with "solid" and has "facet"/"endsolid" text; some binary writers
    also start their header with "solid", so the declared size decides when it matches."""
    if len(data) >= STL_HEADER:
        count = struct.unpack_from("<I", data, 80)[0]
        if len(data) == STL_HEADER + STL_RECORD * count:
            return True
    head = data[:1024].lstrip().lower()
    return not (head.startswith(b"solid") and (b"facet" in head or b"endsolid" in head or len(data) < STL_HEADER))


def _ascii_stl_triangles(data: bytes, path: str) -> np.ndarray:
    text = data.decode("ascii", errors="replace")
    vertices = []
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if words and words[0].lower() == "vertex":
            try:
                xyz = [float(w) for w in words[1:4]]
            except ValueError:
                raise MeshFileError(f"{path}:{number}: vertex is not numeric: {line.strip()!r}") from None
            if len(xyz) != 3:
                raise MeshFileError(f"{path}:{number}: vertex needs three coordinates: {line.strip()!r}")
            vertices.append(xyz)
    if len(vertices) % 3:
        raise MeshFileError(
            f"{path}: ASCII STL has {len(vertices)} vertices, not a multiple of three: the last facet is incomplete"
        )
    return np.asarray(vertices, np.float64).reshape(-1, 3, 3)


# --- Everything else, through trimesh ------------------------------------------------------------


def read_with_trimesh(path: str, max_bytes: int | None = MAX_FILE_BYTES) -> MeshData:
    """PLY, OFF, glTF/GLB. Each geometry node's vertices are moved by its transform, and
    its normals by the transform's inverse transpose (then renormalised)."""
    check_regular(path, "mesh file", MeshFileError, max_bytes)
    ext = os.path.splitext(path)[1].lower()
    trimesh = require("trimesh", "formats")
    try:
        scene = trimesh.load(path, force="scene", process=False)
        nodes = [scene.graph[node] for node in scene.graph.nodes_geometry]
        parts = [(np.asarray(transform, np.float64), scene.geometry[name]) for transform, name in nodes]
    except Exception as exc:  # trimesh raises many unrelated types for a bad file
        raise MeshFileError(f"{path}: not a readable {ext[1:].upper()} mesh ({type(exc).__name__}: {exc})") from exc
    parts = [(t, p) for t, p in parts if hasattr(p, "faces") and len(p.faces)]

    positions: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    normals: list[np.ndarray | None] = []  # None: a part whose file supplied no normals
    uvs: list[np.ndarray | None] = []
    offset = 0
    for transform, part in parts:
        v = np.asarray(part.vertices, dtype=np.float64)
        with np.errstate(invalid="ignore", over="ignore"):  # NaN or huge vertices: Mesh's check names them
            positions.append(v @ transform[:3, :3].T + transform[:3, 3])
        faces.append(np.asarray(part.faces, dtype=np.int64) + offset)
        offset += len(v)
        stored = part._cache.cache.get("vertex_normals")  # only normals the file itself supplied
        if stored is None or len(stored) != len(v):
            normals.append(None)
        else:
            n = np.asarray(stored, np.float64) @ np.linalg.inv(transform[:3, :3])  # (M⁻ᵀ n)ᵀ = nᵀ M⁻¹
            length = np.linalg.norm(n, axis=1, keepdims=True)
            normals.append(np.divide(n, length, out=np.zeros_like(n), where=length > 0))
        uv = getattr(getattr(part, "visual", None), "uv", None)
        uvs.append(None if uv is None or len(uv) != len(v) else np.asarray(uv, dtype=np.float64))
    if not parts:
        return MeshData(np.zeros((0, 3)), np.zeros((0, 3), np.int64), None, None)
    return MeshData(
        positions=np.concatenate(positions),
        faces=np.concatenate(faces),
        normals=_joined(normals),
        uvs=_joined(uvs),
    )


def _joined(arrays: list[np.ndarray | None]) -> np.ndarray | None:
    """The per-part arrays end to end, or None where any part has none (a per-vertex
    attribute is kept only when every vertex has it)."""
    present = [a for a in arrays if a is not None]
    return np.concatenate(present) if len(present) == len(arrays) else None
