"""Resident memory over many GPU renders at random frame sizes: the render-target cache
is bounded, so RSS levels off instead of growing with every new size.

    python benchmarks/memory.py [--renders 2000] [--max-side 512]

Prints RSS after the warm-up, after 200 renders and at the end, and the growth from 200
to the end (the issue's bound: within 10%).
"""

from __future__ import annotations

import argparse
import gc

import numpy as np

from shaderlab import gl
from shaderlab.data import BUNNY
from shaderlab.scene import Camera, Mesh, PointLight, RenderOptions, Scene


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--renders", type=int, default=2000)
    parser.add_argument("--max-side", type=int, default=512)
    args = parser.parse_args()
    bunny = Mesh.load(BUNNY)
    scene = Scene(meshes=(bunny,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(bunny.bounds))
    rng = np.random.default_rng(1)
    with gl.Renderer() as renderer:
        print(f"renderer: {renderer.info.renderer} ({renderer.info.backend})")
        renderer.render(scene, RenderOptions(width=64, height=64, shading="phong"))
        gc.collect()
        start = rss_mib()
        print(f"after warm-up: RSS {start:.1f} MiB")
        at_200 = None
        for k in range(1, args.renders + 1):
            w, h = (int(v) for v in rng.integers(16, args.max_side + 1, size=2))
            renderer.render(scene, RenderOptions(width=w, height=h, shading="phong"))
            if k == 200:
                at_200 = rss_mib()
                print(f"after {k} renders: RSS {at_200:.1f} MiB")
        end = rss_mib()
        print(f"after {args.renders} renders: RSS {end:.1f} MiB; render targets kept: {len(renderer.targets.targets)}")
        if at_200:
            print(f"growth from render 200 to {args.renders}: {100 * (end - at_200) / at_200:+.1f}%")


if __name__ == "__main__":
    main()
