"""Built-in meshes as (positions, faces) arrays, counter-clockwise seen from outside."""

from __future__ import annotations

import numpy as np


def icosphere(subdivisions: int = 2, radius: float = 1.0):
    """A sphere from an icosahedron whose faces are split into four `subdivisions` times,
    new vertices pushed onto the sphere. 20·4^s faces, closed."""
    t = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = v[unique].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m = inverse.reshape(3, -1).T + len(v)          # midpoints of edges (01, 12, 20) per face
        v = np.concatenate([v, mid])
        a, b, c = f.T
        m01, m12, m20 = m.T
        f = np.concatenate([np.stack([a, m01, m20], 1), np.stack([b, m12, m01], 1),
                            np.stack([c, m20, m12], 1), np.stack([m01, m12, m20], 1)])
    return v * radius, f


def cube(size: float = 1.0):
    """An axis-aligned cube centred at the origin with 24 vertices (hard edges: each face
    has its own four) and 12 triangles."""
    h = size / 2
    positions, faces = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.roll(n, 1) if sign > 0 else np.roll(n, 2)   # u × v = n: counter-clockwise from outside
            u = np.abs(u)
            v = np.cross(n, u)
            base = len(positions)
            positions += [h * (n - u - v), h * (n + u - v), h * (n + u + v), h * (n - u + v)]
            faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(positions), np.array(faces)


def grid(nx: int = 16, ny: int = 16, size: float = 2.0):
    """A flat nx × ny grid of squares (two triangles each) in the z = 0 plane, facing +z."""
    xs, ys = np.linspace(-size / 2, size / 2, nx + 1), np.linspace(-size / 2, size / 2, ny + 1)
    X, Y = np.meshgrid(xs, ys)
    positions = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    b, c, d = a + 1, a + nx + 2, a + nx + 1
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return positions, faces


def fan(segments: int = 24, radius: float = 1.0, centre=(0.0, 0.0)):
    """A disc of `segments` triangles sharing the centre vertex, in the z = 0 plane."""
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    rim = np.stack([centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles),
                    np.zeros(segments)], axis=1)
    positions = np.concatenate([[[centre[0], centre[1], 0.0]], rim])
    k = np.arange(segments)
    faces = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], axis=1)
    return positions, faces
