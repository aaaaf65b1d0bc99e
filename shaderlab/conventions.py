"""Every implementation-defined choice of the pipeline, named in one place.

The reference rasterizer and the GL side follow these rules; each docstring cites how the
rule was measured, and `python benchmarks/conventions.py` prints those measurements again.
Choices on which drivers legitimately differ are grouped into profiles (a registry):
`exact` follows the specification's formulas with correctly rounded arithmetic, and
`llvmpipe` and `softpipe` reproduce what Mesa's two software rasterizers do. The GL side
reports which profile its driver matches (`gl.Renderer.profile`, filled in from the live
context); parity tests compare against it and against `exact`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from shaderlab.registry import Registry

# --- Rasterization -----------------------------------------------------------------------

PIXEL_CENTER = 0.5
"""Pixel (i, j) has its centre at window coordinates (i + 0.5, j + 0.5)."""

SUBPIXEL_BITS = 8
"""The reference's integer grid: window coordinates are integers in 1/256 pixel. A profile
snaps vertices to its own `subpixel_bits` (at most these), rounding to nearest (ties to
even): 8 on llvmpipe, the GL_SUBPIXEL_BITS of the context under `exact`."""

SUBPIXEL = 1 << SUBPIXEL_BITS

CLIP_PLANES = (
    # (a, b, c, d): a vertex is inside when a·x + b·y + c·z + d·w >= 0.  Mesa's order.
    (-1.0, 0.0, 0.0, 1.0),  # x <= w
    (1.0, 0.0, 0.0, 1.0),  # x >= -w
    (0.0, -1.0, 0.0, 1.0),  # y <= w
    (0.0, 1.0, 0.0, 1.0),  # y >= -w
    (0.0, 0.0, 1.0, 1.0),  # z >= -w (near)
    (0.0, 0.0, -1.0, 1.0),  # z <= w  (far)
)
"""Triangles are clipped in clip space against the view volume, with no guard band:
llvmpipe and softpipe (one clipper, Mesa's draw module) clip to x, y = ±w as well as to
the near and far planes. The reversed depth convention clips z to [0, w] instead
(DEPTH_CONVENTIONS["reversed"].clip_planes)."""


@dataclass(frozen=True)
class FillRule:
    """Which triangle owns a pixel centre that lies exactly on an edge shared by two.

    owns(dx, dy) -> bool array: whether an edge running (dx, dy) in GL window space (y up)
    of a counter-clockwise triangle owns the centres exactly on it. The name is D3D's, for
    the image as read back (row 0 at the top, y down)."""

    name: str
    owns: Callable
    description: str


FILL_RULES: Registry[FillRule] = Registry("fill rule")
FILL_RULES.register(
    FillRule(
        "top-left",
        lambda dx, dy: (dy < 0) | ((dy == 0) & (dx > 0)),
        "left edges (running down, y up) and bottom edges (running right) own their centres; llvmpipe, and D3D",
    )
)
FILL_RULES.register(
    FillRule(
        "top-right",
        lambda dx, dy: (dy > 0) | ((dy == 0) & (dx > 0)),
        "right edges (running up, y up) and bottom edges (running right) own their centres; softpipe",
    )
)
FILL_RULES.register(
    FillRule(
        "bottom-left",
        lambda dx, dy: (dy < 0) | ((dy == 0) & (dx < 0)),
        "left edges and top edges (y up, running left) own their centres",
    )
)
FILL_RULES.register(
    FillRule(
        "bottom-right",
        lambda dx, dy: (dy > 0) | ((dy == 0) & (dx < 0)),
        "right edges and top edges (y up) own their centres",
    )
)

FILL_RULE = "top-left"
"""The default rule. The live profile takes the driver's own from a probe (gl/probes.py
draws squares sharing edges through columns and rows of pixel centres). Measured: llvmpipe
top-left; softpipe top-right (its scanline spans exclude a centre on the left edge and
include one on the right); the other rules match 77–90% of the probe scene's pixels."""

# --- Depth -------------------------------------------------------------------------------

