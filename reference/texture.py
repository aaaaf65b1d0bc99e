"""Texture mapping: parameterisations, wrap modes, the filters (nearest, bilinear, bicubic,
nearest-mipmap, trilinear), mip chains and the level of detail, tangent frames for
normal maps.

Conventions (GL's): texture coordinate u runs along the texel rows, v along the columns
from the bottom of the picture; texel (i, j) has its centre at ((i + ½)/W, (j + ½)/H).
Samples are float RGBA in [0, 1] (texel / 255).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shaderlab.conventions import RuleTable
from shaderlab.derived import texture_levels
from shaderlab.reference.twins import twin
from shaderlab.registry import TEXTURE_FILTERS, WRAP_MODES
from shaderlab.scene import Texture

# --- Parameterisations, for meshes without uvs -------------------------------------------------


# --- Mip chains ----------------------------------------------------------------------------------


# --- Wrap modes ---------------------------------------------------------------------------------


def wrap_repeat(i: np.ndarray, n: int) -> np.ndarray:
    """i mod n."""
    return np.mod(i, n)


def wrap_mirror(i: np.ndarray, n: int) -> np.ndarray:
    """Mirrored repeat: 0..n−1, then n−1..0, and so on."""
    m = np.mod(i, 2 * n)
    return np.where(m < n, m, 2 * n - 1 - m)


def wrap_clamp(i: np.ndarray, n: int) -> np.ndarray:
    """Clamp to the edge texel."""
    return np.clip(i, 0, n - 1)


def wrap_index(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Texel index i (any integer) into 0..n−1 by the wrap mode named `mode`."""
    return twin(WRAP_MODES[mode].index, sys.modules[__name__])(i, n)


def _fetch(level: np.ndarray, i, j, wrap: str) -> np.ndarray:
    h, w = level.shape[:2]
    return level[wrap_index(j, h, wrap), wrap_index(i, w, wrap)].astype(np.float64) / 255.0


# --- Filters ------------------------------------------------------------------------------------


def sample_nearest(level: np.ndarray, u, v, wrap: str) -> np.ndarray:
    """The texel whose square contains (u·W, v·H): i = ⌊u·W⌋, j = ⌊v·H⌋."""
    h, w = level.shape[:2]
    return _fetch(level, np.floor(u * w).astype(np.int64), np.floor(v * h).astype(np.int64), wrap)


def lerp(a, b, w):
    """a + w·(b − a), in float."""
    return a + w * (b - a)


def lerp_unorm8(a, b, w8):
    """llvmpipe's lerp on RGBA8 textures: a and b integers 0..255, w8 an 8-bit weight in
    0..255, the result the integer a + ((b − a)·w8 + 128) >> 8."""
    return a + (((b - a) * w8 + 128) >> 8)


def bilinear_float(level: np.ndarray, u, v, wrap: str) -> np.ndarray:
    """The four texels around (x, y) = (u·W − ½, v·H − ½): two lerps along s, then one
    along t, with weights frac(x) and frac(y); floats in [0, 1]."""
    h, w = level.shape[:2]
    x, y = u * w - 0.5, v * h - 0.5
    i, j = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    a, b = (x - i)[:, None], (y - j)[:, None]

    def texel(di, dj):
        return _fetch(level, i + di, j + dj, wrap)

    bottom = lerp(texel(0, 0), texel(1, 0), a)
    top = lerp(texel(0, 1), texel(1, 1), a)
    return lerp(bottom, top, b)


def bilinear_unorm8(level: np.ndarray, u, v, wrap: str) -> np.ndarray:
    """llvmpipe's fixed-point `bilinear_float`: x and y rounded to 1/256 of a texel,
    (x·256 rounded) >> 8 the texel and its low 8 bits the weight, integer lerps
    (`lerp_unorm8`) on the 8-bit texels; 8-bit results."""
    h, w = level.shape[:2]
    x, y = u * w - 0.5, v * h - 0.5
    xf, yf = np.rint(x * 256).astype(np.int64), np.rint(y * 256).astype(np.int64)
    i, j, a, b = xf >> 8, yf >> 8, (xf & 255)[:, None], (yf & 255)[:, None]

    def texel(di, dj):
        return level[wrap_index(j + dj, h, wrap), wrap_index(i + di, w, wrap)].astype(np.int64)

    bottom = lerp_unorm8(texel(0, 0), texel(1, 0), a)
    top = lerp_unorm8(texel(0, 1), texel(1, 1), a)
    return lerp_unorm8(bottom, top, b)


