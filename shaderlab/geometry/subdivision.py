"""Loop subdivision (Charles Loop, 1987), vectorised with numpy and scipy.sparse.

One level splits every triangle (a, b, c) into four at its edge midpoints::

            c                     new faces (orientation kept):
           / \\                     (a,  ab, ca)
         ca---bc                   (ab, b,  bc)
         / \\ / \\                   (ca, bc, c )
        a---ab---b                 (ab, bc, ca)

and moves the points with the Loop masks:

* new ("odd") vertex on an interior edge AB with opposite vertices C, D:
  3/8 (A + B) + 1/8 (C + D);  on a boundary edge: 1/2 (A + B);
* old ("even") interior vertex p of valence n with neighbours q_j:
  (1 - n u) p + u sum q_j, with Loop's u = (1/n) (5/8 - (3/8 + 1/4 cos(2 pi / n))^2)
  or Warren's u = 3 / (8 n) (n > 3), 3/16 (n = 3);
* old boundary vertex p with boundary neighbours b0, b1: 3/4 p + 1/8 (b0 + b1),
  so the boundary polygon is refined as a uniform cubic B-spline curve.

Output vertex order: the N old vertices first (same order), then one new vertex
per unique edge in the order of :func:`reference.geometry.mesh.unique_edges`.
"""

from __future__ import annotations

import numpy as np

from shaderlab.extras import require
from shaderlab.geometry.mesh import check_manifold, edge_face_counts, unique_edges, validate_mesh

sparse = require("scipy.sparse", "geometry")

__all__ = ["loop_subdivide", "loop_vertex_weight", "loop_subdivide_once"]


def loop_vertex_weight(valence, weights="loop"):
    """Neighbour weight u(n) of the even-vertex mask (array in, array out)."""
    n = np.asarray(valence, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        if weights == "loop":
            # u = (1/n) (5/8 - (3/8 + 1/4 cos(2 pi / n))^2)
            u = (5.0 / 8.0 - (3.0 / 8.0 + 0.25 * np.cos(2.0 * np.pi / n)) ** 2) / n
        elif weights == "warren":
            # u = 3 / (8 n) for n > 3, 3/16 for n = 3
            u = np.where(n == 3, 3.0 / 16.0, 3.0 / (8.0 * n))
        else:
            raise ValueError(f'weights must be "loop" or "warren", got {weights!r}')
    return np.where(n > 0, u, 0.0)


def _adjacency_matrix(edges, n_vertices):
    """Symmetric 0/1 sparse matrix with A[i, j] = 1 for every edge (i, j)."""
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    return sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices))


def _odd_vertices(vertices, faces, edges, inverse, is_boundary_edge):
    """New edge points: 3/8 (A + B) + 1/8 (C + D) inside, 1/2 (A + B) on the boundary."""
    a = vertices[edges[:, 0]]
    b = vertices[edges[:, 1]]
    # half-edge 3*f+i (corners i, i+1) has its opposite vertex at corner i+2
    opposite = np.roll(faces, -2, axis=1).reshape(-1)
    opposite_position = vertices[opposite]
    opposite_sum = np.column_stack(
        [np.bincount(inverse, weights=opposite_position[:, k], minlength=len(edges)) for k in range(3)]
    )
    interior = 3.0 / 8.0 * (a + b) + 1.0 / 8.0 * opposite_sum
    midpoint = 0.5 * (a + b)
    return np.where(is_boundary_edge[:, None], midpoint, interior)