DEPTH_BITS = 24
DEPTH_MAX = (1 << DEPTH_BITS) - 1
"""Window depth z in [0, 1] is stored as the integer nearest z·(2²⁴−1) (the product in
float32), or, under a profile whose depth_rounding is "truncate", the one below it: the
specification allows either of the two nearest, preferring the nearer."""


@dataclass(frozen=True)
class DepthConvention:
    """Which way depth runs, on both sides.

    remap: the 4×4 matrix put in front of the camera's projection (so both renderers get
    the same mvp); clip_planes: the view volume (the clipper reads them); window_z: the
    viewport's (scale, offset) for z_ndc, glClipControl's depth mode; func: the depth test
    on stored integers ("less" or "greater"; ties keep the earlier fragment either way);
    clear: the cleared depth, which a fragment must beat."""

    name: str
    remap: tuple
    clip_planes: tuple
    window_z: tuple
    func: str
    clear: float
    gl_clip_depth: str
    description: str


DEPTH_CONVENTIONS: Registry[DepthConvention] = Registry("depth convention")
DEPTH_CONVENTIONS.register(
    DepthConvention(
        "standard",
        remap=((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)),
        clip_planes=CLIP_PLANES,
        window_z=(0.5, 0.5),
        func="less",
        clear=1.0,
        gl_clip_depth="negative_one_to_one",
        description="GL's default: near plane at window depth 0, far at 1, z_ndc in [-1, 1], GL_LESS, clear to 1",
    )
)
DEPTH_CONVENTIONS.register(
    DepthConvention(
        "reversed",
        # z' = (w − z)/2: z_ndc = −1 (near) -> 1, +1 (far) -> 0, kept in [0, 1] by glClipControl
        remap=((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, -0.5, 0.5), (0, 0, 0, 1)),
        clip_planes=CLIP_PLANES[:4] + ((0.0, 0.0, 1.0, 0.0), (0.0, 0.0, -1.0, 1.0)),  # 0 <= z <= w
        window_z=(1.0, 0.0),
        func="greater",
        clear=0.0,
        gl_clip_depth="zero_to_one",
        description="larger z is nearer (the course's z-buffer): near plane at 1, far at 0, z_ndc in [0, 1] "
        "(glClipControl), GL_GREATER, clear to 0; float32 keeps its precision near 0, where far "
        "surfaces are",
    )
)

DEPTH_CONVENTION = "standard"
"""The default convention: GL_LESS on the stored integers, cleared to 1, so that on equal
depth the earlier triangle stays, and a fragment at exactly z = 1 never passes against the
cleared buffer."""

# --- Colour ------------------------------------------------------------------------------

COLOR_BITS = 8
COLOR_MAX = (1 << COLOR_BITS) - 1
"""Colours are clamped to [0, 1] and stored as round(c·255), the product in float32 and
ties to even (178.5 -> 178, 127.5 -> 128): 1,511 of 1,512 channel values matched llvmpipe
(the other is 1.002, out of range), floor(c·255 + ½) only 91.5%; softpipe the same, 99.93%
against 91.5% (`python benchmarks/conventions.py` prints both)."""

# --- Tessellation --------------------------------------------------------------------------

TESSELLATION_GRID = "index_times_reciprocal"
"""A patch tessellated at level n is evaluated at u_i = float32(i)·float32(1/n) (and v_j
likewise) on both sides. Mesa's tessellator hands the evaluation shader gl_TessCoord in
16.16 fixed point (measured: 1/7 arrives as 0.14285278, not 0.14285715), so the shader
first recovers i = round(gl_TessCoord·n). See shaderlab/curves/patches.py."""


# --- Ambiguity (where a different but legal rounding could change the answer) -----------

EDGE_AMBIGUITY_SUBPIXELS = 2.0
"""A pixel is ambiguous when a triangle edge passes within this many 1/256-pixel units
of its centre, at 8 subpixel bits: one unit of vertex snapping on either side, plus a
unit of float error in the vertex transform. At fewer bits the snapping term is one step
of that grid (`Profile.edge_band`). An axis-aligned edge between two vertices that every
arithmetic puts on the same grid point is exempt: the fill rule alone decides its
centres, on every rasterizer (`raster.exact_corners`)."""

