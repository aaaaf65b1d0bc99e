"""The shading exercises: the Phong model with flat, Gouraud and Phong shading in software;
bilinear filtering, the mip pyramid and the level of detail; the shadow-buffer test.
Expectations from reference.shading, reference.texture, reference.shadow and the model's
mip chain (derived.mip_chain)."""

from __future__ import annotations

import numpy as np

from shaderlab import derived
from shaderlab.conventions import DEPTH_MAX
from shaderlab.lab.course.model import COURSE, Case, Exercise, Function, Mistake, close, describe, exact
from shaderlab.reference import shading, shadow, texture
from shaderlab.scene import PointLight, Texture
from shaderlab.transforms import look_at, perspective

# --- Phong lighting and the three shading modes -------------------------------------------------------
# material: (r, g, b, ka, kd, ks, shininess); one white point light of radiance 1, no attenuation.


def _material(material, n):
    m = np.asarray(material, np.float64)
    return {
        "color": np.broadcast_to(m[:3], (n, 3)),
        "ka": np.full(n, m[3]),
        "kd": np.full(n, m[4]),
        "ks": np.full(n, m[5]),
        "shininess": np.full(n, m[6]),
    }


def _lights(light):
    return derived.LightArrays.from_lights((PointLight(position=tuple(float(v) for v in light)),))


def phong_expect(position, normal, eye, light, material, blinn=False):
    return shading.phong_lighting(position, normal, eye, _material(material, len(position)), _lights(light), blinn)


def _scene(rng):
    """A random scene: eye, light, material."""
    eye = rng.uniform(-4, 4, 3) + np.array([0, 0, 6.0])
    light = rng.uniform(-4, 4, 3) + np.array([0, 4.0, 2.0])
    material = np.concatenate([rng.uniform(0.2, 1, 3), [rng.uniform(0, 0.3), rng.uniform(0.3, 0.8)]])
    return eye, light, np.concatenate([material, [rng.uniform(0.1, 0.6), rng.choice([1.0, 8.0, 32.0])]])


def _phong_cases(rng, hidden):
    def case(kind, n=40):
        eye, light, material = _scene(rng)
        normal = rng.normal(size=(n, 3))
        return Case(
            kind, (rng.uniform(-1, 1, (n, 3)), normal / np.linalg.norm(normal, axis=1)[:, None], eye, light, material)
        )

    if hidden:
        return [case("hidden") for _ in range(6)]
    below = case("light behind")  # normals away from the light: ambient only, no highlight
    position, normal, eye, light, material = below.args
    away = -(light - position) / np.linalg.norm(light - position, axis=1)[:, None]
    return [Case("light behind", (position, away, eye, light, material))] + [case("random") for _ in range(4)]


def _phong_replayed(backface_check=True, mirrored=False, diffuse_clamped=True):
    """The Phong model with one mistake: a highlight where the light is behind the surface
    (n·l <= 0), r = l − 2(n·l)n (the mirror direction turned around), or an unclamped
    diffuse term that subtracts light where n·l < 0."""

    def wrong(position, normal, eye, light, material):
        m = _material(material, len(position))
        l = shading.normalize(np.asarray(light) - position)
        v = shading.normalize(np.asarray(eye) - position)
        n_dot_l = shading.dot(normal, l)
        r = (2 * n_dot_l[:, None] * normal - l) * (-1 if mirrored else 1)
        spec = m["ks"] * np.power(np.maximum(shading.dot(r, v), 0), m["shininess"])
        if backface_check:
            spec = np.where(n_dot_l > 0, spec, 0.0)
        diffuse = np.maximum(n_dot_l, 0) if diffuse_clamped else n_dot_l
        return m["ka"][:, None] * m["color"] + m["kd"][:, None] * m["color"] * diffuse[:, None] + spec[:, None]

    return wrong


def _phong_blinn(position, normal, eye, light, material):
    return phong_expect(position, normal, eye, light, material, blinn=True)


def _mesh(rng):
    """A small bumpy grid: vertices, unit vertex normals, faces."""
    n = 4
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    z = 0.3 * rng.normal(size=x.shape)
    vertices = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    faces = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            faces += [(a, a + 1, a + n + 1), (a, a + n + 1, a + n)]
    faces = np.array(faces)
    normals = np.zeros_like(vertices)
    np.add.at(normals, faces.ravel(), np.repeat(shading.face_normals(vertices, faces), 3, axis=0))
    return vertices, shading.normalize(normals), faces


