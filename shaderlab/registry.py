"""One record per vocabulary, and the registry that holds each vocabulary's records.

Every name a user can pass (a shading mode, a texture filter, a wrap mode, a shadow
filter, a traversal, a primitive kind, an output, a conventions profile, a curve kind, a
fractal and its precision, an L-system; on the GPU side, a GL backend) is one record
in one registry, which the reference, the GPU side, `compare`, the command line, scene
files and the test parametrisation all read. Adding a shading mode is one GLSL file, one
reference function and one `SHADING_MODES.register(ShadingMode(...))` (see
docs/ARCHITECTURE.md).

The records are defined here, with no dependencies, and the built-in vocabulary is
registered here too, as plain records: each names its GPU twin (a program, a GL constant)
and its reference twin by the name of a function (a `Twin`), which the reference resolves
(reference/twins.py), so that a process that only renders on the GPU knows every name
without importing the reference. The other vocabularies are filled by the module that
implements them (conventions.py, curves/, fractals.py, gl/context.py); those declared here
name it (Registry.filled_by), and reading one imports it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import numpy as np


class Named(Protocol):
    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=Named)

Twin = Callable | str
"""A record's reference twin: the function, or the name of a function in the reference
module that implements the vocabulary (resolved by reference/twins.py)."""


class Registry(Generic[T]):
    """Named records of one kind, in registration order. filled_by: the module that
    registers the built-in ones, when it is not this one; reading the registry imports it
    first, so that no reader sees it empty for want of an import (`shaderlab fractal`'s
    choices once were)."""

    def __init__(self, kind: str, filled_by: str | None = None):
        self.kind = kind
        self.filled_by = filled_by
        self._entries: dict[str, T] = {}

    def _filled(self) -> dict[str, T]:
        """The entries, once the module that fills them has been imported (it registers as it loads)."""
        if self.filled_by is not None and self.filled_by not in sys.modules:
            importlib.import_module(self.filled_by)
        return self._entries

    def register(self, entry: T) -> T:
        name = entry.name
        if not isinstance(name, str) or not name:
            raise ValueError(f"a {self.kind} needs a non-empty name, got {name!r}")
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> T:
        return self._entries.pop(self[name].name)

    @contextmanager
    def registered(self, entry: T) -> Iterator[T]:
        """Register `entry` for the duration of a with-block (tests, experiments)."""
        self.register(entry)
        try:
            yield entry
        finally:
            self._entries.pop(entry.name, None)

    @contextmanager
    def replaced(self, entry: T) -> Iterator[T]:
        """Stand `entry` in for the registered record of the same name for the duration of
        a with-block (tests: a backend that fails, a mode with another bound)."""
        previous = self[entry.name]
        self._entries[entry.name] = entry
        try:
            yield entry
        finally:
            self._entries[entry.name] = previous

    def __getitem__(self, name: str) -> T:
        try:
            return self._filled()[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self.kind} {name!r}; choose one of {', '.join(self.names())}") from None

    def check(self, name, field: str) -> None:
        """Raise ValueError naming `field` unless `name` is registered."""
        if not isinstance(name, str) or name not in self._filled():
            raise ValueError(f"{field} must be one of {', '.join(self.names())}; got {name!r}")

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._filled()

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._filled()))

    def __len__(self) -> int:
        return len(self._filled())

    def names(self) -> tuple:
        return tuple(self._filled())

    def values(self) -> tuple:
        return tuple(self._filled().values())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"


@dataclass(frozen=True)
class ShadingMode:
    """How visible surfaces are coloured, on both sides.

    program: the GLSL program that draws it (a file stem in shaders/, or a .glsl path).
    shade: the reference twin, shade(surface) -> (N, 3) RGB in [0, 1] as written to the
    colour buffer, given a `render.Surface` (the visible pixels and their inputs).
    color_bound: the comparison policy's per-channel bound, in unorm8 units.
    geometry_stage: the program has a geometry shader (on llvmpipe this changes the
    viewport arithmetic of its vertices: conventions.Profile.viewport_transform).
    lit: reads the scene's lights. shadows: lights per pixel, so shadow maps apply.
    normal(surface) -> (N, 3): the unit world normal the mode shades with, the "normal"
    output's reference (None: the interpolated vertex normal, renormalised, Surface.normal)."""

    name: str
    program: object
    shade: Twin
    color_bound: int
    geometry_stage: bool = False
    lit: bool = True
    shadows: bool = False
    normal: Twin | None = None
    description: str = ""


