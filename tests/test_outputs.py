"""Outputs on request (registry.OUTPUTS, RenderOptions.outputs): a render makes what it was
asked for and nothing else, on both sides, and every output it makes is bit-equal to the
same output of a render that made them all; Frames without some outputs are compared,
saved and resolved as far as they allow, and say what they lack."""

from __future__ import annotations

import ctypes
import dataclasses

import moderngl
import numpy as np
import pytest

from shaderlab import conventions, gl, reference, shapes
from shaderlab import transforms as T
from shaderlab.comparison import compare
from shaderlab.data import BUNNY
from shaderlab.derived import resolve_ssaa
from shaderlab.gl import passes
from shaderlab.gl.context import gl_function
from shaderlab.gl.resources import FramebufferCalls, Target
from shaderlab.registry import OUTPUTS, SHADING_MODES, outputs_of
from shaderlab.scene import (
    DEFAULT_OUTPUTS,
    Camera,
    DirectionalLight,
    Frame,
    Material,
    Mesh,
    PointLight,
    RenderOptions,
    Scene,
    SpotLight,
)

LOCAL = outputs_of("local")
"""The outputs the rasterizers make (the tracer's components: tests/test_raytrace.py)."""
SUBSETS = sorted(
    {
        tuple(n for n in LOCAL if n in chosen)
        for chosen in [{n} for n in LOCAL] + [set(LOCAL) - {n} for n in LOCAL] + [set(LOCAL)]
    },
    key=lambda s: (len(s), s),
)
"""Each output alone, all but each one, and all of them: every subset while there are three
outputs, and a number that grows linearly (not 2^n) as G-buffer outputs are added."""


@pytest.fixture(scope="module")
def scene():
    """The bunny on a plane under a spot, a point and a directional light: every light
    kind, so the specialised lighting covers each branch."""
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.72, 0.55), ks=0.4), model=T.scale(0.1))
    p, f = shapes.grid(1, 1, 3.0)
    ground = Mesh(positions=p, faces=f, model=T.rotate_x(-90), material=Material(color=(0.6, 0.6, 0.6)))
    lights = (
        SpotLight(position=(1.0, 2.0, 1.0), direction=(-0.5, -1.0, -0.5), outer_angle=35.0),
        PointLight(position=(0.8, 1.4, 0.6), intensity=0.6),
        DirectionalLight(direction=(-0.5, -1.0, -0.3)),
    )
    return Scene(
        meshes=(bunny, ground),
        lights=lights,
        camera=Camera.look_at(eye=(0.3, 1.4, 2.6), target=(0, 0.3, 0), aspect=1.5),
    )


def options_for(renderer, **changes):
    return RenderOptions(**{"width": 96, "height": 64, "shading": "phong", "profile": renderer.profile, **changes})


# --- the vocabulary ----------------------------------------------------------------------------


def test_every_output_is_a_frame_field_and_the_default_makes_the_three():
    fields = {f.name for f in dataclasses.fields(Frame)}
    assert set(OUTPUTS) <= fields and fields - set(OUTPUTS) == {"ambiguous", "lost", "depth_bound", "depth_clear"}
    assert RenderOptions().outputs == DEFAULT_OUTPUTS == ("color", "depth", "triangle_id")
    for output in OUTPUTS.values():
        assert output.ssaa in ("mean", "centre") and output.read[1] in ("f1", "f4", "i4", "u4")


def test_every_shading_program_writes_each_output_at_its_location_under_its_define():
    """An output a fragment shader writes (Output.location) is declared by every shading
    mode's own program (its includes expanded: they share include/outputs.glsl) as
    `layout(location = N) out` inside `#if defined DEFINE`: a new output record without its
    GLSL fails here, naming the file."""
    import re

    from shaderlab.gl.programs import Source, active_lines, program_path

    for mode in SHADING_MODES.values():
        text = Source(program_path(mode.program), "FRAGMENT_SHADER", {}).text
        for output in OUTPUTS.values():
            if output.location is None:
                continue
            pattern = rf"layout\(location = {output.location}\) out \w+ \w+;"
            assert re.search(pattern, text), f"{mode.program}: no `layout(location = {output.location}) out`"
            for defines, present in (({output.define: 1}, True), ({}, False)):
                lines = "\n".join(active_lines("\n".join(f"#define {k} {v}" for k, v in defines.items()) + "\n" + text))
                assert bool(re.search(pattern, lines)) == present, (mode.program, output.name, defines)
    assert len({o.location for o in OUTPUTS.values() if o.location is not None}) == sum(
        o.location is not None for o in OUTPUTS.values()
    )  # one location per output
    assert len({o.define for o in OUTPUTS.values() if o.define}) == sum(bool(o.define) for o in OUTPUTS.values())


