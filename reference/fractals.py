"""Escape-time fractals on the reference side: the twin of shaders/fractal.glsl.

For each pixel's point p of the complex plane, iterate z <- z² + c from z_0 (Mandelbrot:
z_0 = 0, c = p; Julia: z_0 = p, c fixed) and count the iterations until |z|² > R². The
reference does exactly what the fragment shader does, in the same precision (float32, or
float64 where the driver has dvec2) and in the same order:

    p   = center + (pixel centre − size/2) · step           step = extent / (zoom · height)
    |z|² = x·x + y·y,   z <- ((x + y)·(x − y) + c_x,  (2x)·y + c_y)

each product and sum rounded (conventions.Profile.shader_arithmetic says whether the
driver contracts a·b + c into one fused multiply-add; llvmpipe and softpipe do not). So the
iteration counts are equal at every pixel; the reference marks a pixel `ambiguous` where
its orbit passed within float rounding of the escape radius (|z|² within ESCAPE_AMBIGUITY
of R² at some step), where a driver that rounds differently could count one more or one
less. Smooth colouring: ν = n + 1 − log2(log2 |z_n|), through a cosine palette.

The views, images, their comparison and the figures (Koch, L-systems, IFS, terrain) are
the shared model's (shaderlab/fractals.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shaderlab import conventions
from shaderlab.conventions import RuleTable
from shaderlab.fractals import ESCAPE_AMBIGUITY, PALETTE_PERIOD, FractalImage, FractalView
from shaderlab.registry import FRACTALS


def fma32(a, b, c) -> np.ndarray:
    """a·b + c rounded once to float32 (a fused multiply-add). The product of two float32
    numbers is exact in float64; the float64 sum is then rounded to odd (its last bit set
    when inexact), after which rounding to float32 is correct: float64 has more than
    2·24 + 2 bits."""
    a, b, c = (np.asarray(v, dtype=np.float32).astype(np.float64) for v in (a, b, c))
    p = a * b
    s = p + c
    # TwoSum: the exact rounding error of s = p + c
    bv = s - p
    err = (p - (s - bv)) + (c - bv)
    bits = s.view(np.int64)
    inexact_even = (err != 0) & (bits & 1 == 0) & np.isfinite(s)
    toward = np.where(err > 0, np.inf, -np.inf)
    s = np.where(inexact_even, np.nextafter(s, toward), s)
    return s.astype(np.float32)


def multiply_add(a, b, c):
    """a·b + c, the product rounded, then the sum: no fused multiply-add."""
    return a * b + c


@dataclass(frozen=True)
class ShaderArithmetic:
    """A shader arithmetic rule (conventions.Profile.shader_arithmetic): multiply_add(a, b,
    c) as the driver's compiler evaluates a·b + c, in the precisions (numpy type names) the
    reference models it in."""

    multiply_add: Callable
    precisions: tuple


SHADER_ARITHMETIC = RuleTable(
    "shader_arithmetic",
    {
        "separate": ShaderArithmetic(multiply_add, ("float32", "float64")),
        "fused": ShaderArithmetic(fma32, ("float32",)),  # no float64 reference for a fused multiply-add
    },
)


def _multiply_add(profile, dtype):
    """a·b + c as the profile's shader arithmetic evaluates it (SHADER_ARITHMETIC)."""
    p = conventions.get_profile(profile)
    arithmetic = SHADER_ARITHMETIC[p.shader_arithmetic]
    if np.dtype(dtype).name not in arithmetic.precisions:
        usable = [name for name, a in SHADER_ARITHMETIC.items() if np.dtype(dtype).name in a.precisions]
        raise ValueError(
            f"no {np.dtype(dtype).name} reference for {p.shader_arithmetic} shader arithmetic; use a profile with "
            f"shader_arithmetic {' or '.join(map(repr, usable))} or another precision "
            f"({', '.join(arithmetic.precisions)})"
        )
    return arithmetic.multiply_add


def pixel_points(view: FractalView, madd=None):
    """The complex point of every pixel centre, (x, y) arrays (H, W) in the view's precision
    with row 0 at the bottom (GL window order): center + (i + ½ − W/2, j + ½ − H/2)·step,
    the offsets exact, the product and the sum each rounded (by `madd`, the view's
    profile's multiply-add unless given)."""
    t = view.dtype
    assert view.center is not None  # FractalView.__post_init__ fills in the kind's default
    madd = madd or _multiply_add(view.profile, t)
    step, (cx, cy) = t(view.step), (t(v) for v in view.center)
    dx = np.arange(view.width, dtype=t) + t(0.5) - t(view.width / 2)
    dy = np.arange(view.height, dtype=t) + t(0.5) - t(view.height / 2)
    x, y = madd(dx, step, cx), madd(dy, step, cy)
    return np.broadcast_to(x, (view.height, view.width)).copy(), np.broadcast_to(
        y[:, None], (view.height, view.width)
    ).copy()