def blend_unorm8(a, b, frac):
    """Two mip levels' 8-bit results blended with the weight ⌊256·frac(λ)⌋."""
    return lerp_unorm8(a, b, np.floor(frac * 256).astype(np.int64))


@dataclass(frozen=True)
class FilterArithmetic:
    """The arithmetic of bilinear and trilinear filtering of RGBA8 textures
    (conventions.Profile.filter_weights): bilinear(level, u, v, wrap) -> the 2×2 blend and
    blend(a, b, frac) -> two mip levels' results blended by frac(λ), both in `units` per 1."""

    bilinear: Callable
    blend: Callable
    units: float
    split: Callable  # x -> (⌊x⌋ as the texel, the weight of the next one), as `bilinear` splits it
    texel: Callable  # uint8 texels -> values in units
    lerp: Callable  # (a, b, weight from split) -> a + weight·(b − a) in units


def split_float(x):
    """x -> (⌊x⌋, frac x)."""
    i = np.floor(x).astype(np.int64)
    return i, x - i


def split_unorm8(x):
    """x rounded to 1/256: (its integer part, its low 8 bits), as `bilinear_unorm8`."""
    xf = np.rint(x * 256).astype(np.int64)
    return xf >> 8, xf & 255


FLOAT_WEIGHTS = FilterArithmetic(bilinear_float, lerp, 1.0, split_float, lambda t: t.astype(np.float64) / 255.0, lerp)
FILTER_WEIGHTS = RuleTable(
    "filter_weights",
    {
        "float": FLOAT_WEIGHTS,
        "unorm8": FilterArithmetic(
            bilinear_unorm8, blend_unorm8, 255.0, split_unorm8, lambda t: t.astype(np.int64), lerp_unorm8
        ),
    },
)


def sample_bilinear(level: np.ndarray, u, v, wrap: str, weights: FilterArithmetic = FLOAT_WEIGHTS) -> np.ndarray:
    """Bilinear filtering in the arithmetic `weights` (FILTER_WEIGHTS), as floats in [0, 1]."""
    return weights.bilinear(level, u, v, wrap) / weights.units


def cubic_weights(t: np.ndarray, a: float = -0.5) -> np.ndarray:
    """Keys' cubic convolution weights (Catmull-Rom for a = −½) of the four taps at
    distances 1 + t, t, 1 − t, 2 − t from the sample:
    k(x) = (a+2)|x|³ − (a+3)|x|² + 1 for |x| <= 1, a|x|³ − 5a|x|² + 8a|x| − 4a for 1 < |x| < 2."""

    def near(x):
        return (a + 2) * x**3 - (a + 3) * x**2 + 1

    def far(x):
        return a * x**3 - 5 * a * x**2 + 8 * a * x - 4 * a

    return np.stack([far(1 + t), near(t), near(1 - t), far(2 - t)], axis=-1)


def sample_bicubic(level: np.ndarray, u, v, wrap: str) -> np.ndarray:
    """Catmull-Rom on the 4×4 texels around (u·W − ½, v·H − ½); may overshoot [0, 1]."""
    h, w = level.shape[:2]
    x, y = u * w - 0.5, v * h - 0.5
    i, j = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    wx, wy = cubic_weights(x - i), cubic_weights(y - j)
    out = np.zeros((len(u), 4))
    for m in range(4):
        row = sum(wx[:, n, None] * _fetch(level, i + n - 1, j + m - 1, wrap) for n in range(4))
        out += wy[:, m, None] * row
    return out


def fast_log2(x: np.ndarray) -> np.ndarray:
    """Piecewise-linear log2, exact at powers of two: with x = 2^e·m, m in [1, 2),
    log2 x ≈ e + (m − 1). Its error is at most 0.086 (at m = 1/ln 2). log2 0 = −∞: where
    the footprint has no extent (uv constant over the quad) llvmpipe magnifies whatever
    the bias (measured up to the largest bias GL allows); frexp's 0 would read as −2."""
    m, e = np.frexp(x)  # x = m·2^e with m in [½, 1)
    return np.where(x > 0, (e - 1) + (2 * m - 1), -np.inf)