def _shading_cases(rng, hidden):
    def case(kind):
        vertices, normals, faces = _mesh(rng)
        eye, light, material = _scene(rng)
        face = rng.integers(0, len(faces), 30)
        weights = rng.dirichlet((1, 1, 1), 30)
        return Case(kind, (vertices, normals, faces, face, weights, eye, light, material))

    return [case("hidden" if hidden else "random") for _ in range(6 if hidden else 4)]


def flat_expect(vertices, normals, faces, face, weights, eye, light, material):
    """One evaluation per face at its centroid with its face normal, clamped to [0, 1]."""
    f = faces[face]
    lit = phong_expect(shading.face_centroids(vertices, f), shading.face_normals(vertices, f), eye, light, material)
    return np.clip(lit, 0, 1)


def gouraud_expect(vertices, normals, faces, face, weights, eye, light, material):
    """Lighting at the three corners with the vertex normals, interpolated, clamped."""
    corners = faces[face].ravel()
    colours = phong_expect(vertices[corners], normals[corners], eye, light, material).reshape(-1, 3, 3)
    return np.clip(np.einsum("nv,nvc->nc", weights, colours), 0, 1)


def phong_shading_expect(vertices, normals, faces, face, weights, eye, light, material):
    """Position and normal interpolated, the normal renormalised, lit per point, clamped."""
    f = faces[face]
    position = np.einsum("nv,nvc->nc", weights, vertices[f])
    normal = shading.normalize(np.einsum("nv,nvc->nc", weights, normals[f]))
    return np.clip(phong_expect(position, normal, eye, light, material), 0, 1)


def _flat_at_first_vertex(vertices, normals, faces, face, weights, eye, light, material):
    f = faces[face]
    return np.clip(phong_expect(vertices[f[:, 0]], shading.face_normals(vertices, f), eye, light, material), 0, 1)


def _phong_not_renormalised(vertices, normals, faces, face, weights, eye, light, material):
    f = faces[face]
    position = np.einsum("nv,nvc->nc", weights, vertices[f])
    normal = np.einsum("nv,nvc->nc", weights, normals[f])
    m = _material(material, len(position))
    l = shading.normalize(np.asarray(light) - position)
    v = shading.normalize(np.asarray(eye) - position)
    n_dot_l = shading.dot(normal, l)  # too short a normal dims the diffuse term
    r = 2 * n_dot_l[:, None] * normal - l
    spec = np.where(n_dot_l > 0, m["ks"] * np.power(np.maximum(shading.dot(r, v), 0), m["shininess"]), 0)
    lit = (
        m["ka"][:, None] * m["color"] + m["kd"][:, None] * m["color"] * np.maximum(n_dot_l, 0)[:, None] + spec[:, None]
    )
    return np.clip(lit, 0, 1)


def _gouraud_thirds(vertices, normals, faces, face, weights, eye, light, material):
    return gouraud_expect(vertices, normals, faces, face, np.asarray(weights) / 3, eye, light, material)


def _gouraud_per_pixel(vertices, normals, faces, face, weights, eye, light, material):
    return phong_shading_expect(vertices, normals, faces, face, weights, eye, light, material)


COLOUR = close(1e-9, 1e-9)