@dataclass(frozen=True)
class TextureFilter:
    """How a texture is sampled, on both sides.

    sample: the reference twin, sample(levels, u, v, lod, wrap, weights) -> (N, 4) RGBA
    in [0, 1] (`texture.sample` documents the arguments). mipmapped: reads the mip chain
    (needs the level of detail). gl_filter: (minification, magnification), names of
    moderngl's filter constants. shader_filtered: the GLSL program filters with texelFetch
    (the sampler does nearest), selected by the define value 2 instead of 1.
    color_bound: the policy's colour bound in unorm8 units; 0 means exact, but only away
    from texel (and mip-level) boundaries, which callers excuse themselves."""

    name: str
    sample: Twin
    mipmapped: bool
    gl_filter: tuple
    color_bound: int
    shader_filtered: bool = False
    description: str = ""


@dataclass(frozen=True)
class WrapMode:
    """What happens to texel indices outside the texture. index: the reference twin,
    index(i, n) -> i wrapped into 0..n−1; gl_enum: the GL_TEXTURE_WRAP value; code: the
    integer the GLSL `wrap_index` takes (for the bicubic taps)."""

    name: str
    index: Twin
    gl_enum: int
    code: int
    description: str = ""


@dataclass(frozen=True)
class ShadowFilter:
    """How the shadow test filters the depth comparisons.

    footprint(look, options) -> the texels (i, j) it compares, as a list of index-array
    pairs; visibility(smap, look, reference_depth, options) -> light in [0, 1] (both in
    shadow.py). code: the GLSL SHADOW_FILTER define; comparison_sampler: the GPU samples
    with a comparison sampler and linear filtering (its own bilinear 2×2)."""

    name: str
    footprint: Twin
    visibility: Twin
    code: int
    comparison_sampler: bool = False
    description: str = ""


@dataclass(frozen=True)
class Traversal:
    """A way of finding the pixels a triangle covers (raster.py); all give identical
    fragments. traverse(triangles, width, height) -> covered Fragments."""

    name: str
    traverse: Twin
    description: str = ""


@dataclass(frozen=True)
class PrimitiveKind:
    """How a mesh is drawn, on both sides (primitives.py fills PRIMITIVES).

    gl_mode: the name of the moderngl draw mode ("TRIANGLES", "LINES", "POINTS");
    elements(mesh) -> the index array GL draws, (P, k) with k vertices per primitive;
    corners(mesh) -> (P, 3) vertex indices per primitive, padded by repeating the last one
    (a line a–b is (a, b, b), a point v is (v, v, v)): the rows the reference's Surface
    interpolates over, so that every shading mode reads lines and points as it reads
    triangles. Primitive k of a mesh has the scene-wide id offset + k (Frame.triangle_id
    holds these ids, whatever the kind). geometry_layout: the GLSL layout qualifiers of
    a geometry stage that passes such primitives through, (input, output, vertices per
    primitive), e.g. ("lines", "line_strip", 2): its input must match the draw mode."""

    name: str
    gl_mode: str
    elements: Callable
    corners: Callable
    geometry_layout: tuple
    description: str = ""