def test_outputs_are_checked_with_the_known_names():
    assert RenderOptions(outputs="depth").outputs == ("depth",)  # one name is one output
    assert RenderOptions(outputs=["depth", "color"]).outputs == ("depth", "color")
    with pytest.raises(
        ValueError,
        match="RenderOptions.outputs must be one of color, depth, triangle_id, "
        "position, normal, uv, barycentrics, mesh_id, direct, reflected, transmitted; got 'normals'",
    ):
        RenderOptions(outputs=("color", "normals"))
    with pytest.raises(ValueError, match="RenderOptions.outputs is empty"):
        RenderOptions(outputs=())
    with pytest.raises(ValueError, match="names an output twice"):
        RenderOptions(outputs=("depth", "depth"))
    with pytest.raises(ValueError, match="must be names of outputs"):
        RenderOptions(outputs=3)


# --- both renderers make exactly what was asked ------------------------------------------------


def test_the_reference_makes_what_was_asked_and_shades_only_for_colour(renderer, scene):
    options = options_for(renderer, width=48, height=32)
    full = reference.render(scene, options.with_(outputs=LOCAL))
    for subset in SUBSETS:
        frame = reference.render(scene, options.with_(outputs=subset))
        assert frame.outputs == tuple(n for n in OUTPUTS if n in subset)
        for name in LOCAL:
            value = getattr(frame, name)
            assert (value is None) == (name not in subset)
            if value is not None:
                assert value.dtype == getattr(full, name).dtype
                assert np.array_equal(value, getattr(full, name), equal_nan=value.dtype.kind == "f")
        assert np.array_equal(frame.ambiguous, full.ambiguous) and np.array_equal(frame.lost, full.lost)

    def refuse(surface):
        raise AssertionError("shaded without colour being asked for")

    with SHADING_MODES.replaced(dataclasses.replace(SHADING_MODES["phong"], shade=refuse)):
        reference.render(scene, options.with_(outputs=("depth", "triangle_id")))
        with pytest.raises(AssertionError, match="shaded without colour"):
            reference.render(scene, options.with_(outputs=("color",)))


@pytest.mark.parametrize("shadows", [False, True], ids=["lit", "shadowed"])
def test_the_gpu_makes_what_was_asked_bit_equal_to_the_full_render(renderer, scene, shadows):
    options = options_for(renderer, shadows=shadows, shadow_resolution=256, shadow_filter="pcf")
    full = renderer.render(scene, options.with_(outputs=LOCAL))
    for subset in SUBSETS:
        frame = renderer.render(scene, options.with_(outputs=subset))
        assert frame.outputs == tuple(n for n in OUTPUTS if n in subset)
        for name in subset:
            value, expected = getattr(frame, name), getattr(full, name)
            assert value.dtype == expected.dtype and value.shape == expected.shape
            assert value.flags.c_contiguous and value.flags.writeable
            assert np.array_equal(value.view(np.uint8), expected.view(np.uint8)), (subset, name)
        # the target holds an attachment for each asked-for output a shader writes, nothing else
        target = renderer.targets.targets[
            ("frame", 96, 64, tuple(n for n in OUTPUTS if n in subset and OUTPUTS[n].location is not None))
        ]
        assert set(target.attachments) == {n for n in subset if OUTPUTS[n].location is not None}
    assert full.triangle_id.min() == -1 and (full.triangle_id >= 0).mean() > 0.5


def test_outputs_not_asked_for_are_not_computed_nor_read(renderer, scene, monkeypatch):
    options = options_for(renderer, outputs=("color",))
    reads = []
    original = moderngl.Framebuffer.read_into
    monkeypatch.setattr(
        moderngl.Framebuffer,
        "read_into",
        lambda self, *a, **k: reads.append(k.get("attachment", 0)) or original(self, *a, **k),
    )
    renderer.render(scene, options.with_(shadows=True, shadow_resolution=128))
    assert reads == [0]  # the colour alone; never the shadow map, never the depth
    reads.clear()
    renderer.render(scene, options.with_(outputs=("depth", "triangle_id")))
    assert reads == [-1, 0]  # depth, then the ids: the target's only colour attachment
    lighting = passes.lighting_defines(scene, options)
    with renderer.ctx:

        def uniforms(outputs):
            program = renderer.program("phong", {**passes.output_defines(outputs), **lighting})
            return {name for name in program if type(program[name]).__name__ == "Uniform"}

        assert "triangle_offset" not in uniforms(("color",))  # no id computed
        assert "triangle_offset" in uniforms(("color", "triangle_id"))
        assert uniforms(("depth",)) == {"mvp"}  # no lighting, no id: depth alone
        assert uniforms(("depth", "triangle_id")) == {"mvp", "triangle_offset"}


