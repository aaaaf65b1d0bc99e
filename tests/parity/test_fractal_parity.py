"""Escape-time fractals, GPU against reference: Mandelbrot and Julia at three zooms each,
in float32 and (where the driver has dvec2) float64. Iteration counts must be equal at
every pixel outside the reference's ambiguous mask (orbits within float rounding of the
escape radius), which must stay under 0.5% of the pixels; measured on llvmpipe and
softpipe: equal at every pixel, mask empty. Colour within the precision's bound (1)."""

import numpy as np
import pytest

from shaderlab import fractals
from shaderlab.fractals import FractalView
from shaderlab.gl.fractal import PrecisionUnavailable, render_fractal, supports_precision
from shaderlab.gl.programs import ShaderError
from shaderlab.reference import fractals as ref_fractals
from shaderlab.registry import FRACTAL_PRECISIONS

DEEP = (-0.743643887037151, 0.131825904205330)
VIEWS = {  # name: (kind, centre, zoom); the deepest float32 one is where float32 still resolves pixels
    "mandelbrot_whole": ("mandelbrot", None, 1.0),
    "mandelbrot_valley": ("mandelbrot", (-0.7453, 0.1127), 60.0),
    "mandelbrot_deep": ("mandelbrot", DEEP, 2.0e4),
    "julia_whole": ("julia", None, 1.0),
    "julia_arm": ("julia", (0.1, 0.2), 8.0),
    "julia_deep": ("julia", (1.315, -0.005), 2000.0),
}
SIZE = (160, 120)
MAX_AMBIGUOUS = 0.005


def check(renderer, view, name):
    gpu, ref = render_fractal(renderer, view), ref_fractals.render_fractal(view)
    report = fractals.compare_fractals(gpu, ref, precision=view.precision)
    print(f"{name:>18} {view.precision}: {report.summary()}")
    assert report.ambiguous_fraction < MAX_AMBIGUOUS
    assert report.iteration_mismatch == 0, report.summary()
    assert report.iteration_mismatch_ambiguous == 0  # measured: none even inside the mask
    assert report.color_over_tolerance == 0 and report.color_max_diff <= FRACTAL_PRECISIONS[view.precision].color_bound
    assert report.color_exact_fraction > 0.999
    return gpu, ref


@pytest.mark.parametrize("name", list(VIEWS))
def test_float32_iteration_counts_are_equal(renderer, name):
    kind, center, zoom = VIEWS[name]
    view = FractalView(
        kind=kind, center=center, zoom=zoom, width=SIZE[0], height=SIZE[1], iterations=256, profile=renderer.profile
    )
    gpu, ref = check(renderer, view, name)
    escaped = ref.iterations < view.iterations
    assert escaped.mean() > 0.05 and len(np.unique(ref.iterations)) > 20  # a picture, not a flat field


@pytest.mark.parametrize("name", ["mandelbrot_whole", "julia_arm", "mandelbrot_deep"])
def test_float64_iteration_counts_are_equal(renderer, name):
    if not supports_precision(renderer, "float64"):
        pytest.skip(f"{renderer.info.renderer} compiles no dvec2 shaders")
    kind, center, zoom = VIEWS[name]
    view = FractalView(
        kind=kind,
        center=center,
        zoom=zoom,
        width=SIZE[0],
        height=SIZE[1],
        iterations=256,
        precision="float64",
        profile=renderer.profile,
    )
    check(renderer, view, name)


def test_float64_resolves_what_float32_cannot(renderer):
    """At zoom 10⁷ float32 gives blocks of equal pixels; the float64 twin still matches and
    resolves every pixel."""
    if not supports_precision(renderer, "float64"):
        pytest.skip(f"{renderer.info.renderer} compiles no dvec2 shaders")
    view = FractalView(center=DEEP, zoom=1e7, width=96, height=72, iterations=2000, profile=renderer.profile)
    f32 = render_fractal(renderer, view)
    f64, _ = check(renderer, view.with_(precision="float64"), "deep_float64")
    assert np.array_equal(f32.iterations, ref_fractals.render_fractal(view).iterations)  # float32 is wrong, equally

    def runs(image):  # mean length of runs of equal counts along the rows
        change = np.diff(image.iterations, axis=1) != 0
        return image.iterations.shape[1] / (change.sum(axis=1).mean() + 1)

    assert runs(f32) > 3 * runs(f64)
    assert len(np.unique(f32.iterations)) < 0.1 * len(np.unique(f64.iterations))  # measured: 38 against 894


def test_a_driver_without_float64_refuses_clearly(renderer, monkeypatch):
    def no_doubles(name, defines=None):
        if defines and "FLOAT64" in defines:
            raise ShaderError(
                "shaders/fractal.glsl: fragment stage does not compile:\n0:1(10): error: "
                "extension `GL_ARB_gpu_shader_fp64' unsupported"
            )
        return original(name, defines)

    original = renderer.programs.get
    monkeypatch.setattr(renderer.programs, "get", no_doubles)
    with pytest.raises(PrecisionUnavailable, match="needs GL 4.0 or ARB_gpu_shader_fp64"):
        render_fractal(renderer, FractalView(precision="float64", width=8, height=8))
    assert not supports_precision(renderer, "float64")
    assert render_fractal(renderer, FractalView(width=8, height=8)).iterations.shape == (8, 8)


def test_a_wrong_reference_is_caught(renderer, monkeypatch):
    """x² − y² + c_x as written (which Mesa reorders) instead of (x + y)(x − y) + c_x: the
    counts part ways, and the comparison says so."""
    view = FractalView(center=(-0.7453, 0.1127), zoom=60.0, width=96, height=72, profile=renderer.profile)
    gpu = render_fractal(renderer, view)

    def wrong_escape_time(v):
        cx, cy = ref_fractals.pixel_points(v)
        t = np.float32
        x, y, n = np.zeros_like(cx), np.zeros_like(cy), np.full(cx.shape, v.iterations, np.int32)
        m2_out = np.full(cx.shape, np.nan, np.float32)
        alive = np.ones(cx.shape, bool)
        for k in range(v.iterations):
            m2 = x * x + y * y
            out = alive & (m2 > t(v.escape_radius) ** 2)
            n[out], m2_out[out], alive = k, m2[out], alive & ~out
            x, y = np.where(alive, x * x - y * y + cx, x), np.where(alive, t(2) * x * y + cy, y)
        return ref_fractals.EscapeTime(n, m2_out, np.zeros(cx.shape, bool))

    monkeypatch.setattr(ref_fractals, "escape_time", wrong_escape_time)
    report = fractals.compare_fractals(gpu, ref_fractals.render_fractal(view))
    assert not report.passed and report.iteration_mismatch > 50
