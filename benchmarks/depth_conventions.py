"""Depth fighting under the standard and the reversed depth convention, on a scene with a
wide near/far range: near 0.01, far 10,000, and 24 pairs of parallel quads from 2 to 5,000
units away, each pair's back quad a fixed fraction of its distance behind the front one
and drawn first, so that a pixel shows the front quad unless depth cannot tell the two
apart (equal stored depth keeps the earlier, back quad) or orders them wrongly. A
depth-fighting pixel is one where the back quad shows through. Counted on the GPU and on
the reference, for several gaps.

    python benchmarks/depth_conventions.py
"""

from __future__ import annotations

import os
import platform
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from shaderlab import (  # noqa: E402
    gl,
    reference,
    transforms,  # noqa: E402
)
from shaderlab.conventions import DEPTH_CONVENTIONS  # noqa: E402
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene  # noqa: E402

NEAR, FAR = 0.01, 10_000.0
SIZE = 384
PAIRS = 24


def fighting_scene(gap: float) -> tuple[Scene, np.ndarray]:
    """The quads, and for each the id of its front triangle pair (to tell who shows)."""
    distances = np.geomspace(2.0, 5000.0, PAIRS)
    meshes, front_ids = [], []
    half = np.tan(np.radians(30.0))  # the half-width of the view at distance 1
    for k, d in enumerate(distances):
        y0, y1 = -half + 2 * half * k / PAIRS, -half + 2 * half * (k + 1) / PAIRS
        for depth, color in ((d * (1 + gap), (0.9, 0.2, 0.2)), (d, (0.2, 0.8, 0.3))):  # back first, then front
            p = np.array([[-half, y0, -1], [half, y0, -1], [half, y1, -1], [-half, y1, -1]]) * depth
            meshes.append(Mesh(positions=p, faces=[[0, 1, 2], [0, 2, 3]], material=Material(color=color)))
        front_ids.append(4 * k + 2)
    camera = Camera(view=np.eye(4), projection=transforms.perspective(60.0, 1.0, NEAR, FAR))
    return Scene(meshes=tuple(meshes), camera=camera), np.array(front_ids)


def fighting(frame) -> tuple:
    """(pixels where a back quad shows (its triangle ids are 4k and 4k + 1), the distance of
    the nearest pair that fights anywhere)."""
    ids = frame.triangle_id
    back = (ids >= 0) & (ids % 4 < 2)
    pairs = np.unique(ids[back] // 4)
    distances = np.geomspace(2.0, 5000.0, PAIRS)
    return int(back.sum()), (f"{distances[pairs.min()]:.0f}" if len(pairs) else "-")


def main():
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs")
    renderer = gl.Renderer()
    print(
        f"GPU: {renderer.info.renderer} ({renderer.info.backend}); {SIZE}x{SIZE}, near {NEAR}, far {FAR}, "
        f"{PAIRS} quad pairs from 2 to 5,000 units\n"
    )
    print(
        f"{'gap':>8} {'convention':<10} {'GPU fighting pixels':>20} {'from distance':>14} {'reference':>10} "
        f"{'from distance':>14}"
    )
    totals = {name: [0, 0] for name in DEPTH_CONVENTIONS}
    for gap in (1e-2, 3e-3, 1e-3, 3e-4, 1e-4):
        scene, _ = fighting_scene(gap)
        for name in DEPTH_CONVENTIONS:
            options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile, depth_convention=name)
            (g, g_from), (r, r_from) = (
                fighting(renderer.render(scene, options)),
                fighting(reference.render(scene, options)),
            )
            totals[name][0] += g
            totals[name][1] += r
            print(f"{gap:>8.0e} {name:<10} {g:>20} {g_from:>14} {r:>10} {r_from:>14}")
    print(f"\n{'all gaps':>8} " + "; ".join(f"{name}: GPU {g}, reference {r}" for name, (g, r) in totals.items()))
    standard, reversed_ = totals["standard"][0], totals["reversed"][0]
    print(
        f"reversed depth removes {standard - reversed_} of {standard} fighting pixels on the GPU "
        f"({100 * (standard - reversed_) / max(standard, 1):.1f}%)"
    )
    print(
        "\nA fighting pixel shows the back quad of a pair; the gap is a fraction of the pair's distance;"
        "\n'from distance' is the nearest pair that fights. Both conventions store depth in 24 bits."
    )
    renderer.release()


if __name__ == "__main__":
    main()
