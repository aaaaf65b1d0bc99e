"""The Phong local lighting model and flat, Gouraud and Phong shading.

Twin of shaders/include/lighting.glsl: each function here has a GLSL function of the same
name doing the same arithmetic (in float32 there, float64 here). Vectorised over N
shading points: positions and normals are (N, 3) world-space arrays.

    I = Σ_lights  k_a·C·I_a + k_d·C·I_d·max(n·l, 0) + k_s·I_s·max(r·v, 0)^p

with C the material colour, l the unit vector towards the light, v towards the eye,
r = 2(n·l)n − l the mirror direction (Blinn-Phong: max(n·h, 0)^p with h = (l + v)/|l + v|),
and no specular term where the light is behind the surface (n·l <= 0).

The shading modes (unlit, flat, Gouraud, Phong) are at the end: each is one function of
a `render.Surface` (the visible pixels and what a fragment shader would read there),
registered with the GLSL program it is the twin of.
"""

from __future__ import annotations

import numpy as np

from shaderlab.derived import DIRECTIONAL, SPOT, LightArrays


def normalize(v: np.ndarray) -> np.ndarray:
    """v / |v| along the last axis (zero vectors stay zero)."""
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...k,...k->...", a, b)


def light_direction(lights: LightArrays, k: int, position: np.ndarray):
    """l, the unit vector from each point towards light k, and the light's attenuation
    factor 1 / (c + l·d + q·d²) at each point (1 for directional lights), times a spot
    light's cone factor."""
    if lights.kind[k] == DIRECTIONAL:
        l = np.broadcast_to(normalize(-lights.vector[k]), position.shape)
        return l, np.ones(len(position))
    to_light = lights.vector[k] - position
    d = np.linalg.norm(to_light, axis=-1)
    c, lin, q = lights.attenuation[k]
    l = normalize(to_light)
    factor = 1.0 / (c + lin * d + q * d * d)
    if lights.kind[k] == SPOT:
        factor = factor * spot_factor(dot(-l, lights.axis[k]), *lights.cone[k])
    return l, factor


def spot_factor(cos_angle, cos_inner, cos_outer):
    """1 inside the inner cone, 0 outside the outer one, linear in cos θ between."""
    return np.clip((cos_angle - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0)


def ambient_term(ka, color, radiance):
    """I_ambient = k_a·C·I_a."""
    return ka[:, None] * color * radiance


def diffuse_term(kd, color, radiance, n_dot_l):
    """I_diffuse = k_d·C·I_d·max(n·l, 0) (Lambert)."""
    return kd[:, None] * color * radiance * np.maximum(n_dot_l, 0.0)[:, None]


def specular_term(ks, shininess, radiance, normal, l, v, n_dot_l, blinn: bool):
    """I_specular = k_s·I_s·max(r·v, 0)^p with r = 2(n·l)n − l (Phong), or k_s·I_s·max(n·h, 0)^p
    with h = normalize(l + v) (Blinn-Phong); zero where n·l <= 0 (light behind)."""
    if blinn:
        cosine = dot(normal, normalize(l + v))
    else:
        r = 2.0 * n_dot_l[:, None] * normal - l
        cosine = dot(r, v)
    highlight = np.power(np.maximum(cosine, 0.0), shininess)
    return (ks * np.where(n_dot_l > 0, highlight, 0.0))[:, None] * radiance


def phong_lighting(
    position, normal, eye, material, lights: LightArrays, blinn: bool = False, visibility=None
) -> np.ndarray:
    """The local illumination (N, 3) of N points with unit normals, seen from `eye`.
    `material` holds per-point arrays: color (N, 3), ka, kd, ks, shininess (N,).
    visibility (N, L) in [0, 1], from shadow maps, scales each light's diffuse and
    specular terms; its ambient term stays."""
    position = np.asarray(position, float)
    normal = normalize(np.asarray(normal, float))
    v = normalize(np.asarray(eye, float) - position)
    total = np.zeros_like(position)
    for k in range(len(lights.kind)):
        l, attenuation = light_direction(lights, k, position)
        radiance = lights.radiance[k] * attenuation[:, None]
        n_dot_l = dot(normal, l)
        lit = diffuse_term(material["kd"], material["color"], radiance, n_dot_l) + specular_term(
            material["ks"], material["shininess"], radiance, normal, l, v, n_dot_l, blinn
        )
        if visibility is not None:
            lit = lit * visibility[:, k : k + 1]
        total += ambient_term(material["ka"], material["color"], radiance) + lit
    return total


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) on linear values in [0, 1]:
    12.92·c for c <= 0.0031308, else 1.055·c^(1/2.4) − 0.055."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def output_color(lit: np.ndarray, color_space: str) -> np.ndarray:
    """The colour written to the framebuffer: clamped to [0, 1], sRGB-encoded if asked."""
    c = np.clip(lit, 0.0, 1.0)
    return linear_to_srgb(c) if color_space == "srgb" else c


