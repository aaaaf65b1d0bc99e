"""Indexed triangle meshes: validation, adjacency and simple measures.

A mesh is a pair of arrays, as in trimesh and libigl:

* ``vertices``: (N, 3) float64 positions,
* ``faces``:    (F, 3) int64 vertex indices, counter-clockwise seen from outside.

Every function here is vectorised with numpy (no Python loop over vertices or
faces) and never modifies the arrays it is given.

Edge conventions
----------------
Face ``f = (a, b, c)`` has three *half-edges* ``(a, b), (b, c), (c, a)``;
half-edge ``3 * f + i`` starts at corner ``i`` and its *opposite corner* is
``(i + 2) % 3``.  An *edge* is an unordered pair, stored sorted ``(lo, hi)``.
"""

from __future__ import annotations

import numpy as np

from shaderlab.extras import require

sparse = require("scipy.sparse", "geometry")
csgraph = require("scipy.sparse.csgraph", "geometry")


__all__ = [
    "validate_vertices",
    "validate_faces",
    "validate_mesh",
    "face_normals",
    "face_areas",
    "half_edges",
    "unique_edges",
    "edge_face_counts",
    "edge_faces",
    "boundary_edges",
    "boundary_vertices",
    "vertex_one_rings",
    "vertex_fan_counts",
    "check_manifold",
    "is_manifold",
    "euler_characteristic",
    "is_watertight",
    "is_consistently_oriented",
    "signed_volume",
    "surface_area",
    "remove_unreferenced_vertices",
]


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------


def validate_vertices(vertices, name="vertices"):
    """Return a float64 copy of ``vertices`` after checking shape and finiteness."""
    v = np.asarray(vertices)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {v.shape}")
    if not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)):
        raise ValueError(f"{name} must be numeric, got dtype {v.dtype}")
    v = np.array(v, dtype=np.float64, copy=True)
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} contain {int(bad.sum())} non-finite row(s); first at index {first}: {v[first]}")
    return v


def validate_faces(faces, n_vertices, allow_degenerate=False, allow_empty=False):
    """Return an int64 copy of ``faces`` after checking shape, dtype and index range."""
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (F, 3) (triangles), got {f.shape}")
    if f.size and not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must have an integer dtype, got {f.dtype}")
    if len(f) == 0 and not allow_empty:
        raise ValueError("faces is empty: at least one triangle is required")
    f = np.array(f, dtype=np.int64, copy=True)
    out = (f < 0) | (f >= n_vertices)
    if out.any():
        row = int(np.flatnonzero(out.any(axis=1))[0])
        raise ValueError(
            f"faces reference vertex indices outside [0, {n_vertices}): "
            f"{int(out.any(axis=1).sum())} face(s), first is face {row} = {f[row].tolist()}"
        )
    if not allow_degenerate:
        deg = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
        if deg.any():
            row = int(np.flatnonzero(deg)[0])
            raise ValueError(f"{int(deg.sum())} face(s) repeat a vertex index; first is face {row} = {f[row].tolist()}")
    return f


def validate_mesh(vertices, faces, allow_degenerate=False, allow_empty=False):
    """Checked float64 / int64 copies of a mesh (raises ValueError with a clear message)."""
    v = validate_vertices(vertices)
    f = validate_faces(faces, len(v), allow_degenerate=allow_degenerate, allow_empty=allow_empty)
    return v, f


# --------------------------------------------------------------------------
# per-face measures
# --------------------------------------------------------------------------


def _face_cross(vertices, faces):
    # (B - A) x (C - A): twice the area times the unit normal (rows gathered by take: several
    # times faster than fancy indexing in numpy 2)
    a, b, c = (vertices.take(faces[:, i], axis=0) for i in range(3))
    return np.cross(b - a, c - a)


def face_normals(vertices, faces):
    """Unit face normals (right-hand rule); zero rows for degenerate faces."""
    n = _face_cross(np.asarray(vertices, float), np.asarray(faces))
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def face_areas(vertices, faces):
    """Triangle areas: |(B - A) x (C - A)| / 2."""
    return 0.5 * np.linalg.norm(_face_cross(np.asarray(vertices, float), np.asarray(faces)), axis=1)


