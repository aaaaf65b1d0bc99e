"""The GPU's Whitted tracer (gl/raytrace.py, shaders/raytrace.glsl) against the numpy one
(reference/raytrace.py) on the same BVH (shaderlab.bvh): first-hit triangle ids equal
outside the ambiguous band, depth and colour within bounds derived at each assertion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.gl.probes import ProbeError
from shaderlab.reference import raytrace

from ..test_raytrace import spheres_scene

BAND = 1e-4
"""A primary ray is ambiguous where its hit's smallest barycentric is below this: float32
Möller–Trumbore errs by a few 2⁻²⁴ relative in u and v, amplified by 1/|det| on thin or
grazing triangles; 1e-4 holds that with margin, and marks under 1% of pixels here."""


def primary_band(scene, options) -> np.ndarray:
    """(H, W): pixels whose primary ray passes within BAND of an edge of the hit triangle."""
    ts = raytrace.TracedScene.of(scene)
    origins, directions = raytrace.primary_rays(scene, options)
    hit, _, u, v = raytrace.intersect(ts.bvh, origins, directions)
    near = (hit >= 0) & (np.minimum(np.minimum(u, v), 1 - u - v) < BAND)
    return near.reshape(options.height, options.width)[::-1]


def skip_softpipe(renderer):
    """softpipe: the "ray tracing" probe marks the tracer unavailable (it does not finish
    the probe's 4×4 frame in its budget), and a render refuses with that reason."""
    if renderer.info.renderer.startswith("softpipe"):
        reason = renderer.unavailable("ray tracing")
        assert reason and "did not finish" in reason
        with pytest.raises(ProbeError, match="cannot do this: .*did not finish in"):
            renderer.render(spheres_scene(), raytrace_options(1))
        pytest.skip("softpipe refuses the GPU tracer (the probe's reason, checked above)")


def test_the_tracer_runs_where_its_probe_passes(renderer):
    if renderer.info.renderer.startswith("llvmpipe"):
        assert renderer.unavailable("ray tracing") is None


@pytest.mark.parametrize("max_depth", [1, 3])
def test_the_gpu_tracer_agrees_with_the_reference(renderer, max_depth):
    skip_softpipe(renderer)
    scene = spheres_scene()
    options = raytrace_options(max_depth)
    gpu = renderer.render(scene, options)
    ref = reference.render(scene, options)
    band = primary_band(scene, options)
    hit = ref.triangle_id >= 0
    assert hit.mean() > 0.4 and band.mean() < 0.01
    assert np.array_equal(gpu.triangle_id[~band], ref.triangle_id[~band])
    # depth: window z in float32, a few roundings of values near 1 (1 unit = 2⁻²⁴ each) plus
    # the float32 hit point's error times dz/dt (< 1 here): within 6 units
    same = hit & (gpu.triangle_id == ref.triangle_id)
    assert np.abs(gpu.depth_units[same].astype(np.int64) - ref.depth_units[same]).max() <= 6
    # colour: each level of the ray tree carries weights summing to at most 1, and each
    # term is the same float32 arithmetic as the reference's float64 within half a unit
    # (rounded to unorm8: one unit); so within max_depth + 1 units at every pixel
    diff = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=-1)
    assert diff[~band].max() <= max_depth + 1
    assert (diff[~band] == 0).mean() > 0.99  # measured 99.97% on llvmpipe at depth 2


def raytrace_options(max_depth):
    from ..test_raytrace import OPTIONS

    return OPTIONS.with_(illumination="global", max_depth=max_depth, width=48, height=36, profile="exact")


def test_the_gpu_tracer_refuses_what_it_does_not_trace(renderer):
    from shaderlab.data import BRICK
    from shaderlab.scene import Scene, Texture

    scene = spheres_scene()
    options = raytrace_options(1)
    with pytest.raises(ValueError, match="GPU's ray tracer makes color, depth, triangle_id, not reflected"):
        renderer.render(scene, options.with_(outputs=("color", "reflected")))
    floor = textured(scene.meshes[2], Texture.load(BRICK))
    mirror = textured(scene.meshes[0], Texture.load(BRICK))  # equal, but another Texture: a second one
    with pytest.raises(ValueError, match="'mirror' and 'floor' have different textures: .* one texture per scene"):
        renderer.render(Scene(meshes=(mirror, floor), camera=scene.camera), options)


