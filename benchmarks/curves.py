"""Curve and surface figures: evaluation throughput of our evaluators against scipy's on the
same curves (and the largest difference), the teapot's tessellation on the CPU (the float32
reference) and on the GPU (the tessellation shaders), and the README pictures.

    python benchmarks/curves.py [--pictures docs]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from common import machine_line  # noqa: E402
from raster import timed  # noqa: E402
from scipy.interpolate import BPoly, BSpline, CubicHermiteSpline, make_interp_spline  # noqa: E402

from shaderlab import (
    curves,
    fractals,  # noqa: E402
    gl,  # noqa: E402
)

SAMPLES = 1_000_000


def line(name: str, ours, theirs, ours_time: float, theirs_time: float):
    diff = np.abs(ours - theirs).max()
    print(
        f"    {name:<34} ours {SAMPLES / ours_time / 1e6:6.2f} M points/s   scipy {SAMPLES / theirs_time / 1e6:6.2f} "
        f"M points/s   ours/scipy time {ours_time / theirs_time:5.2f}   max |diff| {diff:.1e}"
    )


def throughput():
    rng = np.random.default_rng(0)
    t = rng.uniform(0, 1, SAMPLES)
    print(f"[1] evaluating {SAMPLES:,} parameter values of a 3-D curve (median of 3):")
    p = rng.standard_normal((4, 3))
    bpoly = BPoly(p[:, None, :], [0.0, 1.0])
    line(
        "cubic Bézier, de Casteljau",
        curves.de_casteljau(p, t),
        bpoly(t),
        timed(lambda: curves.de_casteljau(p, t), 3),
        timed(lambda: bpoly(t), 3),
    )
    line(
        "cubic Bézier, Bernstein sum",
        curves.bezier_bernstein(p, t),
        bpoly(t),
        timed(lambda: curves.bezier_bernstein(p, t), 3),
        timed(lambda: bpoly(t), 3),
    )
    p = rng.standard_normal((50, 3))
    knots = curves.open_uniform_knots(50, 3)
    spline = BSpline(knots, p, 3)
    line(
        "cubic B-spline, 50 points, de Boor",
        curves.de_boor(p, knots, 3, t),
        spline(t),
        timed(lambda: curves.de_boor(p, knots, 3, t), 3),
        timed(lambda: spline(t), 3),
    )
    x = np.sort(rng.uniform(0, 1, 50))
    x[0], x[-1] = 0.0, 1.0
    y, m = rng.standard_normal((50, 3)), rng.standard_normal((50, 3))
    hermite = CubicHermiteSpline(x, y, m)
    line(
        "cubic Hermite spline, 50 points",
        curves.hermite_spline(y, m, t, x),
        hermite(t),
        timed(lambda: curves.hermite_spline(y, m, t, x), 3),
        timed(lambda: hermite(t), 3),
    )
    control, k = curves.interpolate(y, 3, x, knots="not-a-knot")
    ours_fit = timed(lambda: curves.interpolate(y, 3, x, knots="not-a-knot"), 20)
    theirs_fit = timed(lambda: make_interp_spline(x, y, k=3), 20)
    diff = np.abs(curves.de_boor(control, k, 3, t[:10000]) - make_interp_spline(x, y, k=3)(t[:10000])).max()
    print(
        f"    interpolation through 50 points: ours {ours_fit * 1e3:.2f} ms, make_interp_spline "
        f"{theirs_fit * 1e3:.2f} ms, max |diff| on the curve {diff:.1e} (relative to its size "
        f"{diff / np.abs(y).max():.1e})"
    )


def tessellation(renderer):
    print("\n[2] the teapot's 32 patches tessellated (vertices with normals and uvs), median of 5:")
    control = curves.teapot_patches()
    tessellator = renderer.meshes.tessellator
    for level in (8, 32, 64):
        vertices = 32 * (level + 1) ** 2
        cpu = timed(lambda: curves.tessellate(control, level), 5)
        if renderer.tessellation.available:
            with renderer.ctx:
                gpu = timed(lambda: tessellator.read(control, level), 5)  # read back: arrays in memory, as the CPU's
            print(
                f"    level {level:>2} ({vertices:>7,} vertices): CPU (float32 reference) {cpu * 1e3:7.1f} ms   "
                f"GPU {gpu * 1e3:6.1f} ms   CPU/GPU {cpu / gpu:5.1f}x"
            )
        else:
            print(
                f"    level {level:>2} ({vertices:>7,} vertices): CPU {cpu * 1e3:7.1f} ms; "
                f"GPU: {renderer.tessellation.describe()}"
            )


def pictures(renderer, directory):
    from PIL import Image

    from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene

    os.makedirs(directory, exist_ok=True)
    teapot = curves.PatchMesh(
        patches=curves.teapot_patches(), level=12, material=Material(color=(0.85, 0.45, 0.25), ks=0.55, shininess=48)
    )
    positions, faces = fractals.terrain(levels=7, roughness=0.55, seed=4, size=12.0, height=0.6)
    ground = Mesh(
        positions=positions,
        faces=faces,
        material=Material(color=(0.45, 0.58, 0.36), ks=0.05),
        model=np.array([[1, 0, 0, 0], [0, 1, 0, -0.35], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
    )
    scene = Scene(
        meshes=(teapot, ground),
        lights=(
            DirectionalLight(direction=(-0.5, -1.0, -0.4), intensity=0.95),
            PointLight(position=(-6, 4, 8), color=(0.5, 0.6, 1.0), intensity=0.35),
        ),
        camera=Camera.look_at(eye=(5.5, 4.2, 8.0), target=(0.2, 0.9, 0.0), fov_y=38.0, aspect=4 / 3),
    )
    options = RenderOptions(
        width=640,
        height=480,
        shading="phong",
        shadows=True,
        shadow_filter="pcf",
        shadow_resolution=2048,
        background=(0.62, 0.74, 0.88, 1.0),
        profile=renderer.profile,
    )
    renderer.render(scene, options).save(os.path.join(directory, "teapot.png"))

    # the figures, drawn by the GPU through the line and point twins, each checked against the reference
    from shaderlab import reference
    from tests.parity.figures import PICTURE, figure

    panels = []
    for name in PICTURE:
        scene, options = figure(name)
        options = options.with_(profile=renderer.profile)
        gpu = renderer.render(scene, options)
        c = reference.compare(gpu, reference.render(scene, options))
        print(
            f"    {name:<8} {scene.primitive_count:>6} primitives: ids differ at {c.id_mismatch} pixels, depth by at "
            f"most {c.depth_max_diff}, colour by at most {c.color_max_diff} ({c.drawn} pixels drawn)"
        )
        panels.append(gpu.color[..., 0])
    size = panels[0].shape[0]
    gap = np.full((size, 4), 255, np.uint8)
    strip = np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)
    Image.fromarray(strip).save(os.path.join(directory, "curve_figures.png"))
    print(f"\nwrote {directory}/teapot.png and {directory}/curve_figures.png")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pictures", help="write the README's teapot and curve pictures into this directory")
    args = parser.parse_args()
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend}); patches: {renderer.tessellation.describe()}\n")
    throughput()
    tessellation(renderer)
    if args.pictures:
        pictures(renderer, args.pictures)
    renderer.release()


if __name__ == "__main__":
    main()