DEPTH_AMBIGUITY_UNITS = 1
"""...or when another fragment's depth is within this many 24-bit units of the visible
one, since both sides may round depth differently by one unit (under a profile with the
derived depth bound, within the two fragments' bounds added)."""


# --- Profiles ----------------------------------------------------------------------------

RULES = {
    "vertex_transform": ("correctly_rounded", "sequential_float32"),
    "viewport_transform": ("exact", "llvmpipe", "separate"),
    "coverage": ("edge_functions", "softpipe_scanline"),
    "depth_interpolation": ("barycentric", "plane_fma", "plane_softpipe"),
    "depth_rounding": ("nearest", "truncate"),
    "texture_lod": ("exact", "fast_log2", "softpipe"),
    "filter_weights": ("float", "unorm8"),
    "depth_bound": ("derived", "one_unit"),
    "shader_arithmetic": ("separate", "fused"),
    "line_rasterization": ("diamond_exit", "llvmpipe", "bresenham"),
    "point_rasterization": ("square", "llvmpipe", "softpipe"),
    "polygon_offset": ("exact", "llvmpipe", "softpipe"),
    "shader_derivatives": ("fine", "coarse_upper"),
}
"""Every rule a Profile chooses, and its alternatives (Profile documents each). Each rule
is implemented by a table of named implementations next to its functions (`RuleTable`):
the reference's in reference/, vertex_transform's in transforms.py, coverage's edge band
here; a Profile naming anything else is refused when it is made."""


class RuleTable(Mapping):
    """The implementations of one rule a Profile chooses, by name: a read-only table from
    each alternative RULES lists to what implements it (a function, or a record of the
    functions the rule's stages call), so that code dispatches on the rule through the
    table instead of comparing its name. A table must implement exactly the alternatives
    RULES lists, and looking up another name is an error naming them. Every table made is
    listed in RULE_TABLES under its rule."""

    def __init__(self, rule: str, implementations: dict):
        if rule not in RULES:
            raise ValueError(f"{rule!r} is not a profile rule; the rules are {', '.join(RULES)}")
        names = RULES[rule]
        missing = [n for n in names if n not in implementations]
        unknown = [n for n in implementations if n not in names]
        if missing or unknown:
            raise ValueError(
                f"a {rule} table implements exactly {', '.join(names)}"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; {', '.join(map(repr, unknown))} is not one of them" if unknown else "")
            )
        self.rule = rule
        self._table = {name: implementations[name] for name in names}
        RULE_TABLES.setdefault(rule, []).append(self)

    def __getitem__(self, name: str):
        try:
            return self._table[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self.rule} {name!r}; choose one of {', '.join(self._table)}") from None

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._table

    def __iter__(self) -> Iterator[str]:
        return iter(self._table)

    def __len__(self) -> int:
        return len(self._table)

    def __repr__(self) -> str:
        return f"RuleTable({self.rule!r}: {', '.join(self._table)})"


RULE_TABLES: dict[str, list[RuleTable]] = {}
"""rule -> the RuleTables that implement it (filled as the modules that hold them load)."""


def snapped_edge_band(subpixel_bits: int) -> float:
    """Coverage from snapped vertices: one step of the profile's subpixel grid plus one unit
    of float error, in 1/256 pixel (2 at 8 bits)."""
    return float(1 << (SUBPIXEL_BITS - subpixel_bits)) + EDGE_AMBIGUITY_SUBPIXELS - 1


def modelled_edge_band(subpixel_bits: int) -> float:
    """Coverage whose arithmetic the reference models (softpipe's scanline setup): only the
    float unit and one unit of vertex rounding remain, whatever the grid."""
    return EDGE_AMBIGUITY_SUBPIXELS


EDGE_BANDS = RuleTable("coverage", {"edge_functions": snapped_edge_band, "softpipe_scanline": modelled_edge_band})
"""The ambiguity band around edges under each coverage rule (Profile.edge_band); the
rasterization itself is reference.raster.COVERAGES."""


