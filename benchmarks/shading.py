"""Shading figures: each mode at 512×512 on a 58,784-triangle bunny (Loop-subdivided
twice), reference and GPU in the same run, with their ratio; and the README picture of
the three modes side by side on the original 3,674-triangle bunny.

    python benchmarks/shading.py [--picture docs/shading_modes.png]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402
from raster import bunny_scene, reference_vs_gpu  # noqa: E402

from shaderlab import gl  # noqa: E402
from shaderlab.scene import DirectionalLight, Material, PointLight, RenderOptions, Scene  # noqa: E402


def lit(scene: Scene) -> Scene:
    mesh = scene.meshes[0].with_(material=Material(color=(0.85, 0.72, 0.55), ks=0.4, shininess=24))
    lights = (
        PointLight(position=(8.0, 12.0, 14.0), intensity=0.9),
        DirectionalLight(direction=(1.0, -0.3, -0.6), color=(0.35, 0.45, 0.9), intensity=0.5),
    )
    return Scene(meshes=(mesh,), lights=lights, camera=scene.camera)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--picture", help="also write the three modes side by side to this PNG")
    args = parser.parse_args()
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")
    scene = lit(bunny_scene(2))
    print(f"{scene.triangle_count} triangles at 512x512:")
    frames = []
    for mode in ("unlit", "flat", "gouraud", "phong"):
        options = RenderOptions(width=512, height=512, shading=mode, profile=renderer.profile)
        print(f"  {mode:>8}: {reference_vs_gpu(renderer, scene, options)}")
    if args.picture:  # the original bunny (3,674 triangles), where the modes differ visibly
        coarse = lit(bunny_scene(0))
        for mode in ("flat", "gouraud", "phong"):
            options = RenderOptions(width=320, height=320, shading=mode, profile=renderer.profile)
            frames.append(renderer.render(coarse, options).color[..., :3])
        from PIL import Image

        gap = np.full((320, 6, 3), 255, np.uint8)
        strip = np.concatenate([frames[0], gap, frames[1], gap, frames[2]], axis=1)
        Image.fromarray(strip).save(args.picture)
        print(f"\nwrote {args.picture} (flat | Gouraud | Phong)")
    renderer.release()


if __name__ == "__main__":
    main()
