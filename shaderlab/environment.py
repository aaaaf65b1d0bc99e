"""Environment geometry both twins share: the cube map's faces as the GL specification
orients them, and the equirectangular (latitude-longitude) picture converted to a cube.

A direction d selects the face of its major axis, the component of largest magnitude
(registry.CUBE_FACES holds the specification's table: OpenGL 4.6 §8.13, table 8.19,
GL 3.3 §3.8.6, table 3.21), and within it the face coordinates

    s = (sc/|ma| + 1) / 2,   t = (tc/|ma| + 1) / 2

with sc, tc and ma the components the table names. Texel (i, j) of a face covers
s in [i/S, (i+1)/S), t in [j/S, (j+1)/S); a face's image is given as glTexImage2D takes
it, row j = t (so the rows of the usual skybox files, uploaded as stored, run down the
side faces: their tc is −ry). Where two components tie, the specification leaves the
face to the implementation: directions near a cube edge are ambiguous.

The reference's lookups (reference/environment.py) and the GLSL samplerCube read these
faces; this module only maps between directions and face coordinates, which making a cube
from another picture needs too.
"""

from __future__ import annotations

import numpy as np

from shaderlab.registry import CUBE_FACES


def face_direction(face: int, s, t) -> np.ndarray:
    """The (unnormalised) direction (N, 3) that face `face` (an index into CUBE_FACES) shows
    at face coordinates (s, t): the point (sc, tc, ma) = (2s − 1, 2t − 1, 1) put back on
    the axes the table names. s and t outside [0, 1] continue the face's plane."""
    record = CUBE_FACES.values()[face]
    s, t = np.asarray(s, np.float64), np.asarray(t, np.float64)
    d = np.zeros(s.shape + (3,))
    d[..., record.axis] = record.sign
    d[..., record.sc[0]] = record.sc[1] * (2 * s - 1)
    d[..., record.tc[0]] = record.tc[1] * (2 * t - 1)
    return d


def texel_directions(size: int) -> np.ndarray:
    """(6, S, S, 3): the unit direction through the centre of every texel, faces in GL
    order, [face, j, i] for texel (i, j)."""
    centres = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(centres, centres)  # s along i (columns), t along j (rows)
    d = np.stack([face_direction(k, s, t) for k in range(6)])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def equirectangular_coordinates(d: np.ndarray):
    """Where direction d (N, 3) lies on an equirectangular picture, as (u, v) in [0, 1]:
    u = ½ + atan2(x, −z)/2π, the longitude, so that the picture's centre column looks down
    −z (the default camera's view) and u grows towards +x; v = acos(y/|d|)/π, the polar
    angle, 0 at the top row (+y) and 1 at the bottom (−y)."""
    d = np.asarray(d, np.float64)
    u = 0.5 + np.arctan2(d[..., 0], -d[..., 2]) / (2 * np.pi)
    v = np.arccos(np.clip(d[..., 1] / np.linalg.norm(d, axis=-1), -1.0, 1.0)) / np.pi
    return u, v


def cube_from_equirectangular(image: np.ndarray, size: int) -> np.ndarray:
    """(6, S, S, 4) uint8 faces from an (H, W, 4) uint8 equirectangular picture (row 0 at
    the top): each texel is the picture bilinearly filtered (in float, rounded to nearest)
    at its centre's direction (equirectangular_coordinates), longitude repeating, latitude
    clamped to the first and last rows."""
    image = np.asarray(image, np.float64)
    h, w = image.shape[:2]
    u, v = equirectangular_coordinates(texel_directions(size))
    x, y = u * w - 0.5, v * h - 0.5
    i, j = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    a, b = (x - i)[..., None], (y - j)[..., None]

    def texel(di, dj):
        return image[np.clip(j + dj, 0, h - 1), np.mod(i + di, w)]

    top = texel(0, 0) * (1 - a) + texel(1, 0) * a
    bottom = texel(0, 1) * (1 - a) + texel(1, 1) * a
    return np.rint(top * (1 - b) + bottom * b).astype(np.uint8)
