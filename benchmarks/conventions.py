"""The measurements behind reference/conventions.py: for each implementation-defined choice,
how often the reference matches the GPU with each candidate rule.

    python benchmarks/conventions.py
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from shaderlab import gl  # noqa: E402
from shaderlab import reference  # noqa: E402
from shaderlab.reference import conventions, shapes, transforms  # noqa: E402
from shaderlab.reference import texture as tx  # noqa: E402
from shaderlab.reference.data import BUNNY  # noqa
from shaderlab.reference.registry import SHADING_MODES  # noqa: E402
from shaderlab.reference.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene, Texture  # noqa: E402
from tests.parity.test_texture_parity import _bumps, plane_scene, uv_grid  # noqa: E402

LLVMPIPE = conventions.PROFILES["llvmpipe"]


def variant(**fields) -> conventions.Profile:
    return dataclasses.replace(LLVMPIPE, name="variant", **fields)


def vertex_transform(renderer):
    """mat4·vec4 through transform feedback against each evaluation order."""
    ctx = renderer.ctx
    rng = np.random.default_rng(1)
    n = 200_000
    positions = rng.normal(size=(n, 3)).astype(np.float32)
    matrix = rng.normal(size=(4, 4)).astype(np.float32)
    with ctx:
        fbo = ctx.simple_framebuffer((4, 4))   # transform feedback needs a bound framebuffer
        fbo.use()
        prog = ctx.program(vertex_shader="#version 330 core\nin vec3 p; uniform mat4 m; out vec4 o;\n"
                                         "void main() { o = m * vec4(p, 1.0); }", varyings=["o"])
        prog["m"].write(np.ascontiguousarray(matrix.T))
        vbo, out = ctx.buffer(positions), ctx.buffer(reserve=n * 16)
        ctx.vertex_array(prog, [(vbo, "3f", "p")]).transform(out, vertices=n)
        gpu = np.frombuffer(out.read(), np.float32).reshape(n, 4)
    for method in ("correctly_rounded", "sequential_float32"):
        mine = transforms.clip_coordinates(matrix, positions, method)
        print(f"  vertex_transform={method:<20} {(mine == gpu).all(axis=1).mean():8.2%} of {n} vertices bit-equal")


def color_rounding(renderer):
    values = np.concatenate([np.arange(256) / 255, (np.arange(256) + 0.5) / 255,
                             np.random.default_rng(0).random(1000)]).astype(np.float32)
    got = []
    for c in values.reshape(-1, 4):
        mesh = Mesh(positions=[[-1, -1, 0], [3, -1, 0], [-1, 3, 0]], faces=[[0, 1, 2]],
                    material=Material(color=tuple(float(x) for x in c)))
        got.append(renderer.render(Scene(meshes=(mesh,)), RenderOptions(width=2, height=2)).color[0, 0])
    got = np.concatenate(got).astype(int)
    for name, rule in (("round half to even, float32", np.rint(values * np.float32(255))),
                       ("floor(c·255 + ½), float32", np.floor(values * np.float32(255) + np.float32(0.5)))):
        print(f"  colour {name:<30} {(rule == got).mean():8.2%} of {len(values)} channel values equal")


def depth_rules(renderer):
    bunny = Mesh.load(BUNNY)
    for size in (256, 384):
        scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds))
        base = RenderOptions(width=size, height=size)
        gpu = renderer.render(scene, base)
        for name, profile in (("llvmpipe profile", LLVMPIPE),
                              ("depth_interpolation=barycentric", variant(depth_interpolation="barycentric")),
                              ("viewport_transform=exact", variant(viewport_transform="exact"))):
            ref = reference.render(scene, base.with_(profile=profile))
            both = (gpu.triangle_id >= 0) & (ref.triangle_id >= 0)
            d = np.abs(gpu.depth_units.astype(np.int64) - ref.depth_units.astype(np.int64))[both]
            print(f"  bunny {size}², {name:<34} depth bit-equal at {(d == 0).mean():7.2%} of {both.sum()} "
                  f"pixels, max diff {d.max()}")
    p, f = shapes.icosphere(3)
    scene = Scene(meshes=(Mesh(positions=p, faces=f),), lights=(PointLight(),), camera=Camera.look_at(eye=(0.4, 0.3, 3.2)))
    options = RenderOptions(width=200, height=160, shading="flat")
    gpu = renderer.render(scene, options)
    flat = SHADING_MODES["flat"]
    for name, mode in (("geometry stage known (flat)", flat), ("ignored", dataclasses.replace(flat, geometry_stage=False))):
        with SHADING_MODES.replaced(mode):
            ref = reference.render(scene, options.with_(profile=LLVMPIPE))
        both = (gpu.triangle_id >= 0) & (ref.triangle_id >= 0)
        d = np.abs(gpu.depth_units.astype(np.int64) - ref.depth_units.astype(np.int64))[both]
        print(f"  flat icosphere 200×160, {name:<29} depth max diff {d.max()}")


def texture_rules(renderer):
    scene = plane_scene(Texture(image=uv_grid(), filter="trilinear"))
    options = RenderOptions(width=256, height=192, shading="unlit")
    gpu = renderer.render(scene, options)
    for lod in ("exact", "fast_log2"):
        for weights in ("float", "unorm8"):
            ref = reference.render(scene, options.with_(profile=variant(texture_lod=lod, filter_weights=weights)))
            d = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=2)
            print(f"  trilinear plane, texture_lod={lod:<9} filter_weights={weights:<6} "
                  f"{(d == 0).mean():8.3%} of pixels equal, max diff {d.max()}")
    p, f = shapes.icosphere(4)
    mesh = Mesh(positions=p, faces=f, uvs=tx.spherical_uvs(p),
                material=Material(color=(0.8, 0.6, 0.4), normal_map=Texture(image=_bumps(), filter="bilinear"),
                                  ks=0.5, shininess=32))
    scene = Scene(meshes=(mesh,), lights=(PointLight(position=(3, 2, 4)),), camera=Camera.look_at(eye=(0.2, 0.5, 3.0)))
    options = RenderOptions(width=192, height=192, shading="phong")
    gpu = renderer.render(scene, options)
    for weights in ("float", "unorm8"):
        ref = reference.render(scene, options.with_(profile=variant(filter_weights=weights)))
        d = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=2)
        print(f"  bilinear normal map under a highlight, filter_weights={weights:<6} "
              f"{(d == 0).mean():8.3%} of pixels equal, max diff {d.max()}")


def main():
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs")
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")
    vertex_transform(renderer)
    color_rounding(renderer)
    depth_rules(renderer)
    texture_rules(renderer)
    renderer.release()


if __name__ == "__main__":
    main()
