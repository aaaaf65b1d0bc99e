"""Phong lighting and shading in software. Read README.md; check with
`shaderlab lab check shading THIS_FILE`.

material = (r, g, b, ka, kd, ks, shininess); one white point light at `light`, radiance 1.
"""

import numpy as np  # noqa: F401  (yours to use)


def phong(position, normal, eye, light, material):
    """The Phong model at N points: (N, 3) positions and unit normals -> (N, 3) colours
    (not clamped): ka·C + kd·C·max(n·l, 0) + ks·max(r·v, 0)^p, no specular where n·l <= 0."""
    # TODO
    raise NotImplementedError("phong")


def flat(vertices, normals, faces, face, weights, eye, light, material):
    """The colour at N points, point k inside triangle faces[face[k]] with barycentric
    weights weights[k]: flat shading, clamped to [0, 1]."""
    # TODO
    raise NotImplementedError("flat")


def gouraud(vertices, normals, faces, face, weights, eye, light, material):
    """The same points, Gouraud shading."""
    # TODO
    raise NotImplementedError("gouraud")


def phong_shading(vertices, normals, faces, face, weights, eye, light, material):
    """The same points, Phong shading."""
    # TODO
    raise NotImplementedError("phong_shading")
