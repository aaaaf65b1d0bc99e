"""The capability probes' analytic expectations (gl/probes.py), without a GPU: each agrees
with the reference twin on its scene (tests may import both twins; the probes may not),
and each judge passes the frame a working driver gives and fails deliberately wrong ones,
the driver bugs the probes are there to catch. The probes' outcomes on the live driver
are pinned in tests/parity/test_probe_outcomes.py."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.comparison import output_bound
from shaderlab.conventions import DEPTH_MAX, to_unorm8
from shaderlab.gl import passes, probes
from shaderlab.gl.probes import SIZE, SPLIT_SIZE, Capabilities
from shaderlab.reference import shadow
from shaderlab.registry import OUTPUTS, SHADING_MODES, TEXTURE_FILTERS
from shaderlab.scene import Frame, Material, RenderOptions, Texture

SUBPIXEL_BITS = (8, 4)  # llvmpipe's, softpipe's


def options(**changes) -> RenderOptions:
    return RenderOptions(**{"width": SPLIT_SIZE, "height": SPLIT_SIZE, "profile": "exact", **changes})


@pytest.fixture(scope="module", params=SUBPIXEL_BITS, ids=lambda b: f"{b}-bit")
def expected(request):
    return probes.split_expectation(request.param)


def split_frame(e: probes.SplitExpectation, **changes) -> Frame:
    """The split scene's frame as a working driver draws it: every output exactly as expected,
    depth stored as the nearest 24-bit integer."""
    depth = (np.rint(e.depth * DEPTH_MAX) / DEPTH_MAX).astype(np.float32)
    fields = dict(
        color=e.color.copy(),
        depth=depth,
        triangle_id=e.triangle_id.astype(np.int32),
        mesh_id=e.mesh_id.astype(np.int32),
        **{name: value.astype(np.float32) for name, value in e.outputs.items()},
    )
    fields.update(changes)
    return Frame(**fields)


# --- The split scene: ids, depth, float outputs, MSAA ----------------------------------------------


def test_the_split_scene_is_judged_on_every_triangle_and_the_background(expected):
    judged = expected.judged
    counts = {int(i): int(((expected.triangle_id == i) & judged).sum()) for i in (-1, 1, 2, 3)}
    assert min(counts.values()) >= 30, counts
    # B is judged where C lies behind it: without the depth test, C (drawn last) would show there
    window = probes.window_triangles(probes.split_scene(), SPLIT_SIZE, SPLIT_SIZE)[0]
    x, y = probes.pixel_centres(SPLIT_SIZE, SPLIT_SIZE)
    under_b = probes.visible(window[3:4], x, y).index.reshape(x.shape) == 0
    assert (judged & (expected.triangle_id == 2) & under_b).sum() >= 10


def test_the_split_expectation_is_the_reference_twins_frame(expected):
    names = ("color", "depth", "triangle_id") + probes.FLOAT_OUTPUTS + ("mesh_id",)
    for mode in SHADING_MODES:
        ref = reference.render(probes.split_scene(), options(shading=mode, outputs=names))
        judged, shown = expected.judged, expected.judged & (expected.triangle_id >= 0)
        assert np.array_equal(ref.triangle_id[judged], expected.triangle_id[judged]), mode
        assert np.array_equal(ref.mesh_id[judged], expected.mesh_id[judged]), mode
        units = ref.depth_units.astype(np.int64) - np.rint(expected.depth * DEPTH_MAX)
        assert (np.abs(units[shown]) <= expected.depth_bound[shown]).all(), mode
        for name in probes.FLOAT_OUTPUTS:
            bound = output_bound(name, expected.outputs[name], shown)
            assert np.abs(getattr(ref, name)[shown] - expected.outputs[name][shown]).max() <= bound, (mode, name)
        if mode == "unlit":
            assert np.array_equal(ref.color[judged], expected.color[judged])


def test_the_split_judges_pass_the_frame_a_working_driver_draws(expected):
    frame = split_frame(expected)
    assert probes.judge_ids(frame, expected) is None
    assert probes.judge_depth(frame, expected) is None
    assert probes.judge_float_outputs(frame, expected, probes.FLOAT_OUTPUTS) is None
    truncated = split_frame(expected, depth=(np.floor(expected.depth * DEPTH_MAX) / DEPTH_MAX).astype(np.float32))
    assert probes.judge_depth(truncated, expected) is None  # the other legal rounding


def test_judge_ids_fails_swapped_dropped_and_misnumbered_ids_and_a_lost_depth_test(expected):
    ids = expected.triangle_id
    swapped = np.select([ids == 1, ids == 2], [2, 1], ids)
    assert "in triangle id" in probes.judge_ids(split_frame(expected, triangle_id=swapped), expected)
    nothing = np.full_like(ids, -1)
    assert probes.judge_ids(split_frame(expected, triangle_id=nothing), expected) == "nothing was drawn"
    primitive_id_zero = np.select([ids == 1, ids == 3], [0, 2], ids)  # gl_PrimitiveID always 0
    assert probes.judge_ids(split_frame(expected, triangle_id=primitive_id_zero), expected)
    no_offset = np.where(ids >= 2, ids - 2, ids)  # triangle_offset ignored
    assert probes.judge_ids(split_frame(expected, triangle_id=no_offset), expected)
    window = probes.window_triangles(probes.split_scene(), SPLIT_SIZE, SPLIT_SIZE)[0]
    x, y = probes.pixel_centres(SPLIT_SIZE, SPLIT_SIZE)
    last_drawn = probes.visible(window[3:4], x, y).index.reshape(x.shape) == 0  # no depth test: C covers B
    assert probes.judge_ids(split_frame(expected, triangle_id=np.where(last_drawn, 3, ids)), expected)
    shifted = np.roll(ids, 3, axis=1)  # drawn 3 pixels off
    assert "differ in coverage" in probes.judge_ids(split_frame(expected, triangle_id=shifted), expected)


def test_judge_depth_fails_two_units_off_fewer_bits_and_an_uncleared_buffer(expected):
    frame = split_frame(expected)
    off = np.where(expected.triangle_id >= 0, frame.depth + np.float32(2 / DEPTH_MAX), frame.depth)
    assert "beyond the bound" in probes.judge_depth(split_frame(expected, depth=off.astype(np.float32)), expected)
    sixteen = (np.rint(expected.depth * 0xFFFF) / 0xFFFF).astype(np.float32)
    assert "beyond the bound" in probes.judge_depth(split_frame(expected, depth=sixteen), expected)
    uncleared = np.where(expected.triangle_id < 0, np.float32(0.5), frame.depth).astype(np.float32)
    assert "not 1.0" in probes.judge_depth(split_frame(expected, depth=uncleared), expected)


def test_judge_float_outputs_fails_one_hundredth_off_a_missing_clear_and_a_wrong_attribute(expected):
    names = probes.FLOAT_OUTPUTS
    shown = expected.judged & (expected.triangle_id >= 0)
    r, c = np.argwhere(shown)[len(np.argwhere(shown)) // 2]
    for name in names:
        value = expected.outputs[name].astype(np.float32).copy()
        value[r, c, 0] += 1e-2
        failure = probes.judge_float_outputs(split_frame(expected, **{name: value}), expected, names)
        assert failure and failure.startswith(name), name
        uncleared = np.nan_to_num(expected.outputs[name]).astype(np.float32)
        assert "not NaN" in probes.judge_float_outputs(split_frame(expected, **{name: uncleared}), expected, names)
    position_as_uv = expected.outputs["position"][..., :2].astype(np.float32)
    assert probes.judge_float_outputs(split_frame(expected, uv=position_as_uv), expected, names)
    mesh_ids = np.where(expected.mesh_id >= 0, 0, -1).astype(np.int32)
    assert "mesh_id" in probes.judge_float_outputs(split_frame(expected, mesh_id=mesh_ids), expected, names)


def test_judge_msaa_wants_interiors_unchanged_and_some_blend(expected):
    e, interior = expected, probes.msaa_interior()
    assert interior.sum() > SPLIT_SIZE**2 / 2 and (~interior).sum() > 20
    blended = e.color.copy()
    blended[~interior] = (blended[~interior] // 2 + 1).astype(np.uint8)  # a colour none of the surfaces has
    assert probes.judge_msaa(blended, e, 4) is None
    assert "changed no edge pixel" in probes.judge_msaa(e.color, e, 4)  # no resolve
    darker = blended.copy()
    darker[interior & (e.mesh_id == 0)] -= np.uint8(1)
    assert "inside triangles changed" in probes.judge_msaa(darker, e, 4)


# --- Fill rule, linear filters, shadows -----------------------------------------------------------


def fill_rule_counts(rule: str) -> np.ndarray:
    """check_fill_rule's coverage counts as a driver with `rule` gives them (row 0 at the top)."""
    counts = np.zeros((SIZE, SIZE), np.int32)
    left, bottom = rule.endswith("left"), rule.startswith("top")  # "top" names the y-up bottom
    xs = range(2, 12) if left else range(3, 13)
    for j in range(3, 8) if bottom else range(4, 9):
        counts[j, list(xs)] = 1
    for j in range(8, 13) if bottom else range(9, 14):
        counts[j, list(range(2, 7) if left else range(3, 8))] = 1
    return counts[::-1]