LOG2_TABLE_BITS = 8
"""Mesa's util_fast_log2 (softpipe's λ) looks log2 of the mantissa up in a table of
2^bits + 1 entries, log2(1 + i/2^bits), at the nearest entry: 8 bits in Mesa's current
source, 16 in older ones; the two give the same pixels on every scene measured here."""


def table_log2(x: np.ndarray, bits: int = LOG2_TABLE_BITS) -> np.ndarray:
    """util_fast_log2: the float32 exponent of x plus log2 of its mantissa rounded to the
    nearest of 2^bits steps (float32 table values)."""
    x = np.asarray(x, dtype=np.float32)
    raw = x.view(np.int32)
    exponent = ((raw & 0x7F800000) >> 23) - 127
    index = ((raw & 0x007FFFFF) + (1 << (22 - bits))) >> (23 - bits)
    table = np.log2(1.0 + np.arange((1 << bits) + 1) / (1 << bits)).astype(np.float32)
    return np.where(x > 0, exponent.astype(np.float32) + table[index], -np.inf).astype(np.float32)


def level_of_detail(texture: Texture, dudx, dvdx, dudy, dvdy, method: str = "exact") -> np.ndarray:
    """λ = log2 ρ + bias, clamped to [min_lod, max_lod], with ρ the larger of the
    footprint's two side lengths in texels, log2 ρ as the rule `method` computes it
    (TEXTURE_LODS)."""
    return TEXTURE_LODS[method].level(texture, dudx, dvdx, dudy, dvdy)


def _rho2(w, h, dudx, dvdx, dudy, dvdy) -> np.ndarray:
    """ρ² = max(|(du, dv)/dx|², |(du, dv)/dy|²), in texels."""
    return np.maximum((dudx * w) ** 2 + (dvdx * h) ** 2, (dudy * w) ** 2 + (dvdy * h) ** 2)


def log2_rho_exact(w, h, dudx, dvdx, dudy, dvdy) -> np.ndarray:
    """½·log2 ρ²."""
    return 0.5 * np.log2(_rho2(w, h, dudx, dvdx, dudy, dvdy))


def log2_rho_fast(w, h, dudx, dvdx, dudy, dvdy) -> np.ndarray:
    """½·fast_log2(ρ²), as llvmpipe computes it."""
    return 0.5 * fast_log2(_rho2(w, h, dudx, dvdx, dudy, dvdy))


def log2_rho_softpipe(w, h, dudx, dvdx, dudy, dvdy) -> np.ndarray:
    """The approximation the specification allows, ρ = max(m_u, m_v) with m_u =
    max(|du/dx|, |du/dy|)·W, m_v = max(|dv/dx|, |dv/dy|)·H in float32, and table_log2(ρ),
    as softpipe computes it."""
    f = np.float32
    m_u = np.maximum(np.abs(dudx).astype(f), np.abs(dudy).astype(f)) * f(w)
    m_v = np.maximum(np.abs(dvdx).astype(f), np.abs(dvdy).astype(f)) * f(h)
    return table_log2(np.maximum(m_u, m_v)).astype(np.float64)


@dataclass(frozen=True)
class LevelOfDetail:
    """A level-of-detail rule (conventions.Profile.texture_lod): log2_rho(W, H, du/dx,
    dv/dx, du/dy, dv/dy) -> log2 ρ; derivative_row: the row of each 2×2 quad du/dx is
    taken on, 0 its lower, 1 its upper (softpipe; render.uv_derivatives)."""

    log2_rho: Callable
    derivative_row: int = 0

    def level(self, texture: Texture, dudx, dvdx, dudy, dvdy) -> np.ndarray:
        """λ = log2 ρ + bias, clamped to [min_lod, max_lod] (`level_of_detail`)."""
        w, h = texture.size
        with np.errstate(divide="ignore"):
            lam = self.log2_rho(w, h, dudx, dvdx, dudy, dvdy) + texture.lod_bias
        return np.clip(lam, texture.min_lod, texture.max_lod)


TEXTURE_LODS = RuleTable(
    "texture_lod",
    {
        "exact": LevelOfDetail(log2_rho_exact),
        "fast_log2": LevelOfDetail(log2_rho_fast),
        "softpipe": LevelOfDetail(log2_rho_softpipe, derivative_row=1),
    },
)


