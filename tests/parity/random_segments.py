"""The seeded random-segment set of the line parity tests and benchmarks/lines.py:
segments in six families, each with the camera it needs. Every segment renders alone,
in a SIZE × SIZE frame."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.scene import Camera

SIZE = 64  # a power of two, so that window coordinates on a 1/1024 grid are exact in float32

SHARES = {"octants": 0.2, "grid": 0.15, "axis": 0.1, "subpixel": 0.15, "outside": 0.2, "near-plane": 0.2}


def _ndc(window_xy):
    return np.asarray(window_xy, np.float64) * (2.0 / SIZE) - 1.0


def families(n: int = 2000, seed: int = 15):
    """Yield (family, camera, (2, 3) positions) for n segments:
    octants: every direction, lengths 1 to 45 pixels, ends on a 1/1024 grid;
    grid: ends at pixel centres, pixel corners, half-integers and on the 1/256 grid
    (where the rules' ties are);
    axis: horizontal, vertical and 45° segments;
    subpixel: shorter than a pixel, some inside one pixel's diamond;
    outside: clip coordinates reaching up to 1.6× beyond the viewport on every side;
    near-plane: eye space under a perspective camera, crossing the near plane (ends
    behind the eye among them)."""
    rng = np.random.default_rng(seed)
    clip_camera = Camera()
    counts = {f: int(round(share * n)) for f, share in SHARES.items()}
    counts["near-plane"] += n - sum(counts.values())

    def z():
        return rng.uniform(-0.95, 0.95, 2)

    for _ in range(counts["octants"]):
        a = rng.uniform(4, SIZE - 4, 2)
        angle, length = rng.uniform(0, 2 * np.pi), rng.uniform(1, 45)
        b = np.clip(a + length * np.array([np.cos(angle), np.sin(angle)]), 0.5, SIZE - 0.5)
        xy = np.round(np.stack([a, b]) * 1024) / 1024
        yield "octants", clip_camera, np.column_stack([_ndc(xy), z()])
    for _ in range(counts["grid"]):
        step = rng.choice([1.0, 0.5, 1 / 256])
        offset = rng.choice([0.0, 0.5]) if step == 1.0 else 0.0
        xy = np.round(rng.uniform(2, SIZE - 2, (2, 2)) / step) * step + offset
        if (xy[0] == xy[1]).all():
            xy[1, 0] += 3
        yield "grid", clip_camera, np.column_stack([_ndc(xy), z()])
    for k in range(counts["axis"]):
        a = np.round(rng.uniform(4, SIZE - 4, 2) * 4) / 4
        length = rng.integers(1, 30) * rng.choice([-1, 1])
        d = [np.array([length, 0]), np.array([0, length]), np.array([length, length]), np.array([length, -length])][
            k % 4
        ]
        b = np.clip(a + d, 0.25, SIZE - 0.25)
        yield "axis", clip_camera, np.column_stack([_ndc(np.stack([a, b])), z()])
    for _ in range(counts["subpixel"]):
        centre = rng.integers(2, SIZE - 2, 2) + 0.5 + rng.uniform(-0.5, 0.5, 2)
        xy = centre + rng.uniform(-0.5, 0.5, (2, 2)) * rng.uniform(0.1, 1.0)
        xy = np.round(xy * 1024) / 1024
        if (xy[0] == xy[1]).all():
            xy[1, 1] += 1 / 64
        yield "subpixel", clip_camera, np.column_stack([_ndc(xy), z()])
    for _ in range(counts["outside"]):
        yield "outside", clip_camera, np.column_stack([rng.uniform(-1.6, 1.6, (2, 2)), z()])
    near, far = 0.5, 10.0
    perspective = Camera(view=np.eye(4), projection=transforms.perspective(70.0, 1.0, near, far))
    for _ in range(counts["near-plane"]):
        depth = np.array([rng.uniform(-9.0, -0.6), rng.uniform(-0.8, 0.8)])  # one end in front, one near or behind
        rng.shuffle(depth)
        xy = rng.uniform(-1.4, 1.4, (2, 2)) * np.maximum(np.abs(depth), 0.3)[:, None]
        yield "near-plane", perspective, np.column_stack([xy, depth])
