"""The measurements behind shaderlab/conventions.py: for each rule a Profile chooses, how
often the reference matches the GPU with each alternative, on llvmpipe and on softpipe
(each in its own process, so that GALLIUM_DRIVER takes effect). The profile's own choice
is marked with *.

    python benchmarks/conventions.py                 # both drivers
    python benchmarks/conventions.py --driver softpipe     # one of them
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(__file__))
from shaderlab import (
    conventions,  # noqa: E402
    gl,  # noqa: E402
    reference,  # noqa: E402
    shapes,  # noqa: E402
    transforms,
)
from shaderlab.data import BUNNY  # noqa: E402
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene, Texture  # noqa: E402
from tests.parity.random_triangles import SIZE, families  # noqa: E402
from tests.parity.test_texture_parity import _bumps, plane_scene, uv_grid  # noqa: E402

DRIVERS = {"llvmpipe": {}, "softpipe": {"GALLIUM_DRIVER": "softpipe"}}


def line(rule: str, value: str, chosen: str, rate: float, detail: str):
    mark = "*" if value == chosen else " "
    print(f"  {mark} {rule + '=' + value:<38} {100 * rate:8.3f}%  {detail}")


def vertex_transform(renderer, profile):
    """mat4·vec4 through transform feedback against each evaluation order."""
    ctx = renderer.ctx
    rng = np.random.default_rng(1)
    n = 200_000
    positions = rng.normal(size=(n, 3)).astype(np.float32)
    matrix = rng.normal(size=(4, 4)).astype(np.float32)
    with ctx:
        fbo = ctx.simple_framebuffer((4, 4))  # transform feedback needs a bound framebuffer
        fbo.use()
        prog = ctx.program(
            vertex_shader="#version 330 core\nin vec3 p; uniform mat4 m; out vec4 o;\n"
            "void main() { o = m * vec4(p, 1.0); }",
            varyings=["o"],
        )
        prog["m"].write(np.ascontiguousarray(matrix.T))
        vbo, out = ctx.buffer(positions), ctx.buffer(reserve=n * 16)
        ctx.vertex_array(prog, [(vbo, "3f", "p")]).transform(out, vertices=n)
        gpu = np.frombuffer(out.read(), np.float32).reshape(n, 4)
    for method in conventions.RULES["vertex_transform"]:
        mine = transforms.clip_coordinates(matrix, positions, method)
        line(
            "vertex_transform",
            method,
            profile.vertex_transform,
            (mine == gpu).all(axis=1).mean(),
            f"of {n} vertices bit-equal",
        )


def _triangles():
    """Every other triangle of the raster parity set (500: all five families)."""
    return [(camera, p) for k, (_, camera, p) in enumerate(families()) if k % 2 == 0]


def coverage_and_depth(renderer, profile):
    """Coverage (fragment counts) and stored depth of single random triangles and the
    bunny, per alternative of the rules that decide them."""
    options = RenderOptions(width=SIZE, height=SIZE)
    scenes = [Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),), camera=camera) for camera, p in _triangles()]
    gpu_counts = [renderer.coverage_count(s, options) for s in scenes]
    gpu_frames = [renderer.render(s, options) for s in scenes]

    def variant(**fields):
        return dataclasses.replace(profile, **fields)

    for coverage in conventions.RULES["coverage"]:
        p = variant(coverage=coverage)
        same = sum(
            int((reference.coverage_count(s, options.with_(profile=p)) == g).sum()) for s, g in zip(scenes, gpu_counts)
        )
        line(
            "coverage",
            coverage,
            profile.coverage,
            same / (len(scenes) * SIZE * SIZE),
            f"of {len(scenes)}×{SIZE}² pixels with the same fragment count",
        )
    for bits in (4, 8):
        p = variant(coverage="edge_functions", subpixel_bits=bits)
        same = sum(
            int((reference.coverage_count(s, options.with_(profile=p)) == g).sum()) for s, g in zip(scenes, gpu_counts)
        )
        print(f"      (edge functions at {bits} subpixel bits: {100 * same / (len(scenes) * SIZE * SIZE):.3f}%)")

    def depth_rate(p, frames=gpu_frames, scene_list=scenes, opts=options):
        equal = total = 0
        for s, g in zip(scene_list, frames):
            ref = reference.render(s, opts.with_(profile=p))
            both = (g.triangle_id >= 0) & (g.triangle_id == ref.triangle_id)
            equal += int((g.depth_units == ref.depth_units)[both].sum())
            total += int(both.sum())
        return equal / max(total, 1), total

    for method in conventions.RULES["depth_interpolation"]:
        rate, total = depth_rate(variant(depth_interpolation=method))
        line("depth_interpolation", method, profile.depth_interpolation, rate, f"of {total} pixels' depth bit-equal")
    for rounding in conventions.RULES["depth_rounding"]:
        rate, total = depth_rate(variant(depth_rounding=rounding))
        line("depth_rounding", rounding, profile.depth_rounding, rate, f"of {total} pixels' depth bit-equal")
    bunny = Mesh.load(BUNNY)
    bunny_scene = [Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds))]
    bunny_options = RenderOptions(width=384, height=384)
    bunny_gpu = [renderer.render(bunny_scene[0], bunny_options)]
    for method in conventions.RULES["viewport_transform"]:
        rate, total = depth_rate(variant(viewport_transform=method), bunny_gpu, bunny_scene, bunny_options)
        line(
            "viewport_transform",
            method,
            profile.viewport_transform,
            rate,
            f"of {total} bunny pixels' depth bit-equal (384², unlit)",
        )


def fill_rule(renderer, profile):
    """Two pairs of squares sharing edges through pixel centres (the probe's scene), per rule."""
    from shaderlab.gl.probes import SIZE as PROBE
    from shaderlab.gl.probes import fill_rule_scene

    scene = fill_rule_scene()
    options = RenderOptions(width=PROBE, height=PROBE)
    gpu = renderer.render(scene, options).triangle_id
    for rule in conventions.FILL_RULES:
        ref = reference.render(
            scene,
            options.with_(profile=dataclasses.replace(conventions.PROFILES["exact"], fill_rule=rule, subpixel_bits=8)),
        )
        line(
            "fill_rule",
            rule,
            profile.fill_rule,
            (ref.triangle_id == gpu).mean(),
            f"of {PROBE}² pixels with the same triangle (centres on shared edges)",
        )


def color_rounding(renderer, profile):
    values = np.concatenate(
        [np.arange(256) / 255, (np.arange(256) + 0.5) / 255, np.random.default_rng(0).random(1000)]
    ).astype(np.float32)
    got = []
    for c in values.reshape(-1, 4):
        mesh = Mesh(
            positions=[[-1, -1, 0], [3, -1, 0], [-1, 3, 0]],
            faces=[[0, 1, 2]],
            material=Material(color=tuple(float(x) for x in c)),
        )
        got.append(renderer.render(Scene(meshes=(mesh,)), RenderOptions(width=2, height=2)).color[0, 0])
    got = np.concatenate(got).astype(int)
    for name, rule in (
        ("round half to even", np.rint(values * np.float32(255))),
        ("floor(c·255 + ½)", np.floor(values * np.float32(255) + np.float32(0.5))),
    ):
        line("colour", name, "round half to even", (rule == got).mean(), f"of {len(values)} channel values equal")


def texture_rules(renderer, profile):
    scene = plane_scene(Texture(image=uv_grid(), filter="trilinear"))
    options = RenderOptions(width=256, height=192, shading="unlit")
    gpu = renderer.render(scene, options)
    for lod in conventions.RULES["texture_lod"]:
        for weights in conventions.RULES["filter_weights"]:
            p = dataclasses.replace(profile, texture_lod=lod, filter_weights=weights)
            d = np.abs(gpu.color.astype(int) - reference.render(scene, options.with_(profile=p)).color.astype(int)).max(
                axis=2
            )
            mark = "*" if (lod, weights) == (profile.texture_lod, profile.filter_weights) else " "
            print(
                f"  {mark} texture_lod={lod:<9} filter_weights={weights:<6} {100 * (d == 0).mean():8.3f}%  "
                f"of the trilinear plane's pixels equal, max diff {d.max()}"
            )
    p, f = shapes.icosphere(4)
    mesh = Mesh(
        positions=p,
        faces=f,
        uvs=shapes.spherical_uvs(p),
        material=Material(
            color=(0.8, 0.6, 0.4), normal_map=Texture(image=_bumps(), filter="bilinear"), ks=0.5, shininess=32
        ),
    )
    scene = Scene(meshes=(mesh,), lights=(PointLight(position=(3, 2, 4)),), camera=Camera.look_at(eye=(0.2, 0.5, 3.0)))
    options = RenderOptions(width=192, height=192, shading="phong")
    gpu = renderer.render(scene, options)
    for weights in conventions.RULES["filter_weights"]:
        p = dataclasses.replace(profile, filter_weights=weights)
        d = np.abs(gpu.color.astype(int) - reference.render(scene, options.with_(profile=p)).color.astype(int)).max(
            axis=2
        )
        line(
            "filter_weights",
            weights,
            profile.filter_weights,
            (d == 0).mean(),
            f"of the bilinear normal map's pixels equal under a highlight, max diff {d.max()}",
        )


def measure():
    renderer = gl.Renderer()
    profile = renderer.profile
    print(
        f"GPU: {renderer.info.renderer} ({renderer.info.backend}); profile '{profile.name}' "
        f"(* marks its choice); probes: "
        + ", ".join(f"{r.name} {r.outcome}" for r in renderer.probes if r.outcome != "passed")
    )
    vertex_transform(renderer, profile)
    coverage_and_depth(renderer, profile)
    fill_rule(renderer, profile)
    color_rounding(renderer, profile)
    texture_rules(renderer, profile)
    from lines import line_and_point_rules  # benchmarks/lines.py, beside this file

    line_and_point_rules(renderer)
    renderer.release()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--driver", choices=list(DRIVERS), action="append", help="only this driver (default: both)")
    p.add_argument("--here", action="store_true", help=argparse.SUPPRESS)  # the child: measure this process's driver
    args = p.parse_args(argv)
    if args.here:
        measure()
        return 0
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs")
    for name in args.driver or DRIVERS:
        print()
        sys.stdout.flush()
        environment = {k: v for k, v in os.environ.items() if k != "GALLIUM_DRIVER"}
        subprocess.run([sys.executable, __file__, "--here"], env={**environment, **DRIVERS[name]}, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
