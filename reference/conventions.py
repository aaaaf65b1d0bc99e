"""Every implementation-defined choice of the pipeline, named in one place.

The reference rasterizer and the GL side follow these rules; each docstring cites how the
rule was measured, and `python benchmarks/conventions.py` prints those measurements again.
Choices on which drivers legitimately differ are grouped into profiles (a registry):
`exact` follows the specification's formulas with correctly rounded arithmetic, and
`llvmpipe` reproduces what Mesa's software rasterizer does. The GL side reports which
profile its driver matches (`gl.Renderer.profile`); parity tests compare against it.
"""

from __future__ import annotations

from dataclasses import dataclass

from .registry import Registry

# --- Rasterization -----------------------------------------------------------------------

PIXEL_CENTER = 0.5
"""Pixel (i, j) has its centre at window coordinates (i + 0.5, j + 0.5)."""

SUBPIXEL_BITS = 8
"""Window coordinates snap to 1/256 pixel, rounding to nearest (ties to even)."""

SUBPIXEL = 1 << SUBPIXEL_BITS

CLIP_PLANES = (
    # (a, b, c, d): a vertex is inside when a·x + b·y + c·z + d·w >= 0.  Mesa's order.
    (-1.0, 0.0, 0.0, 1.0),  # x <= w
    (1.0, 0.0, 0.0, 1.0),   # x >= -w
    (0.0, -1.0, 0.0, 1.0),  # y <= w
    (0.0, 1.0, 0.0, 1.0),   # y >= -w
    (0.0, 0.0, 1.0, 1.0),   # z >= -w (near)
    (0.0, 0.0, -1.0, 1.0),  # z <= w  (far)
)
"""Triangles are clipped in clip space against the view volume, with no guard band:
llvmpipe clips to x, y = ±w as well as to the near and far planes."""

FILL_RULE = "top-left"
"""A pixel centre exactly on an edge belongs to the triangle when, with the triangle
counter-clockwise in GL window space (y up), the edge runs downward (dy < 0) or is
horizontal and runs to the right (dy = 0, dx > 0): left edges and bottom edges in
y-up terms, which is D3D's top-left rule in the row-0-at-y-0 array that GL reads back."""

# --- Depth -------------------------------------------------------------------------------

DEPTH_BITS = 24
DEPTH_MAX = (1 << DEPTH_BITS) - 1
"""Window depth z in [0, 1] is stored as round(z·(2²⁴−1)), the product taken in float32."""

DEPTH_CLEAR = DEPTH_MAX
DEPTH_FUNC = "less"
"""GL_LESS on the stored integers: on equal depth the earlier triangle stays, and a
fragment at exactly z = 1 never passes against the cleared buffer."""

# --- Colour ------------------------------------------------------------------------------

COLOR_BITS = 8
"""Colours are clamped to [0, 1] and stored as round(c·255), the product in float32 and
ties to even (178.5 -> 178, 127.5 -> 128): 1,511 of 1,512 channel values matched llvmpipe
(the other is 1.002, out of range), floor(c·255 + ½) only 91.5%."""

# --- Tessellation --------------------------------------------------------------------------

TESSELLATION_GRID = "index_times_reciprocal"
"""A patch tessellated at level n is evaluated at u_i = float32(i)·float32(1/n) (and v_j
likewise) on both sides. Mesa's tessellator hands the evaluation shader gl_TessCoord in
16.16 fixed point (measured: 1/7 arrives as 0.14285278, not 0.14285715), so the shader
first recovers i = round(gl_TessCoord·n). See reference/curves/patches.py."""


# --- Ambiguity (where a different but legal rounding could change the answer) -----------

EDGE_AMBIGUITY_SUBPIXELS = 2.0
"""A pixel is ambiguous when a triangle edge passes within this many 1/256-pixel units
of its centre: one unit of vertex snapping on either side, plus a unit of float error
in the vertex transform."""

DEPTH_AMBIGUITY_UNITS = 1
"""...or when another fragment's depth is within this many 24-bit units of the visible
one, since both sides may round depth differently by one unit."""


