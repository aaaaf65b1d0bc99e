"""Supersampling renders k×k samples per pixel and averages them with the same function on
both sides, so SSAA frames pass the bound of the underlying mode; MSAA is the driver's own
and is only compared with SSAA and reported."""

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.derived import resolve_ssaa
from shaderlab.io import scenefile
from shaderlab.scene import Frame, RenderOptions, Texture

from ..conftest import assert_parity
from .claims import claim_for, table
from .test_texture_parity import IMAGE, plane_scene

SSAA = {
    "unlit": table(
        {
            "llvmpipe": (1, 98.04, 2.2),
            "softpipe": (1, 99.94, 2.2),
            "exact/llvmpipe": (2, 77.86, 2.25),
            "exact": (4, 77.86, 10.75),
        }
    ),
    "phong": table(
        {
            "llvmpipe": (1, 99.96, 2.2),
            "softpipe": (1, 99.95, 2.2),
            "exact/llvmpipe": (2, 83.4, 2.25),
            "exact": (2, 82.55, 10.75),
        }
    ),
    "trilinear": table(
        {
            "llvmpipe": (1, 99.46, 0.2),
            "softpipe": (1, 99.97, 0.2),
            "exact/llvmpipe": (3, 83.68, 0.2),
            "exact": (11, 81.7, 1.6),
        }
    ),
}
"""The worst of k = 2 and 4: the demo scene at 160×100 (it has a trilinear-textured ground,
so exact differs most there) and the trilinear plane at 128×96; row format as in
test_texture_parity.FILTERS."""


@pytest.mark.parametrize("k", [2, 4])
@pytest.mark.parametrize("mode", ["unlit", "phong"])
def test_ssaa_passes_the_bound_of_the_mode(renderer, profile, k, mode):
    scene, options = scenefile.demo_scene(160 / 100)
    options = options.with_(width=160, height=100, shading=mode, ssaa=k, profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert gpu.color.shape == (100, 160, 4)
    assert_parity(gpu, ref, f"ssaa{k}_{mode}_{profile.name}", claim_for(SSAA[mode], renderer, profile))


@pytest.mark.parametrize("k", [2, 4])
def test_ssaa_with_trilinear_texture(renderer, profile, k):
    scene = plane_scene(Texture(image=IMAGE, filter="trilinear"))
    options = RenderOptions(width=128, height=96, shading="unlit", ssaa=k, profile=profile)
    assert_parity(
        renderer.render(scene, options),
        reference.render(scene, options),
        f"ssaa{k}_trilinear_{profile.name}",
        claim_for(SSAA["trilinear"], renderer, profile),
    )


def test_resolve_averages_blocks_and_keeps_the_centre_sample():
    color = np.zeros((4, 4, 4), np.uint8)
    color[:2, :2] = [255, 0, 0, 255]  # one full block red, one block with a single red sample
    color[2, 2] = [255, 0, 0, 255]
    ids = np.arange(16, dtype=np.int32).reshape(4, 4)
    frame = Frame(color=color, depth=np.zeros((4, 4), np.float32), triangle_id=ids, ambiguous=np.eye(4, dtype=bool))
    out = resolve_ssaa(frame, 2)
    assert out.color[0, 0].tolist() == [255, 0, 0, 255] and out.color[1, 1].tolist() == [64, 0, 0, 64]
    assert out.triangle_id.tolist() == [[5, 7], [13, 15]]  # sample (1, 1) of each block
    assert out.ambiguous.tolist() == [[True, False], [False, True]]


def test_msaa_changes_only_edges_and_stays_near_ssaa(renderer):
    """MSAA is the driver's own (no reference): it shades once per pixel, at the centre, so
    a pixel whose 3×3 neighbourhood shows one triangle keeps the single-sample colour; the
    edges change, and MSAA 4× stays close to SSAA 2×2. Measured on llvmpipe: one interior
    pixel of 12,938 differs, by 1 unit (the trilinear ground); 47.2% of all pixels equal to
    SSAA, at most 32 apart."""
    reason = renderer.unavailable("msaa")
    if reason:
        pytest.skip(reason)
    scene, options = scenefile.demo_scene(160 / 100)
    options = options.with_(width=160, height=100, profile=renderer.profile)
    msaa = renderer.render(scene, options.with_(msaa=4))
    ssaa = renderer.render(scene, options.with_(ssaa=2))
    plain = renderer.render(scene, options)
    assert np.array_equal(msaa.triangle_id, plain.triangle_id)  # MSAA changes colour only
    ids = np.pad(plain.triangle_id, 1, mode="edge")
    interior = np.all(
        [
            ids[1 + dy : ids.shape[0] - 1 + dy, 1 + dx : ids.shape[1] - 1 + dx] == plain.triangle_id
            for dy in (-1, 0, 1)
            for dx in (-1, 0, 1)
        ],
        axis=0,
    )
    change = np.abs(msaa.color.astype(int) - plain.color.astype(int)).max(axis=2)
    changed = change > 0
    assert change[interior].max() <= 1 and changed[interior].mean() <= 0.001, (
        f"{int(changed[interior].sum())} interior pixels changed under MSAA, by up to {change[interior].max()}"
    )
    assert changed[~interior].sum() > 100  # it did smooth the edges
    d = np.abs(msaa.color.astype(int) - ssaa.color.astype(int)).max(axis=2)
    print(
        f"measured MSAA 4x vs SSAA 2x2: {100 * (d == 0).mean():.2f}% of pixels equal, max diff {d.max()}, "
        f"{int(changed[~interior].sum())} edge and {int(changed[interior].sum())} interior pixels changed"
    )
    assert (d == 0).mean() >= 0.45 and d.max() <= 40  # measured 47.2% equal (the textured ground differs
    #                                                      a little everywhere: SSAA filters 4 samples), max 32
    with pytest.raises(ValueError, match="no reference"):
        reference.render(scene, options.with_(msaa=4))
