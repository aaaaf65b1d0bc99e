"""A shading mode registered at run time is one file: docs/ARCHITECTURE.md's worked example
(normals.glsl, one reference function, one registry entry), executed as written there,
makes every output of the local model (registry.outputs_of) on both sides, and the two agree stage by stage:
coverage and triangle ids exactly outside the ambiguous pixels, mesh ids bit-equal, depth
within its bound, colour within the mode's and the filters' bound, each float output
within its Output.bound. The outputs come from include/outputs.glsl's write_outputs, which
the program calls once; a copy of the program that writes colour and ids itself instead
(a mode from before that include) leaves the G-buffer undefined (the clear value, NaN or
−1, where nothing is written; llvmpipe puts its other outputs' bits in an attachment no
output feeds), against the reference's values, and fails: the test does see the call."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.comparison import color_bound, compare, output_stages
from shaderlab.io import scenefile
from shaderlab.registry import OUTPUTS, SHADING_MODES, outputs_of

from ..test_registry import example

WRITE_CALL = "    write_outputs(v_world, n, v_uv, vec4(n * 0.5 + 0.5, 1.0));\n"
OWN_OUTPUTS = (
    "uniform int triangle_offset;\n"
    "layout(location = 0) out vec4 frag_color;\n"
    "layout(location = 1) out int frag_triangle_id;\n"
)
OWN_WRITES = "    frag_color = vec4(n * 0.5 + 0.5, 1.0);\n    frag_triangle_id = triangle_offset + gl_PrimitiveID;\n"
"""What a mode's fragment stage declared and wrote before include/outputs.glsl: colour and
ids only, no output at the G-buffer's locations."""


def without_the_call(program: str) -> str:
    """The program with its fragment stage's include and write_outputs call replaced by
    its own colour and id outputs."""
    vertex, fragment = program.split("#elif defined FRAGMENT_SHADER")
    fragment = fragment.replace('#include "outputs.glsl"\n', OWN_OUTPUTS).replace(WRITE_CALL, OWN_WRITES)
    return vertex + "#elif defined FRAGMENT_SHADER" + fragment


def register(tmp_path, name: str, program: str):
    """The worked example's registration, with its program written to tmp_path/name (an
    absolute path: the session's renderer keeps programs by path)."""
    path = tmp_path / name
    path.write_text(program)
    namespace: dict = {}
    exec(compile(example("register"), "ARCHITECTURE.md", "exec"), namespace)
    mode = SHADING_MODES["normals"]
    SHADING_MODES.unregister("normals")
    return SHADING_MODES.registered(dataclasses.replace(mode, program=str(path)))


@pytest.fixture(scope="module")
def demo():
    """The bunny, a textured ground, a cube and a sphere: every mesh id, a trilinear texture."""
    return scenefile.demo_scene()


def frames(renderer, demo, profile):
    """Both renders of the demo scene in the registered "normals" mode, every output asked
    for, and the colour bound (the mode's 1, the ground's trilinear filter's 4)."""
    scene, options = demo
    options = options.with_(width=160, height=100, shading="normals", outputs=outputs_of("local"), profile=profile)
    return renderer.render(scene, options), reference.render(scene, options), color_bound(scene, options)


def test_a_mode_registered_at_run_time_makes_every_output_on_both_sides(renderer, demo, profile, tmp_path):
    if renderer.unavailable("float outputs"):
        pytest.skip(renderer.unavailable("float outputs"))
    program = example("normals.glsl")
    assert program.count(WRITE_CALL) == 1 and "frag_" not in program  # the include writes every output
    with register(tmp_path, "normals.glsl", program):
        gpu, ref, bound = frames(renderer, demo, profile)
    assert gpu.outputs == ref.outputs == outputs_of("local") and bound == 4
    report = compare(gpu, ref, color_tolerance=bound)
    assert report.passed and report.first_failure is None and not report.unchecked, report.summary()
    # coverage and ids exactly outside the ambiguous pixels; mesh ids bit-equal where both drew
    assert report.coverage_mismatch == 0 and report.id_mismatch == 0
    assert report.outputs["mesh_id"].over == 0 and report.outputs["mesh_id"].compared > 5000
    assert set(np.unique(gpu.mesh_id)) == set(np.unique(ref.mesh_id)) == {-1, 0, 1, 2, 3}
    # depth within its bound, colour within the mode's and the filters' bound
    assert report.depth_over_tolerance == 0 and report.depth_compared > 5000
    assert report.color_over_tolerance == 0 and report.color_max_diff <= bound
    # each float output within its bound, on the same pixels; values where each side drew, NaN elsewhere
    floats = [n for n in output_stages() if OUTPUTS[n].kind == "float"]
    assert set(floats) == {"position", "normal", "uv", "barycentrics"}
    for name in floats:
        check = report.outputs[name]
        assert check.compared == report.outputs["mesh_id"].compared
        assert check.over == 0 and check.max_diff <= check.bound, report.summary()
        for frame in (gpu, ref):
            assert not np.isnan(getattr(frame, name)[frame.triangle_id >= 0]).any(), name
            assert np.isnan(getattr(frame, name)[frame.triangle_id < 0]).all(), name
    # the colour is the normal output, as the mode says: n/2 + 1/2
    drawn = ~np.isnan(gpu.normal).any(axis=2) & ~ref.ambiguous
    expected = np.rint(np.clip(gpu.normal[drawn] * 0.5 + 0.5, 0, 1) * 255)
    assert np.abs(gpu.color[drawn][:, :3].astype(int) - expected).max() <= 1


def test_the_parity_test_fails_a_program_that_does_not_call_write_outputs(renderer, demo, profile, tmp_path):
    """The mutant: the same program writing colour and ids itself, the write_outputs call
    gone. Coverage, ids, depth and colour still pass; every G-buffer output differs from the
    reference's values (NaN, −1 or another output's bits on the GPU) on most pixels
    both drew, and compare fails at the first of them, the mesh ids."""
    if renderer.unavailable("float outputs"):
        pytest.skip(renderer.unavailable("float outputs"))
    mutant = without_the_call(example("normals.glsl"))
    assert "write_outputs" not in mutant and mutant.count('#include "outputs.glsl"') == 1  # the vertex stage's
    with register(tmp_path, "normals_without_the_call.glsl", mutant):
        gpu, ref, bound = frames(renderer, demo, profile)
    report = compare(gpu, ref, color_tolerance=bound)
    assert report.coverage_mismatch == 0 and report.id_mismatch == 0
    assert report.depth_over_tolerance == 0 and report.color_over_tolerance == 0
    assert not report.passed and report.first_failure == "mesh_id", report.summary()
    for name in output_stages():
        check = report.outputs[name]
        assert check.compared > 5000 and check.over > 0.5 * check.compared, (name, check)
        if OUTPUTS[name].kind == "float":  # far beyond its bound (inf where NaN meets a value)
            assert check.max_diff > 1e3 * check.bound, (name, check)