def test_msaa_renders_only_what_its_outputs_need(renderer, scene, monkeypatch):
    options = options_for(renderer, msaa=4)
    if renderer.unavailable("msaa"):  # softpipe: GL_MAX_SAMPLES 1; refused whatever the outputs, nothing drawn
        from shaderlab.gl.probes import ProbeError

        monkeypatch.setattr(renderer.targets, "frame", lambda *a: pytest.fail("a target was made"))
        for subset in SUBSETS:
            with pytest.raises(ProbeError, match=r"cannot do this: multisampled colour .*GL_MAX_SAMPLES"):
                renderer.render(scene, options.with_(outputs=subset))
        return
    full = renderer.render(scene, options)
    made = []
    for kind in ("frame", "multisampled"):
        original = getattr(renderer.targets, kind)
        monkeypatch.setattr(renderer.targets, kind, lambda *a, _o=original, _k=kind: made.append(_k) or _o(*a))
    color = renderer.render(scene, options.with_(outputs=("color",)))
    assert made == ["multisampled"] and np.array_equal(color.color, full.color) and color.depth is None
    made.clear()
    depth = renderer.render(scene, options.with_(outputs=("depth",)))
    assert made == ["frame"] and np.array_equal(depth.depth, full.depth) and depth.color is None


def test_rows_come_out_the_same_without_pack_invert(renderer, scene):
    """GL_MESA_pack_invert reads rows top first; a driver without it gets the rows flipped
    after the read: the same frame."""
    options = options_for(renderer)
    frame = renderer.render(scene, options)
    calls = renderer.targets.gl
    assert calls.pack_invert  # Mesa has it: llvmpipe and softpipe, EGL and OSMesa
    calls.pack_invert = False
    try:
        flipped = renderer.render(scene, options)
    finally:
        calls.pack_invert = True
    for name in DEFAULT_OUTPUTS:
        assert np.array_equal(getattr(flipped, name), getattr(frame, name))
    assert frame.triangle_id[-1].max() >= 0 > frame.triangle_id[0].min()  # the ground at the bottom, sky on top


def test_depth_read_as_float_is_exact_for_every_24_bit_value(renderer):
    """Frames read depth as GL_FLOAT; the Frame promises the stored 24-bit value d as
    d / (2^24 − 1) in float32. All 2^24 values, stored through a 4096² depth texture."""
    N = 4096
    with renderer.ctx:
        ctx = renderer.ctx
        texture = ctx.depth_texture((N, N))
        z = np.arange(N * N, dtype=np.uint32)
        unorm32 = (z << 8) | 0x80  # the 24-bit value z as a 32-bit unorm, rounding to z
        texture.use(0)
        gl_function(
            ctx, "glTexSubImage2D", [ctypes.c_uint] + [ctypes.c_int] * 5 + [ctypes.c_uint] * 2 + [ctypes.c_void_p]
        )(0x0DE1, 0, 0, 0, N, N, 0x1902, 0x1405, unorm32.ctypes.data)  # GL_DEPTH_COMPONENT, GL_UNSIGNED_INT
        fbo = ctx.framebuffer(depth_attachment=texture)
        try:
            target = Target(fbo, {}, None, (), FramebufferCalls(ctx))
            depth = target.read(("depth",), N, N)["depth"][::-1].ravel()  # back to texel order
            stored = np.empty((N, N), np.uint32)
            fbo.read_into(stored, attachment=-1, dtype="u4")
        finally:
            fbo.release()
            texture.release()
    assert np.array_equal(stored.ravel() >> 8, z)  # every value is there
    expected = (z / np.float32(conventions.DEPTH_MAX)).astype(np.float32)  # the Frame's definition
    assert np.array_equal(depth.view(np.uint32), expected.view(np.uint32))


