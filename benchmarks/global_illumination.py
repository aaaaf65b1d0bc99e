"""Local against global illumination on one scene: a mirror sphere and a glass sphere over
a brick floor, in a sky made from an equirectangular picture. Prints what each render
costs (wall time and pixels per second, this machine, one process; the traced frames on
the reference and on the GPU's tracer, its brick floor textured on both), and with --picture
writes local (the GPU's environment-mapped approximation) beside global (the Whitted
tracer) as one PNG. With --rays, the tracer's rays per second on the bunny instead: a
glass bunny (k_t = 0.6, k_r = 0.3) on a mirror floor, at --size (512x512 for the issue's
figure) and --depths (1,2,3,4), every ray the tracer casts counted (primary, shadow,
reflected, refracted: each passes through raytrace.intersect once).

    python benchmarks/global_illumination.py [--size 240x180] [--picture docs/global.png]
    python benchmarks/global_illumination.py --rays [--size 512x512] [--depths 1,2,3,4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shaderlab import gl, reference, shapes
from shaderlab import transforms as T
from shaderlab.data import BRICK, BUNNY
from shaderlab.io.atomic import write_png
from shaderlab.reference import raytrace
from shaderlab.scene import Camera, CubeMap, Material, Mesh, PointLight, RenderOptions, Scene, Texture


def sky(size: int = 48) -> CubeMap:
    """A sky: blue deepening towards the zenith, warm at the horizon, a dark ground, and
    a row of bright columns around it so that reflections show where they look."""
    h, w = 128, 256
    y, x = np.mgrid[0:h, 0:w] / np.array([h, w])[:, None, None]
    up = np.clip(1 - 2 * y, 0, 1)[..., None]
    image = up * np.array([0.25, 0.45, 0.95]) + (1 - up) * np.array([0.95, 0.75, 0.5])
    image[y >= 0.5] = (0.22, 0.2, 0.18)
    columns = (np.abs((x * 12) % 1 - 0.5) < 0.08) & (y > 0.3) & (y < 0.5)
    image[columns] = (1.0, 1.0, 0.9)
    return CubeMap.from_equirectangular(np.dstack([image, np.ones((h, w))]), size=size, filter="bilinear")


def scene() -> Scene:
    p, f = shapes.icosphere(3)
    mirror = Mesh(
        positions=p * 0.7 + [-0.8, 0, 0],
        faces=f,
        material=Material(color=(0.9, 0.9, 0.9), reflectivity=0.85),
        name="mirror",
    )
    glass = Mesh(
        positions=p * 0.7 + [0.8, 0, 0.2], faces=f, material=Material(transmission=0.9, ior=1.5, ks=0.6), name="glass"
    )
    floor = Mesh(
        positions=[[-4, -0.7, -4], [4, -0.7, -4], [4, -0.7, 4], [-4, -0.7, 4]],
        faces=[[0, 2, 1], [0, 3, 2]],
        uvs=[[0, 0], [4, 0], [4, 4], [0, 4]],
        material=Material(color=(0.9, 0.8, 0.7), texture=Texture.load(BRICK, filter="bilinear")),
        name="floor",
    )
    return Scene(
        meshes=(mirror, glass, floor),
        lights=(PointLight(position=(3, 4, 3)),),
        camera=Camera.look_at(eye=(0, 0.9, 3.6), target=(0, -0.1, 0), fov_y=45, aspect=4 / 3),
        environment=sky(),
    )


def bunny_scene(aspect: float) -> Scene:
    bunny = Mesh.load(
        BUNNY, material=Material(color=(0.85, 0.72, 0.55), reflectivity=0.3, transmission=0.6), model=T.scale(0.1)
    )
    lo = bunny.positions.min(axis=0) * 0.1
    floor = Mesh(
        positions=[[-2, lo[1], -2], [2, lo[1], -2], [2, lo[1], 2], [-2, lo[1], 2]],
        faces=[[0, 2, 1], [0, 3, 2]],
        material=Material(color=(0.6, 0.6, 0.6), reflectivity=0.5),
    )
    return Scene(
        meshes=(bunny, floor),
        lights=(PointLight(position=(1.5, 3.0, 2.0)),),
        camera=Camera.look_at(eye=(0, 0.6, 2.2), target=(0, 0.42, 0), fov_y=40, aspect=aspect),
        environment=sky(),
    )


def rays_per_second(w: int, h: int, depths: list) -> None:
    """The reference tracer's rays per second on the bunny (module docstring)."""
    s = bunny_scene(w / h)
    counted = [0]
    intersect = raytrace.intersect

    def counting(bvh, origins, *args, **kwargs):
        counted[0] += len(origins)
        return intersect(bvh, origins, *args, **kwargs)

    raytrace.intersect = counting
    print(f"{w}x{h}, the bunny: {s.triangle_count} triangles, numpy reference tracer, one process")
    for depth in depths:
        counted[0] = 0
        frame, t = timed(
            reference.render,
            s,
            RenderOptions(width=w, height=h, shading="phong", illumination="global", max_depth=depth),
        )
        covered = ((frame.triangle_id >= 0) & (frame.triangle_id < len(s.meshes[0].faces))).mean()
        print(
            f"  depth {depth}: {counted[0]:11,} rays in {t:7.2f} s  {counted[0] / t:12,.0f} rays/s  (the bunny covers {covered:.0%})"
        )
    raytrace.intersect = intersect


