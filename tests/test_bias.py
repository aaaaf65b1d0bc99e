"""The bias stage of compare(): the mean signed colour difference over the judged pixels
against bias_bound. Legal rounding differences are unbiased, so noise within the
per-pixel bound passes; a systematic 1% change over half the image, which the per-pixel
bound cannot see, fails at "bias" (synthetic frames, then a replaced GPU program on the
driver of the session: run under llvmpipe and under GALLIUM_DRIVER=softpipe)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.comparison import BIAS_FLOOR, BIAS_K, bias_bound, policy_bounds
from shaderlab.scene import Frame

H, W = 64, 64


def scene_frame(seed=0) -> Frame:
    """A reference-like frame: one triangle id everywhere, colours spread over 60..200."""
    rng = np.random.default_rng(seed)
    color = rng.integers(60, 200, (H, W, 4)).astype(np.uint8)
    color[..., 3] = 255
    return Frame(
        color=color,
        depth=np.full((H, W), 0.5, np.float32),
        triangle_id=np.zeros((H, W), np.int32),
        ambiguous=np.zeros((H, W), bool),
    )


def with_color(f: Frame, color: np.ndarray) -> Frame:
    return dataclasses.replace(f, color=np.clip(np.round(color), 0, 255).astype(np.uint8))


def scaled_half(f: Frame, factor: float, channels=slice(0, 3)) -> Frame:
    """The right half of `f`'s colour scaled by `factor` (alpha kept)."""
    c = f.color.astype(np.float64)
    c[:, W // 2 :, channels] *= factor
    return with_color(f, c)


def test_the_bound_is_three_worst_case_standard_errors_with_a_floor():
    judged = np.zeros((H, W), bool)
    judged[:25, :40] = True  # N = 1000
    assert bias_bound(2, judged) == pytest.approx(np.full(4, BIAS_K * 2 / math.sqrt(1000)))  # 0.19 > floor
    per_pixel = np.zeros((H, W, 4), np.int64)
    per_pixel[:25, :40] = 2
    per_pixel[:5, :40, 0] = 6  # 200 pixels of R at 6: √(200·36 + 800·4)/1000
    expected_r = BIAS_K * math.sqrt(200 * 36 + 800 * 4) / 1000
    assert bias_bound(per_pixel, judged)[0] == pytest.approx(expected_r)
    assert bias_bound(per_pixel, judged)[1] == pytest.approx(BIAS_K * 2 / math.sqrt(1000))
    assert (bias_bound(0, judged) == BIAS_FLOOR).all()  # exact colour: only the floor
    assert (bias_bound(2, np.ones((512, 512), bool)) == BIAS_FLOOR).all()  # 3·2/512 = 0.012 < floor
    assert (bias_bound(2, np.zeros((H, W), bool)) == BIAS_FLOOR).all()


@pytest.mark.parametrize("factor", [0.99, 1.01])
def test_a_one_percent_change_over_half_the_image_fails_at_bias(factor):
    ref = scene_frame()
    report = reference.compare(scaled_half(ref, factor), ref, color_tolerance=2)
    assert report.color_over_tolerance == 0 and report.color_max_diff == 2  # invisible per pixel
    assert report.first_failure == "bias" and not report.passed
    assert report.bias_over == ("R", "G", "B")  # alpha untouched
    expected = (factor - 1) / 2 * ref.color[..., :3].mean()  # about ±0.65
    assert report.bias_max == pytest.approx(expected, abs=0.05) and report.bias_ratio > 2
    assert "bias (mean signed colour difference" in report.summary() and "over in R, G, B" in report.summary()


def test_one_channel_alone_is_enough():
    ref = scene_frame()
    report = reference.compare(scaled_half(ref, 0.99, channels=slice(0, 1)), ref, color_tolerance=2)
    assert report.first_failure == "bias" and report.bias_over == ("R",)


def test_unbiased_noise_within_the_bound_passes():
    ref = scene_frame()
    rng = np.random.default_rng(1)
    noise = rng.integers(-2, 3, (H, W, 4)).astype(np.float64)  # ±2 units, no preferred sign
    noise[..., 3] = 0
    report = reference.compare(with_color(ref, ref.color + noise), ref, color_tolerance=2)
    assert report.color_max_diff == 2 and report.color_over_tolerance == 0
    assert report.passed and report.bias_ratio < 1, report.summary()
    # the same noise, all of it made one-signed, is a bias: the judge is not blind
    biased = reference.compare(with_color(ref, ref.color + np.abs(noise)), ref, color_tolerance=2)
    assert biased.first_failure == "bias"


def test_colour_failures_come_before_bias_and_only_judged_pixels_count():
    ref = scene_frame()
    gpu = scaled_half(ref, 0.99)
    color = gpu.color.copy()
    color[0, 0, 0] = 0  # far over the per-pixel bound
    assert reference.compare(with_color(gpu, color), ref, color_tolerance=2).first_failure == "color"
    amb = np.zeros((H, W), bool)
    amb[:, W // 2 :] = True  # the changed half is ambiguous: not judged
    report = reference.compare(gpu, dataclasses.replace(ref, ambiguous=amb), color_tolerance=2)
    assert report.passed and report.bias_compared == H * W // 2 and report.bias_max == 0
    ids = ref.triangle_id.copy()
    ids[:, W // 2 :] = -1  # the reference drew nothing there: the GPU's extra pixels are coverage's
    other = reference.compare(gpu, dataclasses.replace(ref, triangle_id=ids), color_tolerance=2)
    assert other.first_failure == "coverage" and other.bias_compared == H * W // 2


def test_a_stated_bias_bound_replaces_the_derived_one_and_bad_ones_are_refused():
    ref = scene_frame()
    gpu = scaled_half(ref, 0.99)
    assert reference.compare(gpu, ref, color_tolerance=2, bias_tolerance=0.8).passed  # the mean is about -0.68
    assert not reference.compare(gpu, ref, color_tolerance=2, bias_tolerance=(0.5, 0.8, 0.8, 0.8)).passed
    for bad in (0, -1, "0.1", (0.1, 0.1), True):
        with pytest.raises(ValueError, match="bias_tolerance must be a number > 0"):
            reference.compare(gpu, ref, color_tolerance=2, bias_tolerance=bad)


def test_policy_bounds_derive_the_bias_from_the_colour_bound_in_force():
    from shaderlab.scene import Mesh, RenderOptions, Scene

    amb = np.ones((H, W), bool)
    amb[:25, :40] = False  # N = 1000 judged pixels: 3·2/√1000 = 0.19, above the floor
    ref = dataclasses.replace(scene_frame(), ambiguous=amb)
    scene = Scene(meshes=(Mesh(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]]),))
    bounds = policy_bounds(scene, RenderOptions(width=W, height=H, shading="phong"), ref)
    assert bounds.color == 2 and bounds.depth == 1  # phong's bound; one depth unit without a derived bound
    assert bounds.bias == pytest.approx(np.full(4, BIAS_K * 2 / math.sqrt(1000)))
    stated = policy_bounds(scene, RenderOptions(width=W, height=H, shading="phong"), ref, color=8)
    assert stated.color == 8 and stated.bias == pytest.approx(np.full(4, BIAS_K * 8 / math.sqrt(1000)))
    darker = scaled_half(ref, 0.99)
    darker.color[:25, 20:40, :3] = np.round(ref.color[:25, 20:40, :3] * 0.99)  # in the judged block too
    assert bounds.compare(ref, ref).passed and bounds.compare(darker, ref).first_failure == "bias"


LIT = "phong_lighting(v_world, n, material_color.rgb * texel.rgb)"
"""The lit colour in shaders/phong.glsl, before output_color clamps and encodes it."""


@pytest.mark.parametrize("factor", ["0.99", "1.01"])
def test_a_gpu_program_one_percent_off_on_half_the_image_fails_at_bias(renderer, tmp_path, factor):
    """On the session's driver (llvmpipe, or softpipe with GALLIUM_DRIVER=softpipe): the
    phong program darkened or brightened by 1% right of x = 24 fails at the bias stage,
    within the per-pixel bound; the program itself passes."""
    from shaderlab import gl, shapes
    from shaderlab.gl.programs import SHADER_DIR
    from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

    source = (SHADER_DIR / "phong.glsl").read_text()
    assert source.count(LIT) == 1
    path = tmp_path / "phong_off.glsl"
    path.write_text(source.replace(LIT, f"({LIT} * (gl_FragCoord.x < 24.0 ? 1.0 : {factor}))"))
    p, f = shapes.icosphere(2)
    scene = Scene(
        meshes=(Mesh(positions=p, faces=f, material=Material(color=(0.45, 0.35, 0.3), ks=0.1)),),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0.3, 0.4, 2.6)),
    )
    options = RenderOptions(width=48, height=48, shading="phong", profile=renderer.profile)
    ref = reference.render(scene, options)
    bounds = policy_bounds(scene, options, ref)
    honest = bounds.compare(renderer.render(scene, options), ref)
    assert honest.passed, honest.summary()
    with gl.Renderer(backend=renderer.info.backend, programs={"phong": str(path)}) as off:
        report = bounds.compare(off.render(scene, options), ref)
    print(f"{renderer.info.renderer}: honest bias {honest.bias_max:+.3f}, ×{factor} {report.bias_max:+.3f}")
    assert report.color_over_tolerance == 0 and report.first_failure == "bias", report.summary()
    assert abs(honest.bias_max) < 0.5 * min(bounds.bias)  # measured: 0.000 on llvmpipe and on softpipe
