import numpy as np


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def phong(position, normal, eye, light, material):
    color, (ka, kd, ks, p) = np.asarray(material[:3]), material[3:]
    n = np.asarray(normal, float)  # unit normals, as the README promises
    l = _unit(light - position)
    v = _unit(eye - position)
    n_dot_l = np.sum(n * l, axis=1)
    r = 2 * n_dot_l[:, None] * n - l
    specular = np.where(n_dot_l > 0, ks * np.maximum(np.sum(r * v, axis=1), 0) ** p, 0.0)
    return ka * color + kd * color * np.maximum(n_dot_l, 0)[:, None] + specular[:, None]


def flat(vertices, normals, faces, face, weights, eye, light, material):
    a, b, c = (vertices[faces[face, k]] for k in range(3))
    normal = _unit(np.cross(b - a, c - a))
    return np.clip(phong((a + b + c) / 3, normal, eye, light, material), 0, 1)


def gouraud(vertices, normals, faces, face, weights, eye, light, material):
    colour = 0
    for k in range(3):
        corner = faces[face, k]
        colour = colour + weights[:, k : k + 1] * phong(vertices[corner], normals[corner], eye, light, material)
    return np.clip(colour, 0, 1)


def phong_shading(vertices, normals, faces, face, weights, eye, light, material):
    position = sum(weights[:, k : k + 1] * vertices[faces[face, k]] for k in range(3))
    normal = sum(weights[:, k : k + 1] * normals[faces[face, k]] for k in range(3))
    return np.clip(phong(position, _unit(normal), eye, light, material), 0, 1)
