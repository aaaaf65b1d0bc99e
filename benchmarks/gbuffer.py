"""The G-buffer outputs on this driver: per output and shading mode, the largest
|GPU − reference| on the demo scene (what tests/parity/test_gbuffer_parity.py asserts) and
its bound; then what asking for them costs (median GPU frame time, one run).

    python benchmarks/gbuffer.py [--size 160x100] [--figure docs/gbuffer.png]
    GALLIUM_DRIVER=softpipe python benchmarks/gbuffer.py      # softpipe; SHADERLAB_BACKEND=osmesa|native
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from shaderlab import gbuffer, gl, reference
from shaderlab.comparison import color_bound, compare, output_stages
from shaderlab.io import scenefile
from shaderlab.registry import SHADING_MODES

GBUFFER = ("triangle_id",) + output_stages()


def report(renderer, scene, options):
    print(
        f"{renderer.info.renderer} ({renderer.info.backend}), {options.width}×{options.height}: max |GPU − reference|"
        f" on pixels both drew with the same triangle (bound)"
    )
    print(f"{'mode':9}" + "".join(f"{name:>22}" for name in output_stages()))
    for mode in SHADING_MODES:
        o = options.with_(shading=mode, outputs=GBUFFER, profile=renderer.profile)
        c = compare(renderer.render(scene, o), reference.render(scene, o))
        print(
            f"{mode:9}"
            + "".join(f"{f'{v.max_diff:.2g} ({v.bound:.2g})':>22}" for v in c.outputs.values())
            + ("" if c.passed else f"   FAILED at {c.first_failure}")
        )


def cost(renderer, scene, options, repeats=7):
    def median(outputs):
        o = options.with_(outputs=outputs, profile=renderer.profile)
        renderer.render(scene, o)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            renderer.render(scene, o)
            times.append(time.perf_counter() - t)
        return float(np.median(times))

    base = median(("color", "depth", "triangle_id"))
    print(
        f"cost, median of {repeats} GPU frames at {options.width}×{options.height} (phong), relative to the "
        f"default outputs ({1000 * base:.1f} ms):"
    )
    for outputs in [("color", "depth", "triangle_id", name) for name in output_stages()] + [
        ("color", "depth", "triangle_id") + output_stages()
    ]:
        print(f"  + {', '.join(outputs[3:]):45} {median(outputs) / base:.2f}×")


def figure(renderer, scene, options, path):
    """One panel per G-buffer output, rendered on the GPU and checked against the reference."""
    from shaderlab.io.atomic import write_png

    o = options.with_(outputs=("color", "depth") + GBUFFER, profile=renderer.profile)
    gpu = renderer.render(scene, o)
    c = compare(gpu, reference.render(scene, o), color_tolerance=color_bound(scene, o))
    assert c.passed, c.summary()
    drawn = gpu.covered

    def show(rgb):
        out = np.full(rgb.shape[:2] + (3,), 24, np.uint8)
        out[drawn] = np.clip(np.rint(rgb[drawn] * 255), 0, 255).astype(np.uint8)
        return out

    p = gpu.position[drawn]
    lo, hi = p.min(axis=0), p.max(axis=0)
    depth = gbuffer.linear_depth(gpu, scene.camera, o)
    d = depth[drawn]
    palette = np.array([[0.90, 0.62, 0.30], [0.45, 0.62, 0.40], [0.30, 0.52, 0.85], [0.80, 0.35, 0.55]])
    mesh = np.zeros(gpu.shape + (3,))
    mesh[drawn] = palette[gpu.mesh_id[drawn] % len(palette)]
    lin = np.zeros(gpu.shape + (3,))
    lin[drawn] = (1 - (d - d.min()) / (d.max() - d.min()))[:, None]
    uv = np.zeros(gpu.shape + (3,))
    uv[drawn, :2] = np.mod(gpu.uv[drawn], 1.0)
    panels = [
        show(np.where(drawn[..., None], (gpu.position - lo) / (hi - lo), 0)),
        show(np.where(drawn[..., None], gpu.normal * 0.5 + 0.5, 0)),
        show(uv),
        show(np.nan_to_num(gpu.barycentrics)),
        show(mesh),
        show(lin),
    ]
    gap = np.full((panels[0].shape[0], 4, 3), 255, np.uint8)
    row = [panels[0]]
    for panel in panels[1:]:
        row += [gap, panel]
    top, bottom = np.concatenate(row[:5], axis=1), np.concatenate(row[6:], axis=1)
    image = np.concatenate([top, np.full((4, top.shape[1], 3), 255, np.uint8), bottom], axis=0)
    write_png(path, image)
    print(
        f"wrote {path}: position, normal, uv (fract), barycentrics / mesh id, linear depth "
        f"({d.min():.2f}–{d.max():.2f} world units); the GPU frame passed compare on every output"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="160x100")
    parser.add_argument("--figure")
    parser.add_argument("--no-cost", action="store_true")
    args = parser.parse_args()
    w, h = map(int, args.size.split("x"))
    scene, options = scenefile.demo_scene(aspect=w / h)
    options = options.with_(width=w, height=h)
    with gl.Renderer(os.environ.get("SHADERLAB_BACKEND") or None) as renderer:
        if args.figure:
            figure(renderer, scene, options, args.figure)
            return
        report(renderer, scene, options)
        if not args.no_cost:
            cost(renderer, scene, options.with_(width=640, height=400))


if __name__ == "__main__":
    main()
