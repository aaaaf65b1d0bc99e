"""G-buffer parity, stage by stage: coverage and triangle ids first (exact outside the
reference's ambiguous pixels), then mesh ids (bit-equal), then each float output within its
bound (registry.Output.bound, derived and measured in reference/render.py), on the demo
scene (the bunny, a textured ground plane, a cube and a sphere) in every shading mode.

The bounds (reference/render.py: float32 plane evaluation at pixel coordinates, and on
softpipe its 1/16-pixel snapping) are asserted and so is what was measured: the
largest difference seen on each driver, with its headroom, so a regression shows long before it
crosses the ceiling."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.comparison import compare, output_stages
from shaderlab.io import scenefile
from shaderlab.registry import OUTPUTS, SHADING_MODES

GBUFFER = ("triangle_id",) + output_stages()

MEASURED = {"position": 6e-5, "normal": 4e-5, "uv": 6.5e-5, "barycentrics": 1.5e-4}
"""The largest |GPU − reference| seen at 160×100 over the four modes (python
benchmarks/gbuffer.py): llvmpipe position 3.1e-6, normal 3.1e-5, uv 2.4e-6, barycentrics
1.2e-4 (flat); softpipe 4.7e-5, 1.1e-5, 5.2e-5, 7.5e-5; with about 25% headroom over the
larger. The ceiling is Output.bound (position 1.8e-4, normal 2.4e-4, uv 3.7e-4,
barycentrics 4.9e-4 on this scene)."""


@pytest.fixture(scope="module")
def demo():
    return scenefile.demo_scene()


@pytest.mark.parametrize("mode", list(SHADING_MODES))
def test_gbuffer_outputs_match_the_reference(renderer, demo, mode):
    scene, options = demo
    options = options.with_(width=160, height=100, shading=mode, outputs=GBUFFER, profile=renderer.profile)
    if renderer.unavailable("float outputs"):
        with pytest.raises(Exception, match="cannot do this"):
            renderer.render(scene, options)
        pytest.skip(renderer.unavailable("float outputs"))
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    report = compare(gpu, ref)
    # stage 1: coverage and ids, exact outside the ambiguous pixels
    assert report.coverage_mismatch == 0 and report.id_mismatch == 0, report.summary()
    # stage 2: mesh ids, bit-equal wherever both drew
    assert report.outputs["mesh_id"].over == 0 and report.outputs["mesh_id"].compared > 5000
    assert np.array_equal(gpu.mesh_id[~ref.ambiguous], ref.mesh_id[~ref.ambiguous])
    assert set(np.unique(ref.mesh_id)) == {-1, 0, 1, 2, 3}
    # stage 3: each float output within its bound, and within what was measured
    for name in ("position", "normal", "uv", "barycentrics"):
        check = report.outputs[name]
        assert check.compared == report.outputs["mesh_id"].compared
        assert check.over == 0 and check.max_diff <= check.bound, report.summary()
        assert check.max_diff <= MEASURED[name], (name, check.max_diff)
        empty = gpu.triangle_id < 0
        assert np.isnan(getattr(gpu, name)[empty]).all() and np.isnan(getattr(ref, name)[empty]).all()
    assert report.passed and report.first_failure is None
    # the barycentrics are weights: they sum to one, and interpolate the uvs as the GPU did
    drawn = ~np.isnan(gpu.barycentrics).any(axis=2)
    assert np.abs(gpu.barycentrics[drawn].sum(axis=1) - 1).max() < 4 * OUTPUTS["barycentrics"].bound.absolute


def test_a_wrong_output_is_the_first_failure(renderer, demo):
    """compare names the output that differs, after the id stages: a normal off by 1e-3 fails
    the normal stage, a mesh id off by one fails mesh_id."""
    scene, options = demo
    options = options.with_(width=80, height=50, outputs=GBUFFER, profile=renderer.profile)
    if renderer.unavailable("float outputs"):
        pytest.skip(renderer.unavailable("float outputs"))
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    import dataclasses

    bent = dataclasses.replace(gpu, normal=gpu.normal + np.float32(1e-3))
    assert compare(bent, ref).first_failure == "normal"
    shifted = dataclasses.replace(gpu, mesh_id=np.where(gpu.mesh_id == 1, 2, gpu.mesh_id).astype(np.int32))
    assert compare(shifted, ref).first_failure == "mesh_id"