def textured(mesh, texture):
    """The mesh with `texture` and uvs from its x and z (the floor: 3 repeats across it)."""
    uvs = (mesh.positions[:, [0, 2]] + 3.0) / 2.0
    return mesh.with_(material=dataclasses.replace(mesh.material, texture=texture), uvs=uvs)


@pytest.mark.parametrize("texture_filter", ["nearest", "bilinear", "bicubic", "trilinear"])
def test_the_gpu_tracer_textures_its_hits_as_the_reference(renderer, texture_filter):
    """The floor textured, seen directly, in the mirror and through the glass: each hit's
    texel on level 0 at its interpolated uv, the same texelFetch arithmetic as the
    reference's hit_texels (trilinear at λ = 0 is bilinear on level 0)."""
    from shaderlab.data import BRICK
    from shaderlab.scene import Scene, Texture

    skip_softpipe(renderer)
    plain = spheres_scene()
    mirror, glass, floor = plain.meshes
    floor = textured(floor, Texture.load(BRICK, filter=texture_filter, wrap="repeat"))
    scene = Scene(
        meshes=(mirror, glass, floor), lights=plain.lights, camera=plain.camera, environment=plain.environment
    )
    options = raytrace_options(2)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    band = primary_band(scene, options)
    assert np.array_equal(gpu.triangle_id[~band], ref.triangle_id[~band])
    # the texture shows, in the floor and in the mirror's reflection of it
    untextured = reference.render(plain, options).color.astype(int)
    changed = np.abs(ref.color.astype(int) - untextured).max(axis=-1) > 8
    mesh = np.searchsorted(scene.primitive_offsets, ref.triangle_id, side="right") - 1
    assert changed[mesh == 2].mean() > 0.5 and changed[mesh == 0].mean() > 0.2
    # colour: the bound of the untextured scene (max_depth + 1 units), the texel being the
    # same float32 arithmetic as the reference's float64 within half a unit. Past it only
    # where a hit's float32 uv lands on another texel than the float64 one (a nearest texel
    # at its edge, a bilinear weight across a brick's edge, amplified by refraction): at most
    # 0.2% of the pixels (measured here: none; at most 1 unit, 99.9% equal; the benchmark's
    # glass at 240x180 had one such pixel, at 4 units)
    diff = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=-1)[~band]
    assert (diff > options.max_depth + 1).mean() <= 0.002
    assert (diff == 0).mean() > 0.99


def test_compare_judges_traced_depth_by_its_derived_bound(renderer):
    """The traced reference carries comparison.traced_depth_bound per pixel, so the one policy
    (shaderlab compare, the plugin) passes the GPU's tracer on the demo scene, where a bound
    of one unit failed it (the GPU's depth was 10 units off at a glass silhouette); the bound
    stays tight enough that the depth of a ray pushed a little along itself fails."""
    from shaderlab.comparison import policy_bounds
    from shaderlab.io.scenefile import demo_scene

    skip_softpipe(renderer)
    scene, options = demo_scene(1.6)
    options = options.with_(illumination="global", max_depth=2, width=160, height=100)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    hit = ref.triangle_id >= 0
    assert (ref.depth_bound[~hit] == 0).all() and (ref.depth_bound[hit] >= 1).all()
    # measured: median 10 units, at most 77 (grazing hits); the GPU within 0.32 of it
    assert np.median(ref.depth_bound[hit]) <= 16
    same = hit & (gpu.triangle_id == ref.triangle_id)
    diff = np.abs(gpu.depth_units.astype(np.int64) - ref.depth_units)
    assert (diff[same] <= 0.6 * ref.depth_bound[same]).all()
    report = policy_bounds(scene, options, ref).compare(gpu, ref)
    assert report.passed, report.summary()
    # a depth 24 units off at every hit (1.4e-6 of the range) is beyond the bound at most of them
    shifted = dataclasses.replace(gpu, depth=np.where(hit, gpu.depth + np.float32(24 * 2.0**-24), gpu.depth))
    failed = policy_bounds(scene, options, ref).compare(shifted, ref)
    assert not failed.passed and failed.first_failure == "depth", failed.summary()