def timed(render, *args):
    start = time.perf_counter()
    frame = render(*args)
    return frame, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="240x180")
    parser.add_argument("--picture", default=None)
    parser.add_argument("--rays", action="store_true", help="the tracer's rays per second on the bunny")
    parser.add_argument("--depths", default="1,2,3,4", help="the tracer's max_depth values, comma-separated")
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    if args.rays:
        return rays_per_second(w, h, [int(d) for d in args.depths.split(",")])
    s = scene()
    options = RenderOptions(width=w, height=h, shading="phong")
    renderer = gl.Renderer()
    renderer.render(s, options)  # compile and upload first: the figure is a frame's
    local, t_gpu = timed(renderer.render, s, options.with_(profile=renderer.profile.name))
    _, t_ref = timed(reference.render, s, options)
    print(f"{w}x{h}, {s.triangle_count} triangles, on {renderer.info.renderer}")
    print(f"  local, GPU:       {t_gpu:7.3f} s  {w * h / t_gpu:12,.0f} pixels/s")
    print(f"  local, reference: {t_ref:7.3f} s  {w * h / t_ref:12,.0f} pixels/s")
    traced = None
    for depth in (1, 2, 3):
        traced_options = options.with_(illumination="global", max_depth=depth, profile=renderer.profile.name)
        traced, t = timed(reference.render, s, traced_options)
        renderer.render(s, traced_options)  # the tracer's program for this depth compiled first
        on_gpu, t_traced = timed(renderer.render, s, traced_options)
        within = np.abs(on_gpu.color.astype(int) - traced.color.astype(int)).max()
        same = (on_gpu.triangle_id == traced.triangle_id) & (traced.triangle_id >= 0)
        depth_diff = np.abs(on_gpu.depth_units.astype(np.int64) - traced.depth_units)[same]
        print(
            f"  global, depth {depth}:  reference {t:7.3f} s  {w * h / t:12,.0f} pixels/s;  GPU {t_traced:7.3f} s  "
            f"{w * h / t_traced:12,.0f} pixels/s ({t / t_traced:.1f}x; colours within {within}, depth within "
            f"{depth_diff.max()} units, at most {(depth_diff / traced.depth_bound[same]).max():.2f} of the "
            f"derived bound, median {np.median(traced.depth_bound[same]):.0f})"
        )
    if args.picture:
        write_png(args.picture, np.concatenate([local.color, traced.color], axis=1))
        print(f"wrote {args.picture}: local (left) and global, depth 3 (right)")


if __name__ == "__main__":
    main()
