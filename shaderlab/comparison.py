"""Comparing a frame with its reference, stage by stage: coverage, triangle ids, depth,
colour. Exact where the rules are exact; pixels the reference marks ambiguous are counted
separately rather than hidden under a loose global threshold."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from shaderlab.conventions import DEPTH_MAX
from shaderlab.registry import OUTPUTS, SHADING_MODES, TEXTURE_FILTERS, outputs_of
from shaderlab.scene import Frame

FLOAT32_UNIT = 2.0**-24
"""float32's unit roundoff: the relative error of one correctly rounded operation."""

EVALUATION_ULPS = 4
"""How many roundings of each term's size a driver's float32 plane evaluation may add up:
setting up the gradient, a0 and the two products and sums at the pixel."""


def derived_depth_bound(
    window: np.ndarray, barycentrics: np.ndarray, px: np.ndarray, py: np.ndarray, subpixel_bits: int
) -> np.ndarray:
    """The depth difference (24-bit units) a conformant driver may show at pixel centres
    (px, py) of triangles with unsnapped window corners `window` (N, 3, 3) and screen-space
    barycentrics (N, 3), when its arithmetic is not modelled (the `exact` profile):

        bound = ⌈D·(h·(|z_x| + |z_y|)·Σ_k|λ_k|  +  4u·(|z| + max_k|z_k| + (|z_x| + g_x)·(|px| + max_k|x_k|)
                                                      + (|z_y| + g_y)·(|py| + max_k|y_k|)))⌉ + 1

    with D = 2²⁴ − 1, z_x and z_y the plane's gradient per pixel, h half a subpixel at the
    context's subpixel bits and u = 2⁻²⁴. The first term is how far the depth plane moves
    at the pixel when each vertex moves by the driver's snapping error: moving vertex k by δ
    moves z by −λ_k·∇z·δ. The second is float32 evaluation: a few roundings of each term of
    z_0 + z_x·x + z_y·y (drivers evaluate the plane from the pixel origin, so the terms are
    as large as the gradient times the coordinates), where the gradient itself carries the
    rounding of its setup, g = (Σ|products in its numerator| + |z_x|·Σ|products in the area|)/|area|,
    large for slivers. The last unit is the legal choice between the two nearest integers.
    Degenerate triangles get the whole range."""
    v = np.asarray(window, dtype=np.float64)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    dx1, dy1, dz1 = x[:, 1] - x[:, 0], y[:, 1] - y[:, 0], z[:, 1] - z[:, 0]
    dx2, dy2, dz2 = x[:, 2] - x[:, 0], y[:, 2] - y[:, 0], z[:, 2] - z[:, 0]
    area = dx1 * dy2 - dx2 * dy1
    area_terms = np.abs(dx1 * dy2) + np.abs(dx2 * dy1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        zx = (dz1 * dy2 - dz2 * dy1) / area
        zy = (dx1 * dz2 - dx2 * dz1) / area
        gx = (np.abs(dz1 * dy2) + np.abs(dz2 * dy1) + np.abs(zx) * area_terms) / np.abs(area)
        gy = (np.abs(dx1 * dz2) + np.abs(dx2 * dz1) + np.abs(zy) * area_terms) / np.abs(area)
        lam = np.asarray(barycentrics, dtype=np.float64)
        h = 0.5 / (1 << subpixel_bits)
        snapping = h * (np.abs(zx) + np.abs(zy)) * np.abs(lam).sum(axis=1)
        z_here = np.abs((lam * z).sum(axis=1))
        evaluation = (
            EVALUATION_ULPS
            * FLOAT32_UNIT
            * (
                z_here
                + np.abs(z).max(axis=1)
                + (np.abs(zx) + gx) * (np.abs(px) + np.abs(x).max(axis=1))
                + (np.abs(zy) + gy) * (np.abs(py) + np.abs(y).max(axis=1))
            )
        )
        units = np.ceil(np.nan_to_num((snapping + evaluation) * DEPTH_MAX, nan=DEPTH_MAX, posinf=DEPTH_MAX))
    return np.minimum(units, DEPTH_MAX).astype(np.int64) + 1


def derived_line_depth_bound(ends: np.ndarray, subpixel_bits: int) -> np.ndarray:
    """The depth difference (24-bit units) a conformant driver may show on a line's
    fragments, for segments with window ends `ends` (N, 2, 3), when its arithmetic is not
    modelled (the `exact` profile):

        bound = ⌈D·(s·(1 + 2h) + 4u·(2·max_k|z_k| + s·(max_k|x_k| + max_k|y_k|)))⌉ + 1

    with s = |z₁ − z₀| / max(|x₁ − x₀|, |y₁ − y₀|) the depth change per pixel along the
    major axis. Drivers choose the parameter of a pixel differently: the projection of its
    centre (the specification), the major axis alone (llvmpipe) or a 2×2 quad's corner
    (softpipe), which puts it up to a pixel apart along the segment: s. Snapping the ends
    moves it by h (half a subpixel) at each end, and the rest is float32 evaluation, as in
    `derived_depth_bound`."""
    v = np.asarray(ends, dtype=np.float64)
    dx, dy, dz = (np.abs(v[:, 1, k] - v[:, 0, k]) for k in range(3))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        slope = np.where(dz == 0, 0.0, dz / np.maximum(dx, dy))
        h = 0.5 / (1 << subpixel_bits)
        evaluation = (
            EVALUATION_ULPS
            * FLOAT32_UNIT
            * (
                2 * np.abs(v[..., 2]).max(axis=1)
                + slope * (np.abs(v[..., 0]).max(axis=1) + np.abs(v[..., 1]).max(axis=1))
            )
        )
        units = np.ceil(np.nan_to_num((slope * (1 + 2 * h) + evaluation) * DEPTH_MAX, nan=DEPTH_MAX, posinf=DEPTH_MAX))
    return np.minimum(units, DEPTH_MAX).astype(np.int64) + 1


def derived_point_depth_bound(window: np.ndarray) -> np.ndarray:
    """The same for points at window coordinates (N, 3): a point's depth is its vertex's,
    so only the float32 evaluation of its window z and the last unit's rounding remain."""
    z = np.abs(np.asarray(window, dtype=np.float64)[:, 2])
    return np.ceil(EVALUATION_ULPS * FLOAT32_UNIT * z * DEPTH_MAX).astype(np.int64) + 1


TRACE_ULPS = 6
"""How many roundings of each term's size a float32 ray tracer's hit distance and window
depth may add up: the primary ray from the inverse view-projection, Möller–Trumbore's
cross and dot products and its reciprocal, the hit point and its projection (more than
a plane's EVALUATION_ULPS; 4 left one glass-sphere silhouette pixel of benchmarks/
global_illumination.py's scene 6% over, 6 leaves every scene measured at most 0.75 of it)."""


def traced_depth_bound(view_projection, origins, directions, t, corners) -> np.ndarray:
    """The window depth difference (24-bit units) a float32 ray tracer may show at first
    hits t along rays (origins, unit directions) (N, 3) on triangles `corners` (N, 3, 3):

        bound = ⌈D·(|∂z/∂t|·δt + δz)⌉ + 1,   δt = T·u·(|o| + |a| + t) / max(|n·d|, 10⁻³)

    with z = (c_z / c_w + 1) / 2 the window depth of the hit p = o + t·d (c = VP·p), n the
    triangle's unit normal, a its first corner, u = 2⁻²⁴ and T = TRACE_ULPS. δt is the hit
    distance's error: a few roundings of the sizes in o − a and t, divided by how obliquely the
    ray meets the plane (along the ray, an error across the plane is 1/cos larger); δz is the
    projection's, T·u·(Σ|VP₂ₖ·pₖ| + |c_z/c_w|·Σ|VP₃ₖ·pₖ|) / (2|c_w|). The last unit is the
    legal choice between the two nearest integers."""
    vp = np.asarray(view_projection, dtype=np.float64)
    o, d, t = (np.asarray(a, dtype=np.float64) for a in (origins, directions, t))
    c = np.asarray(corners, dtype=np.float64)
    p = np.column_stack([o + t[:, None] * d, np.ones(len(t))])
    cz, cw = p @ vp[2], p @ vp[3]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dz_dt = np.abs((d @ vp[2, :3]) * cw - cz * (d @ vp[3, :3])) / (2 * cw * cw)
        n = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
        cos = np.abs((n * d).sum(axis=1)) / np.linalg.norm(n, axis=1)
        size = np.linalg.norm(o, axis=1) + np.linalg.norm(c[:, 0], axis=1) + np.abs(t)
        dt = TRACE_ULPS * FLOAT32_UNIT * size / np.maximum(np.nan_to_num(cos), 1e-3)
        projection = (np.abs(p * vp[2]).sum(axis=1) + np.abs(cz / cw) * np.abs(p * vp[3]).sum(axis=1)) / np.abs(cw)
        dz = TRACE_ULPS * FLOAT32_UNIT * projection / 2
        units = np.ceil(np.nan_to_num((dz_dt * dt + dz) * DEPTH_MAX, nan=DEPTH_MAX, posinf=DEPTH_MAX))
    return np.minimum(units, DEPTH_MAX).astype(np.int64) + 1


def color_bound(scene, options, reference: Frame | None = None):
    """The policy's per-channel colour bound (unorm8 units) for a scene and options: the
    looser of the shading mode's (ShadingMode.color_bound: exact where nothing is
    interpolated, then one or two units for float32 arithmetic on the GPU against float64
    here) and those of the texture filters its materials and environment use (TextureFilter.color_bound;
    nearest filters are exact only away from texel and mip-level boundaries, which
    callers excuse themselves, see reference.render.texture_coordinates).

    With sRGB output and textures, and the reference frame given, the bound is per pixel
    and channel (an (H, W, 4) array, see `srgb_bounds`): the linear value may be off by
    the filter's bound less the one unit of its own final rounding (a texel one unit off,
    for bilinear), and that is carried through the sRGB curve, whose slope reaches 12.92."""
    filters = [t.filter for m in scene.meshes for t in (m.material.texture, m.material.normal_map) if t is not None]
    if scene.environment is not None:  # the skybox and reflective materials sample it
        filters.append(scene.environment.filter)
    modes = {options.shading} | {m.shading for m in scene.meshes if m.shading}  # a mesh's own mode too
    bound = max([SHADING_MODES[m].color_bound for m in modes] + [TEXTURE_FILTERS[f].color_bound for f in filters])
    texture_bound = max([TEXTURE_FILTERS[f].color_bound for f in filters], default=0)
    encoded = options.color_space == "srgb" and SHADING_MODES[options.shading].lit
    if reference is None or reference.color is None or not encoded or texture_bound == 0:
        return bound
    bounds = srgb_bounds(reference.color, bound, texture_bound - 1)
    bounds[~reference.covered] = bound  # the background is written as given, not encoded
    return bounds


def _srgb(x):
    """shading.linear_to_srgb, repeated here on purpose: a bound must not move with the
    code it bounds."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def _srgb_inverse(c):
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def srgb_bounds(reference_color: np.ndarray, bound: int, linear_error: int) -> np.ndarray:
    """Per-pixel, per-channel bounds (H, W, 4) for sRGB-encoded frames whose linear value,
    before encoding, may differ by up to `linear_error` unorm8 units (llvmpipe's 8-bit
    texture filtering rounds a texel one unit differently where a coordinate falls on a
    1/256 boundary; measured: under one unit in linear output, 4 units after encoding).

    The reference's encoded value b came from a linear x in [S⁻¹((b − ½)/255),
    S⁻¹((b + ½)/255)]; the GPU's from some x' within e = linear_error/255 of it, so its
    encoded value is within 255·max(S(hi + e) − S(hi), S(lo) − S(lo − e)) of b, plus ½ for
    its own rounding. S is steepest in its linear toe (slope 12.92: up to 13 units for
    e = 1/255 in the darkest pixels) and flatter than 1 above linear 0.21 (encoded 125),
    where the bound stays `bound`. Alpha is not encoded: its bound is `bound`."""
    b = reference_color.astype(np.float64)
    e = linear_error / 255.0
    lo, hi = _srgb_inverse((b - 0.5) / 255), _srgb_inverse((b + 0.5) / 255)
    spread = 255 * np.maximum(_srgb(hi + e) - _srgb(hi), _srgb(lo) - _srgb(np.maximum(lo - e, 0)))
    bounds = np.maximum(bound, np.ceil(spread + 0.5)).astype(np.int64)
    bounds[..., 3] = bound
    return bounds


# --- The bias stage --------------------------------------------------------------------------

BIAS_K = 3.0
"""How many worst-case standard errors the mean signed colour difference may reach (see
`bias_bound`)."""

BIAS_FLOOR = 0.1
"""The least bias bound, in unorm8 units (see `bias_bound`): a tenth of a unit, about twice
the largest mean a scene that passes every other stage shows on llvmpipe or softpipe
(+0.054, benchmarks/bias.py)."""


def bias_bound(color_tolerance, judged: np.ndarray) -> np.ndarray:
    """The bound (unorm8 units, one per channel R, G, B, A) on the mean signed colour
    difference, GPU − reference, over the `judged` pixels ((H, W) bool), when each pixel
    and channel may differ by up to `color_tolerance` (one bound b, or b_i per pixel and
    channel):

        bound = max(BIAS_FLOOR, BIAS_K · √(Σ_i b_i²) / N)      (= max(floor, 3·b/√N) for one b)

    Why. A legal difference d_i = G_i − R_i, |d_i| ≤ b_i, is a rounding difference: both
    sides compute nearly the same value (float32 there, float64 or a modelled arithmetic
    here) and round it to the nearest unorm8; which way a value near a rounding boundary
    goes depends on the last bits of the arithmetic, which have no preferred sign. So the
    mean of legal differences over N pixels is 0 up to its standard error, and a variable
    confined to ±b_i has a variance of at most b_i² (Popoviciu's inequality), so that error
    is at most √(Σ b_i²)/N. Three of those leave room for what independence does not
    cover: neighbouring pixels see nearly the same unrounded values, so their differences
    come in runs.

    The floor is what the model leaves out, where 3·b/√N falls to hundredths on large
    frames: an arithmetic that errs the same way everywhere by a small ε shows as a mean
    of about ε (rounding keeps the mean of an offset), e.g. llvmpipe's 8-bit texture
    filter weights under the `exact` profile (+0.054 on the trilinear plane with a LOD
    bias), and a half unit that a resolve or filter may legally round either way (+0.030
    for llvmpipe's 2×2 SSAA resolve of the unlit demo scene). benchmarks/bias.py prints
    every measured mean against this bound, per scene and driver: at most 0.54 of it on
    llvmpipe and 0.08 on softpipe, where every other stage passes.

    What it catches: a change by a fraction δ on a share f of the judged pixels, whose
    mean value in a channel is v̄, moves that channel's mean by about δ·f·v̄: darkening
    half of a sphere of mean value 130 by 1% moves it by 0.65 units, against a bound of
    0.19 on 48×48 pixels (N ≈ 1,000, b = 2) and 0.1 on larger frames, which a per-pixel
    bound of 2 units cannot see."""
    t = np.asarray(color_tolerance, dtype=np.float64)
    n = int(judged.sum())
    if n == 0:
        return np.full(4, BIAS_FLOOR)
    b = np.broadcast_to(t, judged.shape + (4,))[judged] if t.ndim else np.full((n, 4), float(t))
    return np.maximum(BIAS_FLOOR, BIAS_K * np.sqrt((b**2).sum(axis=0)) / n)


def judged_pixels(frame: Frame, reference: Frame) -> np.ndarray:
    """The pixels the bias stage takes its mean over: outside the reference's ambiguous
    mask, where both frames drew the same triangle (where both have ids; where both drew,
    with depth alone); every pixel outside the mask when neither tells coverage."""
    clear = ~_ambiguous(reference)
    same = _mismatch_masks(frame, reference, 1)["same"]
    return clear if same is None else same & clear


@dataclass(frozen=True)
class Bounds:
    """The comparison policy's bounds for one scene (policy_bounds): colour per channel in
    unorm8 units (one, or one per pixel and channel), depth in 24-bit units (None: the
    reference's per-pixel Frame.depth_bound, derived_depth_bound) and the bias bound per
    channel R, G, B, A (bias_bound)."""

    color: int | np.ndarray
    depth: int | None
    bias: np.ndarray

    def compare(self, frame: Frame, reference: Frame) -> Comparison:
        return compare(
            frame, reference, depth_tolerance=self.depth, color_tolerance=self.color, bias_tolerance=self.bias
        )


def policy_bounds(scene, options, reference: Frame, *, color=None, depth=None, bias=None) -> Bounds:
    """The bounds a GPU frame of `scene` rendered with `options` must meet against its
    `reference` frame: the one policy that `shaderlab compare` and the pytest plugin's
    assert_matches_reference use, so the same frames get the same verdict.

    colour: color_bound(scene, options, reference) (per pixel under sRGB output of
    filtered textures); depth: the reference's per-pixel derived bound where it carries
    one (profiles whose depth_bound is "derived", i.e. `exact`), else one unit (both sides
    may round depth to either nearest unit); bias: bias_bound of the colour bound in force
    over the pixels the reference drew outside its ambiguous mask.

    color=, depth=, bias=: a caller's own bound replaces the policy's (a stated bound
    replaces, it never merges); the bias bound then follows the colour bound in force."""
    color = color_bound(scene, options, reference) if color is None else _color_tolerance(color, reference.shape + (4,))
    if depth is None and reference.depth_bound is None:
        depth = 1
    bias = bias_bound(color, judged_pixels(reference, reference)) if bias is None else _bias_tolerance(bias)
    return Bounds(color=color, depth=depth, bias=bias)


DIFF_GAIN = 64
"""The amplified difference image shows a colour difference of d units as d·64 grey."""

MISMATCH_COLORS = {
    "coverage": (255, 0, 0),  # one side drew the pixel, the other did not
    "triangle_id": (255, 0, 255),  # both drew it, with different triangles
    "depth": (255, 255, 0),  # same triangle, depth beyond the tolerance
}
AMBIGUOUS_TINT = (0, 70, 160)


STAGES = ("coverage", "triangle_id", "depth", "color", "bias")
"""The comparison's stages, in the order a failure is reported."""

STAGE_NEEDS = {
    "coverage": "triangle_id or depth",
    "triangle_id": "triangle_id",
    "depth": "depth",
    "color": "color",
    "bias": "color",
}
"""The outputs (RenderOptions.outputs) each stage needs in both frames."""


CORE_OUTPUTS = ("color", "depth", "triangle_id")
"""The outputs STAGES check; every other registered output is its own stage (output_stages)."""


def output_stages() -> tuple:
    """The stages of the other outputs (the G-buffer's), in registry order: an "id" output
    is checked exactly where both frames drew (right after triangle ids in first_failure),
    a "float" one within its Output.bound where both drew the same triangle (after colour).
    The global model's components (direct, reflected, transmitted) have no GPU twin yet,
    so no stage: their sum is the colour, which is judged."""
    return tuple(name for name in outputs_of("local") if name not in CORE_OUTPUTS)


@dataclass(frozen=True)
class OutputCheck:
    """One G-buffer output's stage: on `compared` pixels (both drew, the same triangle
    where both have ids, outside the reference's ambiguous mask), the largest difference
    per component, how many pixels exceed the bound, and the bound itself (0 for ids;
    for floats absolute + relative · scale, `scale` the largest |reference value| drawn:
    output_bound)."""

    name: str
    compared: int
    max_diff: float
    over: int
    bound: float

    def line(self) -> str:
        if OUTPUTS[self.name].kind == "id":
            return f"{self.name} mismatches: {self.over} of {self.compared} pixels both drew"
        return (
            f"{self.name} on {self.compared} pixels: max |diff| {self.max_diff:.3g}, {self.over} over bound "
            f"{self.bound:.3g}"
        )


def output_bound(name: str, reference: np.ndarray, select: np.ndarray) -> float:
    """The bound a float output's components must meet: Output.bound.absolute +
    Output.bound.relative · (the largest |component| of the reference on `select`), the
    second term for outputs in world or texture units (position, uv), whose rounding
    scales with the scene."""
    bound = OUTPUTS[name].bound
    if bound is None:
        raise ValueError(f"output {name!r} is not a float output: it has no registered bound")
    scale = float(np.abs(reference[select]).max(initial=0.0))
    return bound.absolute + bound.relative * scale


@dataclass(frozen=True)
class Comparison:
    """The outcome of compare(); counts are pixels. "outside" means outside the
    reference's ambiguous mask, where the rules demand an exact match. A stage whose
    outputs are not in both frames is in `unchecked`, its counts 0."""

    pixels: int
    ambiguous: int
    coverage_mismatch: int
    coverage_mismatch_ambiguous: int
    id_mismatch: int
    id_mismatch_ambiguous: int
    depth_compared: int
    depth_max_diff: int
    depth_over_tolerance: int
    color_max_diff: int
    color_over_tolerance: int
    color_exact_fraction: float
    depth_tolerance: int
    color_tolerance: int | np.ndarray  # a bound, or one per pixel and channel (color_bound)
    frame: Frame = field(repr=False)
    reference: Frame = field(repr=False)
    lost: int = 0  # the reference's pixels whose fragments all fell on the cleared depth
    drawn: int | None = 0  # pixels the reference drew (None: unknown, it has neither ids nor depth)
    depth_tolerance_derived: bool = False  # depth_tolerance is the largest of the reference's per-pixel bounds
    unchecked: tuple = ()  # stages (STAGES) that could not be checked: their outputs are not in both frames
    outputs: dict = field(default_factory=dict)  # G-buffer output name -> OutputCheck, where both frames hold it
    bias: tuple = (0.0, 0.0, 0.0, 0.0)  # mean signed colour difference, GPU − reference, per channel (RGBA)
    bias_tolerance: tuple = (BIAS_FLOOR,) * 4  # its bound per channel (bias_bound, or the caller's)
    bias_compared: int = 0  # the pixels it is the mean over (judged_pixels)

    @property
    def bias_max(self) -> float:
        """The mean signed difference of the channel farthest from 0 (signed)."""
        return float(max(self.bias, key=abs))

    @property
    def bias_over(self) -> tuple:
        """The channels (of "RGBA") whose mean signed difference exceeds its bound."""
        return tuple("RGBA"[c] for c in range(4) if abs(self.bias[c]) > self.bias_tolerance[c])

    @property
    def bias_ratio(self) -> float:
        """max over channels of |mean signed difference| / its bound: over 1 fails."""
        return float(max(abs(m) / t for m, t in zip(self.bias, self.bias_tolerance, strict=True)))

    @property
    def ambiguous_fraction(self) -> float:
        return self.ambiguous / self.pixels

    @property
    def checked(self) -> tuple:
        return tuple(stage for stage in STAGES if stage not in self.unchecked) + tuple(self.outputs)

    @property
    def first_failure(self) -> str | None:
        """The earliest checked stage that differs outside ambiguous pixels, or None.
        Before them: "depth range", when the reference drew nothing although fragments
        covered pixels, all at the cleared depth (the near/far range cannot hold the
        scene): two empty frames agree, but nothing was tested, so that is no pass."""
        if self.lost and self.drawn == 0:
            return "depth range"
        if self.coverage_mismatch:
            return "coverage"
        if self.id_mismatch:
            return "triangle_id"
        for name, check in self.outputs.items():
            if check.over and OUTPUTS[name].kind == "id":
                return name
        if self.depth_over_tolerance:
            return "depth"
        if self.color_over_tolerance:
            return "color"
        if "bias" not in self.unchecked and self.bias_over:
            return "bias"
        for name, check in self.outputs.items():
            if check.over:
                return name
        return None

    @property
    def passed(self) -> bool:
        """No checked stage differs (see `unchecked` for those that were not checked)."""
        return self.first_failure is None

    def summary(self) -> str:
        lines = [f"pixels {self.pixels}, ambiguous {self.ambiguous} ({100 * self.ambiguous_fraction:.2f}%)"]
        stage_lines = {
            "coverage": f"coverage mismatches: {self.coverage_mismatch} outside ambiguous, "
            f"{self.coverage_mismatch_ambiguous} inside",
            "triangle_id": f"triangle_id mismatches: {self.id_mismatch} outside ambiguous, "
            f"{self.id_mismatch_ambiguous} inside",
            "depth": f"depth (24-bit units) on {self.depth_compared} pixels: max |diff| {self.depth_max_diff}, "
            f"{self.depth_over_tolerance} over tolerance "
            + (
                f"(derived per pixel, up to {self.depth_tolerance})"
                if self.depth_tolerance_derived
                else f"{self.depth_tolerance}"
            ),
            "color": f"color (unorm8): max |diff| {self.color_max_diff}, {self.color_over_tolerance} pixels over bound "
            f"{self._bound_text()}, {100 * self.color_exact_fraction:.3f}% exactly equal",
            "bias": f"bias (mean signed colour difference, GPU − reference, on {self.bias_compared} pixels): "
            + " ".join(f"{c} {m:+.3f}" for c, m in zip("RGBA", self.bias, strict=True))
            + f"; bound ±{self._bias_bound_text()}"
            + (f"; over in {', '.join(self.bias_over)}" if self.bias_over else ""),
        }
        for stage in STAGES:
            if stage in self.unchecked:
                lines.append(f"{stage}: not checked ({self._missing(stage)})")
            else:
                lines.append(stage_lines[stage])
        lines += [check.line() for check in self.outputs.values()]
        lines += [
            f"{name}: not checked ({self._missing(name)})"
            for name in output_stages()
            if name not in self.outputs and name in self.frame.outputs + self.reference.outputs
        ]
        if self.lost:
            lines.append(
                f"lost to the depth range: {self.lost} pixels had fragments, all at the cleared depth "
                f"2^24-1 (never stored): raise the camera's near plane, or bring the far plane in"
            )
        if self.first_failure == "depth range":
            lines.append(
                "FAILED: nothing was drawn: every fragment fell at the far end of the 24-bit depth range; "
                "raise the camera's near plane"
            )
        elif self.passed:
            lines.append(
                "PASSED"
                + (
                    f" (checked: {', '.join(self.checked)}; not checked: {', '.join(self.unchecked)})"
                    if self.unchecked
                    else ""
                )
            )
        else:
            lines.append(f"FAILED: first differing stage is {self.first_failure}")
        return "\n".join(lines)

    def _missing(self, stage: str) -> str:
        """Which frame lacks what `stage` needs."""
        need = STAGE_NEEDS.get(stage, stage)
        names = need.split(" or ")
        lacking = [
            side
            for side, frame in (("GPU", self.frame), ("reference", self.reference))
            if not any(getattr(frame, name) is not None for name in names)
        ]
        return f"{' and '.join(lacking)} frame{'s have' if len(lacking) > 1 else ' has'} no {need}"

    def _bias_bound_text(self) -> str:
        t = self.bias_tolerance
        return f"{t[0]:.3f}" if len(set(t)) == 1 else " ".join(f"{c} {v:.3f}" for c, v in zip("RGBA", t, strict=True))

    def _bound_text(self) -> str:
        t = np.asarray(self.color_tolerance)
        return str(int(t)) if t.ndim == 0 else f"{int(t.min())}..{int(t.max())} (per pixel)"

    def diff_image(self) -> np.ndarray:
        """(H, W, 3) uint8: the colour difference amplified DIFF_GAIN times in grey (black
        without colour in both frames), ambiguous pixels tinted blue, and mismatches of the
        checked stages painted in MISMATCH_COLORS."""
        a, b = self.frame, self.reference
        image = np.zeros(b.shape + (3,), np.uint8)
        if a.color is not None and b.color is not None:  # "color" not in self.unchecked
            diff = np.abs(a.color.astype(np.int16) - b.color.astype(np.int16)).max(axis=2)
            image[:] = np.clip(diff * DIFF_GAIN, 0, 255).astype(np.uint8)[..., None]
        amb = _ambiguous(b)
        image[amb] = np.maximum(image[amb], np.array(AMBIGUOUS_TINT, np.uint8))
        masks = _mismatch_masks(
            a, b, _depth_tolerance(b, None if self.depth_tolerance_derived else self.depth_tolerance)
        )
        for stage in ("depth", "triangle_id", "coverage"):
            if masks[stage] is not None:
                image[masks[stage]] = MISMATCH_COLORS[stage]
        return image

    def write_images(self, directory, stem: str = "compare") -> list[str]:
        """Write <stem>_gpu.png, <stem>_reference.png, <stem>_diff.png and
        <stem>_side_by_side.png (the three next to each other) into `directory` (made if
        missing), each atomically (atomic.write_png); a frame without colour is shown by
        its depth in grey (near is bright), or its coverage. `stem` is a file-name prefix:
        one with a path separator or a leading dot-dot would write elsewhere and is refused."""
        from shaderlab.io.atomic import check_stem, write_png

        check_stem(stem)
        os.makedirs(directory, exist_ok=True)
        rgb = [picture(self.frame), picture(self.reference), self.diff_image()]
        gap = np.full((rgb[0].shape[0], 4, 3), 255, np.uint8)
        images = {
            "gpu": rgb[0],
            "reference": rgb[1],
            "diff": rgb[2],
            "side_by_side": np.concatenate([rgb[0], gap, rgb[1], gap, rgb[2]], axis=1),
        }
        paths = []
        for name, img in images.items():
            paths.append(write_png(os.path.join(os.fspath(directory), f"{stem}_{name}.png"), img))
        return paths

    def _repr_html_(self) -> str:
        """How Jupyter shows a comparison: the verdict, the GPU image, the reference and the
        amplified difference (PNG data URIs at an integer zoom, pixelated), and a table of
        the stage counts (the lines of `summary`)."""
        import base64
        import html

        from shaderlab.io.outputs import encode_png

        lines = self.summary().splitlines()
        verdict, counts = lines[-1], lines[:-1]
        h, w = self.reference.shape
        zoom = max(1, 256 // max(h, w))
        figures = []
        for caption, image in (
            ("GPU", picture(self.frame)),
            ("reference", picture(self.reference)),
            (f"difference ×{DIFF_GAIN}", self.diff_image()),
        ):
            data = base64.b64encode(encode_png("color", image)).decode("ascii")
            figures.append(
                f"<figure style='margin:0 8px 0 0'><img src='data:image/png;base64,{data}' width='{w * zoom}' "
                f"height='{h * zoom}' style='image-rendering:pixelated' alt='{caption}'>"
                f"<figcaption>{caption}</figcaption></figure>"
            )
        rows = "".join(
            "<tr>"
            + "".join(f"<td style='text-align:left'>{html.escape(c)}</td>" for c in line.split(": ", 1))
            + "</tr>"
            for line in counts
        )
        colour = "#176b17" if self.passed else "#a01010"
        return (
            f"<div class='shaderlab-comparison'><p style='color:{colour};font-weight:600'>{html.escape(verdict)}</p>"
            f"<div style='display:flex'>{''.join(figures)}</div><table>{rows}</table></div>"
        )


def picture(frame: Frame) -> np.ndarray:
    """(H, W, 3) uint8 to look at: Frame.picture (the colour, else the depth in grey, else coverage)."""
    return frame.picture()


def _ambiguous(reference: Frame) -> np.ndarray:
    if reference.ambiguous is None:
        return np.zeros(reference.shape, bool)
    return reference.ambiguous


def _depth_tolerance(reference: Frame, depth_tolerance: int | None):
    """The depth bound per pixel: the one given, or else the reference's derived bound
    (profiles with depth_bound="derived"), or else one unit."""
    if depth_tolerance is not None:
        return depth_tolerance
    if reference.depth_bound is not None:
        return reference.depth_bound.astype(np.int64)
    return 1


def _mismatch_masks(a: Frame, b: Frame, depth_tolerance) -> dict:
    """Per stage, the pixels that differ (None where the stage cannot be checked), and the
    depth differences on the pixels where depth is compared: where both drew the same
    triangle, or without ids in both, where both drew. depth_tolerance: one bound, or one
    per pixel (_depth_tolerance)."""
    have = {
        name: getattr(a, name) is not None and getattr(b, name) is not None
        for name in ("triangle_id", "depth", "color")
    }
    masks: dict[str, np.ndarray | None] = dict.fromkeys(("coverage", "triangle_id", "depth", "depth_diff", "same"))
    if not all(f.triangle_id is not None or f.depth is not None for f in (a, b)):
        return masks  # coverage unknown, and so every stage after it (ids and depth need it)
    cov_a, cov_b = a.covered, b.covered
    masks["coverage"] = cov_a != cov_b
    same = cov_a & cov_b
    if have["triangle_id"]:
        same_id = same & (a.triangle_id == b.triangle_id)
        masks["triangle_id"] = same & ~same_id
        same = same_id
    masks["same"] = same
    if have["depth"]:
        depth_diff = np.abs(a.depth_units.astype(np.int64) - b.depth_units.astype(np.int64))
        masks["depth_diff"] = np.where(same, depth_diff, 0)
        masks["depth"] = same & (depth_diff > depth_tolerance)
    return masks


def _color_tolerance(tolerance, shape):
    """A colour bound as compare takes it: an integer >= 0, or integers >= 0 per pixel and
    channel (anything that broadcasts to the frame's (H, W, 4)); anything else is refused."""
    if isinstance(tolerance, (bool, np.bool_)):
        raise ValueError(f"color_tolerance must be an integer >= 0 (unorm8 units), got {tolerance!r}")
    if isinstance(tolerance, (int, np.integer)):
        if tolerance < 0:
            raise ValueError(f"color_tolerance must be an integer >= 0 (unorm8 units), got {tolerance!r}")
        return int(tolerance)
    t = np.asarray(tolerance)
    if t.dtype.kind not in "iu" or (t.size and t.min() < 0):
        raise ValueError(
            f"color_tolerance must be integers >= 0 (unorm8 units), got {t.dtype} "
            f"from {t.min(initial=0)} to {t.max(initial=0)}"
        )
    try:
        np.broadcast_to(t, shape)
    except ValueError:
        raise ValueError(f"color_tolerance of shape {t.shape} does not fit frames of shape {shape}") from None
    return t


def _bias_tolerance(tolerance) -> np.ndarray:
    """A bias bound as compare takes it: a number > 0, or four (R, G, B, A), in unorm8 units."""
    t = np.asarray(tolerance, dtype=object)
    values = [t.item()] * 4 if t.ndim == 0 else list(t.ravel()) if t.shape == (4,) else None
    if values is None or not all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) and v > 0
        for v in values
    ):
        raise ValueError(
            f"bias_tolerance must be a number > 0 (unorm8 units), or four of them (R, G, B, A), got {tolerance!r}"
        )
    return np.array(values, dtype=np.float64)


def compare(
    frame: Frame,
    reference: Frame,
    depth_tolerance: int | None = None,
    color_tolerance: int | np.ndarray = 0,
    bias_tolerance: float | Sequence[float] | np.ndarray | None = None,
) -> Comparison:
    """Compare `frame` (usually the GPU's) with `reference` (whose `ambiguous` mask says
    where an exact match is not demanded), stage by stage, on the outputs both hold:
    coverage (from ids, or from depth without them), triangle ids, then depth as 24-bit
    integers on pixels where both drew the same triangle (without ids in both: where both
    drew) within `depth_tolerance` units, or where it is None within the reference's
    per-pixel `depth_bound` (the `exact` profile: `derived_depth_bound`), or else one
    unit; then colour per channel in unorm8 units against `color_tolerance`: one bound,
    or an (H, W, 4) array of them (color_bound); then the bias: the mean signed colour
    difference per channel over the judged pixels (judged_pixels) against
    `bias_tolerance` (one bound, or four, per channel), or where it is None against
    bias_bound(color_tolerance, those pixels). A stage whose outputs are not in both
    frames is reported as not checked (Comparison.unchecked); frames that share no
    output are refused. policy_bounds gives all three bounds for a scene."""
    if frame.shape != reference.shape:
        raise ValueError(f"frames differ in size: {frame.shape} vs {reference.shape}")
    if depth_tolerance is not None and (not isinstance(depth_tolerance, (int, np.integer)) or depth_tolerance < 0):
        raise ValueError(f"depth_tolerance must be an integer >= 0 (24-bit units) or None, got {depth_tolerance!r}")
    color_tolerance = _color_tolerance(color_tolerance, reference.shape + (4,))
    tolerance = _depth_tolerance(reference, depth_tolerance)
    derived = not np.isscalar(tolerance)
    m = _mismatch_masks(frame, reference, tolerance)
    has_color = frame.color is not None and reference.color is not None
    unchecked = tuple(stage for stage in STAGES if (not has_color if stage in ("color", "bias") else m[stage] is None))
    amb = _ambiguous(reference)
    clear = ~amb

    def count(mask):
        return (0, 0) if mask is None else (int((mask & clear).sum()), int((mask & amb).sum()))

    color_max = color_over = bias_compared = 0
    color_exact = 1.0
    bias: tuple[float, ...] = (0.0,) * 4
    stated_bias = None if bias_tolerance is None else _bias_tolerance(bias_tolerance)
    bias_bounds = stated_bias if stated_bias is not None else np.full(4, BIAS_FLOOR)
    if frame.color is not None and reference.color is not None:  # "color" not in unchecked
        channel_diff = np.abs(frame.color.astype(np.int16) - reference.color.astype(np.int16))
        color_diff = channel_diff.max(axis=2)
        over = (channel_diff > np.broadcast_to(color_tolerance, channel_diff.shape)).any(axis=2)
        color_max = int(color_diff[clear].max(initial=0))
        color_over = int((over & clear).sum())
        color_exact = float((color_diff[clear] == 0).mean()) if clear.any() else 1.0
        judged = clear if m["same"] is None else m["same"] & clear
        signed = frame.color[judged].astype(np.float64) - reference.color[judged].astype(np.float64)
        bias_compared = int(judged.sum())
        bias = tuple(float(v) for v in signed.mean(axis=0)) if bias_compared else (0.0,) * 4
        bias_bounds = bias_bound(color_tolerance, judged) if stated_bias is None else stated_bias
    (coverage, coverage_amb), (ids, ids_amb) = count(m["coverage"]), count(m["triangle_id"])
    compared = m["same"] if m["depth"] is not None else np.zeros(amb.shape, bool)
    checks = _output_checks(frame, reference, m, clear)
    if len(unchecked) == len(STAGES) and not checks:
        raise ValueError(
            f"nothing to compare: the GPU frame holds {', '.join(frame.outputs)}, the reference "
            f"{', '.join(reference.outputs)}; render both with the outputs to compare"
        )
    return Comparison(
        pixels=int(amb.size),
        ambiguous=int(amb.sum()),
        coverage_mismatch=coverage,
        coverage_mismatch_ambiguous=coverage_amb,
        id_mismatch=ids,
        id_mismatch_ambiguous=ids_amb,
        depth_compared=int(compared.sum()),
        depth_max_diff=0 if m["depth"] is None else int(m["depth_diff"].max(initial=0)),
        depth_over_tolerance=count(m["depth"])[0],
        color_max_diff=color_max,
        color_over_tolerance=color_over,
        color_exact_fraction=color_exact,
        depth_tolerance=int(tolerance[compared].max(initial=1)) if derived else int(tolerance),
        color_tolerance=color_tolerance,
        frame=frame,
        reference=reference,
        lost=0 if reference.lost is None else int(reference.lost.sum()),
        drawn=int(reference.covered.sum())
        if reference.triangle_id is not None or reference.depth is not None
        else None,
        depth_tolerance_derived=derived,
        unchecked=unchecked,
        outputs=checks,
        bias=bias,
        bias_tolerance=tuple(float(v) for v in bias_bounds),
        bias_compared=bias_compared,
    )


def _output_checks(a: Frame, b: Frame, masks: dict, clear: np.ndarray) -> dict:
    """OutputCheck per G-buffer output both frames hold (output_stages), on the pixels
    outside the ambiguous mask where both drew (the same triangle, where ids say so; a
    frame with neither ids nor depth: where the reference's output is not empty)."""
    checks = {}
    for name in output_stages():
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            continue
        if masks["same"] is not None:
            where = masks["same"] & clear
        elif OUTPUTS[name].kind == "id":
            where = (x >= 0) & (y >= 0) & clear
        else:
            where = ~np.isnan(x).any(axis=-1) & ~np.isnan(y).any(axis=-1) & clear
        if OUTPUTS[name].kind == "id":
            differ = x[where] != y[where]
            checks[name] = OutputCheck(name, int(where.sum()), float(differ.any()), int(differ.sum()), 0.0)
            continue
        diff = np.abs(x[where].astype(np.float64) - y[where].astype(np.float64))
        bound = output_bound(name, y, where)
        over = ~(diff <= bound).all(axis=-1)  # NaN on one side only counts as over
        checks[name] = OutputCheck(
            name, int(where.sum()), float(np.nan_to_num(diff, nan=np.inf).max(initial=0.0)), int(over.sum()), bound
        )
    return checks
