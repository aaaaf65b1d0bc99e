"""The README picture of the bunny at several levels: QEM-simplified to 10% and 30% of its
faces, as loaded, and Loop-subdivided once and twice; flat shading shows the facets.

    python benchmarks/geometry_pictures.py docs/bunny_levels.png
"""

from __future__ import annotations

import sys

import numpy as np
from PIL import Image

from shaderlab import gl
from shaderlab.data import BUNNY
from shaderlab.geometry import loop_subdivide, simplify_qem
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene


def main(path: str):
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.72, 0.55), ks=0.25, shininess=16))
    v, f = bunny.positions.astype(float), bunny.faces.astype(int)
    levels = [
        simplify_qem(v, f, target_faces=len(f) // 10),
        simplify_qem(v, f, target_faces=len(f) * 3 // 10),
        (v, f),
        loop_subdivide(v, f, 1),
        loop_subdivide(v, f, 2),
    ]
    camera = Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0), fov_y=30.0)
    lights = (
        PointLight(position=(8.0, 12.0, 14.0), intensity=0.9),
        DirectionalLight(direction=(1.0, -0.3, -0.6), color=(0.35, 0.45, 0.9), intensity=0.5),
    )
    tiles = []
    with gl.Renderer() as renderer:
        for lv, lf in levels:
            scene = Scene(meshes=(bunny.with_(positions=lv, faces=lf, normals=None),), lights=lights, camera=camera)
            frame = renderer.render(scene, RenderOptions(width=240, height=240, shading="flat"))
            tiles.append(frame.color[..., :3])
            print(f"{len(lf):>6} faces")
    gap = np.full((240, 4, 3), 255, np.uint8)
    strip = np.concatenate(sum([[t, gap] for t in tiles], [])[:-1], axis=1)
    Image.fromarray(strip).save(path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bunny_levels.png")
