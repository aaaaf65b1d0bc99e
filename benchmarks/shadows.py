"""Shadow figures: 512×512 Phong frames of the bunny on a plane, one light of each kind,
2048² shadow maps; reference and GPU in one run with their ratio, and the cost of the
shadow pass alone. `--picture PATH` writes the README picture (the three lights, PCF).

    python benchmarks/shadows.py [--picture docs/shadows.png]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402
from raster import timed  # noqa: E402

from shaderlab import (
    gl,  # noqa: E402
    reference,  # noqa: E402
    shapes,
)
from shaderlab import transforms as T  # noqa: E402
from shaderlab.data import BUNNY  # noqa: E402
from shaderlab.reference import shadow  # noqa: E402
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene, SpotLight  # noqa: E402

LIGHTS = {
    "directional": DirectionalLight(direction=(-0.5, -1.0, -0.3)),
    "spot": SpotLight(position=(1.0, 2.0, 1.0), direction=(-0.5, -1.0, -0.5), outer_angle=35.0),
    "point": PointLight(position=(0.8, 1.4, 0.6)),
}


def scene_with(light, aspect: float = 1.0) -> Scene:
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.72, 0.55)), model=T.scale(0.1))
    p, f = shapes.grid(1, 1, 3.0)
    ground = Mesh(positions=p, faces=f, model=T.rotate_x(-90), material=Material(color=(0.6, 0.6, 0.6), ks=0.0))
    return Scene(
        meshes=(bunny, ground),
        lights=(light,),
        camera=Camera.look_at(eye=(0.3, 1.4, 2.6), target=(0, 0.3, 0), aspect=aspect),
    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--picture")
    args = parser.parse_args()
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")
    options = RenderOptions(
        width=512,
        height=512,
        shading="phong",
        shadows=True,
        shadow_resolution=2048,
        shadow_filter="pcf",
        profile=renderer.profile,
    )
    print("512x512 Phong, 2048² shadow maps (a point light has six), 3x3 PCF:")
    for kind, light in LIGHTS.items():
        scene = scene_with(light)
        ref = timed(lambda: reference.render(scene, options), 1)
        gpu = timed(lambda: renderer.render(scene, options), 5)
        ref_pass = timed(lambda: shadow.render_shadow_map(scene, light, options), 1)
        gpu_pass = timed(lambda: renderer.shadow_maps(scene, options), 5)
        plain = timed(lambda: renderer.render(scene, options.with_(shadows=False)), 5)
        print(
            f"  {kind:>11}: reference {ref:6.2f} s (shadow pass {ref_pass:5.2f} s)   GPU {gpu * 1000:6.1f} ms "
            f"(shadow pass and read-back {gpu_pass * 1000:6.1f} ms; frame without shadows {plain * 1000:5.1f} ms)"
            f"   ratio {ref / gpu:5.0f}x"
        )
    if args.picture:
        from PIL import Image

        frames = [
            renderer.render(
                scene_with(light, 320 / 240), options.with_(width=320, height=240, shadow_resolution=1024)
            ).color[..., :3]
            for light in LIGHTS.values()
        ]
        gap = np.full((240, 4, 3), 255, np.uint8)
        Image.fromarray(np.concatenate([frames[0], gap, frames[1], gap, frames[2]], axis=1)).save(args.picture)
        print(f"\nwrote {args.picture} (directional | spot | point)")
    renderer.release()


if __name__ == "__main__":
    main()