@pytest.mark.parametrize("rule", ["top-left", "top-right", "bottom-left", "bottom-right"])
def test_the_fill_rule_is_named_from_the_counts(rule):
    assert probes.fill_rule_of(fill_rule_counts(rule)) == (rule, None)
    twice = fill_rule_counts(rule)
    twice[twice > 0] = 2
    assert probes.fill_rule_of(twice)[1] == "shared edges are not drawn exactly once"


def test_the_linear_filter_expectation_is_the_reference_twins_frame():
    scene = probes.linear_filter_scene()
    ref = reference.render(scene, options(width=SIZE, height=SIZE)).color
    assert np.abs(ref - probes.linear_filter_expectation(scene)).max() <= 0.5 + 1e-9  # the final rounding alone


def test_judge_linear_filters_fails_a_sampler_three_units_off_and_texels_from_another_tile():
    scene = probes.linear_filter_scene()
    exact = probes.linear_filter_expectation(scene)
    assert probes.judge_linear_filters(np.rint(exact).astype(np.uint8), scene) is None
    for row, name in ((3, "bilinear"), (12, "trilinear")):
        off = np.rint(exact)
        off[row, 5, 1] += TEXTURE_FILTERS[name].color_bound + 1 if name == "trilinear" else 3
        assert probes.judge_linear_filters(np.clip(off, 0, 255).astype(np.uint8), scene).startswith(name)
    # the second column of every bilinear footprint fetched from the tile before (softpipe's bug)
    level = probes.texture_levels(scene.meshes[0].material.texture)[0].astype(np.float64)
    first = ((np.arange(SIZE // 2)[:, None] + 1) * 32 - 1 + np.array([0, 1])) % 256  # each footprint's rows
    right = (np.arange(SIZE) + 1) * 32 % 256  # each footprint's second column
    shift = (level[first[:, :, None], (right - 32) % 256] - level[first[:, :, None], right]).sum(axis=1) / 4
    wrong = np.rint(exact)
    wrong[: SIZE // 2] = np.clip(np.rint(exact[: SIZE // 2] + shift[::-1]), 0, 255)
    assert probes.judge_linear_filters(wrong.astype(np.uint8), scene).startswith("bilinear")


def test_the_shadow_expectations_are_the_reference_twins():
    scene = probes.shadow_scene(lights=2)
    opts = options(width=SIZE, height=SIZE, shading="phong", shadows=True, shadow_resolution=SIZE)
    for light in scene.lights:
        depth, bound, judged = probes.shadow_map_expectation(scene, light, SIZE, 8)
        assert judged.sum() > 0.8 * SIZE * SIZE and len(np.unique(depth[judged])) >= 3
        ref = shadow.render_shadow_map(scene, light, opts).depth[0]
        assert (np.abs(ref - depth)[judged] <= bound[judged]).all()
    scene = probes.shadow_scene()
    ref = reference.render(scene, opts.with_(shadow_filter="pcf2x2")).color
    value, visibility = probes.shadow_filter_expectation(scene)
    assert ((visibility > 0) & (visibility < 1)).sum() >= 20 and (visibility == 0).sum() >= 10
    assert np.abs(ref[:, :, :3] - value).max() <= SHADING_MODES["phong"].color_bound


def test_judge_shadow_maps_fails_fewer_bits_a_flip_and_the_wrong_tile():
    scene = probes.shadow_scene(lights=2)
    expected = [probes.shadow_map_expectation(scene, light, SIZE, 8) for light in scene.lights]
    maps = [depth[None].astype(np.int64) for depth, _, _ in expected]
    assert probes.judge_shadow_maps(maps, expected) is None
    sixteen = [np.rint(np.rint(m / 256) * 256).astype(np.int64) for m in maps]
    assert "beyond the bound" in probes.judge_shadow_maps(sixteen, expected)
    assert probes.judge_shadow_maps([maps[0][:, ::-1], maps[1]], expected).startswith("light 0")
    assert probes.judge_shadow_maps([maps[0], maps[0]], expected).startswith("light 1")  # blitted from tile 0
    assert probes.judge_shadow_maps([maps[0] + 64, maps[1]], expected).startswith("light 0")


def test_judge_shadow_filter_fails_a_hard_penumbra_no_shadow_and_three_units_off():
    scene = probes.shadow_scene()
    value, visibility = probes.shadow_filter_expectation(scene)
    m = scene.meshes[1].material

    def frame(vis):
        rgb = np.rint(np.clip(np.asarray(m.color[:3]) * (m.ka + m.kd * vis[:, :, None]), 0, 1) * 255)
        return np.concatenate([rgb, np.full(vis.shape + (1,), 255)], axis=2).astype(np.uint8)

    assert probes.judge_shadow_filter(frame(visibility), scene) is None
    assert "in the penumbra" in probes.judge_shadow_filter(frame(np.rint(visibility)), scene)  # softpipe's
    assert probes.judge_shadow_filter(frame(np.ones_like(visibility)), scene)  # no shadow at all
    off = frame(visibility)
    off[4, 4, 0] += 3
    assert probes.judge_shadow_filter(off, scene)


# --- The record and what dispatches on it ------------------------------------------------------------


def test_capabilities_is_a_frozen_typed_record():
    found = Capabilities(unavailable={"msaa": "why"}, results=[probes.ProbeResult("msaa", "path", "unavailable")])
    assert found.unavailable["msaa"] == "why" and isinstance(found.results, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        found.shader_linear = True
    with pytest.raises(TypeError):
        found.unavailable["pcf2x2"] = "why"
    assert Capabilities() == Capabilities(fill_rule="top-left") and not Capabilities().unavailable
    assert probes.SHADER_LINEAR.apply(found) == dataclasses.replace(found, shader_linear=True)
    assert probes.PASSTHROUGH.apply(Capabilities()).geometry_passthrough


def test_passes_dispatch_on_the_capabilities():
    texture = Texture(image=np.zeros((4, 4, 4), np.uint8), filter="trilinear")
    material = Material(texture=texture)
    assert passes.texture_defines(material, Capabilities())["COLOR_TEXTURE"] == 1
    shader = passes.texture_defines(material, Capabilities(shader_linear=True))
    assert shader["COLOR_TEXTURE"] == passes.SHADER_LINEAR["trilinear"] and "GL_ARB_texture_query_lod" in shader
    pcf2x2 = RenderOptions(shadow_filter="pcf2x2")
    assert passes.shadow_filter_code(pcf2x2, Capabilities()) == 1
    assert passes.shadow_filter_code(pcf2x2, Capabilities(shader_pcf2x2=True)) == passes.SHADER_PCF2X2
    assert passes.shadow_filter_code(RenderOptions(shadow_filter="pcf"), Capabilities(shader_pcf2x2=True)) == 2


def test_every_probe_docstring_says_what_it_catches():
    for probe in probes.PROBES.values():
        if probe.check is not probes.check_stages:
            assert "Catches" in probe.check.__doc__, probe.name


def test_the_probe_scenes_use_exact_colours():
    assert [tuple(to_unorm8(c)) for c in probes.SPLIT_COLORS] == [(255, 0, 0, 255), (0, 0, 255, 255)]
    assert set(probes.FLOAT_OUTPUTS) == {name for name in OUTPUTS if OUTPUTS[name].kind == "float"}


def test_the_ray_tracing_probe_fails_wrong_ids_a_wrong_background_and_an_overrun(renderer, monkeypatch):
    """judge_trace on the reference tracer's frame of trace_scene() (the expectation is the
    edge test's, not the tracer's), then on broken copies of it; and the child process,
    given a budget no start-up meets, reports that it did not finish."""
    scene = probes.trace_scene()
    good = reference.render(scene, probes.trace_options(renderer))
    assert probes.judge_trace(good) is None
    hit = good.triangle_id >= 0
    assert 0 < hit.sum() < hit.size and len(np.unique(good.triangle_id[hit])) >= 3  # sphere, floor, background
    other = np.where(hit, np.where(good.triangle_id == 80, 0, 80), -1)  # sphere and floor swapped
    assert "primary rays hit another triangle" in probes.judge_trace(dataclasses.replace(good, triangle_id=other))
    none = np.full_like(good.triangle_id, -1)
    assert probes.judge_trace(dataclasses.replace(good, triangle_id=none)) == "no primary ray hit anything"
    grey = good.color.copy()
    grey[~hit] = 128
    assert "background" in probes.judge_trace(dataclasses.replace(good, color=grey))
    assert "did not finish in 0.01 s" in probes.run_trace_child(renderer.info.backend, 0.01)


def test_the_tracing_child_imports_the_installed_package_not_one_in_the_working_directory(
    renderer, tmp_path, monkeypatch
):
    """Run from a source checkout after `pip install .`, the working directory's shaderlab/
    holds no gl/ (the install maps it in): a child started with the working directory first
    on sys.path found no shaderlab.gl, and the feature was marked unavailable for that."""
    if renderer.unavailable("ray tracing"):
        pytest.skip(f"the tracer does not run here: {renderer.unavailable('ray tracing')}")
    (tmp_path / "shaderlab").mkdir()
    (tmp_path / "shaderlab" / "__init__.py").write_text("")  # a package without gl, as a checkout's
    monkeypatch.chdir(tmp_path)
    assert probes.run_trace_child(renderer.info.backend, probes.TRACE_BUDGET_S) is None


def test_only_an_optional_probe_of_a_feature_can_be_deferred():
    """A deferred probe runs when its feature is first asked for: a required path must be
    known before a renderer is handed out, and a probe without a feature is never asked for."""
    with pytest.raises(ValueError, match="only an optional probe of a feature"):
        probes.Probe("x", "a path", lambda r: None, required=True, feature="x", deferred=True)
    with pytest.raises(ValueError, match="only an optional probe of a feature"):
        probes.Probe("x", "a path", lambda r: None, required=False, deferred=True)
    assert [p.name for p in probes.PROBES.values() if p.deferred] == ["ray tracing"]
