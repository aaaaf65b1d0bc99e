"""Test meshes for the geometry tests: a few constructed meshes."""

import numpy as np

from shaderlab import shapes


def icosahedron():
    """The unit icosahedron (12 vertices, 20 faces): the icosphere before any split."""
    return shapes.icosphere(0)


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
