import math

import numpy as np


def loop_weight(n):
    return (5 / 8 - (3 / 8 + math.cos(2 * math.pi / n) / 4) ** 2) / n


def _edges(faces):
    """{(lo, hi): [opposite vertices]} over the faces."""
    found = {}
    for a, b, c in faces.tolist():
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            found.setdefault((min(u, v), max(u, v)), []).append(w)
    return found


def edge_points(vertices, faces):
    found = _edges(faces)
    edges = sorted(found)
    points = []
    for u, v in edges:
        opposite = found[(u, v)]
        if len(opposite) == 1:
            points.append((vertices[u] + vertices[v]) / 2)
        else:
            points.append(3 / 8 * (vertices[u] + vertices[v]) + 1 / 8 * (vertices[opposite[0]] + vertices[opposite[1]]))
    return np.array(edges).reshape(-1, 2), np.array(points).reshape(-1, 3)


def vertex_points(vertices, faces):
    found = _edges(faces)
    neighbours = [set() for _ in vertices]
    boundary = [[] for _ in vertices]
    for (u, v), opposite in found.items():
        neighbours[u].add(v)
        neighbours[v].add(u)
        if len(opposite) == 1:
            boundary[u].append(v)
            boundary[v].append(u)
    out = np.array(vertices, float)
    for k, p in enumerate(vertices):
        if boundary[k]:
            b0, b1 = boundary[k]
            out[k] = 3 / 4 * p + 1 / 8 * (vertices[b0] + vertices[b1])
        elif neighbours[k]:
            n = len(neighbours[k])
            u = loop_weight(n)
            out[k] = (1 - n * u) * p + u * sum(vertices[q] for q in neighbours[k])
    return out


def subdivide(vertices, faces):
    edges, points = edge_points(vertices, faces)
    index = {tuple(e): len(vertices) + k for k, e in enumerate(edges.tolist())}
    new = []
    for a, b, c in faces.tolist():
        ab, bc, ca = index[(min(a, b), max(a, b))], index[(min(b, c), max(b, c))], index[(min(c, a), max(c, a))]
        new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return np.concatenate([vertex_points(vertices, faces), points]), np.array(new)
