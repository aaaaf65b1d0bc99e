"""Supersampling renders k×k samples per pixel and averages them with the same function on
both sides, so SSAA frames pass the bound of the underlying mode; MSAA is the driver's own
and is only compared with SSAA and reported."""

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.reference import scenefile
from shaderlab.reference.compare import color_bound
from shaderlab.reference.render import resolve_ssaa
from shaderlab.reference.scene import Frame, RenderOptions, Texture

from ..conftest import assert_parity
from .test_texture_parity import BOUND, IMAGE, plane_scene


@pytest.mark.parametrize("k", [2, 4])
@pytest.mark.parametrize("mode", ["unlit", "phong"])
def test_ssaa_passes_the_bound_of_the_mode(renderer, profile, k, mode):
    scene, options = scenefile.demo_scene(160 / 100)
    options = options.with_(width=160, height=100, shading=mode, ssaa=k, profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert gpu.color.shape == (100, 160, 4)
    report = assert_parity(gpu, ref, f"ssaa{k}_{mode}", color_tolerance=color_bound(scene, options))
    print(f"ssaa {k} {mode}: max colour diff {report.color_max_diff}, {100 * report.color_exact_fraction:.3f}% equal")


@pytest.mark.parametrize("k", [2, 4])
def test_ssaa_with_trilinear_texture(renderer, profile, k):
    scene = plane_scene(Texture(image=IMAGE, filter="trilinear"))
    options = RenderOptions(width=128, height=96, shading="unlit", ssaa=k, profile=profile)
    report = assert_parity(renderer.render(scene, options), reference.render(scene, options),
                           f"ssaa{k}_trilinear", color_tolerance=BOUND["trilinear"])
    print(f"ssaa {k} trilinear: max colour diff {report.color_max_diff}")


def test_resolve_averages_blocks_and_keeps_the_centre_sample():
    color = np.zeros((4, 4, 4), np.uint8)
    color[:2, :2] = [255, 0, 0, 255]        # one full block red, one block with a single red sample
    color[2, 2] = [255, 0, 0, 255]
    ids = np.arange(16, dtype=np.int32).reshape(4, 4)
    frame = Frame(color=color, depth=np.zeros((4, 4), np.float32), triangle_id=ids,
                  ambiguous=np.eye(4, dtype=bool))
    out = resolve_ssaa(frame, 2)
    assert out.color[0, 0].tolist() == [255, 0, 0, 255] and out.color[1, 1].tolist() == [64, 0, 0, 64]
    assert out.triangle_id.tolist() == [[5, 7], [13, 15]]       # sample (1, 1) of each block
    assert out.ambiguous.tolist() == [[True, False], [False, True]]


def test_msaa_is_reported_against_ssaa(renderer, profile):
    if renderer.info.max_samples < 4:
        pytest.skip(f"{renderer.info.renderer} offers {renderer.info.max_samples} samples")
    scene, options = scenefile.demo_scene(160 / 100)
    options = options.with_(width=160, height=100, profile=profile)
    msaa = renderer.render(scene, options.with_(msaa=4))
    ssaa = renderer.render(scene, options.with_(ssaa=2))
    plain = renderer.render(scene, options)
    assert np.array_equal(msaa.triangle_id, plain.triangle_id)   # MSAA changes colour only
    d = np.abs(msaa.color.astype(int) - ssaa.color.astype(int)).max(axis=2)
    edges = np.abs(plain.color.astype(int) - ssaa.color.astype(int)).max(axis=2) > 0
    print(f"MSAA 4x vs SSAA 2x2: {100 * (d == 0).mean():.2f}% of pixels equal, max diff {d.max()}, "
          f"mean diff {d.mean():.3f}; the two differ from no AA at {100 * edges.mean():.2f}% of pixels")
    assert (np.abs(msaa.color.astype(int) - plain.color.astype(int)).max(axis=2) > 0).any()  # it did smooth edges
    with pytest.raises(ValueError, match="no reference"):
        reference.render(scene, options.with_(msaa=4))