def face_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals of triangles, (b − a) × (c − a) normalised: the flat-shading normal."""
    a, b, c = (positions[faces[:, k]] for k in range(3))
    return normalize(np.cross(b - a, c - a))


def face_centroids(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(a + b + c) / 3: where flat shading evaluates the lighting of each triangle."""
    return positions[faces].mean(axis=1)


# --- Shading modes: what colours each visible pixel ---------------------------------------------


def shade_unlit(s) -> np.ndarray:
    """The material colour times its texel: no lighting, no output encoding."""
    return s.material["color"] * s.texel[:, :3]


def shade_flat(s) -> np.ndarray:
    """One lighting evaluation per visible triangle, at its centroid with its face normal,
    modulated by the texel per pixel (GL_MODULATE)."""
    visible, inverse = np.unique(s.triangle, return_inverse=True)
    faces = s.world.faces[visible]
    material = {k: v[visible] for k, v in s.world.material.items()}
    lit = phong_lighting(
        face_centroids(s.world.positions, faces),
        face_normals(s.world.positions, faces),
        s.eye,
        material,
        s.lights,
        s.blinn,
    )[inverse]
    return output_color(np.clip(lit, 0.0, 1.0) * s.texel[:, :3], s.options.color_space)


def flat_normal(s) -> np.ndarray:
    """The normal flat shading lights with: each visible pixel's face normal."""
    return face_normals(s.world.positions, s.faces)


def phong_normal(s) -> np.ndarray:
    """The normal Phong shading lights with: interpolated, renormalised, perturbed by the
    material's normal map where it has one."""
    return s.shading_normal


def shade_gouraud(s) -> np.ndarray:
    """Lighting at the three vertices of each pixel's triangle (vertex normals), the colours
    interpolated perspective-correct, then modulated by the texel."""
    corners = s.faces.ravel()
    material = {k: np.repeat(v, 3, axis=0) for k, v in s.material.items()}
    vertex_colors = phong_lighting(
        s.world.positions[corners], s.world.normals[corners], s.eye, material, s.lights, s.blinn
    ).reshape(-1, 3, 3)
    lit = np.clip(np.einsum("nv,nvc->nc", s.barycentrics, vertex_colors), 0.0, 1.0) * s.texel[:, :3]
    return output_color(lit, s.options.color_space)


def shade_phong(s) -> np.ndarray:
    """World position and normal interpolated perspective-correct, the normal renormalised
    (and perturbed by a normal map), the surface colour C·texel lit at every pixel, each
    light's diffuse and specular terms scaled by its shadow-map visibility; a reflective
    or transmissive material adds the environment's terms (render.environment_terms)."""
    material = dict(s.material, color=s.material["color"] * s.texel[:, :3])
    lit = phong_lighting(s.position, s.shading_normal, s.eye, material, s.lights, s.blinn, s.visibility())
    terms = s.global_terms  # a reflective or transmissive material's environment (Material)
    if terms is not None:
        lit = terms.w_local[:, None] * lit + terms.reflected + terms.transmitted
    return output_color(lit, s.options.color_space)
