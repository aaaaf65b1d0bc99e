"""Shadow mapping: a depth buffer rendered from each light ("the camera placed at the
light"), then, for each visible point, its depth in light space compared with the buffer.

Directional lights get an orthographic map fitted to the scene's bounding sphere, spot
lights a perspective map covering their cone, point lights six 90° maps (a cube: +x, −x,
+y, −y, +z, −z, chosen by the largest component of p − light). The maps are rendered by
the same rasterizer as the image (pipeline.py), so the GPU's buffers can be compared with
these first. Twin of shaders/include/shadow.glsl, function by function.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from shaderlab import conventions, transforms
from shaderlab.derived import light_cameras, shadow_casters
from shaderlab.reference.pipeline import rasterize_scene
from shaderlab.reference.state import RasterState
from shaderlab.reference.twins import twin
from shaderlab.registry import SHADOW_FILTERS
from shaderlab.scene import PointLight, RenderOptions, Scene

MAX_SLOPE = 10.0
"""tan θ in the slope-scaled bias is capped here (θ is 84° there)."""


@dataclass
class ShadowMap:
    """A light's shadow buffer: depth (F, R, R) as stored 24-bit integers, row 0 at the
    bottom (GL's texel order); matrices (F, 4, 4) float32 projection·view of each face;
    ambiguous (F, R, R) where the rasterizer marks the depth ambiguous; depth_bound
    (F, R, R) the depth difference a driver may show at each texel (one unit, or the
    derived bound under a profile that uses it: compare.derived_depth_bound); derived:
    the bounds are derived, the profile does not model the driver's rasterizer (its
    depth_bound rule keeps a bound per fragment: raster.DEPTH_BOUNDS)."""

    depth: np.ndarray
    matrices: np.ndarray
    ambiguous: np.ndarray
    point: bool
    depth_bound: np.ndarray
    derived: bool = False

    @property
    def resolution(self) -> int:
        return self.depth.shape[1]


def shadow_options(options: RenderOptions) -> RenderOptions:
    """How a shadow map is rendered: square, unlit, no culling, the same profile."""
    return RenderOptions(
        width=options.shadow_resolution,
        height=options.shadow_resolution,
        profile=options.profile,
        traversal=options.traversal,
    )


def render_shadow_map(scene: Scene, light, options: RenderOptions) -> ShadowMap:
    """Render the depth buffer of every face of `light`'s map with the reference rasterizer."""
    R = options.shadow_resolution
    state = RasterState.of(shadow_options(options))  # one pass's state for every face
    depths, matrices, ambiguous, bounds = [], [], [], []
    for camera in light_cameras(light, scene):
        face = Scene(meshes=shadow_casters(scene.meshes), camera=camera)
        r = rasterize_scene(face, state)
        depths.append(r.zbuffer.depth.reshape(R, R))
        ambiguous.append(r.ambiguous.reshape(R, R))
        bound = r.visible_depth_bound()
        bounds.append(np.ones((R, R), np.int64) if bound is None else bound.reshape(R, R))
        matrices.append((camera.projection @ camera.view).astype(np.float32))
    return ShadowMap(
        np.stack(depths),
        np.stack(matrices),
        np.stack(ambiguous),
        isinstance(light, PointLight),
        np.stack(bounds),
        derived=state.depth_bounds.per_fragment,
    )