@dataclass(frozen=True)
class Profile:
    """The implementation-defined arithmetic of one driver family, and what the live
    context says about the driver (`for_context`).

    vertex_transform: how ``mat4 * vec4`` is evaluated.
        "correctly_rounded" - each clip coordinate is the exact dot product, rounded once
        to float32 (the mathematically nearest result).
        "sequential_float32" - ((c0·x + c1·y) + c2·z) + c3·w over the matrix columns,
        every product and sum rounded to float32, no fused multiply-add. Measured with
        transform feedback, 200,000 random vertices: bit-equal at 100% on llvmpipe and
        on softpipe (correctly rounded: 7.5% on softpipe).

    viewport_transform: how clip coordinates become window coordinates.
        "exact" - x_w = (x/w)·W/2 + W/2 in float64, rounded once to float32.
        "llvmpipe" - ndc = x·(1/w) in float32, then ndc·W/2 + W/2 as one fused
        multiply-add for vertices straight from a vertex shader, and as a separate float32
        multiply and add for the vertices its clipper made or a geometry shader emitted
        (ShadingMode.geometry_stage says which programs have one).
        "separate" - the separate form for every vertex: Mesa's draw module without LLVM
        (softpipe), ((x·(1/w))·W/2) + W/2; measured: 100% of the bunny's depth bit-equal on
        softpipe at 384², llvmpipe's mix 84.2%, "exact" 59.7%.
        Measured: with "exact" instead, llvmpipe bunny depth is bit-equal at 65% of the
        pixels at 384×384 (max difference 47 units); treating the flat program's
        geometry-stage vertices as fused leaves differences of up to 3 units on an icosphere.

    coverage: which pixel centres a triangle covers.
        "edge_functions" - vertices snapped to `subpixel_bits`, integer edge functions,
        ties by `fill_rule` (llvmpipe; every rasterizer with a fixed-point setup).
        "softpipe_scanline" - softpipe's float32 scanline setup, no snapping at all
        (`softpipe.rasterize`). Measured on 500 random triangles: every pixel's fragment
        count equal; with edge functions at the 4 subpixel bits softpipe reports, 99.977%
        (at 8 bits 99.999%); the parity tests' 1,000 triangles: ids equal at every pixel.

    depth_interpolation: how window depth is interpolated at a pixel centre.
        "barycentric" - z = Σ λ_k z_k, float64 barycentrics of the unsnapped triangle.
        "plane_fma" - llvmpipe's float32 plane equation evaluated with two fused
        multiply-adds (`raster.depth_plane_llvmpipe` has the formula and its measurement).
        "plane_softpipe" - softpipe's float32 plane through its y-sorted vertices, from
        the origin, stepped across each 2×2 quad (`softpipe.fragment_depth`); measured
        bit-equal on every pixel of the 1,000 random triangles.

    depth_rounding: "nearest" (llvmpipe) or "truncate" (softpipe: the float32 product
        z·(2²⁴−1) converted toward zero). Measured on 182,502 pixels of random triangles:
        truncation 100% on softpipe (rounding 86.3%), rounding 100% on llvmpipe (87.2%).

    texture_lod: how the level of detail λ is computed from the derivatives.
        "exact" - λ = ½·log2 ρ², ρ the longer side of the footprint. "fast_log2" - ½
        times a piecewise-linear log2 that is exact at powers of two (`texture.fast_log2`),
        as llvmpipe does. "softpipe" - ρ = max of the components' largest derivatives, a
        table log2, derivatives on the quad's upper row (`texture.level_of_detail`):
        99.982% of a trilinear plane's pixels equal on softpipe, 82.2% with "exact".

    filter_weights: the arithmetic of bilinear and trilinear filtering of RGBA8 textures.
        "float" - exact weights. "unorm8" - llvmpipe's fixed point: texel coordinates
        rounded to 1/256 texel, 8-bit weights, integer lerps a + ((b − a)·w8 + 128) >> 8
        on 8-bit values, and the two mip levels blended with the weight ⌊256·frac(λ)⌋
        (`texture.FILTER_WEIGHTS`, `texture.lerp_unorm8`).
    Measured: a bilinearly filtered normal map under a sharp highlight differed from
    llvmpipe by up to 7 units with float weights and by 1 with these (99.99% of the
    pixels equal); a trilinear checkerboard plane at a grazing angle matched at 99.96% of
    the pixels with fast_log2 and unorm8, 80.7% with the exact formulas (max 5). softpipe
    filters in float: the normal map equal at 100% of the pixels with float weights,
    74.7% with unorm8.

    shader_derivatives: GLSL's dFdx and dFdy (which the environment's level of detail
        reads: reference.environment.SHADER_DERIVATIVES). "fine" - per pixel, along its
        own row and column of the 2×2 quad (llvmpipe). "coarse_upper" - one pair per quad,
        dFdx on its upper row, dFdy on its left column (softpipe). Measured (a mirror and
        a glass sphere in a trilinear 32² cube, 200×150): llvmpipe 0 pixels over 1 unit
        with fine, 71 with coarse; softpipe 0 with coarse_upper, 73 with fine.

    shader_arithmetic: how a shader evaluates a·b + c (the reference's fractals follow it).
        "separate" - the product rounded, then the sum: no fused multiply-add.
        "fused" - contracted into one rounding (drivers may do so without `precise`).
    Measured (transform feedback, 4,096 random float32 triples): on llvmpipe and on
    softpipe a*b + c equals the separately rounded result for 100% of them, the fused
    one for 76.9%. Both compilers also reassociate sums: p*p - b*b + c came out as
    (p*p + c) - b*b for 100% (as written: 71.9%), so twins write expressions that leave
    no order to choose: two terms at a time, z² + c as (x + y)·(x − y) + c_x, or
    `precise` where GLSL 4 is available (tessellation).

    line_rasterization: which pixels a one-pixel-wide line lights, and its depth and
    attribute interpolation (reference/primitives.py implements each).
        "diamond_exit" - the GL specification: a pixel is lit when the segment, its end
        points moved by (−ε, −ε²), leaves the pixel's diamond |x − x_c| + |y − y_c| < ½ (so
        the last pixel is dropped when the end lies in its diamond), decided exactly on the
        end points snapped to SUBPIXEL_BITS; depth and attributes at t, the projection of
        the pixel centre onto the segment (the specification's formula), perspective-
        correct for attributes.
        "llvmpipe" - Mesa's: the start and end pixels decided by a float32 diamond test
        (ignoring the pixel-centre offset), each end moved half a pixel along the line
        where the test disagrees with what the rectangle would draw, then a parallelogram
        one pixel high along the minor axis, its corners snapped with round-half-away-from-
        zero (not the triangles' ties-to-even), filled with the triangles' edge functions
        and their bottom-left rule; depth and attributes on a plane along the major axis
        only ("the preferred wide-lines formula"). Measured on llvmpipe (Mesa 22.3) with the
        2,000 random segments of the parity tests (every octant, ties, sub-pixel, outside
        the viewport, w < 0, across the near plane; 35,046 pixels), drawn one at a time:
        2,000 light the same pixels and store the same depth, bit for bit; with the
        diamond-exit rule 1,869 light the same pixels (where they part: benchmarks/
        lines.py; above all, llvmpipe leaves out the first pixel of a y-major line running
        downwards from a pixel centre).
        "bresenham" - softpipe's: the end points truncated to integers, Bresenham's
        error term stepping the minor axis on ties too, the last pixel dropped; depth on
        the projection plane, evaluated from each 2×2 quad's corner and truncated to 24
        bits (a fragment with z < 0 fails the depth test). Measured on softpipe: the same
        2,000 segments (34,823 pixels) under the softpipe profile's vertex and viewport
        arithmetic, 2,000 light the same pixels and store the same depth (the diamond-exit
        rule: 698).
        Lines are clipped in clip space against the view volume on all three, as
        triangles are (CLIP_PLANES, no guard band; Mesa's Liang-Barsky order: t₀ and t₁
        the largest entry and exit parameters over the planes, in float32).

    point_rasterization: which pixels a point of size s lights (depth: its vertex's). The
        renderer sizes points with glPointSize (Mesh.point_size) and leaves
        GL_PROGRAM_POINT_SIZE off, so a program's gl_PointSize is ignored; measured, a
        point sized by gl_PointSize lights the same pixels (1,200 of 1,200, llvmpipe and
        softpipe).
        "square" - the specification: the pixels whose centres lie in the square of side s
        centred on the point, the left and bottom edges included.
        "llvmpipe" - the same square with its corner and side snapped to 1/256 pixel,
        round half away from zero, and a side of at least one pixel. Measured: 1,200
        points of sizes 0.3 to 8 on grids of 1/2 to 1/1024 pixel light the same pixels
        (the square rule: 1,065); in clip space (tests/parity/test_line_parity.py) points
        are discarded exactly when their vertex is outside the view volume, however large.
        "softpipe" - two triangles of softpipe's rasterizer, the square moved by (⅛, −⅛)
        pixel (Mesa's draw module for GL's point sprites): 1,197 of the 1,200 points match,
        the other three have a pixel centre exactly on the square's edge.

    polygon_offset: glPolygonOffset(factor, units) on filled triangles (Mesh.depth_offset).
        "exact" - o = factor·max(|∂z/∂x|, |∂z/∂y|) + units·r, with the plane's exact
        slopes and r = 1/(2²⁴ − 1), one depth unit, added before rounding.
        "llvmpipe" - the slopes from the float32 cross product in setup order, r two
        units (2/(2²⁴ − 1)), and o added in float32 to the interpolated depth in the
        fragment stage, then clamped to [0, 1]: 289,536 of 289,536 offset pixels of 900
        random triangles (six (factor, units) settings) bit-equal; with "exact", 65,402.
        "softpipe" - Mesa's draw module: the same o, its slopes from the float32 cross
        product of the edges from the third vertex, added to the three vertices' window z
        before rasterization and clamped to [0, 1] (primitives.offset_vertices); the depth
        plane then goes through the moved vertices. Measured on softpipe: 289,922 of
        289,922 offset pixels bit-equal (with "llvmpipe", 200,137; "exact", 42,240).

    depth_bound: what `compare` allows between the two depths of a pixel.
        "one_unit" - the profile reproduces the driver's depth arithmetic: ±1 unit.
        "derived" - a bound per pixel from its own triangle (`compare.derived_depth_bound`),
        for drivers whose arithmetic the reference does not model.

    From the context (`for_context`; the registered profiles carry llvmpipe's values):
    subpixel_bits (GL_SUBPIXEL_BITS, at most SUBPIXEL_BITS), fill_rule (a name in
    FILL_RULES, probed), and what is recorded for the probes and the report: driver
    (GL_RENDERER), gl_version (e.g. 450), stages (the optional programmable stages the
    version offers) and max_samples. `matches`: the GL_RENDERER substring of the driver
    the profile models ("" for none).

    Every figure here is printed by `python benchmarks/conventions.py`.
    """

    name: str
    vertex_transform: str
    viewport_transform: str
    depth_interpolation: str
    texture_lod: str
    filter_weights: str
    coverage: str = "edge_functions"
    depth_rounding: str = "nearest"
    depth_bound: str = "derived"
    shader_arithmetic: str = "separate"
    line_rasterization: str = "diamond_exit"
    point_rasterization: str = "square"
    polygon_offset: str = "exact"
    shader_derivatives: str = "fine"
    matches: str = ""
    subpixel_bits: int = SUBPIXEL_BITS
    fill_rule: str = FILL_RULE
    driver: str = ""
    gl_version: int = 0
    stages: tuple = ()
    max_samples: int = 0

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a conventions profile needs a name, got {self.name!r}")
        for rule, choices in RULES.items():
            value = getattr(self, rule)
            if value not in choices:
                raise ValueError(f"profile {self.name!r}: {rule} must be one of {', '.join(choices)}; got {value!r}")
        if not isinstance(self.subpixel_bits, int) or not 1 <= self.subpixel_bits <= SUBPIXEL_BITS:
            raise ValueError(
                f"profile {self.name!r}: subpixel_bits must be an integer in 1..{SUBPIXEL_BITS} "
                f"(the reference's grid is 1/{SUBPIXEL} pixel); got {self.subpixel_bits!r}"
            )
        FILL_RULES.check(self.fill_rule, f"profile {self.name!r}: fill_rule")

    @property
    def edge_band(self) -> float:
        """The ambiguity band around edges, in 1/256 pixel, by the coverage rule
        (EDGE_BANDS): one step of the profile's subpixel grid plus one unit of float error
        (2 at 8 bits); softpipe_scanline models the driver's coverage arithmetic itself, so
        only the float unit and one unit of vertex rounding remain."""
        return EDGE_BANDS[self.coverage](self.subpixel_bits)

    def for_context(
        self, *, driver: str, subpixel_bits: int, fill_rule: str, gl_version: int, stages: tuple, max_samples: int
    ) -> Profile:
        """This profile with what a live context reports in place of the registered
        values. A driver reporting more subpixel bits than the reference's grid is
        modelled at SUBPIXEL_BITS; one reporting none keeps the profile's."""
        bits = min(subpixel_bits, SUBPIXEL_BITS) if subpixel_bits > 0 else self.subpixel_bits
        return dataclasses.replace(
            self,
            driver=driver,
            subpixel_bits=bits,
            fill_rule=fill_rule,
            gl_version=gl_version,
            stages=tuple(stages),
            max_samples=max_samples,
        )