@dataclass(frozen=True)
class EscapeTime:
    """Per pixel (row 0 at the bottom): iterations n (int32), |z_n|² (float32) when it
    escaped (NaN where not), and whether the orbit came within rounding of the radius."""

    iterations: np.ndarray
    magnitude2: np.ndarray
    ambiguous: np.ndarray


def escape_time(view: FractalView) -> EscapeTime:
    """Iterate every pixel as shaders/fractal.glsl does: for n = 0, 1, …: |z|² = x·x + y·y;
    stop if |z|² > R²; else z <- ((x + y)(x − y) + c_x, (2x)·y + c_y). Only the pixels
    still iterating are carried from one step to the next."""
    t = view.dtype
    assert view.parameter is not None  # FractalView.__post_init__ fills in the kind's default
    madd = _multiply_add(view.profile, t)  # the profile resolved once for the whole image
    px, py = pixel_points(view, madd)
    x, y, cx, cy = (a.ravel() for a in FRACTALS[view.kind].start(px, py, tuple(t(v) for v in view.parameter)))
    r2 = t(view.escape_radius) * t(view.escape_radius)
    band = ESCAPE_AMBIGUITY[view.precision] * float(r2)
    count = x.size
    iterations = np.full(count, view.iterations, np.int32)
    magnitude2 = np.full(count, np.nan, np.float32)
    ambiguous = np.zeros(count, bool)
    alive = np.arange(count)
    x, y, cx, cy = (a.astype(t).copy() for a in (x, y, cx, cy))
    for n in range(view.iterations):
        m2 = madd(x, x, y * y)
        ambiguous[alive[np.abs(m2.astype(np.float64) - float(r2)) <= band]] = True
        escaped = m2 > r2
        if escaped.any():
            iterations[alive[escaped]] = n
            magnitude2[alive[escaped]] = m2[escaped]
            keep = ~escaped
            alive, x, y, cx, cy = alive[keep], x[keep], y[keep], cx[keep], cy[keep]
            if not len(alive):
                break
        x, y = madd(x + y, x - y, cx), madd(t(2) * x, y, cy)
    shape = (view.height, view.width)
    return EscapeTime(iterations.reshape(shape), magnitude2.reshape(shape), ambiguous.reshape(shape))


def smooth_iteration(n: np.ndarray, magnitude2: np.ndarray) -> np.ndarray:
    """ν = n + 1 − log2(log2 |z_n|) = n + 1 − log2(½ log2 |z_n|²), float32."""
    f = np.float32
    m2 = np.asarray(magnitude2, np.float32)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (np.asarray(n, f) + f(1) - np.log2(f(0.5) * np.log2(m2))).astype(f)


def palette(t: np.ndarray) -> np.ndarray:
    """A cosine palette, ½ + ½ cos(2π (t + (0, 0.1, 0.2))) per channel, float32 (…, 3)."""
    f = np.float32
    t = np.asarray(t, f)[..., None]
    phase = f(2 * math.pi) * (t + np.array([0.55, 0.65, 0.75], f))
    return (f(0.5) + f(0.5) * np.cos(phase)).astype(f)


def render_fractal(view: FractalView) -> FractalImage:
    """The reference image of `view`: escape_time, then smooth_iteration (or the integer
    count) through the palette; black inside the set."""
    from shaderlab.conventions import to_unorm8

    e = escape_time(view)
    escaped = e.iterations < view.iterations
    smooth = np.where(escaped, smooth_iteration(e.iterations, e.magnitude2), np.nan).astype(np.float32)
    value = smooth if view.smooth else e.iterations.astype(np.float32)
    rgb = np.where(escaped[..., None], palette(value / np.float32(PALETTE_PERIOD)), np.float32(0))
    color = np.concatenate([to_unorm8(rgb), np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)
    flip = (slice(None, None, -1),)
    return FractalImage(
        color=np.ascontiguousarray(color[flip]),
        iterations=np.ascontiguousarray(e.iterations[flip]),
        smooth=np.ascontiguousarray(smooth[flip]),
        ambiguous=np.ascontiguousarray(e.ambiguous[flip]),
    )
