"""One record per vocabulary, and the registry that holds each vocabulary's records.

Every name a user can pass (a shading mode, a texture filter, a wrap mode, a shadow
filter, a traversal, a primitive kind, an output, a conventions profile, a curve kind, a
fractal and its precision, an L-system; on the GPU side, a GL backend) is one record
in one registry, which the reference, the GPU side, `compare`, the command line, scene
files and the test parametrisation all read. Adding a shading mode is one GLSL file, one
reference function and one `SHADING_MODES.register(ShadingMode(...))` (see
docs/ARCHITECTURE.md).

The records are defined here, with no dependencies; each registry is filled by the
module that implements its vocabulary (shading.py, texture.py, shadow.py, raster.py,
primitives.py, render.py (OUTPUTS), conventions.py, curves/__init__.py, fractals.py,
gl/context.py), which the package imports before any of them is used.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Generic, Iterator, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """Named records of one kind, in registration order."""

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, T] = {}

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
            return self._entries[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self.kind} {name!r}; choose one of {', '.join(self.names())}") from None

    def check(self, name, field: str) -> None:
        """Raise ValueError naming `field` unless `name` is registered."""
        if not isinstance(name, str) or name not in self._entries:
            raise ValueError(f"{field} must be one of {', '.join(self.names())}; got {name!r}")

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._entries))

    def __len__(self) -> int:
        return len(self._entries)

    def names(self) -> tuple:
        return tuple(self._entries)

    def values(self) -> tuple:
        return tuple(self._entries.values())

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
    shade: Callable
    color_bound: int
    geometry_stage: bool = False
    lit: bool = True
    shadows: bool = False
    normal: Callable | None = None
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
    sample: Callable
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
    index: Callable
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
    footprint: Callable
    visibility: Callable
    code: int
    comparison_sampler: bool = False
    description: str = ""


@dataclass(frozen=True)
class Traversal:
    """A way of finding the pixels a triangle covers (raster.py); all give identical
    fragments. traverse(triangles, width, height) -> covered Fragments."""

    name: str
    traverse: Callable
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
    at the bottom), given the render.Surface of the visible pixels (render.py).
    location: the fragment shader output that writes it (the programs' interface: the
    target's draw buffer `location` is its attachment, GL_NONE where not asked for), None
    for the depth buffer, which every frame has for the depth test. define: the GLSL
    define under which our programs compute and write it (a replacement program may write
    it regardless: with no attachment behind it the write is dropped). read: (components,
    moderngl dtype) of its attachment and of glReadPixels.
    ssaa: how render.resolve_ssaa makes a pixel from its k×k samples: "mean" (rounded to
    nearest) or "centre" (the sample nearest the pixel centre).
    attached: the components of its attachment where they differ from read's (RGB32F
    need not be colour-renderable: a 3-vector is attached as RGBA32F and read as RGB).
    kind: what it holds, which a saver chooses a file format by: "color" (RGBA8: PNG),
    "id" (an integer per pixel, −1 where nothing was drawn: 16-bit PNG of id + 1),
    "depth" (window depth in [0, 1]: 16-bit PNG) or "float" (float32 vectors: NPZ only).
    bound: for "float" outputs, the comparison's bound (compare.output_bound documents
    it): |GPU − reference| per component ≤ bound.absolute + bound.relative · scale, where
    scale is the output's per-pixel magnitude (compare.output_scale)."""

    name: str
    dtype: str
    shape: tuple
    empty: object
    reference: Callable
    location: int | None
    define: str | None
    read: tuple
    ssaa: str = "centre"
    attached: int | None = None
    kind: str = "float"
    bound: "FloatBound | None" = None
    description: str = ""


@dataclass(frozen=True)
class FloatBound:
    """A float output's comparison bound per component: absolute + relative · scale (see
    Output.bound), with why at its registration (reference/render.py)."""

    absolute: float
    relative: float


SHADING_MODES: Registry[ShadingMode] = Registry("shading mode")
OUTPUTS: Registry[Output] = Registry("output")
TEXTURE_FILTERS: Registry[TextureFilter] = Registry("texture filter")
WRAP_MODES: Registry[WrapMode] = Registry("wrap mode")
SHADOW_FILTERS: Registry[ShadowFilter] = Registry("shadow filter")
TRAVERSALS: Registry[Traversal] = Registry("triangle traversal")
PRIMITIVES: Registry[PrimitiveKind] = Registry("primitive kind")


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


CURVES: Registry[CurveKind] = Registry("curve kind")
FRACTALS: Registry[FractalKind] = Registry("fractal")
FRACTAL_PRECISIONS: Registry[FractalPrecision] = Registry("fractal precision")
LSYSTEMS: Registry[LSystem] = Registry("L-system")