@dataclass(frozen=True)
class Output:
    """A per-pixel output a render can be asked for (RenderOptions.outputs), held in the
    Frame field of the same name. An output nobody asked for is not made: its Frame field
    is None, the GPU neither attaches, writes nor reads it, and the reference skips the
    work only it needs (shading, for colour).

    dtype, shape: the field is an (H, W) + shape array of numpy dtype `dtype`.
    empty: its value where nothing was drawn, what the GPU clears its attachment to;
    "background" for RenderOptions.background (as unorm8); for depth, the value under the
    standard depth convention (the frame's own is Frame.depth_clear).
    reference(surface) -> the whole frame's values, (W·H,) + shape in raster order (row 0
    at the bottom), given the render.Surface of the visible pixels (render.py); None for
    an output only the ray tracer makes (reference.raytrace.render_global).
    location: the fragment shader output that writes it (the programs' interface: the
    target's draw buffer `location` is its attachment, GL_NONE where not asked for), None
    for the depth buffer, which every frame has for the depth test. define: the GLSL
    define under which our programs compute and write it (a replacement program may write
    it regardless: with no attachment behind it the write is dropped). read: (components,
    moderngl dtype) of its attachment and of glReadPixels.
    ssaa: how derived.resolve_ssaa makes a pixel from its k×k samples: "mean" (rounded to
    nearest) or "centre" (the sample nearest the pixel centre).
    attached: the components of its attachment where they differ from read's (RGB32F
    need not be colour-renderable: a 3-vector is attached as RGBA32F and read as RGB).
    kind: what it holds, which a saver chooses a file format by: "color" (RGBA8: PNG),
    "id" (an integer per pixel, −1 where nothing was drawn: 16-bit PNG of id + 1),
    "depth" (window depth in [0, 1]: 16-bit PNG), "float" (float32 vectors: NPZ only) or
    "radiance" (linear RGB float32: an 8-bit PNG to look at, exact in the NPZ).
    bound: for "float" outputs, the comparison's bound (compare.output_bound documents
    it): |GPU − reference| per component ≤ bound.absolute + bound.relative · scale, where
    scale is the output's per-pixel magnitude (compare.output_scale).
    illuminations: the illumination models (ILLUMINATIONS) whose renders make it;
    RenderOptions refuses an output its model does not make."""

    name: str
    dtype: str
    shape: tuple
    empty: float | str
    reference: Twin | None
    location: int | None
    define: str | None
    read: tuple
    ssaa: str = "centre"
    attached: int | None = None
    kind: str = "float"
    bound: FloatBound | None = None
    illuminations: tuple = ("local",)
    description: str = ""


@dataclass(frozen=True)
class FloatBound:
    """A float output's comparison bound per component: absolute + relative · scale (see
    Output.bound), with why at its registration (reference/render.py)."""

    absolute: float
    relative: float


@dataclass(frozen=True)
class CubeFace:
    """A face of a cube map, as the GL specification's major-axis table gives it (OpenGL
    4.6 table 8.19; shaderlab/environment.py): the face shows the directions whose
    component `axis` (0 x, 1 y, 2 z) has the largest magnitude and the sign `sign`;
    sc and tc are (axis, sign): sc = sign·r[axis] (and tc likewise), ma = r[axis];
    s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2. target: its GL_TEXTURE_CUBE_MAP_* constant,
    the face order of glTexImage2D and of CubeMap.faces (+x, −x, +y, −y, +z, −z)."""

    name: str
    target: int
    axis: int
    sign: int
    sc: tuple
    tc: tuple
    description: str = ""


@dataclass(frozen=True)
class Illumination:
    """An illumination model a frame is rendered with (RenderOptions.illumination).

    render: the reference twin, render(scene, options) -> Frame: the rasterizer's
    (reference.render.render_local: the local lighting model, with environment-mapped
    reflection and refraction) or the ray tracer's (reference.raytrace.render_global:
    Whitted's recursive rays). gpu: whether the GPU renders it (a GPU-only model would
    name its program); a model it does not render is refused there with this record's
    description. max_depth: whether RenderOptions.max_depth (the recursion depth) applies."""

    name: str
    render: Twin
    gpu: bool
    max_depth: bool
    description: str = ""


