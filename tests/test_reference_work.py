"""The reference does only what it is asked (issue 25, item 2), and its batches change no
bit: every output a render asks for equals the same output of a render that asked for all
of them (tests/test_outputs.py checks that per subset); here, the work an output alone
needs (shading inputs, shadow maps, ids over the whole frame) is not done when nobody
asks for that output, and the batch sizes that bound the memory (render.SHADE_BATCH,
raster.BATCH and MAX_CANDIDATES) leave every output bit-identical. No GL: CPU only."""

from __future__ import annotations

import dataclasses
import importlib
from types import SimpleNamespace

import numpy as np
import pytest

from shaderlab import conventions, reference
from shaderlab.io.scenefile import demo_scene
from shaderlab.reference import pipeline, raster, shadow
from shaderlab.registry import OUTPUTS, outputs_of
from shaderlab.scene import PointLight, RenderOptions, SpotLight

render_module = importlib.import_module("shaderlab.reference.render")  # `reference.render` is the function

ALL = outputs_of("local")  # every output the rasterizer makes (the tracer's components are not)


@pytest.fixture(scope="module")
def scene_options():
    """The demo scene (a trilinear-textured ground, the bunny, a cube, a sphere) with a spot
    light added, the cube shaded Gouraud (a mesh with its own mode), at 72×45 with shadows:
    every input a Surface computes is read somewhere."""
    scene, options = demo_scene()
    meshes = list(scene.meshes)
    meshes[2] = dataclasses.replace(meshes[2], shading="gouraud")
    spot = SpotLight(position=(0.5, 2.0, 1.0), direction=(-0.3, -1.0, -0.4), outer_angle=40.0)
    scene = dataclasses.replace(scene, meshes=tuple(meshes), lights=scene.lights + (spot,))
    return scene, options.with_(width=72, height=45, shadows=True, shadow_resolution=64)


def raising(what):
    def refuse(*args, **kwargs):
        raise AssertionError(f"{what} without an output that needs it")

    return refuse


@pytest.mark.parametrize("outputs", [("depth",), ("triangle_id",), ("depth", "triangle_id")])
def test_without_colour_or_a_gbuffer_output_nothing_is_shaded_nor_lit(scene_options, monkeypatch, outputs):
    """Depth and ids come from the z-buffer: no world geometry, no light arrays, no shadow
    map, no shading function is touched."""
    scene, options = scene_options
    monkeypatch.setattr(render_module.WorldGeometry, "of", raising("world geometry built"))
    monkeypatch.setattr(render_module, "shade", raising("shaded"))
    monkeypatch.setattr(shadow, "render_shadow_map", raising("shadow map rendered"))
    monkeypatch.setattr(render_module.derived.LightArrays, "from_lights", raising("lights prepared"))
    frame = reference.render(scene, options.with_(outputs=outputs))
    assert all((getattr(frame, n) is None) == (n not in outputs) for n in OUTPUTS)
    with pytest.raises(AssertionError, match="without an output that needs it"):  # the guard is live
        reference.render(scene, options.with_(outputs=("color",)))


@pytest.mark.parametrize("outputs", [("color", "depth"), ("depth",), ("color",), ("normal", "uv")])
def test_without_ids_no_frame_of_ids_is_made(scene_options, monkeypatch, outputs):
    """The frame-sized int64 ids (Rasterized.visible_triangle) are made only for the
    triangle_id output; colour reads the ids of the visible pixels alone, depth none."""
    scene, options = scene_options
    monkeypatch.setattr(pipeline.Rasterized, "visible_triangle", raising("a frame of ids made"))
    frame = reference.render(scene, options.with_(outputs=outputs))
    assert frame.triangle_id is None
    if "depth" in outputs:  # depth alone reads no id at all
        monkeypatch.setattr(pipeline.Rasterized, "source_of", raising("ids looked up"))
        reference.render(scene, options.with_(outputs=("depth",)))


