"""Fractal figures: Mandelbrot at 1024×768 and 256 iterations on the GPU and on the numpy
reference (float32 and float64), iteration counts compared; how many pixels a driver that
fused its multiply-adds would count differently; and the README pictures.

    python benchmarks/fractals.py [--pictures docs]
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
    conventions,
    fractals,  # noqa: E402
    gl,  # noqa: E402
)
from shaderlab.fractals import FractalView  # noqa: E402
from shaderlab.gl.fractal import render_fractal, supports_precision  # noqa: E402
from shaderlab.reference import fractals as ref_fractals  # noqa: E402

DEEP = (-0.743643887037151, 0.131825904205330)
"""A point in the Mandelbrot set's seahorse valley, where zooms go deep."""


def speed(renderer):
    print("[1] Mandelbrot, 1024x768, 256 iterations, the whole set:")
    for precision in ("float32", "float64"):
        if not supports_precision(renderer, precision):
            print(f"    {precision}: not available on this driver")
            continue
        view = FractalView(width=1024, height=768, iterations=256, precision=precision, profile=renderer.profile)
        gpu_time = timed(lambda: render_fractal(renderer, view), 10)
        ref_time = timed(lambda: ref_fractals.render_fractal(view), 3)
        report = fractals.compare_fractals(
            render_fractal(renderer, view), ref_fractals.render_fractal(view), precision=precision
        )
        print(
            f"    {precision}: reference {ref_time * 1000:7.1f} ms   GPU {gpu_time * 1000:6.1f} ms   "
            f"ratio {ref_time / gpu_time:5.1f}x   iteration mismatches {report.iteration_mismatch}, "
            f"ambiguous {report.ambiguous_fraction:.3%}, colour max diff {report.color_max_diff}"
        )


def fused_sensitivity():
    """The mask covers rounding at the escape test. A driver that contracted a·b + c into
    fused multiply-adds (legal without `precise`) would follow other orbits: how many
    pixels would count differently, by the reference under each arithmetic."""
    fused = conventions.Profile(
        name="fused",
        vertex_transform="correctly_rounded",
        viewport_transform="exact",
        depth_interpolation="barycentric",
        texture_lod="exact",
        filter_weights="float",
        shader_arithmetic="fused",
    )
    print("\n[2] float32 iteration counts under fused multiply-add against separate rounding (256x192):")
    for name, view in (
        ("whole set", FractalView(width=256, height=192)),
        ("zoom 60", FractalView(center=(-0.7453, 0.1127), zoom=60.0, width=256, height=192)),
        ("zoom 2000", FractalView(center=DEEP, zoom=2000.0, width=256, height=192, iterations=400)),
    ):
        a, b = ref_fractals.escape_time(view), ref_fractals.escape_time(view.with_(profile=fused))
        differ = a.iterations != b.iterations
        print(f"    {name:>9}: {differ.mean():6.2%} of pixels differ, ambiguous mask {a.ambiguous.mean():.3%}")


def pictures(renderer, directory):
    from PIL import Image

    os.makedirs(directory, exist_ok=True)
    m = render_fractal(
        renderer,
        FractalView(
            center=(-0.7453, 0.1127), zoom=60.0, width=360, height=270, iterations=512, profile=renderer.profile
        ),
    )
    j = render_fractal(
        renderer, FractalView(kind="julia", width=360, height=270, iterations=256, profile=renderer.profile)
    )
    whole = render_fractal(renderer, FractalView(width=360, height=270, profile=renderer.profile))
    gap = np.full((270, 4, 4), 255, np.uint8)
    Image.fromarray(np.concatenate([whole.color, gap, m.color, gap, j.color], axis=1)[..., :3]).save(
        os.path.join(directory, "fractals.png"), optimize=True
    )
    rows = []
    for precision in ("float32", "float64"):
        row = []
        for zoom in (1e4, 1e6, 1e7):
            view = FractalView(
                center=DEEP,
                zoom=zoom,
                width=256,
                height=192,
                iterations=2000,
                precision=precision,
                profile=renderer.profile,
            )
            row.append(render_fractal(renderer, view).color)
            row.append(np.full((192, 4, 4), 255, np.uint8))
        rows.append(np.concatenate(row[:-1], axis=1))
        rows.append(np.full((4, rows[-1].shape[1], 4), 255, np.uint8))
    Image.fromarray(np.concatenate(rows[:-1], axis=0)[..., :3]).save(
        os.path.join(directory, "fractal_precision.png"), optimize=True
    )
    print(f"\nwrote {directory}/fractals.png and {directory}/fractal_precision.png")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pictures", help="write the README's fractal pictures into this directory")
    args = parser.parse_args()
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")
    speed(renderer)
    fused_sensitivity()
    if args.pictures:
        pictures(renderer, args.pictures)
    renderer.release()


if __name__ == "__main__":
    main()
