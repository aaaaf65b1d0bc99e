"""Texture figures: a textured 512×512 frame per filter (the brick texture on a receding
plane), reference and GPU in one run, with their ratio and the colour agreement; and the
README pictures (`--pictures DIR`): the filters side by side, and aliasing without
mipmaps, with mipmaps, and with 4×4 supersampling.

    python benchmarks/texture.py [--pictures docs]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402
from raster import reference_vs_gpu  # noqa: E402

from shaderlab import gl  # noqa: E402
from shaderlab.data import BRICK  # noqa: E402
from shaderlab.registry import TEXTURE_FILTERS  # noqa: E402
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene, Texture  # noqa: E402

FILTERS = TEXTURE_FILTERS.names()


def plane(texture: Texture, repeats: float = 6.0, aspect: float = 1.0) -> Scene:
    p = np.array([[-4, 0, -4], [4, 0, -4], [4, 0, 4], [-4, 0, 4]], float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * repeats
    mesh = Mesh(positions=p, faces=[[0, 1, 2], [0, 2, 3]], uvs=uv, material=Material(color=(1, 1, 1), texture=texture))
    return Scene(
        meshes=(mesh,), camera=Camera.look_at(eye=(0, 0.45, 3.9), target=(0, 0, -1.0), fov_y=45.0, aspect=aspect)
    )


def checker(size=256, cells=32) -> np.ndarray:
    y, x = np.mgrid[0:size, 0:size]
    c = ((x * cells // size + y * cells // size) % 2 * 255).astype(np.uint8)
    return np.stack([c, c, c, np.full_like(c, 255)], axis=-1)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pictures", help="directory for the README pictures")
    args = parser.parse_args()
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")
    brick = Texture.load(BRICK)
    print("brick texture (512x512) on a receding plane, 512x512, unlit:")
    for f in FILTERS:
        scene = plane(brick.with_(filter=f))
        options = RenderOptions(width=512, height=512, shading="unlit", profile=renderer.profile)
        print(f"  {f:>15}: {reference_vs_gpu(renderer, scene, options)}")
    if args.pictures:
        from PIL import Image

        def strip(frames, name):
            gap = np.full((frames[0].shape[0], 4, 3), 255, np.uint8)
            Image.fromarray(np.concatenate(sum([[f[..., :3], gap] for f in frames], [])[:-1], axis=1)).save(
                os.path.join(args.pictures, name)
            )
            print(f"wrote {os.path.join(args.pictures, name)}")

        crop = (slice(120, 300), slice(100, 280))  # a close-up of the far, minified part
        frames = []
        for f in ("nearest", "bilinear", "bicubic", "trilinear"):
            frame = renderer.render(
                plane(brick.with_(filter=f), repeats=12.0), RenderOptions(width=400, height=400, shading="unlit")
            )
            frames.append(np.asarray(Image.fromarray(frame.color[crop]).resize((240, 240), Image.NEAREST)))
        strip(frames, "texture_filters.png")
        fine = Texture(image=checker())
        variants = [
            (fine.with_(filter="bilinear"), 1),
            (fine.with_(filter="trilinear"), 1),
            (fine.with_(filter="bilinear"), 4),
        ]
        frames = [
            renderer.render(
                plane(t, repeats=8.0, aspect=1.5), RenderOptions(width=300, height=200, shading="unlit", ssaa=k)
            ).color
            for t, k in variants
        ]
        strip(frames, "texture_aliasing.png")
    renderer.release()


if __name__ == "__main__":
    main()
