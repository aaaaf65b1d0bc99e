"""The state the reference's stages read, resolved once per render pass from the options and
their conventions profile, as Mesa's state trackers turn GL state into a rasterizer state
(pipe_rasterizer_state) and sampler states the stages then read without asking again.

`RasterState.of(options)` looks the profile up (conventions.get_profile) and picks, for
every rule the profile chooses, the implementation from the table of that rule
(conventions.RuleTable, next to the functions it names): the vertex transform, the
viewport transform, coverage, depth interpolation, rounding and bounds, the line, point
and polygon offset rules, the level of detail and the filter arithmetic. pipeline.py hands
it to every stage of a pass; the Rasterized it returns carries it on to the Surface that
shades (render.py); a shadow map's pass has its own (shadow.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from shaderlab import conventions, transforms
from shaderlab.conventions import DepthConvention, Profile
from shaderlab.reference import environment, primitives, raster, texture
from shaderlab.scene import RenderOptions


@dataclass(frozen=True)
class RasterState:
    """What the stages of one pass read: the options, the profile they name, and each of
    the profile's rules as its implementation.

    vertex_transform(mvp, positions) -> clip coordinates, and other_vertex_transforms, the
    alternatives (which `raster.exact_corners` compares against); viewport(clip, made,
    width, height, depth convention) -> window coordinates; coverage: raster.Coverage,
    and edge_band its ambiguity band (Profile.edge_band);
    depth_interpolation(tris, frags) -> window depth; depth_rounding(z) -> integers
    (raster.depth_units_by); depth_bounds: raster.DepthBounds; lines: primitives.LineRule;
    points: primitives.PointRule; polygon_offset: primitives.PolygonOffset; texture_lod:
    texture.LevelOfDetail; filter_weights: texture.FilterArithmetic, which the texture
    filters of registry.TEXTURE_FILTERS take (TextureFilter.sample); shader_derivatives:
    environment.DerivativeRule, GLSL's dFdx and dFdy."""

    options: RenderOptions
    profile: Profile
    depth_convention: DepthConvention
    vertex_transform: Callable
    other_vertex_transforms: tuple
    viewport: Callable
    coverage: raster.Coverage
    edge_band: float
    depth_interpolation: Callable
    depth_rounding: Callable
    depth_bounds: raster.DepthBounds
    lines: primitives.LineRule
    points: primitives.PointRule
    polygon_offset: primitives.PolygonOffset
    texture_lod: texture.LevelOfDetail
    filter_weights: texture.FilterArithmetic
    shader_derivatives: environment.DerivativeRule

    @classmethod
    def of(cls, options: RenderOptions | RasterState) -> RasterState:
        """The state of a pass with `options` (a RasterState passes through)."""
        if isinstance(options, RasterState):
            return options
        p = conventions.get_profile(options.profile)
        return cls(
            options=options,
            profile=p,
            depth_convention=conventions.DEPTH_CONVENTIONS[options.depth_convention],
            vertex_transform=transforms.VERTEX_TRANSFORMS[p.vertex_transform],
            other_vertex_transforms=tuple(
                f for n, f in transforms.VERTEX_TRANSFORMS.items() if n != p.vertex_transform
            ),
            viewport=raster.VIEWPORT_TRANSFORMS[p.viewport_transform],
            coverage=raster.COVERAGES[p.coverage],
            edge_band=p.edge_band,
            depth_interpolation=raster.DEPTH_INTERPOLATIONS[p.depth_interpolation],
            depth_rounding=raster.DEPTH_ROUNDINGS[p.depth_rounding],
            depth_bounds=raster.DEPTH_BOUNDS[p.depth_bound],
            lines=primitives.LINE_RULES[p.line_rasterization],
            points=primitives.POINT_RULES[p.point_rasterization],
            polygon_offset=primitives.POLYGON_OFFSETS[p.polygon_offset],
            texture_lod=texture.TEXTURE_LODS[p.texture_lod],
            filter_weights=texture.FILTER_WEIGHTS[p.filter_weights],
            shader_derivatives=environment.SHADER_DERIVATIVES[p.shader_derivatives],
        )

    def for_options(self, options: RenderOptions) -> RasterState:
        """The state of a Surface shaded with `options`: this one where they name the same
        profile (a subset of the pixels, another shading mode), else their own (the shader
        lab shades the driver's rasterization under the exact profile too)."""
        return self if options.profile == self.options.profile else RasterState.of(options)

    @property
    def width(self) -> int:
        return self.options.width

    @property
    def height(self) -> int:
        return self.options.height

    @property
    def clip_planes(self) -> tuple:
        return self.depth_convention.clip_planes

    @property
    def subpixel_bits(self) -> int:
        return self.profile.subpixel_bits

    def setup(self, window, cull_back_faces: bool, exact=None) -> raster.Triangles:
        """raster.setup_triangles by this pass's coverage rule, subpixel bits and fill rule."""
        return raster.setup_by(
            window, cull_back_faces, self.coverage, self.subpixel_bits, self.profile.fill_rule, exact
        )

    def window(self, clip, made):
        """Window coordinates of clip coordinates by the profile's viewport transform;
        made marks the vertices clipping created or a geometry shader emitted."""
        return self.viewport(clip, made, self.width, self.height, self.depth_convention.name)