PROFILES: Registry[Profile] = Registry("conventions profile")
PROFILES.register(
    Profile(
        name="exact",
        vertex_transform="correctly_rounded",
        viewport_transform="exact",
        coverage="edge_functions",
        depth_interpolation="barycentric",
        depth_rounding="nearest",
        texture_lod="exact",
        filter_weights="float",
        depth_bound="derived",
    )
)
PROFILES.register(
    Profile(
        name="llvmpipe",
        matches="llvmpipe",
        vertex_transform="sequential_float32",
        viewport_transform="llvmpipe",
        coverage="edge_functions",
        depth_interpolation="plane_fma",
        depth_rounding="nearest",
        texture_lod="fast_log2",
        filter_weights="unorm8",
        depth_bound="one_unit",
        line_rasterization="llvmpipe",
        point_rasterization="llvmpipe",
        polygon_offset="llvmpipe",
    )
)
PROFILES.register(
    Profile(
        name="softpipe",
        matches="softpipe",
        vertex_transform="sequential_float32",
        viewport_transform="separate",
        coverage="softpipe_scanline",
        depth_interpolation="plane_softpipe",
        depth_rounding="truncate",
        texture_lod="softpipe",
        filter_weights="float",
        depth_bound="one_unit",
        shader_derivatives="coarse_upper",
        fill_rule="top-right",
        subpixel_bits=4,
        line_rasterization="bresenham",
        point_rasterization="softpipe",
        polygon_offset="softpipe",
    )
)

DEFAULT_PROFILE = "exact"


def get_profile(profile: str | Profile) -> Profile:
    """The Profile named `profile` (a Profile passes through)."""
    if isinstance(profile, Profile):
        return profile
    return PROFILES[profile]


def profile_for_renderer(renderer: str) -> Profile:
    """The profile whose rules a GL driver follows, from its GL_RENDERER string: the
    first whose `matches` it contains, else `exact`."""
    for profile in PROFILES.values():
        if profile.matches and profile.matches in renderer.lower():
            return profile
    return PROFILES[DEFAULT_PROFILE]


def to_unorm8(color) -> np.ndarray:
    """Colours to 8-bit: round(clamp(c, 0, 1)·255) in float32, ties to even
    (conventions.COLOR_BITS)."""
    c = np.clip(np.asarray(color, dtype=np.float32), 0, 1)
    return np.rint(c * np.float32(COLOR_MAX)).astype(np.uint8)