def test_fewer_outputs_are_bit_identical_and_the_rest_none(scene_options):
    """The issue's rows: colour and depth, depth only, ids only, against all of them."""
    scene, options = scene_options
    full = reference.render(scene, options.with_(outputs=ALL))
    for outputs in [("color", "depth"), ("depth",), ("triangle_id",), ("color",)]:
        frame = reference.render(scene, options.with_(outputs=outputs))
        for name in OUTPUTS:
            value = getattr(frame, name)
            assert (value is None) == (name not in outputs), (outputs, name)
            if value is not None:
                assert value.dtype == getattr(full, name).dtype
                assert np.array_equal(value, getattr(full, name), equal_nan=True), (outputs, name)
        for name in ("ambiguous", "lost"):
            assert np.array_equal(getattr(frame, name), getattr(full, name)), (outputs, name)
        assert (frame.depth_bound is None) == ("depth" not in outputs)


def test_batch_sizes_change_no_bit_and_shadow_maps_are_rendered_once(scene_options, monkeypatch):
    """Shading 7 pixels at a time and rasterizing in batches of 50 fragments (tiles of 64
    candidates) gives every output, the ambiguity and the depth bound bit for bit as the
    default batches do; each light's shadow map is rendered once per frame however many
    batches read it."""
    scene, options = scene_options
    options = options.with_(outputs=ALL)
    default = reference.render(scene, options)
    drawn = []
    render_shadow_map = shadow.render_shadow_map

    def counted(scene, light, options):
        drawn.append(light)
        return render_shadow_map(scene, light, options)

    monkeypatch.setattr(shadow, "render_shadow_map", counted)
    monkeypatch.setattr(render_module, "SHADE_BATCH", 7)
    monkeypatch.setattr(raster, "BATCH", 50)
    monkeypatch.setattr(raster, "MAX_CANDIDATES", 64)
    small = reference.render(scene, options)
    assert len(drawn) == len(scene.lights) and len(set(map(id, drawn))) == len(scene.lights)
    assert sum(isinstance(light, PointLight) for light in scene.lights) >= 1  # a six-face map among them
    for name in ALL + ("ambiguous", "lost", "depth_bound"):
        assert np.array_equal(getattr(small, name), getattr(default, name), equal_nan=True), name
    # not trivially equal: something drawn, and edges inside and between meshes marked ambiguous
    assert (default.triangle_id >= 0).mean() > 0.5 and 0 < default.ambiguous.mean() < 0.5


def test_depth_in_float32_is_the_float64_quotient_rounded_for_every_24_bit_value():
    """depth_output divides in float32: for each of the 2^24 stored depths, the value the
    float64 quotient rounds to (double rounding is harmless for a quotient of 24-bit
    integers, 53 >= 2·24 + 2), under both depth conventions' key orders."""
    units = np.arange(1 << 24, dtype=np.int64)
    expected = (units / conventions.DEPTH_MAX).astype(np.float32)
    for reversed_ in (False, True):
        keys = (conventions.DEPTH_MAX - units if reversed_ else units) << raster.ORDER_BITS
        zbuffer = raster.DepthBuffer(keys, reversed_)
        depth = render_module.depth_output(SimpleNamespace(rasterized=SimpleNamespace(zbuffer=zbuffer)))
        assert depth.dtype == np.float32 and np.array_equal(depth, expected), reversed_


def test_batches_change_no_bit_under_an_environment(monkeypatch):
    """A mirror and a glass sphere before a mipmapped cube map (the skybox behind them):
    the environment's terms, their quad differences and the lookups' ambiguity come out of
    97-pixel batches bit for bit as out of the default ones."""
    from .parity.test_environment_parity import spheres_scene

    scene = spheres_scene("trilinear")
    options = RenderOptions(width=80, height=60, shading="phong")
    default = reference.render(scene, options)
    monkeypatch.setattr(render_module, "SHADE_BATCH", 97)
    small = reference.render(scene, options)
    for name in ("color", "depth", "triangle_id", "ambiguous", "lost", "depth_bound"):
        assert np.array_equal(getattr(small, name), getattr(default, name)), name
    assert default.ambiguous.any() and (default.triangle_id >= 0).mean() > 0.2