@pytest.mark.parametrize("convention", conventions.DEPTH_CONVENTIONS.names())
def test_depth_without_ids_gives_the_coverage_under_each_depth_convention(renderer, scene, convention):
    """Without ids, coverage comes from depth: every pixel whose depth is not the
    convention's cleared one (1.0 standard, 0.0 reversed). Both sides say so, and compare
    pairs a depth-only GPU frame with the reference on coverage and depth."""
    options = options_for(renderer, depth_convention=convention, shading="unlit")
    full = renderer.render(scene, options)
    ref = reference.render(scene, options.with_(outputs=("depth",)))
    gpu = renderer.render(scene, options.with_(outputs=("depth",)))
    clear = conventions.DEPTH_CONVENTIONS[convention].clear
    assert gpu.depth_clear == ref.depth_clear == clear
    assert np.array_equal(gpu.covered, full.triangle_id >= 0) and gpu.covered.mean() > 0.5
    assert ref.depth_bound is not None or renderer.profile.depth_bound != "derived"
    report = compare(gpu, ref)
    assert report.unchecked == ("triangle_id", "color", "bias") and report.depth_compared > 0.5 * gpu.depth.size
    assert report.coverage_mismatch == 0 and report.depth_over_tolerance == 0, report.summary()
    assert np.array_equal(resolve_ssaa(gpu, 1).covered, gpu.covered)


def test_the_pass_through_geometry_stage_comes_only_with_ids(renderer, scene, monkeypatch):
    """Where the driver needs a geometry stage to write gl_PrimitiveID (softpipe's probe;
    forced here), only programs that compute ids get it: a render without ids reads no
    gl_PrimitiveID and runs vertex and fragment stages alone, with the same bits."""
    from shaderlab.gl import programs

    made = []
    original = programs.passthrough_geometry_stage
    monkeypatch.setattr(programs, "passthrough_geometry_stage", lambda *a: made.append(a) or original(*a))
    forced = gl.Renderer(backend=renderer.info.backend)
    try:
        with forced.ctx:
            forced.programs.release()
        forced.programs.geometry_passthrough = True
        made.clear()
        options = options_for(renderer, shading="phong")
        with_ids = forced.render(scene, options)
        assert len(made) == 1 and np.array_equal(with_ids.triangle_id, renderer.render(scene, options).triangle_id)
        made.clear()
        without = forced.render(scene, options.with_(outputs=("color", "depth")))
        assert made == [] and np.array_equal(without.color, with_ids.color)
    finally:
        forced.release()


# --- the specialised programs --------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"specular": "blinn-phong", "color_space": "srgb"},
        {"shadows": True, "shadow_filter": "pcf", "shadow_pcf_size": 5},
        {"shading": "gouraud"},
        {"shading": "flat"},
    ],
    ids=["phong", "blinn-srgb", "shadowed", "gouraud", "flat"],
)
def test_programs_compiled_for_the_frame_give_the_same_bits_as_the_uniform_driven_ones(renderer, scene, changes):
    """Our programs get the frame's lights, specular model, colour space and shadow layout
    as defines; a replacement program (here: our own files, given as replacements) reads
    the same from uniforms. The arithmetic is the same: so is every bit."""
    options = options_for(renderer, shadow_resolution=256, **changes)
    generic = gl.Renderer(backend=renderer.info.backend, programs={options.shading: options.shading})
    try:
        a, b = renderer.render(scene, options), generic.render(scene, options)
    finally:
        generic.release()
    assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)
    assert passes.lighting_defines(scene, options)["LIGHT_KINDS"] == "2, 0, 1"


# --- frames without some outputs ---------------------------------------------------------------


def _frames():
    """A GPU-like and a reference-like frame, 4×3, one triangle covering the left half."""
    ids = np.full((3, 4), -1, np.int32)
    ids[:, :2] = 7
    depth = np.where(ids >= 0, np.float32(0.5), np.float32(1.0)).astype(np.float32)
    color = np.zeros((3, 4, 4), np.uint8)
    color[ids >= 0] = (200, 100, 50, 255)
    ref = Frame(
        color=color, depth=depth, triangle_id=ids, ambiguous=np.zeros((3, 4), bool), lost=np.zeros((3, 4), bool)
    )
    return Frame(color=color.copy(), depth=depth.copy(), triangle_id=ids.copy()), ref


