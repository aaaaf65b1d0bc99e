"""Test meshes for the geometry tests: a few constructed meshes."""

import numpy as np


def icosahedron():
    t = (1.0 + 5.0**0.5) / 2.0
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
        dtype=np.float64,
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
        ],
        dtype=np.int64,
    )
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


def grid_mesh(n=6, noise=0.0, seed=0):
    """Open (n x n)-quad grid in the xy plane, two CCW triangles per quad, optional z noise."""
    x, y = np.meshgrid(np.arange(n + 1, dtype=float), np.arange(n + 1, dtype=float), indexing="ij")
    z = np.random.default_rng(seed).normal(0.0, noise, x.shape) if noise else np.zeros_like(x)
    v = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return v, f


def half_bunny(vertices, faces):
    """Bunny cut open: drop faces whose centroid z exceeds the median centroid z."""
    from shaderlab.geometry import remove_unreferenced_vertices

    cz = vertices[faces].mean(axis=1)[:, 2]
    keep = faces[cz <= np.median(cz)]
    v, f, _ = remove_unreferenced_vertices(vertices, keep)
    return v, f