SHADING_MODES: Registry[ShadingMode] = Registry("shading mode")
OUTPUTS: Registry[Output] = Registry("output")
TEXTURE_FILTERS: Registry[TextureFilter] = Registry("texture filter")
WRAP_MODES: Registry[WrapMode] = Registry("wrap mode")
SHADOW_FILTERS: Registry[ShadowFilter] = Registry("shadow filter")
TRAVERSALS: Registry[Traversal] = Registry("triangle traversal")
PRIMITIVES: Registry[PrimitiveKind] = Registry("primitive kind")
CUBE_FACES: Registry[CubeFace] = Registry("cube-map face")
ILLUMINATIONS: Registry[Illumination] = Registry("illumination model")


@dataclass(frozen=True)
class CurveKind:
    """A family of curves a user can name (curves/__init__.py fills CURVES).

    evaluate(control, t, **params) -> points t.shape + (d,); domain(control, **params)
    -> (t0, t1), the parameter interval the curve is drawn over; params: the keyword
    arguments it takes beyond the control points (knots, degree, weights, ...)."""

    name: str
    evaluate: Callable
    domain: Callable
    params: tuple = ()
    description: str = ""


@dataclass(frozen=True)
class FractalKind:
    """An escape-time fractal, on both sides (fractals.py fills FRACTALS).

    code: the FRACTAL_KIND define of shaders/fractal.glsl; start(points, parameter) ->
    (z0, c), the orbit's first point and its constant at the pixels' complex points;
    center, extent: the default view (its centre, and the height of the image in the
    complex plane at zoom 1); parameter: the default constant (Julia's c), or None."""

    name: str
    code: int
    start: Callable
    center: tuple
    extent: float
    parameter: tuple | None = None
    description: str = ""


@dataclass(frozen=True)
class FractalPrecision:
    """The arithmetic an escape-time fractal is iterated in: dtype, the numpy type name of
    the reference; define, the GLSL define that selects it (None: the default float);
    color_bound: the policy's colour bound in unorm8 units (the palette's cos and log2
    are the driver's own approximations)."""

    name: str
    dtype: str
    define: str | None
    color_bound: int
    description: str = ""


@dataclass(frozen=True)
class LSystem:
    """A Lindenmayer system drawn by a turtle (fractals.py fills LSYSTEMS): rewrite the
    axiom `iterations` times with `rules` ((symbol, replacement) pairs), then F and G draw
    a unit step, f moves without drawing, + and − turn by `angle` degrees (counter-
    clockwise and clockwise), [ and ] push and pop the turtle; other symbols only rewrite.
    heading: the initial direction in degrees from +x."""

    name: str
    axiom: str
    rules: tuple
    angle: float
    iterations: int
    heading: float = 0.0
    description: str = ""


CURVES: Registry[CurveKind] = Registry("curve kind", filled_by="shaderlab.curves")
FRACTALS: Registry[FractalKind] = Registry("fractal", filled_by="shaderlab.fractals")
FRACTAL_PRECISIONS: Registry[FractalPrecision] = Registry("fractal precision", filled_by="shaderlab.fractals")
LSYSTEMS: Registry[LSystem] = Registry("L-system", filled_by="shaderlab.fractals")


# === The built-in vocabulary ==================================================================
# Plain records: each names its GPU twin (a program, a GL constant, a define) and its reference
# twin (a function name in the reference module the section names), which each side resolves.


# --- Shading modes (the reference twins: functions of shaderlab.reference.shading) ---

SHADING_MODES.register(
    ShadingMode(
        "unlit",
        program="unlit",
        shade="shade_unlit",
        color_bound=0,
        lit=False,
        description="the material colour (times its texture), no lighting",
    )
)
SHADING_MODES.register(
    ShadingMode(
        "flat",
        program="flat",
        shade="shade_flat",
        color_bound=1,
        geometry_stage=True,
        normal="flat_normal",
        description="lit once per triangle, in a geometry shader",
    )
)
SHADING_MODES.register(
    ShadingMode(
        "gouraud",
        program="gouraud",
        shade="shade_gouraud",
        color_bound=1,
        description="lit at the vertices, colours interpolated",
    )
)
SHADING_MODES.register(
    ShadingMode(
        "phong",
        program="phong",
        shade="shade_phong",
        color_bound=2,
        shadows=True,
        normal="phong_normal",
        description="lit at every pixel, normals interpolated",
    )
)