# --- Profiles ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Profile:
    """The implementation-defined arithmetic of one driver family.

    vertex_transform: how ``mat4 * vec4`` is evaluated.
        "correctly_rounded" - each clip coordinate is the exact dot product, rounded once
        to float32 (the mathematically nearest result).
        "sequential_float32" - ((c0·x + c1·y) + c2·z) + c3·w over the matrix columns,
        every product and sum rounded to float32, no fused multiply-add. Measured on
        llvmpipe with transform feedback: 200,000 of 200,000 random vertices bit-equal.

    viewport_transform: how clip coordinates become window coordinates.
        "exact" - x_w = (x/w)·W/2 + W/2 in float64, rounded once to float32.
        "llvmpipe" - ndc = x·(1/w) in float32, then ndc·W/2 + W/2 as one fused
        multiply-add for vertices straight from a vertex shader, and as a separate float32
        multiply and add for the vertices its clipper made or a geometry shader emitted
        (ShadingMode.geometry_stage says which programs have one).
        Measured: with "exact" instead, bunny depth is bit-equal at 65% of the pixels at
        384×384 (max difference 47 units); treating the flat program's geometry-stage
        vertices as fused leaves differences of up to 3 units on an icosphere.

    depth_interpolation: how window depth is interpolated at a pixel centre.
        "barycentric" - z = Σ λ_k z_k, float64 barycentrics of the unsnapped triangle.
        "plane_fma" - llvmpipe's float32 plane equation evaluated with two fused
        multiply-adds (`raster.depth_plane_llvmpipe` has the formula and its measurement).

    texture_lod: how the level of detail λ is computed from ρ².
        "exact" - λ = ½·log2 ρ². "fast_log2" - ½ times a piecewise-linear log2 that is
        exact at powers of two (`texture.fast_log2`), as llvmpipe does.

    filter_weights: the arithmetic of bilinear and trilinear filtering of RGBA8 textures.
        "float" - exact weights. "unorm8" - llvmpipe's fixed point: texel coordinates
        rounded to 1/256 texel, 8-bit weights, integer lerps a + ((b − a)·w8 + 128) >> 8
        on 8-bit values, and the two mip levels blended with the weight ⌊256·frac(λ)⌋
        (`texture.sample_bilinear`, `texture.lerp`).
    Measured: a bilinearly filtered normal map under a sharp highlight differed from
    llvmpipe by up to 7 units with float weights and by 1 with these (99.99% of the
    pixels equal); a trilinear checkerboard plane at a grazing angle matched at 99.96% of
    the pixels with fast_log2 and unorm8, 80.7% with the exact formulas (max 5).

    shader_arithmetic: how a shader evaluates a·b + c (the reference's fractals follow it).
        "separate" - the product rounded, then the sum: no fused multiply-add.
        "fused" - contracted into one rounding (drivers may do so without `precise`).
    Measured (transform feedback, 4,096 random float32 triples): on llvmpipe and on
    softpipe a*b + c equals the separately rounded result for 100% of them, the fused
    one for 76.9%. Both compilers also reassociate sums: p*p - b*b + c came out as
    (p*p + c) - b*b for 100% (as written: 71.9%), so twins write expressions that leave
    no order to choose: two terms at a time, z² + c as (x + y)·(x − y) + c_x, or
    `precise` where GLSL 4 is available (tessellation).

    Every figure here is printed by `python benchmarks/conventions.py`.
    """

    name: str
    vertex_transform: str
    viewport_transform: str
    depth_interpolation: str
    texture_lod: str
    filter_weights: str
    shader_arithmetic: str = "separate"


PROFILES: Registry[Profile] = Registry("conventions profile")
PROFILES.register(Profile(name="exact", vertex_transform="correctly_rounded", viewport_transform="exact",
                          depth_interpolation="barycentric", texture_lod="exact", filter_weights="float"))
PROFILES.register(Profile(name="llvmpipe", vertex_transform="sequential_float32", viewport_transform="llvmpipe",
                          depth_interpolation="plane_fma", texture_lod="fast_log2", filter_weights="unorm8"))

DEFAULT_PROFILE = "exact"


def get_profile(profile: str | Profile) -> Profile:
    """The Profile named `profile` (a Profile passes through)."""
    if isinstance(profile, Profile):
        return profile
    return PROFILES[profile]


def profile_for_renderer(renderer: str) -> Profile:
    """The profile whose rules a GL driver follows, from its GL_RENDERER string."""
    if "llvmpipe" in renderer.lower():
        return PROFILES["llvmpipe"]
    return PROFILES["exact"]
