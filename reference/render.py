"""The reference renderer: render(scene, options) -> Frame, the same face as gl.render.

The pipeline, stage by stage (pipeline.py): vertex transform to clip space, clipping to
the view volume, window transform and snapping, rasterization with the fill rule, the
z-buffer; then here, colour for the visible fragment of each pixel only, by the shading
mode's function (registry.SHADING_MODES) of the pixel's `Surface`.
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Hashable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from shaderlab import conventions, derived
from shaderlab.conventions import to_unorm8
from shaderlab.derived import (
    check_global_terms,
    check_primitive_shading,
    eye_position,
    mesh_shading,
    resolve_ssaa,
)
from shaderlab.reference import environment, primitives, raster, raytrace, shading, shadow
from shaderlab.reference.pipeline import Rasterized, primitive_fragments, rasterize_scene, to_image, vertex_stage
from shaderlab.reference.state import RasterState
from shaderlab.reference.texture import perturbed_normal, sample
from shaderlab.reference.twins import twin
from shaderlab.reference.world import MATERIAL_SCALARS, WorldGeometry  # noqa: F401 (WorldGeometry: its old home)
from shaderlab.registry import ILLUMINATIONS, OUTPUTS, SHADING_MODES
from shaderlab.scene import Frame, RenderOptions, Scene


def pixel_barycentrics(r: Rasterized, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Perspective-correct barycentric weights (N, 3) of the centres of pixels (i, j) with
    respect to the scene primitive behind rasterized primitive t (a Rasterized handle):
    for a triangle, screen-space weights of the (possibly clipped) triangle, extended
    outside it where the pixel is (helper pixels), made perspective-correct with its
    corners' clip w, then carried through the clipper's weights back to the source
    triangle's vertices; for a segment, the same along it (`line_barycentrics`); for a
    point, (1, 0, 0)."""
    if len(t) > raster.BATCH:  # in batches: the temporaries stay small (rows are independent)
        return np.concatenate(
            [
                pixel_barycentrics(r, t[k : k + raster.BATCH], i[k : k + raster.BATCH], j[k : k + raster.BATCH])
                for k in range(0, len(t), raster.BATCH)
            ]
        )
    kind = r.kind_of(t)
    if kind.any():
        out = np.zeros((len(t), 3))
        out[kind == 2, 0] = 1.0
        for k, select in ((0, kind == 0), (1, kind == 1)):
            if select.any():
                out[select] = (triangle_barycentrics if k == 0 else line_barycentrics)(
                    r, t[select], i[select], j[select]
                )
        return out
    return triangle_barycentrics(r, t, i, j)


