"""Environment mapping: the light arriving from far away along a direction, read from a cube
map, and the mirror and refraction terms of the global model that look it up.

Twin of shaders/include/environment.glsl (each function there names its twin here).

The cube map (shaderlab/environment.py holds the orientation, registry.CUBE_FACES the
specification's table): direction d picks the face of its major axis, the component of
largest magnitude, and inside it

    s = (sc/|ma| + 1)/2,   t = (tc/|ma| + 1)/2.

Filtering is GL's, seamless (GL_TEXTURE_CUBE_MAP_SEAMLESS): a bilinear tap beyond a face's
edge reads the texel of the neighbouring face that continues it. The level of detail is
computed the same way on both sides (`cube_lod`) and handed to the sampler
(textureLod), since the specification leaves a cube map's to the implementation.

The terms (Material): with v the unit vector towards the eye and n the unit normal,

    r = reflect(−v, n) = −v + 2(n·v)n                          the mirror direction
    t = refract(−v, n, η) = −ηv + (η·cos θ_i − √k)·n,  k = 1 − η²(1 − cos² θ_i)   (Snell)
        with η = 1/ior entering (n·v > 0), ior leaving (seen from behind: n flipped);
        k < 0 is total internal reflection: no t, all of it reflected
    F = F0 + (1 − F0)(1 − cos θ)^5,  F0 = ((ior − 1)/(ior + 1))²   (Schlick; θ the angle
        on the optically thinner side: θ_i entering, θ_t = acos √k leaving)

    reflected = (k_r + k_t·F)·E(r),   transmitted = k_t·(1 − F)·E(t).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shaderlab.conventions import RuleTable
from shaderlab.derived import cube_levels
from shaderlab.environment import face_direction
from shaderlab.reference.shading import dot, normalize
from shaderlab.reference.texture import FLOAT_WEIGHTS, FilterArithmetic
from shaderlab.registry import CUBE_FACES, NORMAL_BOUND, TEXTURE_FILTERS

CUBE_WEIGHTS = FLOAT_WEIGHTS
"""The arithmetic of cube-map filtering on every profile: float weights (texture.FILTER_WEIGHTS).
llvmpipe's 8-bit fixed-point path takes 2-D textures only; measured (a mirror and a glass
sphere in a 32² checker cube, bilinear, 200×150): 24 pixels differ from llvmpipe with float
weights, 10129 with its 2-D "unorm8" arithmetic; softpipe 22 and 10124."""

_AXES = np.array([f.axis for f in CUBE_FACES.values()])
_SIGNS = np.array([f.sign for f in CUBE_FACES.values()])
_SC = np.array([f.sc for f in CUBE_FACES.values()])
_TC = np.array([f.tc for f in CUBE_FACES.values()])


# --- GLSL's derivatives ------------------------------------------------------------------------------


@dataclass(frozen=True)
class DerivativeRule:
    """Where GLSL's dFdx and dFdy at pixel (i, j) (row 0 at the bottom) take their
    differences (conventions.Profile.shader_derivatives): points(i, j) -> four pixels
    (a, b, c, d), each (x, y), with dFdx f = f(b) − f(a) and dFdy f = f(d) − f(c), the
    triangle's plane extended to the 2×2 quad's helper pixels."""

    points: Callable


def fine_points(i, j):
    """Along the pixel's own row and column of its quad."""
    x0, y0 = i & ~1, j & ~1
    return (x0, j), (x0 + 1, j), (i, y0), (i, y0 + 1)


def coarse_upper_points(i, j):
    """One pair per quad: dFdx on its upper row, dFdy on its left column."""
    x0, y0 = i & ~1, j & ~1
    return (x0, y0 + 1), (x0 + 1, y0 + 1), (x0, y0), (x0, y0 + 1)


SHADER_DERIVATIVES = RuleTable(
    "shader_derivatives", {"fine": DerivativeRule(fine_points), "coarse_upper": DerivativeRule(coarse_upper_points)}
)


def differences(rule: DerivativeRule, f, i, j):
    """(dFdx f, dFdy f) at pixels (i, j) by `rule`, f(x, y) -> (N, k) at pixel indices."""
    a, b, c, d = rule.points(i, j)
    return f(*b) - f(*a), f(*d) - f(*c)


# --- Face selection and face coordinates ---------------------------------------------------------