def surface_area(vertices, faces):
    """Total surface area."""
    return float(face_areas(vertices, faces).sum())


def signed_volume(vertices, faces):
    """Signed enclosed volume: (1/6) sum A . (B x C); positive for a closed outward-oriented mesh."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces)
    a, b, c = (v[f[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# --------------------------------------------------------------------------
# edges and adjacency
# --------------------------------------------------------------------------


def half_edges(faces):
    """(3F, 2) directed half-edges; row 3*f+i goes from corner i to corner i+1 of face f."""
    f = np.asarray(faces)
    return np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)


def unique_edges(faces):
    """Unique undirected edges.

    Returns ``(edges, inverse)``: ``edges`` is (E, 2) sorted pairs (lo < hi), in
    lexicographic order, and ``inverse`` (3F,) maps half-edge ``3*f+i`` to its edge.
    Each pair is encoded as the integer key lo * n + hi so one 1-D sort finds them.
    """
    he = half_edges(faces).astype(np.int64)
    lo, hi = np.minimum(he[:, 0], he[:, 1]), np.maximum(he[:, 0], he[:, 1])
    n = int(hi.max()) + 1 if len(he) else 1
    keys = lo * n + hi
    # np.unique(keys, return_inverse=True), by one (unstable, faster) argsort
    order = np.argsort(keys)
    ranked = keys[order]
    new = np.r_[True, ranked[1:] != ranked[:-1]] if len(keys) else np.zeros(0, bool)
    inverse = np.empty(len(keys), np.int64)
    inverse[order] = np.cumsum(new) - 1
    keys = ranked[new]
    edges = np.stack([keys // n, keys % n], axis=1)
    return edges, inverse


def edge_face_counts(faces, inverse=None, n_edges=None):
    """Number of faces on each unique edge (1 = boundary, 2 = interior, >2 = non-manifold)."""
    if inverse is None:
        edges, inverse = unique_edges(faces)
        n_edges = len(edges)
    return np.bincount(inverse, minlength=n_edges)


def edge_faces(faces):
    """(E, 2) faces on each edge, -1 in column 1 for boundary edges.

    Raises ValueError when an edge has more than two faces.
    """
    edges, inverse = unique_edges(faces)
    counts = edge_face_counts(faces, inverse, len(edges))
    _refuse_non_manifold_edges(edges, counts)
    face_of_half_edge = np.arange(len(inverse)) // 3
    order = np.argsort(inverse, kind="stable")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    result = np.full((len(edges), 2), -1, dtype=np.int64)
    result[:, 0] = face_of_half_edge[order[start]]
    two = counts == 2
    result[two, 1] = face_of_half_edge[order[start[two] + 1]]
    return edges, result


def boundary_edges(faces):
    """(B, 2) sorted edges that belong to exactly one face."""
    edges, inverse = unique_edges(faces)
    return edges[edge_face_counts(faces, inverse, len(edges)) == 1]


def boundary_vertices(faces, n_vertices=None):
    """Boolean mask of vertices on a boundary edge."""
    f = np.asarray(faces)
    n = int(f.max()) + 1 if n_vertices is None else n_vertices
    mask = np.zeros(n, dtype=bool)
    mask[boundary_edges(f).reshape(-1)] = True
    return mask


def vertex_one_rings(faces, n_vertices=None):
    """Vertex one-rings in CSR form: neighbours of ``v`` are ``indices[indptr[v]:indptr[v+1]]``.

    Returns ``(indptr, indices)`` (neighbours sorted ascending).
    """
    f = np.asarray(faces)
    n = int(f.max()) + 1 if n_vertices is None else n_vertices
    edges, _ = unique_edges(f)
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    adj = sparse.csr_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    adj.sort_indices()
    return adj.indptr.astype(np.int64), adj.indices.astype(np.int64)


# --------------------------------------------------------------------------
# manifoldness
# --------------------------------------------------------------------------


def _refuse_non_manifold_edges(edges, counts):
    bad = np.flatnonzero(counts > 2)
    if len(bad):
        e = bad[0]
        raise ValueError(
            f"non-manifold mesh: {len(bad)} edge(s) shared by more than two faces; "
            f"first is edge ({edges[e, 0]}, {edges[e, 1]}) with {counts[e]} faces"
        )


def vertex_fan_counts(faces, n_vertices=None, edges_and_inverse=None):
    """Number of face fans (edge-connected groups of incident faces) around each vertex.

    A manifold vertex has exactly one fan; a "bow-tie" vertex has two or more.
    Computed as connected components of the corner graph: corners (f, i) and
    (g, j) at the same vertex are linked when faces f and g share an edge through
    that vertex.  Requires every edge to have at most two faces.
    """
    f = np.asarray(faces)
    n = int(f.max()) + 1 if n_vertices is None else n_vertices
    edges, inverse = unique_edges(f) if edges_and_inverse is None else edges_and_inverse
    counts = edge_face_counts(f, inverse, len(edges))
    _refuse_non_manifold_edges(edges, counts)
    corner_vertex = f.reshape(-1)
    n_half = len(inverse)
    # half-edge h = 3*f+i has corners 3*f+i (start) and 3*f+(i+1)%3 (end)
    h = np.arange(n_half)
    start_corner = h
    end_corner = 3 * (h // 3) + (h % 3 + 1) % 3
    # pair the two half-edges of every interior edge (in either order: the graph is undirected)
    order = np.argsort(inverse)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    interior = counts == 2
    h1 = order[first[interior]]
    h2 = order[first[interior] + 1]
    # corners of h2 ordered to match the vertices of h1's (start, end)
    same = corner_vertex[start_corner[h2]] == corner_vertex[start_corner[h1]]
    h2_at_start = np.where(same, start_corner[h2], end_corner[h2])
    h2_at_end = np.where(same, end_corner[h2], start_corner[h2])
    rows = np.concatenate([start_corner[h1], end_corner[h1]])
    cols = np.concatenate([h2_at_start, h2_at_end])
    graph = sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_half, n_half))
    _, label = csgraph.connected_components(graph, directed=False)
    # each component lives at one vertex: count components per vertex
    component_vertex = np.zeros(label.max() + 1, dtype=np.int64)
    component_vertex[label] = corner_vertex
    return np.bincount(component_vertex, minlength=n)


def check_manifold(faces, n_vertices=None, edges_and_inverse=None):
    """Raise ValueError naming the first non-manifold edge or vertex."""
    f = np.asarray(faces)
    fans = vertex_fan_counts(f, n_vertices, edges_and_inverse)  # also refuses edges with > 2 faces
    bad = np.flatnonzero(fans > 1)
    if len(bad):
        v = bad[0]
        raise ValueError(
            f"non-manifold mesh: {len(bad)} vertex/vertices where separate face fans meet; "
            f"first is vertex {v} with {fans[v]} fans"
        )


def is_manifold(faces):
    """True when every edge has one or two faces and every vertex a single fan."""
    try:
        check_manifold(faces)
    except ValueError:
        return False
    return True


def is_consistently_oriented(faces):
    """True when every interior edge is traversed in opposite directions by its two faces."""
    he = half_edges(faces)
    # a directed half-edge may appear only once in an oriented manifold
    directed, counts = np.unique(he, axis=0, return_counts=True)
    return bool((counts == 1).all())


def euler_characteristic(vertices, faces):
    """V - E + F, counting only vertices referenced by a face."""
    f = np.asarray(faces)
    n_v = len(np.unique(f))
    n_e = len(unique_edges(f)[0])
    return int(n_v - n_e + len(f))


def is_watertight(faces):
    """Closed: every edge is shared by exactly two faces, traversed in opposite directions."""
    f = np.asarray(faces)
    if len(f) == 0:
        return False
    edges, inverse = unique_edges(f)
    if not (edge_face_counts(f, inverse, len(edges)) == 2).all():
        return False
    return is_consistently_oriented(f)


def remove_unreferenced_vertices(vertices, faces):
    """Compact a mesh: drop vertices no face uses; returns (vertices, faces, old_index)."""
    v = np.asarray(vertices)
    f = np.asarray(faces)
    used = np.unique(f)
    new_index = np.full(len(v), -1, dtype=np.int64)
    new_index[used] = np.arange(len(used))
    return v[used].copy(), new_index[f], used