# --- Wrap modes and texture filters (twins: functions of shaderlab.reference.texture) ---

WRAP_MODES.register(WrapMode("repeat", "wrap_repeat", gl_enum=0x2901, code=0, description="GL_REPEAT"))
WRAP_MODES.register(WrapMode("mirror", "wrap_mirror", gl_enum=0x8370, code=1, description="GL_MIRRORED_REPEAT"))
WRAP_MODES.register(WrapMode("clamp", "wrap_clamp", gl_enum=0x812F, code=2, description="GL_CLAMP_TO_EDGE"))
TEXTURE_FILTERS.register(
    TextureFilter("nearest", "filter_nearest", mipmapped=False, gl_filter=("NEAREST", "NEAREST"), color_bound=0)
)
TEXTURE_FILTERS.register(
    TextureFilter("bilinear", "filter_bilinear", mipmapped=False, gl_filter=("LINEAR", "LINEAR"), color_bound=2)
)
TEXTURE_FILTERS.register(
    TextureFilter(
        "bicubic",
        "filter_bicubic",
        mipmapped=False,
        gl_filter=("NEAREST", "NEAREST"),
        color_bound=2,
        shader_filtered=True,
    )
)
TEXTURE_FILTERS.register(
    TextureFilter(
        "nearest_mipmap",
        "filter_nearest_mipmap",
        mipmapped=True,
        gl_filter=("NEAREST_MIPMAP_NEAREST", "NEAREST"),
        color_bound=0,
    )
)
TEXTURE_FILTERS.register(
    TextureFilter(
        "trilinear", "filter_trilinear", mipmapped=True, gl_filter=("LINEAR_MIPMAP_LINEAR", "LINEAR"), color_bound=4
    )
)


# --- Shadow filters (twins: functions of shaderlab.reference.shadow) ---

SHADOW_FILTERS.register(ShadowFilter("hard", "hard_footprint", "hard_visibility", code=0, description="one comparison"))
SHADOW_FILTERS.register(
    ShadowFilter(
        "pcf2x2",
        "pcf2x2_footprint",
        "pcf2x2_visibility",
        code=1,
        comparison_sampler=True,
        description="the comparison sampler's bilinearly weighted 2×2",
    )
)
SHADOW_FILTERS.register(
    ShadowFilter(
        "pcf", "pcf_footprint", "pcf_visibility", code=2, description="the mean of shadow_pcf_size² comparisons"
    )
)


# --- Outputs (twins: functions of shaderlab.reference.render) ---