def cube_face(d: np.ndarray) -> np.ndarray:
    """The cube face (0..5: +x, −x, +y, −y, +z, −z) that direction d (N, 3) points through:
    the axis of its largest |component| (x before y before z on ties), then the sign."""
    a = np.abs(d)
    axis = np.where((a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, np.where(a[:, 1] >= a[:, 2], 1, 2))
    negative = np.take_along_axis(d, axis[:, None], axis=1)[:, 0] < 0
    return 2 * axis + negative


@dataclass
class ShadowLookup:
    """Where points fall in a shadow map: face (N,), texel-space x, y (N,) in [0, R) where
    inside, window depth z (N,), and `inside` (N,) false for points the map does not
    cover (behind a spot light or outside its square), which count as lit."""

    face: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    inside: np.ndarray


def shadow_lookup(smap: ShadowMap, light, positions: np.ndarray) -> ShadowLookup:
    """Project world positions into the map: clip = M_face·(p, 1), ndc = clip / w,
    x = (ndc_x + 1)/2·R, y likewise, z = ndc_z/2 + 1/2."""
    p = np.asarray(positions, np.float64)
    face = cube_face(p - np.asarray(light.position)) if smap.point else np.zeros(len(p), int)
    clip = np.einsum("nij,nj->ni", smap.matrices[face].astype(np.float64), transforms.point(p))
    w = clip[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :3] / w[:, None]
    R = smap.resolution
    x, y, z = (ndc[:, 0] + 1) / 2 * R, (ndc[:, 1] + 1) / 2 * R, ndc[:, 2] / 2 + 0.5
    inside = (w > 0) & (x >= 0) & (x < R) & (y >= 0) & (y < R)
    return ShadowLookup(face, np.where(inside, x, 0.0), np.where(inside, y, 0.0), z, inside)


def shadow_bias(options: RenderOptions, n_dot_l: np.ndarray) -> np.ndarray:
    """Constant plus slope-scaled bias: b = c + s·min(tan θ, 10), tan θ = √(1 − (n·l)²)/(n·l)."""
    c = np.clip(n_dot_l, 1e-3, 1.0)
    return options.shadow_bias + options.shadow_slope_bias * np.minimum(np.sqrt(1 - c * c) / c, MAX_SLOPE)


def stored_depth(smap: ShadowMap, face, i, j) -> np.ndarray:
    """The stored depth of texels (i, j) of `face`, clamped to the face, as window depth
    (float32, as a GPU reads a 24-bit depth texel)."""
    R = smap.resolution
    d = smap.depth[face, np.clip(j, 0, R - 1), np.clip(i, 0, R - 1)]
    return (d / np.float32(conventions.DEPTH_MAX)).astype(np.float32)


def texel_lit(smap: ShadowMap, face, i, j, reference_depth) -> np.ndarray:
    """1 where a point with this reference depth is lit by texel (i, j) of `face`:
    reference depth <= stored depth."""
    return (reference_depth <= stored_depth(smap, face, i, j)).astype(np.float64)


def hard_test(smap: ShadowMap, look: ShadowLookup, reference_depth, di=0, dj=0) -> np.ndarray:
    """1 where the point is lit by the texel (⌊x⌋ + di, ⌊y⌋ + dj)."""
    i, j = np.floor(look.x).astype(int) + di, np.floor(look.y).astype(int) + dj
    return texel_lit(smap, look.face, i, j, reference_depth)


# --- Shadow filters: which texels are compared, and how the comparisons are combined ----------


def hard_footprint(look: ShadowLookup, options: RenderOptions) -> list:
    return [(np.floor(look.x).astype(int), np.floor(look.y).astype(int))]


def hard_visibility(smap: ShadowMap, look: ShadowLookup, reference_depth, options: RenderOptions) -> np.ndarray:
    """One comparison, with the texel the point falls in."""
    return hard_test(smap, look, reference_depth)


def pcf_footprint(look: ShadowLookup, options: RenderOptions) -> list:
    half = options.shadow_pcf_size // 2
    i, j = np.floor(look.x).astype(int), np.floor(look.y).astype(int)
    return [(i + di, j + dj) for dj in range(-half, half + 1) for di in range(-half, half + 1)]


def pcf_visibility(smap: ShadowMap, look: ShadowLookup, reference_depth, options: RenderOptions) -> np.ndarray:
    """Percentage-closer filtering: the mean of N×N comparisons with the texels around it."""
    texels = pcf_footprint(look, options)
    return np.asarray(sum(texel_lit(smap, look.face, i, j, reference_depth) for i, j in texels)) / len(texels)


def _pcf2x2_cell(look: ShadowLookup, options: RenderOptions):
    """The lower-left texel (i, j) of the 2×2 around (x − ½, y − ½), kept inside the face,
    and the bilinear weights (a, b) of its right and upper neighbours."""
    R = options.shadow_resolution
    x, y = np.clip(look.x, 0.5, R - 0.5) - 0.5, np.clip(look.y, 0.5, R - 0.5) - 0.5
    i, j = np.floor(x).astype(int), np.floor(y).astype(int)
    return i, j, x - i, y - j


def pcf2x2_footprint(look: ShadowLookup, options: RenderOptions) -> list:
    i, j, _, _ = _pcf2x2_cell(look, options)
    return [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]


def pcf2x2_visibility(smap: ShadowMap, look: ShadowLookup, reference_depth, options: RenderOptions) -> np.ndarray:
    """The four texels around (x − ½, y − ½), each compared, the results weighted
    bilinearly, as a comparison sampler with linear filtering does."""
    i, j, a, b = _pcf2x2_cell(look, options)

    def lit(di, dj):
        return texel_lit(smap, look.face, i + di, j + dj, reference_depth)

    return (1 - b) * ((1 - a) * lit(0, 0) + a * lit(1, 0)) + b * ((1 - a) * lit(0, 1) + a * lit(1, 1))


def reference_depth(smap: ShadowMap, light, positions, normals, to_light, options: RenderOptions):
    """Where the points fall in the map, and their biased light-space depths."""
    look = shadow_lookup(smap, light, positions)
    return look, look.z - shadow_bias(options, np.einsum("ij,ij->i", normals, to_light))


def light_visibility(smap: ShadowMap, light, positions, normals, to_light, options: RenderOptions) -> np.ndarray:
    """How much of `light` reaches each point (N,) in [0, 1], by the options' shadow filter;
    points the map does not cover are lit."""
    look, ref = reference_depth(smap, light, positions, normals, to_light, options)
    lit = twin(SHADOW_FILTERS[options.shadow_filter].visibility, sys.modules[__name__])(smap, look, ref, options)
    return np.where(look.inside, lit, 1.0)


def comparison_margin(smap: ShadowMap, light, positions, normals, to_light, options: RenderOptions) -> np.ndarray:
    """The smallest |reference depth − stored depth| over the texels the filter compares
    (N,), less the depth difference a driver may show at that texel (ShadowMap.depth_bound),
    and, under a profile with a derived depth bound (one that does not model the driver's
    rasterizer), −∞ where a compared texel is ambiguous: the driver may store another
    triangle's depth there. Where the margin is within float rounding, the GPU may
    legitimately decide the other way."""
    look, ref = reference_depth(smap, light, positions, normals, to_light, options)
    texels = twin(SHADOW_FILTERS[options.shadow_filter].footprint, sys.modules[__name__])(look, options)
    R = smap.resolution

    def slack(i, j):
        i, j = np.clip(i, 0, R - 1), np.clip(j, 0, R - 1)
        bound = smap.depth_bound[look.face, j, i] / conventions.DEPTH_MAX
        return np.where(smap.ambiguous[look.face, j, i], np.inf, bound) if smap.derived else bound

    margins = [np.abs(ref - stored_depth(smap, look.face, i, j)) - slack(i, j) for i, j in texels]
    return np.where(look.inside, np.min(margins, axis=0), np.inf)


def near_shadow_boundary(smap: ShadowMap, light, positions, normals, to_light, options: RenderOptions) -> np.ndarray:
    """True where the hard test of the texels within one texel of each point's own
    (a 3×3 neighbourhood) does not agree: the point is within a texel of a shadow edge."""
    look, ref = reference_depth(smap, light, positions, normals, to_light, options)
    tests = np.stack([hard_test(smap, look, ref, di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)])
    return look.inside & (tests.min(axis=0) != tests.max(axis=0))