def line_barycentrics(r: Rasterized, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Weights (N, 3) of a segment's vertices (a, b, b) at the centres of pixels (i, j):
    the screen-space parameter of the profile's line rule (LineRule.parameter), made
    perspective-correct with the ends' clip w, through the clipper's weights."""
    lines, s = r.lines, t - r.line_base
    screen = primitives.along(lines.window, s, i, j, r.state.lines.parameter)
    w = lines.clipped[s, :, 3].astype(np.float64)
    q = np.column_stack([(1 - screen) / w[:, 0], screen / w[:, 1]])
    ends = q / q.sum(axis=1, keepdims=True)
    source = np.einsum("ne,nev->nv", ends, lines.weights[s].astype(np.float64))
    return np.column_stack([source, np.zeros(len(s))])


def triangle_barycentrics(r: Rasterized, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """pixel_barycentrics for triangle handles."""
    tris, g = r.triangles, r.geometry
    none = np.zeros(len(t), bool)
    screen = raster.barycentrics(tris, raster.Fragments(t, i, j, none, none))
    clipped = tris.order[t]
    slots = tris.slots[t]
    w = np.take_along_axis(g.clipped[clipped, :, 3], slots, axis=1).astype(np.float64)
    corner_weights = np.take_along_axis(g.weights[clipped], slots[..., None], axis=1).astype(np.float64)
    return np.einsum("nc,ncv->nv", raster.perspective_correct(screen, w), corner_weights)


def interpolate(b: np.ndarray, vertex_values: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Σ_k b_k·value(vertex k) for each pixel's triangle (faces (N, 3))."""
    return np.einsum("nv,nvc->nc", b, vertex_values[faces])


SHADE_BATCH = 1 << 14
"""Visible pixels shaded at once (`by_rows`): the shading's temporaries (about 450 bytes a
pixel under Phong, so 7 MiB a batch) stay bounded, whatever the frame's size, as fast as
2^16 at a time. Every row is shaded on its own, so the colours do not depend on it."""


PER_FRAME = ("scene", "options", "rasterized", "state", "given_ids", "shared")
"""What Surface.rows keeps of a Surface: everything but its pixels and their values."""


class Surface:
    """The visible surface at the pixels being shaded, one row per pixel: what a shading
    mode's reference function reads, as a fragment shader reads its inputs. Everything is
    computed on first use, so a mode (and an output) pays only for what it reads.

    pixel (N,): the visible pixels, indices in raster order (row-major, row 0 at the
    bottom); triangle (N,): the scene triangle visible at each pixel; world: the scene in
    world space; faces (N, 3): its vertices (rows of world); barycentrics (N, 3): the
    perspective-correct weights of the pixel centre; position, normal (N, 3): interpolated
    (the normal renormalised), shading_normal the normal perturbed by a normal map;
    material: per-pixel material arrays; texel (N, 4): the colour texture's sample (ones
    without one); lights, eye, blinn: what the lighting model needs; visibility() (N, L):
    each light's shadow-map visibility, None without shadows; state: the RasterState whose
    texture rules its lookups follow (the rasterizer's, under the same profile).

    ids (W·H,): the scene-wide id at every pixel, −1 where none; by default the
    rasterization's visible ones, made only where read (a Surface of fewer pixels is
    given its own). `rows` gives the Surface of some of the pixels, which shares what
    every pixel of the frame reads alike (world, lights, eye, the shadow maps: `frame_wide`),
    computed once for all of them."""

    def __init__(self, scene: Scene, options: RenderOptions, rasterized: Rasterized, ids: np.ndarray | None = None):
        self.scene, self.options, self.rasterized, self.given_ids = scene, options, rasterized, ids
        self.state = rasterized.state.for_options(options)
        self.shared: dict = {}  # frame_wide's values, one dict for this Surface and its rows

    def frame_wide(self, name: Hashable, make):
        """The value `name` every pixel of the frame reads alike, made (make()) on first use."""
        if name not in self.shared:
            self.shared[name] = make()
        return self.shared[name]

    def __len__(self):
        return len(self.pixel)

    @cached_property
    def ids(self) -> np.ndarray:
        return self.rasterized.visible_triangle() if self.given_ids is None else self.given_ids

    @cached_property
    def pixel(self) -> np.ndarray:
        return np.flatnonzero((self.rasterized.visible if self.given_ids is None else self.given_ids) >= 0)

    @cached_property
    def hit(self) -> np.ndarray:
        """(W·H,) bool: this Surface's pixels."""
        out = np.zeros(self.options.width * self.options.height, bool)
        out[self.pixel] = True
        return out

    @cached_property
    def fragment_t(self) -> np.ndarray:
        """(N,) the rasterized primitive (a Rasterized handle) visible at each pixel."""
        return self.rasterized.visible[self.pixel]

    @cached_property
    def triangle(self) -> np.ndarray:
        if self.given_ids is None:
            return self.rasterized.source_of(self.fragment_t)
        return self.given_ids[self.pixel]

    @cached_property
    def i(self) -> np.ndarray:
        return self.pixel % self.options.width

    @cached_property
    def j(self) -> np.ndarray:
        return self.pixel // self.options.width

    def rows(self, select, options: RenderOptions | None = None) -> Surface:
        """The Surface of the pixels `select` (a slice, indices or a mask over these rows)
        picks, shaded with `options` (by default these)."""
        part = copy.copy(self)  # the same scene, rasterization and shared values; no per-pixel one
        part.__dict__ = {k: v for k, v in self.__dict__.items() if k in PER_FRAME}
        if options is not None:
            part.options, part.state = options, self.rasterized.state.for_options(options)
        part.pixel, part.fragment_t, part.triangle = self.pixel[select], self.fragment_t[select], self.triangle[select]
        return part

    @property
    def world(self) -> WorldGeometry:
        return self.frame_wide("world", lambda: WorldGeometry.of(self.scene))

    @cached_property
    def faces(self) -> np.ndarray:
        return self.world.faces[self.triangle]

    @cached_property
    def mesh(self) -> np.ndarray:
        """(N,) the index of each pixel's mesh in scene.meshes."""
        return self.rasterized.geometry.mesh_of_triangle[self.triangle]

    @cached_property
    def barycentrics(self) -> np.ndarray:
        return pixel_barycentrics(self.rasterized, self.fragment_t, self.i, self.j)

    def interpolate(self, vertex_values: np.ndarray) -> np.ndarray:
        return interpolate(self.barycentrics, vertex_values, self.faces)

    @cached_property
    def position(self) -> np.ndarray:
        return self.interpolate(self.world.positions)

    @cached_property
    def normal(self) -> np.ndarray:
        return shading.normalize(self.interpolate(self.world.normals))

    @cached_property
    def shading_normal(self) -> np.ndarray:
        mapped = np.array([m.material.normal_map is not None for m in self.scene.meshes], bool)[self.mesh]
        if not mapped.any():
            return self.normal
        normal = self.normal.copy()
        texel = sample_textures(self, "normal_map")
        tangent = self.interpolate(self.world.tangents)
        normal[mapped] = perturbed_normal(normal[mapped], tangent[mapped], texel[mapped])
        return normal

    @cached_property
    def material(self) -> dict:
        return {k: v[self.triangle] for k, v in self.world.material.items()}

    @cached_property
    def texel(self) -> np.ndarray:
        return sample_textures(self, "texture")

    @property
    def lights(self) -> derived.LightArrays:
        return self.frame_wide("lights", lambda: derived.LightArrays.from_lights(self.scene.lights))

    @property
    def eye(self) -> np.ndarray:
        return self.frame_wide("eye", lambda: eye_position(self.scene))

    @property
    def blinn(self) -> bool:
        return self.options.specular == "blinn-phong"

    @cached_property
    def global_terms(self) -> EnvironmentTerms | None:
        """The environment's terms at each pixel (`environment_terms`), None where no
        visible material reflects or transmits."""
        return environment_terms(self)

    def shadow_map(self, k: int) -> shadow.ShadowMap:
        """Light k's shadow map, rendered on first use, once for all rows."""
        return self.frame_wide(
            ("shadow map", k), lambda: shadow.render_shadow_map(self.scene, self.scene.lights[k], self.options)
        )

    def visibility(self) -> np.ndarray | None:
        """(N, L): how much of each light reaches each pixel's point, from its shadow map."""
        if not self.options.shadows:
            return None
        out = np.ones((len(self), len(self.scene.lights)))
        for k, light in enumerate(self.scene.lights):
            l, _ = shading.light_direction(self.lights, k, self.position)
            out[:, k] = shadow.light_visibility(
                self.shadow_map(k), light, self.position, self.shading_normal, l, self.options
            )
        return out

    def subset(self, select: np.ndarray, shading: str) -> Surface:
        """The Surface of the pixels `select` (N,) picks, shaded with `shading` (a mesh's
        own mode, Mesh.shading)."""
        options = self.options.with_(shading=shading, shadows=self.options.shadows and SHADING_MODES[shading].shadows)
        return self.rows(select, options)

    def per_pixel(self, values: np.ndarray) -> np.ndarray:
        """Values of the visible pixels laid out as an image (row 0 at the top), NaN elsewhere."""
        out = np.full((self.options.width * self.options.height,) + values.shape[1:], np.nan)
        out[self.pixel] = values
        return to_image(out, self.options)


@dataclass
class EnvironmentTerms:
    """The global model's weights and terms at each visible pixel (Material): w_local (N,),
    the factor of the local model; reflected and transmitted (N, 3), the environment
    along the mirror and refracted directions times their weights. For the ambiguity of
    the lookups (`environment_ambiguous`): lookups, {"r": ..., "t": ...}, each (d, lod,
    ddx, ddy, error), the direction, its level of detail and coarse differences (None
    unless the cube map is mipmapped) and `environment.direction_error`'s bound (N,);
    k (N,) the refraction's discriminant; select_t (N,), the pixels that refract."""

    w_local: np.ndarray
    reflected: np.ndarray
    transmitted: np.ndarray
    lookups: dict
    k: np.ndarray
    select_t: np.ndarray


def quad_differences(s: Surface, direction_at) -> tuple:
    """GLSL's (dFdx, dFdy) of a lookup direction at the visible pixels, by the profile's
    rule (environment.SHADER_DERIVATIVES), the triangle's plane extended to the helper
    pixels. direction_at(position, normal) -> (N, 3)."""

    def at(x, y):
        b = pixel_barycentrics(s.rasterized, s.fragment_t, x, y)
        position = interpolate(b, s.world.positions, s.faces)
        return direction_at(position, shading.normalize(interpolate(b, s.world.normals, s.faces)))

    return environment.differences(s.state.shader_derivatives, at, s.i, s.j)


def environment_terms(s: Surface) -> EnvironmentTerms | None:
    """The reflected and transmitted terms of each visible pixel's material
    (environment.environment_directions, environment_weights), the environment looked up
    with the cube map's filter; None where no visible material has them."""
    m = s.material
    if not len(s) or not (m["reflectivity"] > 0).any() and not (m["transmission"] > 0).any():
        return None
    cube, background = s.scene.environment, s.options.background
    r, t, fresnel, k = environment.environment_directions(s.position, s.shading_normal, s.eye, m["ior"])
    w_local, w_r, w_t = environment.environment_weights(m["reflectivity"], m["transmission"], fresnel)
    v = shading.normalize(s.eye - s.position)
    facing, eta, _ = environment.refraction_setup(s.shading_normal, v, m["ior"])
    gains = {"r": np.full(len(s), 2.0), "t": environment.refraction_gain(shading.dot(facing, v), eta, k)}
    lookups = {}
    for which, d in (("r", r), ("t", t)):
        lod = ddx = ddy = None
        if cube is not None and cube.mipmapped:
            index = 0 if which == "r" else 1

            def direction_at(position, normal, index=index):
                return environment.environment_directions(position, normal, s.eye, m["ior"])[index]

            ddx, ddy = quad_differences(s, direction_at)
            lod = environment.cube_lod(d, ddx, ddy, cube.size)
        lookups[which] = (d, lod, ddx, ddy, environment.direction_error(gains[which]))
    reflected = w_r[:, None] * environment.environment_radiance(cube, background, r, lookups["r"][1])
    transmitted = np.zeros_like(reflected)
    through = (w_t > 0) & (k >= 0)
    if through.any():
        lod = None if lookups["t"][1] is None else lookups["t"][1][through]
        transmitted[through] = w_t[through, None] * environment.environment_radiance(cube, background, t[through], lod)
    return EnvironmentTerms(w_local, reflected, transmitted, lookups, k, through)


def environment_ambiguous(s: Surface) -> np.ndarray:
    """(W·H,) the pixels whose colour reads the environment where a legal float32
    difference could change the lookup (environment.lookup_ambiguous): the skybox's rays,
    and each reflective or transmissive pixel's mirror and refracted directions, with the
    refractions at the critical angle (|k| < TIR_BAND), SHADE_BATCH pixels at a time."""
    out = by_rows(s, environment_ambiguous_rows, False, bool)
    cube = s.scene.environment
    if cube is not None and s.options.skybox:
        empty = np.flatnonzero(~s.hit)
        x, y = empty % s.options.width, empty // s.options.width
        d, lod, ddx, ddy = environment.skybox_lookups(s.scene, s.options, x, y, s.state.shader_derivatives)
        error = np.full(len(d), environment.VIEW_ERROR)
        out[empty] = environment.lookup_ambiguous(
            cube, d / np.linalg.norm(d, axis=1, keepdims=True), error, lod, ddx, ddy
        )
    return out


def environment_ambiguous_rows(s: Surface) -> np.ndarray:
    """(N,) `environment_ambiguous` at the visible pixels of s."""
    terms = s.global_terms if len(s) else None
    if terms is None:
        return np.zeros(len(s), bool)
    here = np.abs(terms.k) < environment.TIR_BAND
    cube = s.scene.environment
    if cube is not None:
        m = s.material
        for which, select in (("r", (m["reflectivity"] > 0) | (m["transmission"] > 0)), ("t", terms.select_t)):
            d, lod, ddx, ddy, error = terms.lookups[which]
            pick = np.flatnonzero(select)
            if len(pick):
                part = [None if a is None else a[pick] for a in (lod, ddx, ddy)]
                d_unit = shading.normalize(d[pick])
                here[pick] |= environment.lookup_ambiguous(cube, d_unit, error[pick], *part)
    return here & ((s.material["reflectivity"] > 0) | (s.material["transmission"] > 0))


def visible_surface(scene: Scene, options: RenderOptions) -> Surface:
    """Rasterize `scene` and return the Surface of its visible pixels."""
    r = rasterize_scene(scene, options)
    return Surface(scene, options, r)


def uv_derivatives(s: Surface, attribute: str, mipmapped_only: bool = False):
    """Where each visible pixel samples its material's texture (`attribute` "texture" or
    "normal_map") and how fast that changes: (mesh index (N,), uv (N, 2), d uv/dx (N, 2),
    d uv/dy (N, 2)), with −1 and NaN where there is no such texture (and NaN derivatives
    for unmipmapped ones if `mipmapped_only`: they cost three interpolations). The derivatives are
    coarse, per 2×2 quad, taken at the quad's lower-left pixel with the triangle's plane
    extended to the helper pixels: du/dx = u(x0+1, y0) − u(x0, y0), du/dy = u(x0, y0+1) − u(x0, y0);
    softpipe takes du/dx on the quad's upper row instead, u(x0+1, y0+1) − u(x0, y0+1)
    (the level-of-detail rule's derivative_row, texture.TEXTURE_LODS).

    Kept on the Surface (read-only) for its next call: the lab asks for them again for every
    view and every mistake of a level-of-detail exercise, and they are most of its cost."""
    key = f"_uv_derivatives_{attribute}_{mipmapped_only}"
    if key not in s.__dict__:
        s.__dict__[key] = _uv_derivatives(s, attribute, mipmapped_only)
        for array in s.__dict__[key]:
            array.flags.writeable = False
    return s.__dict__[key]


def _uv_derivatives(s: Surface, attribute: str, mipmapped_only: bool):
    which = np.full(len(s), -1)
    uv, ddx, ddy = (np.full((len(s), 2), np.nan) for _ in range(3))
    for k, mesh in enumerate(s.scene.meshes):
        sel = np.flatnonzero(s.mesh == k)
        if getattr(mesh.material, attribute) is None or not len(sel):
            continue
        which[sel] = k
        faces = s.faces[sel]
        uv[sel] = interpolate(s.barycentrics[sel], s.world.uvs, faces)
        if mipmapped_only and not getattr(mesh.material, attribute).mipmapped:
            continue
        t = s.fragment_t[sel]
        x0, y0 = s.i[sel] & ~1, s.j[sel] & ~1
        row = s.state.texture_lod.derivative_row  # du/dx's row of the quad
        at = [
            interpolate(pixel_barycentrics(s.rasterized, t, x0 + dx, y0 + dy), s.world.uvs, faces)
            for dx, dy in ((0, row), (1, row), (0, 1 - row))
        ]
        ddx[sel], ddy[sel] = at[1] - at[0], at[2] - at[0]
    return which, uv, ddx, ddy


def texture_lookups(s: Surface, attribute: str):
    """Where each visible pixel samples its material's texture (`attribute` "texture" or
    "normal_map"): (mesh index (N,), uv (N, 2), λ (N,)), with −1, NaN, NaN where there is
    no such texture and λ NaN for unmipmapped filters. λ comes from the coarse derivatives
    of `uv_derivatives`, by the state's level-of-detail rule."""
    which, uv, ddx, ddy = uv_derivatives(s, attribute, mipmapped_only=True)
    lod = np.full(len(s), np.nan)
    for k in np.unique(which[which >= 0]):
        texture = getattr(s.scene.meshes[k].material, attribute)
        sel = which == k
        if texture.mipmapped:
            lod[sel] = s.state.texture_lod.level(texture, ddx[sel, 0], ddx[sel, 1], ddy[sel, 0], ddy[sel, 1])
    return which, uv, lod


def sample_textures(s: Surface, attribute: str) -> np.ndarray:
    """RGBA texels (N, 4) of each visible pixel's colour texture or normal map (ones where
    its material has none), filtered as its Texture says."""
    out = np.ones((len(s), 4))
    if not any(getattr(m.material, attribute) is not None for m in s.scene.meshes):
        return out
    weights = s.state.filter_weights
    which, uv, lod = texture_lookups(s, attribute)
    for k in np.unique(which[which >= 0]):
        sel = which == k
        texture = getattr(s.scene.meshes[k].material, attribute)
        out[sel] = sample(texture, uv[sel, 0], uv[sel, 1], lod[sel] if texture.mipmapped else None, weights)
    return out


def surface_points(scene: Scene, options: RenderOptions | None = None):
    """Per pixel (row 0 at the top): the world position (H, W, 3) and unit interpolated
    normal (H, W, 3) of the visible surface, NaN where nothing was drawn: what Phong
    shading (and the shadow test) sees at each pixel."""
    s = visible_surface(scene, options or RenderOptions())
    return s.per_pixel(s.position), s.per_pixel(s.normal)


def texture_coordinates(scene: Scene, options: RenderOptions | None = None, attribute: str = "texture"):
    """Per pixel (row 0 at the top): the texture coordinates (H, W, 2) and level of detail
    (H, W) at which the visible surface samples its colour texture (or normal map), NaN
    where it has none: for debugging mappings, and for telling texel and mip-level
    boundaries (where float rounding may legitimately pick a neighbour) in tests."""
    s = visible_surface(scene, options or RenderOptions())
    _, uv, lod = texture_lookups(s, attribute)
    return s.per_pixel(uv), s.per_pixel(lod)


def shade(s: Surface) -> np.ndarray:
    """Colour (N, 4) in [0, 1] of the visible pixels by the options' shading mode, or the
    mode of a pixel's mesh where it has its own (Mesh.shading): deferred, so the cost
    follows the pixels, not the overdraw."""
    modes = np.array([mesh_shading(m, s.options) for m in s.scene.meshes] or [s.options.shading])
    if (modes == s.options.shading).all():
        rgb = twin(SHADING_MODES[s.options.shading].shade, shading)(s)
    else:
        rgb = np.zeros((len(s), 3))
        per_pixel = modes[s.mesh]
        for mode in np.unique(per_pixel):
            select = per_pixel == mode
            rgb[select] = twin(SHADING_MODES[mode].shade, shading)(s.subset(select, str(mode)))
    alpha = s.material["alpha"] * s.texel[:, 3]
    return np.column_stack([rgb, alpha])


def render(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """Render `scene` by the options' illumination model (registry.ILLUMINATIONS): the
    rasterizer's local model (`render_local`) or the ray tracer's global one
    (raytrace.render_global)."""
    options = options or RenderOptions()
    name = ILLUMINATIONS[options.illumination].render
    module = raytrace if isinstance(name, str) and hasattr(raytrace, name) else sys.modules[__name__]
    return twin(name, module)(scene, options)


def render_local(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """Render `scene` with the reference rasterizer: the outputs RenderOptions.outputs asks
    for (the others None; without colour nothing is shaded), and always the ambiguity
    mask and the lost pixels, which the comparison needs."""
    options = options or RenderOptions()
    if options.msaa:
        raise ValueError(
            "MSAA is the GPU's own multisampling and has no reference; use ssaa=k (supersampling), "
            "which both renderers do identically"
        )
    if options.ssaa > 1:
        return resolve_ssaa(render(scene, options.sample_grid), options.ssaa)
    check_global_terms(scene, options)
    r = rasterize_scene(scene, options)
    surface = Surface(scene, options, r)
    lost = r.covered & (r.visible < 0)  # fragments here, none stored: all at the cleared depth
    this = sys.modules[__name__]
    outputs = {name: to_image(twin(OUTPUTS[name].reference, this)(surface), options) for name in options.outputs}
    ambiguous = r.ambiguous
    if "color" in options.outputs:  # the environment's lookups near a face edge, texel or level boundary
        ambiguous = ambiguous | environment_ambiguous(surface)
    bound = r.visible_depth_bound() if "depth" in options.outputs else None  # compare's, for depth only
    return Frame(
        **outputs,
        ambiguous=to_image(ambiguous, options),
        lost=to_image(lost, options),
        depth_bound=None if bound is None else to_image(bound, options),
        depth_clear=conventions.DEPTH_CONVENTIONS[options.depth_convention].clear,
    )


def by_rows(s: Surface, values, empty, dtype, shape: tuple = ()) -> np.ndarray:
    """The whole frame (W·H,) + shape of `dtype`: `empty` where nothing is visible, and
    values(part) at the visible pixels, the Surface's rows taken SHADE_BATCH at a time."""
    out = np.full((s.options.width * s.options.height,) + shape, empty, dtype)
    for start in range(0, len(s), SHADE_BATCH):
        rows = slice(start, start + SHADE_BATCH)
        out[s.pixel[rows]] = values(s.rows(rows))
    return out


def color_output(s: Surface) -> np.ndarray:
    """The background (the skybox where the scene has an environment and the options ask
    for it), and the shading mode's colour at the visible pixels, as unorm8."""
    color = by_rows(s, lambda part: to_unorm8(shade(part)), to_unorm8(s.options.background), np.uint8, (4,))
    if s.scene.environment is not None and s.options.skybox:
        empty = np.flatnonzero(~s.hit)
        x, y = empty % s.options.width, empty // s.options.width
        sky = environment.skybox_colors(s.scene, s.options, x, y, s.state.shader_derivatives)
        color[empty] = to_unorm8(sky)
    return color


def depth_output(s: Surface) -> np.ndarray:
    """The z-buffer's 24-bit depths as window depth in [0, 1] (float32)."""
    # in float32: the quotient of two integers below 2^24, correctly rounded, as the float64
    # one rounded to float32 is (53 >= 2·24 + 2 bits); numpy casts the integers in small buffers
    return np.divide(s.rasterized.zbuffer.depth, np.float32(conventions.DEPTH_MAX), dtype=np.float32)


def triangle_id_output(s: Surface) -> np.ndarray:
    return by_rows(s, lambda part: part.triangle, -1, np.int32)


def shading_normal(s: Surface) -> np.ndarray:
    """(N, 3) the unit world normal each visible pixel was shaded with: its shading mode's
    (ShadingMode.normal: flat's face normal, Phong's interpolated normal perturbed by a
    normal map), by default the interpolated vertex normal, renormalised (Gouraud, unlit)."""
    modes = np.array([mesh_shading(m, s.options) for m in s.scene.meshes] or [s.options.shading])[s.mesh]
    out = np.empty((len(s), 3))
    for mode in np.unique(modes):
        select = modes == mode
        normal = twin(SHADING_MODES[str(mode)].normal, shading)
        sub = s if select.all() else s.subset(select, str(mode))
        out[select] = s.normal[select] if normal is None else normal(sub)
    return out


def position_output(s: Surface) -> np.ndarray:
    """The world position of the pixel centre on the visible surface, interpolated
    perspective-correct, float32; NaN where nothing was drawn."""
    return by_rows(s, lambda part: part.position, np.nan, np.float32, (3,))


def normal_output(s: Surface) -> np.ndarray:
    return by_rows(s, shading_normal, np.nan, np.float32, (3,))


def uv_output(s: Surface) -> np.ndarray:
    """The interpolated texture coordinates (zeros on meshes without), float32."""
    return by_rows(s, lambda part: part.interpolate(part.world.uvs), np.nan, np.float32, (2,))


def barycentrics_output(s: Surface) -> np.ndarray:
    """The perspective-correct weights of the pixel centre with respect to the visible
    primitive's vertices (a segment's (1 − t, t, 0), a point's (1, 0, 0)), float32."""
    return by_rows(s, lambda part: part.barycentrics, np.nan, np.float32, (3,))


def mesh_id_output(s: Surface) -> np.ndarray:
    """The index in scene.meshes of the visible mesh (the scene model has no instancing:
    a mesh drawn twice is two entries, with two ids), −1 where nothing was drawn."""
    return by_rows(s, lambda part: part.mesh, -1, np.int32)


def coverage_count(scene: Scene, options: RenderOptions | None = None) -> np.ndarray:
    """How many fragments each pixel receives with no depth test: (H, W) int32, row 0 at
    the top. A closed or shared-edge mesh, drawn with the fill rule, covers each pixel
    of its interior exactly once per layer."""
    options = options or RenderOptions()
    check_primitive_shading(scene, options)
    state = RasterState.of(options)
    geometry = vertex_stage(scene, state)
    tris = state.setup(geometry.window, options.cull_back_faces, geometry.exact)
    counts = np.zeros(options.width * options.height, np.int64)
    for frags in state.coverage.batches(tris, options.width, options.height, options.traversal, 0):
        counts += np.bincount(frags.j * options.width + frags.i, minlength=len(counts))
    for _, frags, _ in primitive_fragments(scene, state, band=0)[2]:
        counts += np.bincount(frags.j * options.width + frags.i, minlength=len(counts))
    return to_image(counts.astype(np.int32), options)