OUTPUTS.register(
    Output(
        "color",
        illuminations=("local", "global"),
        dtype="uint8",
        shape=(4,),
        empty="background",
        reference="color_output",
        location=0,
        define="OUTPUT_COLOR",
        read=(4, "f1"),
        ssaa="mean",
        kind="color",
        description="RGBA8, the shading mode's colour over the background",
    )
)
OUTPUTS.register(
    Output(
        "depth",
        illuminations=("local", "global"),
        dtype="float32",
        shape=(),
        empty=1.0,
        reference="depth_output",
        location=None,
        define=None,
        read=(1, "f4"),
        kind="depth",
        description="window depth as stored in the 24-bit depth buffer",
    )
)
OUTPUTS.register(
    Output(
        "triangle_id",
        illuminations=("local", "global"),
        dtype="int32",
        shape=(),
        empty=-1,
        reference="triangle_id_output",
        location=1,
        define="OUTPUT_TRIANGLE_ID",
        read=(1, "i4"),
        kind="id",
        description="the scene-wide index of the visible triangle",
    )
)
# The float outputs' comparison bounds (compare.output_bound: absolute + relative · the
# frame's largest |reference value|). The GPU interpolates in float32 from plane equations
# evaluated at pixel coordinates: a weight's error grows with its gradient times the
# coordinate (u = 2⁻²⁴ per rounding, up to a few hundred pixels, steep gradients on
# pixel-sized triangles), then the perspective division. Measured (benchmarks/gbuffer.py,
# demo scene at 320×200, four modes): llvmpipe barycentrics up to 1.8e-4, normals 4.7e-5,
# positions 1.7e-6 and uvs 3e-7 of the frame's largest value; softpipe, which sets its
# planes up from vertices snapped to 1/16 pixel, positions 1.6e-5 and uvs 9e-6 of it (the
# large ground triangles: snapping moves a weight by ~h·|∇λ|, times a 6-unit edge). The
# bounds hold those with 2.7× to 5× to spare, and stay far below what a wrong attribute,
# a missing perspective division or another triangle's values give (10⁻² and up).
BARYCENTRIC_BOUND = FloatBound(absolute=2.0**-11, relative=0.0)
NORMAL_BOUND = FloatBound(absolute=2.0**-12, relative=0.0)
SCALED_BOUND = FloatBound(absolute=0.0, relative=2.0**-14)  # position, uv: relative to the scene's extent
OUTPUTS.register(
    Output(
        "position",
        bound=SCALED_BOUND,
        dtype="float32",
        shape=(3,),
        empty=np.nan,
        reference="position_output",
        location=2,
        define="OUTPUT_POSITION",
        read=(3, "f4"),
        attached=4,
        kind="float",
        description="world-space position of the visible surface at the pixel centre",
    )
)
OUTPUTS.register(
    Output(
        "normal",
        bound=NORMAL_BOUND,
        dtype="float32",
        shape=(3,),
        empty=np.nan,
        reference="normal_output",
        location=3,
        define="OUTPUT_NORMAL",
        read=(3, "f4"),
        attached=4,
        kind="float",
        description="the unit world normal the shading mode used (flat: the face's; "
        "Phong: interpolated, renormalised, normal-mapped; Gouraud, unlit: "
        "the interpolated vertex normal, renormalised)",
    )
)
OUTPUTS.register(
    Output(
        "uv",
        bound=SCALED_BOUND,
        dtype="float32",
        shape=(2,),
        empty=np.nan,
        reference="uv_output",
        location=4,
        define="OUTPUT_UV",
        read=(2, "f4"),
        kind="float",
        description="interpolated texture coordinates (zeros on meshes without)",
    )
)
OUTPUTS.register(
    Output(
        "barycentrics",
        bound=BARYCENTRIC_BOUND,
        dtype="float32",
        shape=(3,),
        empty=np.nan,
        reference="barycentrics_output",
        location=5,
        define="OUTPUT_BARYCENTRICS",
        read=(3, "f4"),
        attached=4,
        kind="float",
        description="perspective-correct weights of the visible primitive's vertices",
    )
)
OUTPUTS.register(
    Output(
        "mesh_id",
        dtype="int32",
        shape=(),
        empty=-1,
        reference="mesh_id_output",
        location=6,
        define="OUTPUT_MESH_ID",
        read=(1, "i4"),
        kind="id",
        description="index of the visible mesh in scene.meshes (no instancing)",
    )
)


# The global model's three components (reference.raytrace: the module docstring's sum) at
# each pixel's first hit, linear radiance before the clamp and the colour space's encoding:
# direct (the local model, weighted), reflected and transmitted (the radiance along the
# mirror and refracted rays, weighted). They sum to the radiance `color` encodes. Made
# by the tracer only (location None: no GPU attachment), NaN where the primary ray escapes.
for _name, _what in (
    ("direct", "(1 − k_r − k_t)·the Phong model with shadow rays"),
    ("reflected", "(k_r + k_t·F)·the radiance along the mirror ray"),
    ("transmitted", "k_t·(1 − F)·the radiance along the refracted ray (0 under total internal reflection)"),
):
    OUTPUTS.register(
        Output(
            _name,
            dtype="float32",
            shape=(3,),
            empty=np.nan,
            reference=None,  # the rasterizer has none: reference.raytrace makes them
            location=None,
            define=None,
            read=(3, "f4"),
            ssaa="mean",
            kind="radiance",
            illuminations=("global",),
            description=f"the global model's {_name} component at the first hit, linear RGB: {_what}",
        )
    )