def cube_face(d: np.ndarray) -> np.ndarray:
    """The face (N,) (an index into CUBE_FACES) of directions d (N, 3): the major axis,
    x where |x| is the largest (ties: x before y before z; the specification leaves ties
    to the implementation), and its sign."""
    a = np.abs(d)
    axis = np.where((a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, np.where(a[:, 1] >= a[:, 2], 1, 2))
    negative = d[np.arange(len(d)), axis] < 0
    return 2 * axis + negative


def cube_coordinates(d: np.ndarray, face: np.ndarray | None = None):
    """(face, s, t, |ma|): the face of d (N, 3) (or the given one) and the specification's
    s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2 on it."""
    face = cube_face(d) if face is None else face
    rows = np.arange(len(d))
    ma = np.abs(d[rows, _AXES[face]])
    sc = _SC[face, 1] * d[rows, _SC[face, 0]]
    tc = _TC[face, 1] * d[rows, _TC[face, 0]]
    return face, (sc / ma + 1) / 2, (tc / ma + 1) / 2, ma


def edge_distance(d: np.ndarray) -> np.ndarray:
    """How far (N,) each direction is from the nearest cube edge, as the angle-like
    quantity 1 − |second largest component| / |largest|: 0 on an edge (two faces tie),
    where the face chosen is the implementation's."""
    a = np.sort(np.abs(d), axis=1)
    return 1 - a[:, 1] / np.maximum(a[:, 2], 1e-300)


# --- Texel fetches, seamless -----------------------------------------------------------------------


def seamless_texel(face: np.ndarray, i: np.ndarray, j: np.ndarray, size: int):
    """The texel (face, i, j) that tap (i, j) of `face` reads under seamless filtering: its
    own where 0 <= i, j < S, else the texel of the face whose centre direction continues
    it across the edge (the face of the tap centre's direction on the extended plane)."""
    outside = (i < 0) | (i >= size) | (j < 0) | (j >= size)
    face, i, j = face.copy(), i.copy(), j.copy()
    if outside.any():
        k = np.flatnonzero(outside)
        d = np.stack(
            [face_direction(f, (ii + 0.5) / size, (jj + 0.5) / size) for f, ii, jj in zip(face[k], i[k], j[k])]
        )
        f2, s2, t2, _ = cube_coordinates(d)
        face[k] = f2
        i[k] = np.clip(np.floor(s2 * size), 0, size - 1).astype(np.int64)
        j[k] = np.clip(np.floor(t2 * size), 0, size - 1).astype(np.int64)
    return face, i, j


def cube_nearest(level: np.ndarray, face, s, t, weights: FilterArithmetic = FLOAT_WEIGHTS) -> np.ndarray:
    """GL_NEAREST on one level (6, S, S, 4): the texel ⌊s·S⌋, ⌊t·S⌋ (clamped: s = 1 is on
    the face's last texel), in the units of `weights`."""
    size = level.shape[1]
    i = np.clip(np.floor(s * size), 0, size - 1).astype(np.int64)
    j = np.clip(np.floor(t * size), 0, size - 1).astype(np.int64)
    return weights.texel(level[face, j, i])


def cube_bilinear(level: np.ndarray, face, s, t, weights: FilterArithmetic = FLOAT_WEIGHTS) -> np.ndarray:
    """GL_LINEAR on one level, seamless: the four texels around (s·S − ½, t·S − ½), those
    beyond an edge read from the next face (`seamless_texel`), two lerps along s and one
    along t in the arithmetic `weights` (the profile's filter weights, as 2-D textures),
    in its units."""
    size = level.shape[1]
    (i, a), (j, b) = weights.split(s * size - 0.5), weights.split(t * size - 0.5)
    a, b = a[:, None], b[:, None]

    def texel(di, dj):
        f, ii, jj = seamless_texel(face, i + di, j + dj, size)
        return weights.texel(level[f, jj, ii])

    bottom = weights.lerp(texel(0, 0), texel(1, 0), a)
    top = weights.lerp(texel(0, 1), texel(1, 1), a)
    return weights.lerp(bottom, top, b)


def cube_lod(d: np.ndarray, ddx: np.ndarray, ddy: np.ndarray, size: int) -> np.ndarray:
    """λ = log2 ρ of a lookup along d whose direction changes by ddx, ddy per pixel:
    ρ = S·max(|(∂s, ∂t)/∂x|, |(∂s, ∂t)/∂y|) on d's face, with
    ∂s = (∂sc·|ma| − sc·∂|ma|) / (2 ma²) (and t likewise): the specification's scale factor
    for the face coordinates, the same formula in the GLSL twin."""
    face = cube_face(d)
    rows = np.arange(len(d))
    sign_ma = _SIGNS[face]

    def face_parts(v):
        return (
            _SC[face, 1] * v[rows, _SC[face, 0]],
            _TC[face, 1] * v[rows, _TC[face, 0]],
            sign_ma * v[rows, _AXES[face]],
        )

    sc, tc, ma = face_parts(d)

    def scale(v):
        dsc, dtc, dma = face_parts(v)
        ds = (dsc * ma - sc * dma) / (2 * ma * ma)
        dt = (dtc * ma - tc * dma) / (2 * ma * ma)
        return ds * ds + dt * dt

    with np.errstate(divide="ignore"):
        return 0.5 * np.log2(np.maximum(scale(ddx), scale(ddy))) + np.log2(size)


def sample_cube(cube, d: np.ndarray, lod=None, weights: FilterArithmetic = FLOAT_WEIGHTS) -> np.ndarray:
    """The cube map along directions d (N, 3), RGBA (N, 4) in [0, 1], by its filter:
    nearest or bilinear on level 0; nearest_mipmap (level ⌈λ + ½⌉ − 1, level 0 where
    λ <= ½) or trilinear (bilinear on ⌊λ⌋ and ⌊λ⌋ + 1, blended by frac λ) at λ = lod."""
    levels = cube_levels(cube)
    face, s, t, _ = cube_coordinates(np.asarray(d, np.float64))
    kind = TEXTURE_FILTERS[cube.filter]
    linear = "LINEAR" in kind.gl_filter[1]  # the magnification filter: nearest or linear taps

    def at(level, select):  # one level's taps, in the units of `weights`
        taps = cube_bilinear if linear else cube_nearest
        return taps(levels[level], face[select], s[select], t[select], weights)

    if not kind.mipmapped:
        return at(0, slice(None)) / weights.units
    if lod is None:
        raise ValueError(f"filter {cube.filter!r} needs the level of detail")
    last = len(levels) - 1
    lod = np.nan_to_num(lod, nan=0.0)  # a footprint with no extent anywhere (lookup_ambiguous marks it)
    out = np.zeros((len(d), 4))
    if not linear:  # nearest_mipmap
        level = np.where(lod <= 0.5, 0, np.clip(np.ceil(lod + 0.5) - 1, 0, last)).astype(int)
        for k in np.unique(level):
            out[level == k] = at(k, level == k) / weights.units
        return out
    d1 = np.clip(np.floor(np.maximum(lod, 0)), 0, last).astype(int)
    frac = np.where((lod > 0) & (d1 < last), lod - np.floor(lod), 0.0)[:, None]
    for k in np.unique(d1):
        sel = d1 == k
        out[sel] = weights.blend(at(k, sel), at(min(k + 1, last), sel), frac[sel]) / weights.units
    return out


# --- The global model's terms -------------------------------------------------------------------------


def reflect(i: np.ndarray, n: np.ndarray) -> np.ndarray:
    """GLSL's reflect(I, N) = I − 2(N·I)N: the mirror direction of incident I about n."""
    return i - 2 * dot(n, i)[:, None] * n


def refract(i: np.ndarray, n: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """GLSL's refract(I, N, η): k = 1 − η²(1 − (N·I)²); 0 where k < 0 (total internal
    reflection), else η·I − (η·(N·I) + √k)·N (Snell's law, sin θ_t = η sin θ_i)."""
    c = dot(n, i)
    k = 1 - eta * eta * (1 - c * c)
    t = eta[:, None] * i - (eta * c + np.sqrt(np.maximum(k, 0)))[:, None] * n
    return np.where((k < 0)[:, None], 0.0, t)


def schlick_fresnel(cos_theta: np.ndarray, ior: np.ndarray) -> np.ndarray:
    """Schlick's approximation of the Fresnel reflectance: F0 + (1 − F0)(1 − cos θ)^5 with
    F0 = ((ior − 1)/(ior + 1))², θ measured on the optically thinner side."""
    f0 = ((ior - 1) / (ior + 1)) ** 2
    return f0 + (1 - f0) * (1 - np.clip(cos_theta, 0.0, 1.0)) ** 5


def refraction_setup(normal: np.ndarray, v: np.ndarray, ior: np.ndarray):
    """The normal facing the eye, η and the discriminant k of the refraction at each point:
    n·v > 0, the eye outside the material: η = 1/ior; otherwise it looks from inside: n is
    flipped and η = ior. k < 0 is total internal reflection."""
    inside = dot(normal, v) < 0
    n = np.where(inside[:, None], -normal, normal)
    eta = np.where(inside, ior, 1 / ior)
    cos_i = dot(n, v)
    return n, eta, 1 - eta * eta * (1 - cos_i * cos_i)


def fresnel_weight(cos_i: np.ndarray, eta: np.ndarray, k: np.ndarray, ior: np.ndarray) -> np.ndarray:
    """F at each point: 1 under total internal reflection (k < 0), else Schlick's with the
    angle on the thinner side: θ_i entering (η <= 1), θ_t (cos θ_t = √k) leaving."""
    cos_thin = np.where(eta <= 1, cos_i, np.sqrt(np.maximum(k, 0)))
    return np.where(k < 0, 1.0, schlick_fresnel(cos_thin, ior))


def environment_directions(position: np.ndarray, normal: np.ndarray, eye: np.ndarray, ior: np.ndarray):
    """The directions the environment is looked up along at each point: (r, t, F, k), the
    mirror direction reflect(−v, n), the refracted one (0 under total internal
    reflection), the Fresnel weight and the refraction's discriminant k."""
    v = normalize(np.asarray(eye, np.float64) - position)
    n, eta, k = refraction_setup(normal, v, ior)
    r = reflect(-v, normal)
    t = refract(-v, n, eta)
    return r, t, fresnel_weight(dot(n, v), eta, k, ior), k


def environment_weights(reflectivity, transmission, fresnel):
    """(w_local, w_reflected, w_transmitted) (N,): 1 − k_r − k_t, k_r + k_t·F, k_t·(1 − F)."""
    return 1 - reflectivity - transmission, reflectivity + transmission * fresnel, transmission * (1 - fresnel)


def environment_radiance(environment, background, d: np.ndarray, lod=None, weights=FLOAT_WEIGHTS) -> np.ndarray:
    """RGB (N, 3): the environment along d, or the background colour without one."""
    if environment is None:
        return np.tile(np.asarray(background[:3], np.float64), (len(d), 1))
    return sample_cube(environment, d, lod, weights)[:, :3]


# --- The skybox ------------------------------------------------------------------------------------


def view_direction(scene, options, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The direction (N, 3) of the ray through window points (x, y) (pixel centres are
    i + ½): the far-plane point minus the near-plane point, both unprojected by
    (projection · view)⁻¹ (so an orthographic camera's rays are parallel)."""
    inverse = np.linalg.inv(scene.camera.projection @ scene.camera.view)
    ndc = np.column_stack([2 * x / options.width - 1, 2 * y / options.height - 1])

    def unproject(z):
        p = np.column_stack([ndc, np.full(len(ndc), z), np.ones(len(ndc))]) @ inverse.T
        return p[:, :3] / p[:, 3:]

    return unproject(1.0) - unproject(-1.0)


def skybox_lookups(scene, options, i: np.ndarray, j: np.ndarray, derivatives: DerivativeRule):
    """The skybox's lookups at pixels (i, j) (row 0 at the bottom): the direction d of the
    ray through each pixel centre and, for a mipmapped cube, its level of detail and
    differences (lod, ddx, ddy) by the profile's `derivatives` (None otherwise)."""
    d = view_direction(scene, options, i + 0.5, j + 0.5)
    if not scene.environment.mipmapped:
        return d, None, None, None
    ddx, ddy = differences(derivatives, lambda x, y: view_direction(scene, options, x + 0.5, y + 0.5), i, j)
    return d, cube_lod(d, ddx, ddy, scene.environment.size), ddx, ddy


def skybox_colors(scene, options, i: np.ndarray, j: np.ndarray, derivatives: DerivativeRule) -> np.ndarray:
    """RGBA (N, 4) in [0, 1] of pixels (i, j) where nothing was drawn: the environment
    along the ray through the pixel centre (`skybox_lookups`), RGB clamped and encoded as
    lit colours are (shading.output_color)."""
    from shaderlab.reference.shading import output_color

    d, lod, _, _ = skybox_lookups(scene, options, i, j, derivatives)
    c = sample_cube(scene.environment, d, lod, CUBE_WEIGHTS)
    return np.column_stack([output_color(c[:, :3], options.color_space), c[:, 3]])


# --- Where a lookup may legitimately differ ----------------------------------------------------------

NORMAL_ERROR = NORMAL_BOUND.absolute
"""How far the GPU's unit normal may be from the reference's (the normal output's bound,
registry.NORMAL_BOUND, measured 4.7e-5 on llvmpipe)."""
VIEW_ERROR = 2.0**-14
"""How far the GPU's unit view vector (and a skybox ray's direction) may be from the
reference's: float32 positions and matrices, relative error a few 2⁻²⁴ times the ratio of
the scene's extent to the eye's distance, with room to spare (registry.SCALED_BOUND)."""
TIR_BAND = 1e-3
"""Refractions whose discriminant k is within this of 0 are at the critical angle, where
the GPU's float32 k may fall on the other side (transmitted or totally reflected)."""


def direction_error(gain) -> np.ndarray:
    """A bound on |Δd|, the GPU's lookup direction against the reference's: the normal's
    error times `gain`, ∂d/∂n (2 for reflect; η + η²·cos θ_i/√k for refract, from
    differentiating Snell's law), plus the view vector's."""
    return gain * NORMAL_ERROR + VIEW_ERROR


def refraction_gain(cos_i, eta, k) -> np.ndarray:
    """|∂t/∂n| bound of refract(−v, n, η): η + η²·cos θ_i/√k (grows without bound at the
    critical angle, which `TIR_BAND` excuses)."""
    return eta + eta * eta * np.abs(cos_i) / np.sqrt(np.maximum(k, TIR_BAND))


def lookup_ambiguous(cube, d: np.ndarray, error: np.ndarray, lod=None, ddx=None, ddy=None) -> np.ndarray:
    """(N,) the lookups along d whose result a direction error of at most `error` (N,) could
    change by more than the filter's own rounding: within 2√3·error of a cube edge (the
    face chosen may differ: |Δs| <= |Δd|/|ma| <= √3·|Δd| moves the two largest components
    by up to that each); for linear filters, a footprint over a face's corner (beyond two
    edges at once, at the levels read: the specification leaves that texel to the
    implementation; llvmpipe and softpipe differ from any single neighbour there by up to
    5 units); for nearest filters within √3·S·error texels of a texel boundary
    (at the level chosen); for nearest_mipmap, λ within Δλ of a level switch, Δλ from the
    relative error of the quad differences, 2·error/(min(|ddx|, |ddy|)·ln 2)."""
    face, s, t, _ = cube_coordinates(d)
    ambiguous = edge_distance(d) < 2 * np.sqrt(3) * error
    kind = TEXTURE_FILTERS[cube.filter]
    if kind.mipmapped:
        ambiguous |= np.isnan(lod)
        lod = np.nan_to_num(lod, nan=0.0)
    if "LINEAR" in kind.gl_filter[1]:  # linear taps move continuously with d, except at corners
        last = len(cube_levels(cube)) - 1
        low = np.zeros(len(d), int) if lod is None else np.clip(np.floor(np.maximum(lod, 0)), 0, last).astype(int)
        for level in (low, np.minimum(low + 1, last)) if kind.mipmapped else (low,):
            size = np.maximum(cube.size >> level, 1)
            margin = np.sqrt(3) * size * error
            beyond = [(x < margin) | (x > size - 1 - margin) for x in (s * size - 0.5, t * size - 0.5)]
            ambiguous |= beyond[0] & beyond[1]
        return ambiguous
    level = np.zeros(len(d), int)
    if kind.mipmapped:
        last = len(cube_levels(cube)) - 1
        level = np.where(lod <= 0.5, 0, np.clip(np.ceil(lod + 0.5) - 1, 0, last)).astype(int)
        spread = np.minimum(np.linalg.norm(ddx, axis=1), np.linalg.norm(ddy, axis=1))
        with np.errstate(divide="ignore"):
            band = 2 * error / (np.maximum(spread, 1e-300) * np.log(2))
        ambiguous |= np.abs(lod - 0.5 - np.round(lod - 0.5)) < band
    size = np.maximum(cube.size >> level, 1)
    margin = np.sqrt(3) * size * error
    for x in (s * size, t * size):
        ambiguous |= np.abs(x - np.round(x)) < margin
    return ambiguous
