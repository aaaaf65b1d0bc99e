"""The bounding-volume hierarchy both ray tracers walk (reference.raytrace in numpy,
shaders/raytrace.glsl on the GPU): built once here, in float64, so that the two twins
differ only in how they intersect, not in what they traverse."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEAF_SIZE = 8
"""Triangles per BVH leaf at most."""
EPSILON = 2.0**-14
"""Secondary rays start this far (relative to the scene's extent) along their direction,
so that they do not hit the surface they leave. Sized for the GPU's float32: a hit point
o + t·d carries a few units of 2⁻²⁴ of the extent in each coordinate, which a shadow ray
leaving the surface at a shallow angle can re-hit at up to ~2⁻¹⁸ of it; 2⁻¹⁴ stays 16
times clear of that (1e-7, float64's margin, let the GPU's floor shadow itself)."""


@dataclass
class BVH:
    """Nodes in depth-first order: lo, hi (M, 3) their boxes; left, right (M,) the child
    nodes (−1 at leaves); start, count (M,) a leaf's triangles, order[start:start+count];
    triangles (T, 3, 3) the corners."""

    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    right: np.ndarray
    start: np.ndarray
    count: np.ndarray
    order: np.ndarray
    triangles: np.ndarray


def build_bvh(triangles: np.ndarray) -> BVH:
    """A BVH over triangles (T, 3, 3): each node's box bounds its triangles; a node of more
    than LEAF_SIZE splits at the median of their centroids along its box's longest axis."""
    centroids = triangles.mean(axis=1)
    order = np.arange(len(triangles))
    nodes: list = []

    def build(indices: np.ndarray, start: int) -> int:
        corners = triangles[indices].reshape(-1, 3)
        node = len(nodes)
        nodes.append([corners.min(axis=0), corners.max(axis=0), -1, -1, start, len(indices)])
        if len(indices) > LEAF_SIZE:
            axis = int(np.argmax(nodes[node][1] - nodes[node][0]))
            indices = indices[np.argsort(centroids[indices, axis], kind="stable")]
            half = len(indices) // 2
            nodes[node][2] = build(indices[:half], start)
            nodes[node][3] = build(indices[half:], start + half)
            nodes[node][5] = 0
        else:
            order[start : start + len(indices)] = indices
        return node

    build(np.arange(len(triangles)), 0)
    lo, hi, left, right, first, count = (np.array([n[k] for n in nodes]) for k in range(6))
    return BVH(lo, hi, left, right, first, count, order, triangles)


def ray_offset(corners: np.ndarray) -> float:
    """How far along its direction a secondary ray starts: EPSILON times the scene's extent
    (the largest |coordinate| of its triangles' corners (T, 3, 3), at least 1)."""
    extent = float(np.abs(corners).max()) if len(corners) else 1.0
    return EPSILON * max(extent, 1.0)


def skips(bvh: BVH) -> np.ndarray:
    """(M,) for each node, the node a stackless walk visits once the node's subtree is done
    or its box missed: its right sibling if it is a left child, else its parent's skip (−1
    past the root). Nodes are in depth-first order, a left child right after its parent."""
    out = np.full(len(bvh.lo), -1, np.int64)
    for node in range(len(bvh.lo)):  # parents before children
        if bvh.left[node] >= 0:
            out[bvh.left[node]] = bvh.right[node]
            out[bvh.right[node]] = out[node]
    return out