COURSE.register(
    Exercise(
        "shading",
        "The Phong lighting model, and flat, Gouraud and Phong shading in software",
        "ambient + diffuse + specular for one point light, evaluated per face, per vertex or per point",
        (
            Function(
                "phong",
                40,
                _phong_cases,
                phong_expect,
                COLOUR,
                (
                    Mistake(
                        "highlight from behind",
                        "no specular term where the light is behind the surface (n·l <= 0)",
                        _phong_replayed(backface_check=False),
                    ),  # noqa: E501
                    Mistake(
                        "Blinn's half vector",
                        "Phong's specular term uses the mirror direction r = 2(n·l)n − l and max(r·v, 0)^p, not Blinn's half vector",
                        _phong_blinn,
                    ),  # noqa: E501
                    Mistake(
                        "mirror direction reversed",
                        "the mirror direction is r = 2(n·l)n − l, l reflected about n: l − 2(n·l)n points into the surface",
                        _phong_replayed(mirrored=True),
                    ),  # noqa: E501
                    Mistake(
                        "diffuse not clamped",
                        "clamp the diffuse term, max(n·l, 0): a light behind the surface adds nothing, it does not subtract",
                        _phong_replayed(diffuse_clamped=False),
                    ),  # noqa: E501
                ),
            ),
            Function(
                "flat",
                20,
                _shading_cases,
                flat_expect,
                COLOUR,
                (
                    Mistake(
                        "first vertex",
                        "flat shading lights each face once at its centroid (a + b + c)/3 with its face normal, not at a corner",
                        _flat_at_first_vertex,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "gouraud",
                20,
                _shading_cases,
                gouraud_expect,
                COLOUR,
                (
                    Mistake(
                        "per pixel",
                        "Gouraud lights the three vertices and interpolates the colours; interpolating the normal and lighting per point is Phong shading",
                        _gouraud_per_pixel,
                    ),
                    Mistake(
                        "weights divided by 3",
                        "the barycentric weights already add up to 1: weight corner k's colour by w_k, not w_k / 3",
                        _gouraud_thirds,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "phong_shading",
                20,
                _shading_cases,
                phong_shading_expect,
                COLOUR,
                (
                    Mistake(
                        "not renormalised",
                        "an interpolated normal is shorter than 1: normalise it before lighting",
                        _phong_not_renormalised,
                    ),
                ),  # noqa: E501
            ),
        ),
    )
)

# --- textures: bilinear, the mip pyramid, the level of detail, trilinear --------------------------------


def _texels(rng, h, w):
    return rng.integers(0, 256, (h, w, 4)).astype(np.uint8)


def _bilinear_cases(rng, hidden):
    def case(kind, h, w, n=50, spread=1.0):
        return Case(
            kind, (_texels(rng, h, w), rng.uniform(-spread, 1 + spread, n), rng.uniform(-spread, 1 + spread, n))
        )

    if hidden:
        return [case("hidden", int(rng.integers(1, 9)), int(rng.integers(1, 9))) for _ in range(6)]
    centres = np.array([0.125, 0.375, 0.875])  # texel centres of a 4-wide texture: no blend
    return [
        Case("texel centres", (_texels(rng, 4, 4), centres, centres)),
        Case("edges", (_texels(rng, 4, 4), np.array([0.0, 1.0, 0.01, 0.99]), np.array([0.5, 0.0, 1.0, 0.02]))),  # wraps
        case("repeat", 3, 5, spread=2.0),
        case("random", 8, 8),
        case("random", 2, 7),
    ]


def bilinear_expect(texels, u, v):
    return texture.sample_bilinear(texels, np.asarray(u, float), np.asarray(v, float), "repeat")


def _bilinear_no_half(texels, u, v):
    """Texel corners taken as centres: x = u·W instead of u·W − ½."""
    h, w = texels.shape[:2]
    return bilinear_expect(texels, np.asarray(u) + 0.5 / w, np.asarray(v) + 0.5 / h)


def _bilinear_weights_swapped(texels, u, v):
    """The horizontal weight taken from y and the vertical one from x."""
    h, w = texels.shape[:2]
    x, y = np.asarray(u, float) * w - 0.5, np.asarray(v, float) * h - 0.5
    i, j = np.floor(x).astype(int), np.floor(y).astype(int)
    b, a = (x - i)[:, None], (y - j)[:, None]

    def texel(di, dj):
        return texels[(j + dj) % h, (i + di) % w] / 255.0

    bottom = texel(0, 0) + a * (texel(1, 0) - texel(0, 0))
    return bottom + b * (texel(0, 1) + a * (texel(1, 1) - texel(0, 1)) - bottom)


def _bilinear_clamp(texels, u, v):
    return texture.sample_bilinear(texels, np.asarray(u, float), np.asarray(v, float), "clamp")


def _mip_cases(rng, hidden):
    if hidden:
        return [Case("hidden", (_texels(rng, int(rng.integers(1, 40)), int(rng.integers(1, 40))),)) for _ in range(5)]
    return [
        Case("square", (_texels(rng, 8, 8),)),
        Case("rectangle", (_texels(rng, 4, 16),)),
        Case("odd", (_texels(rng, 7, 5),)),
        Case("one texel", (_texels(rng, 1, 1),)),
    ]


def mip_expect(texels):
    return tuple(derived.mip_chain(texels))


def mip_judge(answer, expected, args):
    if not isinstance(answer, tuple):
        return f"return the levels as a tuple (level 0 first, down to 1×1), got {describe(answer)}"
    if len(answer) != len(expected):
        return f"expected {len(expected)} levels ({' '.join(f'{e.shape[1]}×{e.shape[0]}' for e in expected)}), got {len(answer)}"  # noqa: E501
    for k, (a, e) in enumerate(zip(answer, expected)):
        problem = exact(a, e, args)
        if problem:
            return f"level {k}: {problem}"
    return None


def _mip_truncating(texels):
    """Averages rounded down: (a + b + c + d) // 4."""
    levels = [np.asarray(texels, np.uint8)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        above = levels[-1].astype(np.uint16)
        h, w = max(above.shape[0] // 2, 1), max(above.shape[1] // 2, 1)
        rows = [0, 0] if above.shape[0] == 1 else [0, 1]
        cols = [0, 0] if above.shape[1] == 1 else [0, 1]
        levels.append((sum(above[r::2][:h][:, c::2][:, :w] for r in rows for c in cols) // 4).astype(np.uint8))
    return tuple(levels)


def _lod_cases(rng, hidden):
    def case(kind, n=40):
        size = [int(rng.choice([16, 64, 256])), int(rng.choice([16, 64, 256]))]
        d = rng.normal(scale=0.02, size=(4, n))
        return Case(kind, (d[0], d[1], d[2], d[3], size[0], size[1]))

    if hidden:
        return [case("hidden") for _ in range(5)]
    return [
        Case("one texel per pixel", (np.array([1 / 64]), np.array([0.0]), np.array([0.0]), np.array([1 / 64]), 64, 64)),
        Case(
            "anisotropic",
            (np.array([4 / 64, 0.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0]), np.array([1 / 64, 8 / 64]), 64, 64),
        ),  # noqa: E501
        case("random"),
        case("random"),
    ]


def lod_expect(dudx, dvdx, dudy, dvdy, width, height):
    t = Texture(image=np.zeros((height, width, 4), np.uint8), filter="trilinear")
    return texture.level_of_detail(t, *(np.asarray(a, float) for a in (dudx, dvdx, dudy, dvdy)))


def _lod_min_side(dudx, dvdx, dudy, dvdy, width, height):
    """The shorter side of the footprint instead of the longer."""
    rho2 = np.minimum((dudx * width) ** 2 + (dvdx * height) ** 2, (dudy * width) ** 2 + (dvdy * height) ** 2)
    with np.errstate(divide="ignore"):
        return 0.5 * np.log2(rho2)


def _lod_no_size(dudx, dvdx, dudy, dvdy, width, height):
    """Derivatives in uv units, not texels (no ·W, ·H)."""
    return lod_expect(dudx, dvdx, dudy, dvdy, 1, 1)


def _lod_not_halved(dudx, dvdx, dudy, dvdy, width, height):
    return 2 * lod_expect(dudx, dvdx, dudy, dvdy, width, height)


def _trilinear_cases(rng, hidden):
    def case(kind, n=40):
        return Case(kind, (_texels(rng, 16, 16), rng.uniform(0, 1, n), rng.uniform(0, 1, n), rng.uniform(-1, 5.5, n)))

    return [case("hidden" if hidden else "random") for _ in range(5 if hidden else 3)] + (
        []
        if hidden
        else [
            Case("magnified", (_texels(rng, 4, 4), np.array([0.3, 0.6]), np.array([0.2, 0.9]), np.array([-2.0, 0.0])))
        ]  # noqa: E501
    )


def trilinear_expect(texels, u, v, lod):
    levels = derived.mip_chain(texels)
    return texture.filter_trilinear(
        levels, np.asarray(u, float), np.asarray(v, float), np.asarray(lod, float), "repeat", texture.FLOAT_WEIGHTS
    )


def _trilinear_one_level(round_level):
    """Bilinear on the one level round_level(λ) picks (np.rint: the nearest; np.floor:
    ⌊λ⌋), not blended with the next."""

    def wrong(texels, u, v, lod):
        levels = derived.mip_chain(texels)
        d = np.clip(round_level(np.maximum(lod, 0)), 0, len(levels) - 1).astype(int)
        out = np.zeros((len(u), 4))
        for k in np.unique(d):
            out[d == k] = texture.sample_bilinear(levels[k], u[d == k], v[d == k], "repeat")
        return out

    return wrong


TEXELS = close(1e-9, 1e-9)

COURSE.register(
    Exercise(
        "texture",
        "Bilinear filtering, the mip pyramid and level selection",
        "GL's texel centres and repeat wrap; 2×2 box levels down to 1×1; λ = log2 ρ; trilinear blending",
        (
            Function(
                "bilinear",
                30,
                _bilinear_cases,
                bilinear_expect,
                TEXELS,
                (
                    Mistake(
                        "no half texel",
                        "texel (i, j) has its centre at ((i + ½)/W, (j + ½)/H): take x = u·W − ½, y = v·H − ½ before the floor",
                        _bilinear_no_half,
                    ),  # noqa: E501
                    Mistake(
                        "clamped",
                        "wrap the texel indices with repeat (i mod W), not clamp: the sample at u = 0.01 blends the last column with the first",
                        _bilinear_clamp,
                    ),  # noqa: E501
                    Mistake(
                        "weights swapped",
                        "blend columns i and i + 1 by frac(x) and rows j and j + 1 by frac(y), not the other way round",
                        _bilinear_weights_swapped,
                    ),
                ),
            ),
            Function(
                "mip_chain",
                25,
                _mip_cases,
                mip_expect,
                mip_judge,
                (
                    Mistake(
                        "truncating average",
                        "round the 2×2 average to nearest: (a + b + c + d + 2) // 4",
                        _mip_truncating,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "level_of_detail",
                20,
                _lod_cases,
                lod_expect,
                close(1e-9, 1e-9),
                (
                    Mistake(
                        "shorter side",
                        "ρ is the longer of the footprint's two sides: max(|(du, dv)/dx|, |(du, dv)/dy|) in texels",
                        _lod_min_side,
                    ),  # noqa: E501
                    Mistake(
                        "uv units",
                        "measure the footprint in texels: multiply du by the width and dv by the height",
                        _lod_no_size,
                    ),  # noqa: E501
                    Mistake(
                        "log of ρ²",
                        "λ = log2 ρ = ½ log2 ρ²: halve the log of the squared length",
                        _lod_not_halved,
                    ),
                ),
            ),
            Function(
                "trilinear",
                25,
                _trilinear_cases,
                trilinear_expect,
                TEXELS,
                (
                    Mistake(
                        "nearest level",
                        "trilinear blends two levels, ⌊λ⌋ and ⌊λ⌋ + 1, by frac(λ); rounding λ to one level is GL_LINEAR_MIPMAP_NEAREST",
                        _trilinear_one_level(np.rint),
                    ),
                    Mistake(
                        "no blend",
                        "blend the two levels by frac(λ), a + frac(λ)(b − a): level ⌊λ⌋ alone jumps at every integer λ",
                        _trilinear_one_level(np.floor),
                    ),
                ),  # noqa: E501
            ),
        ),
    )
)

# --- the shadow buffer --------------------------------------------------------------------------------------


def _light_matrix(rng):
    """A spot-like light's projection·view looking at the origin from above."""
    eye = np.array([rng.uniform(-1, 1), 4.0 + rng.uniform(0, 1), rng.uniform(-1, 1)])
    return (perspective(60.0, 1.0, 1.0, 10.0) @ look_at(eye, (0, 0, 0), (0, 0, 1))).astype(np.float32)


def _shadow_map(matrix, resolution, depth=None):
    r = int(resolution)
    depth = np.zeros((1, r, r), np.int64) if depth is None else np.asarray(depth, np.int64)[None]
    return shadow.ShadowMap(
        depth, np.asarray(matrix, np.float32)[None], np.zeros((1, r, r), bool), False, np.ones((1, r, r), np.int64)
    )  # noqa: E501


def _coordinate_cases(rng, hidden):
    def case(kind):
        return Case(
            kind, (_light_matrix(rng), rng.uniform(-1.2, 1.2, (30, 3)) * [1, 0.3, 1], int(rng.choice([64, 256])))
        )

    return [case("hidden" if hidden else "random") for _ in range(5 if hidden else 4)]


def coordinates_expect(matrix, positions, resolution):
    look = shadow.shadow_lookup(_shadow_map(matrix, resolution), None, positions)
    return np.stack([look.x, look.y, look.z], 1)


def _coordinates_no_divide(matrix, positions, resolution):
    clip = np.c_[positions, np.ones(len(positions))] @ np.asarray(matrix, np.float64).T
    r = resolution
    return np.stack([(clip[:, 0] + 1) / 2 * r, (clip[:, 1] + 1) / 2 * r, clip[:, 2] / 2 + 0.5], 1)


def _coordinates_z_unmapped(matrix, positions, resolution):
    out = coordinates_expect(matrix, positions, resolution)
    out[:, 2] = 2 * out[:, 2] - 1  # NDC z, left in [−1, 1]
    return out


def _lit_cases(rng, hidden):
    def case(kind, n=60, r=16):
        depth = rng.integers(0, DEPTH_MAX, (r, r))
        x, y = rng.uniform(0, r, n), rng.uniform(0, r, n)
        stored = depth[np.floor(y).astype(int), np.floor(x).astype(int)] / DEPTH_MAX
        z = np.clip(stored + rng.choice([-1, 1], n) * rng.uniform(1e-4, 0.05, n), 0, 1)  # off the knife edge
        return Case(kind, (depth, x, y, z, float(rng.choice([0.0, 0.002, 0.01]))))

    if hidden:
        return [case("hidden") for _ in range(5)]
    r = 4
    depth = np.full((r, r), DEPTH_MAX // 2)
    x = np.array([0.5, 1.5, 2.5, 3.99])
    y = np.array([0.5, 0.5, 3.5, 3.99])
    return [
        Case("bias", (depth, x, y, np.array([0.5005, 0.49, 0.503, 0.51]), 0.004)),
        Case(
            "rows and columns",
            (
                np.arange(r * r).reshape(r, r) * (DEPTH_MAX // 16),
                np.array([3.5, 0.5]),
                np.array([0.5, 3.5]),
                np.array([0.2, 0.2]),
                0.0,
            ),
        ),  # noqa: E501
        case("random"),
        case("random"),
    ]


def lit_expect(depth, x, y, z, bias):
    r = depth.shape[0]
    smap = _shadow_map(np.eye(4), r, depth)
    look = shadow.ShadowLookup(
        np.zeros(len(x), int), np.asarray(x), np.asarray(y), np.asarray(z), np.ones(len(x), bool)
    )
    return shadow.hard_visibility(smap, look, np.asarray(z) - bias, None)


def _lit_no_bias(depth, x, y, z, bias):
    return lit_expect(depth, x, y, z, 0.0)


def _lit_rounded(depth, x, y, z, bias):
    """The column found with round(x) (x given as the centre of the texel it picks)."""
    r = np.asarray(depth).shape[0]
    return lit_expect(depth, np.clip(np.round(x), 0, r - 1) + 0.5, y, z, bias)


def _lit_transposed(depth, x, y, z, bias):
    return lit_expect(np.asarray(depth).T, x, y, z, bias)


COURSE.register(
    Exercise(
        "shadow_buffer",
        "The shadow-buffer test",
        "project into the light's map, then compare the biased depth with the stored one",
        (
            Function(
                "shadow_coordinates",
                40,
                _coordinate_cases,
                coordinates_expect,
                close(1e-4, 1e-5),
                (
                    Mistake(
                        "no divide",
                        "divide the light's clip coordinates by w before mapping x, y to texels and z to [0, 1]",
                        _coordinates_no_divide,
                    ),
                    Mistake(
                        "z not mapped",
                        "map z from NDC's [−1, 1] to the map's [0, 1] as GL does: z/2 + ½",
                        _coordinates_z_unmapped,
                    ),
                ),  # noqa: E501
            ),
            Function(
                "lit",
                60,
                _lit_cases,
                lit_expect,
                exact,
                (
                    Mistake(
                        "no bias",
                        "subtract the bias from the point's depth before comparing: without it a surface shadows itself (acne)",
                        _lit_no_bias,
                    ),  # noqa: E501
                    Mistake(
                        "rows and columns swapped", "the map is indexed [row, column] = [⌊y⌋, ⌊x⌋]", _lit_transposed
                    ),  # noqa: E501
                    Mistake(
                        "rounded",
                        "texel i covers x in [i, i + 1): take ⌊x⌋, not round(x), which picks the next texel past the centre",
                        _lit_rounded,
                    ),  # noqa: E501
                ),
            ),
        ),
    )
)