def _even_vertices(vertices, edges, is_boundary_edge, weights):
    """Repositioned old vertices (interior Loop/Warren mask, boundary 3/4-1/8 mask)."""
    n_vertices = len(vertices)
    adjacency = _adjacency_matrix(edges, n_vertices)
    valence = np.asarray(adjacency.sum(axis=1)).ravel()
    u = loop_vertex_weight(valence, weights)
    # (1 - n u) p + u sum of neighbours
    interior = (1.0 - valence * u)[:, None] * vertices + u[:, None] * (adjacency @ vertices)

    boundary_adjacency = _adjacency_matrix(edges[is_boundary_edge], n_vertices)
    boundary_count = np.asarray(boundary_adjacency.sum(axis=1)).ravel()
    # 3/4 p + 1/8 (b0 + b1)
    boundary = 0.75 * vertices + 0.125 * (boundary_adjacency @ vertices)
    on_boundary = boundary_count > 0
    return np.where(on_boundary[:, None], boundary, interior)


def _split_faces(faces, inverse, n_vertices):
    """Four faces per face, with the new vertex of edge e at index n_vertices + e."""
    # e_i is the new vertex on the edge from corner i to corner i+1
    e = inverse.reshape(-1, 3) + n_vertices
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    ab, bc, ca = e[:, 0], e[:, 1], e[:, 2]
    return np.stack(
        [
            np.stack([a, ab, ca], axis=1),
            np.stack([ab, b, bc], axis=1),
            np.stack([ca, bc, c], axis=1),
            np.stack([ab, bc, ca], axis=1),
        ],
        axis=1,
    ).reshape(-1, 3)


def loop_subdivide_once(vertices, faces, weights="loop", check=True):
    """One level of Loop subdivision on already-validated float64/int64 arrays.

    ``check`` refuses non-manifold input; later levels skip it because
    subdividing a manifold mesh gives a manifold mesh.
    """
    edges, inverse = unique_edges(faces)
    if check:
        check_manifold(faces, len(vertices), (edges, inverse))  # names the offending edge / vertex
    counts = edge_face_counts(faces, inverse, len(edges))
    is_boundary_edge = counts == 1
    odd = _odd_vertices(vertices, faces, edges, inverse, is_boundary_edge)
    even = _even_vertices(vertices, edges, is_boundary_edge, weights)
    return np.vstack([even, odd]), _split_faces(faces, inverse, len(vertices))


MAX_FACES = 5_000_000
"""The default limit on loop_subdivide's output: the face count grows fourfold per level
(the bunny's 3,674 faces reach 3.8 million in five levels, 3.9 billion in ten), and
subdividing costs about 100 bytes per output face (measured on the bunny)."""
BYTES_PER_FACE = 100


def loop_subdivide(vertices, faces, iterations=1, weights="loop", max_faces=MAX_FACES):
    """Loop subdivision of a manifold triangle mesh.

    Parameters
    ----------
    vertices : (N, 3) float array
    faces : (F, 3) int array
    iterations : int >= 0
        Number of levels; the face count is multiplied by 4 per level.
    weights : "loop" or "warren"
        Even-vertex weight: Loop's original u(n) or Warren's 3/(8n), 3/16.
    max_faces : int
        Refuse, before any work, to make more faces than this (default MAX_FACES).

    Returns
    -------
    (vertices, faces) : new (N', 3) float64 and (4^k F, 3) int64 arrays.

    Raises ValueError for malformed input or a non-manifold mesh (an edge with
    more than two faces, or a vertex where separate face fans meet); the
    message names the edge (as its two vertex indices) or the vertex.
    """
    if int(iterations) != iterations or iterations < 0:
        raise ValueError(f"iterations must be a non-negative integer, got {iterations!r}")
    if weights not in ("loop", "warren"):
        raise ValueError(f'weights must be "loop" or "warren", got {weights!r}')
    v, f = validate_mesh(vertices, faces)
    result = len(f) * 4 ** int(iterations)
    if result > max_faces:
        raise ValueError(
            f"{len(f):,} faces subdivided {int(iterations)} times make {result:,} faces (about "
            f"{result * BYTES_PER_FACE / 2**30:,.1f} GiB while subdividing), over max_faces = "
            f"{max_faces:,}; raise max_faces to go ahead"
        )
    for level in range(int(iterations)):
        v, f = loop_subdivide_once(v, f, weights, check=level == 0)
    return v, f