def test_compare_checks_what_both_frames_hold_and_says_what_it_could_not():
    gpu, ref = _frames()
    colour_only = compare(Frame(color=gpu.color), ref)
    assert colour_only.passed and colour_only.unchecked == ("coverage", "triangle_id", "depth")
    summary = colour_only.summary()
    assert "coverage: not checked (GPU frame has no triangle_id or depth)" in summary
    assert "depth: not checked (GPU frame has no depth)" in summary
    assert summary.endswith("PASSED (checked: color, bias; not checked: coverage, triangle_id, depth)")

    # coverage from depth alone, and a depth fault found without ids
    moved = gpu.depth.copy()
    moved[0, 0] = np.float32(0.6)
    report = compare(Frame(depth=moved), ref)
    assert report.unchecked == ("triangle_id", "color", "bias") and report.first_failure == "depth"
    assert report.depth_over_tolerance == 1 and report.depth_compared == 6
    grown = gpu.depth.copy()
    grown[0, 2] = np.float32(0.5)
    assert compare(Frame(depth=grown), ref).first_failure == "coverage"
    wrong_id = gpu.triangle_id.copy()
    wrong_id[1, 1] = 3
    assert compare(Frame(triangle_id=wrong_id), ref).first_failure == "triangle_id"
    assert compare(*_frames()).unchecked == () and compare(*_frames()).summary().endswith("\nPASSED")

    with pytest.raises(ValueError, match="nothing to compare: the GPU frame holds color, the reference depth"):
        compare(Frame(color=gpu.color), Frame(depth=ref.depth))
    # images of a comparison without colour: depth in grey
    images = compare(Frame(depth=moved), ref).diff_image()
    assert images.shape == (3, 4, 3) and tuple(images[0, 0]) == (255, 255, 0)  # the depth mismatch


def test_a_frame_says_what_it_lacks(tmp_path):
    gpu, _ = _frames()
    depth_only = Frame(depth=gpu.depth)
    assert depth_only.outputs == ("depth",) and depth_only.shape == (3, 4)
    assert np.array_equal(depth_only.covered, gpu.triangle_id >= 0)  # drawn: depth < 1
    with pytest.raises(
        ValueError,
        match=r"this frame has no color \(its outputs: depth\); render with "
        r"RenderOptions\(outputs=\(\.\.\., 'color'\)\)",
    ):
        depth_only.save(tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(ValueError, match="neither triangle_id nor depth"):
        Frame(color=gpu.color).covered
    with pytest.raises(ValueError, match="no depth"):
        Frame(color=gpu.color).depth_units
    from shaderlab.testing.imagediff import as_image

    with pytest.raises(ValueError, match="the Frame has no color .* 'color' in RenderOptions.outputs"):
        as_image(depth_only)
    assert as_image(gpu).shape == (3, 4, 4)


def test_ssaa_resolves_the_outputs_a_frame_holds():
    rng = np.random.default_rng(1)
    big = Frame(
        color=rng.integers(0, 256, (6, 8, 4), dtype=np.uint8),
        depth=rng.random((6, 8), np.float32),
        triangle_id=rng.integers(-1, 9, (6, 8), dtype=np.int32),
        **{
            n: rng.random((6, 8) + OUTPUTS[n].shape).astype(OUTPUTS[n].dtype)
            for n in OUTPUTS
            if n not in ("color", "depth", "triangle_id")
        },
    )
    full = resolve_ssaa(big, 2)
    for name in OUTPUTS:
        part = resolve_ssaa(dataclasses.replace(big, **{n: None for n in OUTPUTS if n != name}), 2)
        assert part.outputs == (name,) and np.array_equal(getattr(part, name), getattr(full, name))
        if OUTPUTS[name].ssaa == "centre":  # the G-buffer's too: nothing blends across a silhouette
            assert np.array_equal(getattr(full, name), getattr(big, name)[1::2, 1::2])
    assert np.array_equal(full.depth, big.depth[1::2, 1::2]) and full.color.dtype == np.uint8


def test_the_command_line_asks_for_colour_and_ids_only(tmp_path, monkeypatch, capsys):
    from shaderlab.cli import main as cli

    asked = []
    original = gl.Renderer.render

    def render(self, s, o=None):  # the CLI's frame (32×24), not the probes of a Renderer new to this process
        if (o.width, o.height) == (32, 24):
            asked.append(o.outputs)
        return original(self, s, o)

    monkeypatch.setattr(gl.Renderer, "render", render)
    assert cli.main(["render", str(BUNNY), "-o", str(tmp_path / "b.png"), "--size", "32x24"]) == 0
    assert asked == [("color", "triangle_id")] and (tmp_path / "b.png").exists()  # the PNG, the pixels covered
    assert "pixels covered" in capsys.readouterr().out
