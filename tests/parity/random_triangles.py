"""The seeded random-triangle set of the raster parity tests: 1,000 triangles in five
families, each family with the camera it needs. Every triangle renders alone."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.scene import Camera

SIZE = 64  # a power of two, so that grid-aligned NDC values are exact in float32


def _ndc(window_xy):
    return window_xy * (2.0 / SIZE) - 1.0


def families(seed: int = 2026):
    """Yield (family, camera, (3, 3) positions) for 1,000 triangles."""
    rng = np.random.default_rng(seed)
    clip_camera = Camera()  # positions are clip coordinates (w = 1)
    for _ in range(300):  # general, many crossing the viewport edges
        p = np.column_stack([rng.uniform(-1.4, 1.4, (3, 2)), rng.uniform(-0.95, 0.95, 3)])
        yield "general", clip_camera, p
    for k in range(200):  # on the subpixel grid; half with vertices at pixel centres
        if k % 2:
            xy = rng.integers(0, SIZE, (3, 2)) + 0.5
        else:
            xy = rng.integers(-8 * 256, (SIZE + 8) * 256, (3, 2)) / 256.0
        yield "grid", clip_camera, np.column_stack([_ndc(xy), rng.uniform(-0.9, 0.9, 3)])
    for _ in range(150):  # slivers: a third vertex a hair off the segment between two others
        a, b = rng.uniform(-4, SIZE + 4, (2, 2))
        t = rng.uniform(0.1, 0.9)
        normal = np.array([-(b - a)[1], (b - a)[0]]) / (np.linalg.norm(b - a) + 1e-12)
        c = a + t * (b - a) + normal * rng.uniform(0.002, 0.6) * rng.choice([-1, 1])
        yield "sliver", clip_camera, np.column_stack([_ndc(np.stack([a, b, c])), rng.uniform(-0.9, 0.9, 3)])
    for _ in range(150):  # sub-pixel triangles
        centre = rng.integers(0, SIZE, 2) + 0.5 + rng.uniform(-0.2, 0.2, 2)  # near a pixel centre
        xy = centre + rng.uniform(-0.6, 0.6, (3, 2)) * rng.uniform(0.3, 1.0)
        yield "subpixel", clip_camera, np.column_stack([_ndc(xy), rng.uniform(-0.9, 0.9, 3)])
    near, far = 0.5, 10.0
    perspective = Camera(view=np.eye(4), projection=transforms.perspective(70.0, 1.0, near, far))
    for _ in range(200):  # eye space, crossing the near plane (some vertices behind the eye)
        z = rng.uniform(-4.0, 0.6, 3)
        xy = rng.uniform(-1.6, 1.6, (3, 2)) * np.maximum(np.abs(z), 0.3)[:, None]
        yield "near-plane", perspective, np.column_stack([xy, z])