def outputs_of(illumination: str) -> tuple:
    """The names of the outputs an illumination model's renders make (Output.illuminations),
    in registry order."""
    return tuple(name for name in OUTPUTS if illumination in OUTPUTS[name].illuminations)


# --- Triangle traversals (twins: functions of shaderlab.reference.raster; the GPU has its own) ---

TRAVERSALS.register(Traversal("bbox", "traverse_bounding_box", "every pixel centre of the bounding box, in tiles"))
TRAVERSALS.register(Traversal("scanline", "traverse_scanline", "the span of covered centres of each pixel row"))
TRAVERSALS.register(Traversal("quadtree", "traverse_quadtree", "blocks split in four until inside or outside"))


# --- Primitive kinds (used by both twins as they are) ---


def _each_vertex(mesh) -> np.ndarray:
    return np.arange(len(mesh.positions), dtype=np.int32)[:, None]


PRIMITIVES.register(
    PrimitiveKind(
        "triangles",
        "TRIANGLES",
        elements=lambda m: m.faces,
        corners=lambda m: m.faces,
        geometry_layout=("triangles", "triangle_strip", 3),
        description="the mesh's faces, filled",
    )
)
PRIMITIVES.register(
    PrimitiveKind(
        "lines",
        "LINES",
        elements=lambda m: m.lines,
        corners=lambda m: m.lines[:, [0, 1, 1]],
        geometry_layout=("lines", "line_strip", 2),
        description="one-pixel-wide segments: Mesh.lines, by default the faces' edges",
    )
)
PRIMITIVES.register(
    PrimitiveKind(
        "points",
        "POINTS",
        elements=_each_vertex,
        corners=lambda m: np.repeat(_each_vertex(m), 3, axis=1),
        geometry_layout=("points", "points", 1),
        description="each vertex, a square of Mesh.point_size pixels",
    )
)


# --- Cube-map faces (plain data both twins read: the specification's table) ---

for _name, _target, _axis, _sign, _sc, _tc in (
    ("+x", 0x8515, 0, +1, (2, -1), (1, -1)),  # sc = −rz, tc = −ry, ma = rx
    ("-x", 0x8516, 0, -1, (2, +1), (1, -1)),  # sc = +rz, tc = −ry
    ("+y", 0x8517, 1, +1, (0, +1), (2, +1)),  # sc = +rx, tc = +rz
    ("-y", 0x8518, 1, -1, (0, +1), (2, -1)),  # sc = +rx, tc = −rz
    ("+z", 0x8519, 2, +1, (0, +1), (1, -1)),  # sc = +rx, tc = −ry
    ("-z", 0x851A, 2, -1, (0, -1), (1, -1)),  # sc = −rx, tc = −ry
):
    CUBE_FACES.register(
        CubeFace(
            _name,
            _target,
            _axis,
            _sign,
            _sc,
            _tc,
            description=f"GL_TEXTURE_CUBE_MAP_{'POSITIVE' if _sign > 0 else 'NEGATIVE'}_{'XYZ'[_axis]}",
        )
    )


# --- Illumination models (twins: functions of shaderlab.reference.render and .raytrace) ---

ILLUMINATIONS.register(
    Illumination(
        "local",
        render="render_local",
        gpu=True,
        max_depth=False,
        description="the local lighting model, rasterized; reflection and refraction look the "
        "environment map up (no inter-reflection, no shadows from the environment)",
    )
)
ILLUMINATIONS.register(
    Illumination(
        "global",
        render="render_global",
        gpu=True,
        max_depth=True,
        description="Whitted ray tracing (reference/raytrace.py; on the GPU gl/raytrace.py, untextured "
        "meshes): shadow rays, mirror reflection and refraction to RenderOptions.max_depth, the "
        "environment where a ray escapes",
    )
)