def filter_nearest(levels, u, v, lod, wrap: str, weights: FilterArithmetic) -> np.ndarray:
    """GL_NEAREST on level 0."""
    return sample_nearest(levels[0], u, v, wrap)


def filter_bilinear(levels, u, v, lod, wrap: str, weights: FilterArithmetic) -> np.ndarray:
    """GL_LINEAR on level 0."""
    return sample_bilinear(levels[0], u, v, wrap, weights)


def filter_bicubic(levels, u, v, lod, wrap: str, weights: FilterArithmetic) -> np.ndarray:
    """Catmull-Rom on level 0 (in the shader on the GPU: GL has no bicubic filter)."""
    return sample_bicubic(levels[0], u, v, wrap)


def filter_nearest_mipmap(levels, u, v, lod, wrap: str, weights: FilterArithmetic) -> np.ndarray:
    """GL_NEAREST_MIPMAP_NEAREST: λ <= ½ magnifies or barely minifies, level 0; otherwise
    level ⌈λ + ½⌉ − 1, the nearest one, clamped to the last."""
    last = len(levels) - 1
    d = np.clip(np.ceil(lod + 0.5) - 1, 0, last).astype(int)
    d[lod <= 0.5] = 0
    out = np.zeros((len(u), 4))
    for k in np.unique(d):
        sel = d == k
        out[sel] = sample_nearest(levels[k], u[sel], v[sel], wrap)
    return out


def filter_trilinear(levels, u, v, lod, wrap: str, weights: FilterArithmetic) -> np.ndarray:
    """GL_LINEAR_MIPMAP_LINEAR: λ <= 0, bilinear on level 0; otherwise bilinear on levels
    ⌊λ⌋ and ⌊λ⌋ + 1 (clamped to the last), blended by frac(λ); with unorm8 weights the two
    levels' 8-bit results are blended with the weight ⌊256·frac(λ)⌋ (FILTER_WEIGHTS)."""
    last = len(levels) - 1
    d1 = np.clip(np.floor(np.maximum(lod, 0)), 0, last).astype(int)
    d2 = np.minimum(d1 + 1, last)
    frac = np.where((lod > 0) & (d1 < last), lod - np.floor(lod), 0.0)[:, None]
    out = np.zeros((len(u), 4))
    for k1 in np.unique(d1):
        sel = d1 == k1
        a = weights.bilinear(levels[k1], u[sel], v[sel], wrap)
        b = weights.bilinear(levels[d2[sel][0]], u[sel], v[sel], wrap)
        out[sel] = weights.blend(a, b, frac[sel]) / weights.units
    return out


def sample(texture: Texture, u, v, lod=None, weights: FilterArithmetic = FLOAT_WEIGHTS) -> np.ndarray:
    """Sample `texture` at (u, v) with its filter (registry.TEXTURE_FILTERS), (N, 4) RGBA in
    [0, 1]; mipmapped filters need `lod` (λ, from `level_of_detail`). weights: the filter
    arithmetic (FILTER_WEIGHTS: "float", or "unorm8" for llvmpipe's fixed point), as a
    pass's RasterState holds it."""
    u, v = np.asarray(u, np.float64), np.asarray(v, np.float64)
    kind = TEXTURE_FILTERS[texture.filter]
    if kind.mipmapped and lod is None:
        raise ValueError(f"filter {texture.filter!r} needs the level of detail")
    return twin(kind.sample, sys.modules[__name__])(texture_levels(texture), u, v, lod, texture.wrap, weights)


# --- Normal maps ----------------------------------------------------------------------------------


def perturbed_normal(normal, tangent, texel) -> np.ndarray:
    """The shading normal from a tangent-space normal-map texel (RGB in [0, 1]):
    m = 2·texel − 1, n' = normalize(m_x·T + m_y·B + m_z·n) with T the unit tangent and
    B = w·(n × T)."""
    n = normal / np.linalg.norm(normal, axis=1, keepdims=True)
    t = tangent[:, :3] / np.maximum(np.linalg.norm(tangent[:, :3], axis=1, keepdims=True), 1e-300)
    b = tangent[:, 3:4] * np.cross(n, t)
    m = 2.0 * texel[:, :3] - 1.0
    out = m[:, 0:1] * t + m[:, 1:2] * b + m[:, 2:3] * n
    return out / np.linalg.norm(out, axis=1, keepdims=True)
