"""Exercise "shadow": shadow mapping, the depth comparison with a bias, then N × N
percentage-closer filtering."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.lab.exercises.common import (
    COLOUR_TOLERANCE,
    camera,
    cube,
    floor,
    given_stages,
    options,
    orbit,
    phong_shade,
    random_color,
    sphere,
)
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.reference.shading import dot
from shaderlab.reference.shadow import comparison_margin, cube_face, shadow_bias, stored_depth
from shaderlab.scene import DirectionalLight, Material, PointLight, Scene, SpotLight

MARGIN = 1e-5
"""Pixels where a depth comparison is within this of its threshold are not compared: float
rounding on the GPU may decide them the other way (tests/parity/test_shadow_parity.py)."""


def lookup(s, k: int, mistake: str | None = None):
    """Where each pixel's point falls in light k's map, as the exercise's shadow_lookup
    computes it (shadow.shadow_lookup, step by step): (face, x, y, z, inside) with `mistake`."""
    smap, light, p = s.shadow_map(k), s.scene.lights[k], s.position
    face = cube_face(p - np.asarray(light.position)) if smap.point else np.zeros(len(p), int)
    clip = np.einsum("nij,nj->ni", smap.matrices[face].astype(np.float64), transforms.point(p))
    w = clip[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :3] if mistake == "no-divide" else clip[:, :3] / w[:, None]
    R = smap.resolution
    x, y, z = (ndc[:, 0] + 1) / 2 * R, (ndc[:, 1] + 1) / 2 * R, ndc[:, 2] / 2 + 0.5
    inside = (w > 0) & (x >= 0) & (x < R) & (y >= 0) & (y < R)
    return face, np.where(inside, x, 0.0), np.where(inside, y, 0.0), np.where(inside, z, 0.0), inside


def lookup_view(s, mistake: str | None = None) -> np.ndarray:
    """(x / R, y / R, z, 1) where light 0's map covers the point, 0 elsewhere: the colour
    the exercise's LAB_SHOW_SHADOW_LOOKUP writes."""
    _, x, y, z, inside = lookup(s, 0, mistake)
    R = s.shadow_map(0).resolution
    return np.column_stack([x / R, y / R, z, inside.astype(float)])


def visibility(s, k: int, mistake: str | None = None) -> np.ndarray:
    """How much of light k reaches each pixel's point (N,), as shadow.light_visibility with
    the "pcf" filter computes it, step by step as the exercise writes it, with `mistake`."""
    smap, opts = s.shadow_map(k), s.options
    p, n = s.position, s.shading_normal
    l, _ = shading.light_direction(s.lights, k, p)
    face, x, y, z, inside = lookup(s, k, mistake)
    bias = shadow_bias(opts, dot(n, l))
    reference = z + bias if mistake == "bias-sign" else z - bias
    depths, faces = (s.shadow_map(0), np.zeros_like(face)) if mistake == "tile-offset" else (smap, face)
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    half, lit = opts.shadow_pcf_size // 2, np.zeros(len(p))
    for dj in range(-half, half + 1):
        for di in range(-half, half + 1):
            stored = stored_depth(depths, faces, i0 + di, j0 + dj)
            lit += (reference >= stored) if mistake == "comparison" else (reference <= stored)
    n_taps = opts.shadow_pcf_size if mistake == "pcf-divide" else opts.shadow_pcf_size**2
    return np.where(inside, lit / n_taps, 1.0)


def mask(s, mistake: str | None = None) -> np.ndarray:
    return np.clip(visibility(s, 0, mistake), 0, 1)[:, None]


def colour(s, mistake: str | None = None) -> np.ndarray:
    vis = np.column_stack([visibility(s, k, mistake) for k in range(len(s.scene.lights))])
    return phong_shade(s, visibility=vis)


def near_threshold(ctx, lights=None) -> np.ndarray:
    """Pixels where some comparison of these lights' (all by default) is within MARGIN."""
    s = ctx.surface
    out = np.zeros(len(s), bool)
    for k in range(len(s.scene.lights)) if lights is None else lights:
        l, _ = shading.light_direction(s.lights, k, s.position)
        out |= (
            comparison_margin(s.shadow_map(k), s.scene.lights[k], s.position, s.shading_normal, l, s.options) < MARGIN
        )
    return out


LOOKUP_MISTAKES = ("no-divide",)


def _mistake(name: str, hint: str) -> Mistake:
    def shade(ctx):
        if ctx.view.name == "lookup":
            return lookup_view(ctx.surface, name) if name in LOOKUP_MISTAKES else None
        return (mask if ctx.view.name == "shadow" else colour)(ctx.surface, name)

    return Mistake(name, hint, shade=shade)


def shadow_options(pcf: int, resolution: int = 512):
    return options(
        shading="phong", shadows=True, shadow_filter="pcf", shadow_pcf_size=pcf, shadow_resolution=resolution
    )


def shadow_scenes() -> list:
    ground = Material(color=(0.7, 0.7, 0.65), ka=0.25, kd=0.7, ks=0.1)
    box = Material(color=(0.85, 0.45, 0.3), ka=0.2, kd=0.7, ks=0.3)
    ball = Material(color=(0.35, 0.55, 0.85), ka=0.2, kd=0.7, ks=0.5)
    blocks = (
        floor(ground, size=6.0, y=-1.0),
        cube(box, transforms.compose(transforms.translate(-0.6, -0.4, 0.0), transforms.rotate_y(25)), size=1.2),
        sphere(ball, transforms.compose(transforms.translate(0.9, -0.35, 0.6), transforms.scale(0.65)), subdivisions=1),
    )
    return [
        LabScene(
            "a box and a ball under a directional light, one comparison (1x1)",
            Scene(
                meshes=blocks,
                lights=(DirectionalLight((-0.5, -1.0, -0.35)),),
                camera=camera((0.5, 2.6, 5.0), (0.0, -0.5, 0.0)),
            ),
            shadow_options(1),
        ),
        LabScene(
            "the same under a spot light, 3x3 PCF",
            Scene(
                meshes=blocks,
                lights=(
                    SpotLight((1.5, 3.0, 1.5), direction=(-0.45, -1.0, -0.45), inner_angle=30.0, outer_angle=45.0),
                ),
                camera=camera((-1.0, 2.4, 5.0), (0.0, -0.5, 0.0)),
            ),
            shadow_options(3),
        ),
        LabScene(
            "two lights casting shadows, a point light (six faces) and a directional light, 5x5 PCF",
            Scene(
                meshes=blocks,
                lights=(
                    PointLight((-2.0, 3.0, 1.0), intensity=0.8),
                    DirectionalLight((0.6, -1.0, -0.2), intensity=0.6),
                ),
                camera=camera((0.0, 3.0, 5.0), (0.0, -0.6, 0.0)),
            ),
            shadow_options(5, 256),
        ),
    ]


def shadow_hidden(rng) -> list:
    out = []
    for k in range(3):
        meshes = (
            floor(Material(color=random_color(rng), ka=0.2), size=6.0, y=-1.0),
            cube(
                Material(color=random_color(rng)),
                transforms.compose(
                    transforms.translate(*rng.uniform(-0.8, 0.8, 3) * (1, 0, 1) + (0, -0.4, 0)),
                    transforms.rotate_y(rng.uniform(0, 90)),
                ),
                size=float(rng.uniform(0.8, 1.3)),
            ),
            sphere(
                Material(color=random_color(rng)),
                transforms.compose(
                    transforms.translate(*rng.uniform(-1.0, 1.0, 3) * (1, 0, 1) + (0, -0.4, 0)), transforms.scale(0.6)
                ),
            ),
        )
        position = orbit(rng, 3.5, 55, 360 * rng.uniform(), jitter=0)
        light = [
            SpotLight(
                position, direction=tuple(-np.asarray(position) + (0, -1, 0)), inner_angle=30.0, outer_angle=45.0
            ),
            DirectionalLight(tuple(-np.asarray(position))),
            PointLight(position),
        ][k]
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(
                    meshes=meshes,
                    lights=(light,),
                    camera=camera(orbit(rng, 5.5, 30, 360 * rng.uniform()), (0.0, -0.6, 0.0)),
                ),
                shadow_options(int(rng.choice([1, 3, 5])), 256),
                hidden=True,
            )
        )
    return out


def prepare_shadows(scene, opts):
    if not scene.lights:
        raise ValueError("the exercise needs at least one light")
    return scene, opts.with_(shading="phong", shadows=True, shadow_filter="pcf", color_space="linear", ssaa=1, msaa=0)


EXERCISES.register(
    Exercise(
        name="shadow",
        title="Shadow mapping: the depth comparison with a bias, then N x N PCF",
        summary="project each point into the light's depth map, compare with a bias, and average N x N comparisons",
        programs=("phong",),
        views=(
            View("colour", lambda ctx: shading.shade_phong(ctx.surface), excused=near_threshold),
            View("lookup", lambda ctx: lookup_view(ctx.surface), defines={"LAB_SHOW_SHADOW_LOOKUP": 1}, channels=4),
            View(
                "shadow",
                lambda ctx: ctx.surface.visibility()[:, :1],
                defines={"LAB_SHOW_SHADOW": 1},
                channels=1,
                excused=lambda ctx: near_threshold(ctx, lights=(0,)),
            ),
        ),
        stages=given_stages()
        + (
            Stage(
                "shadow coordinates",
                30,
                VALUES,
                view="lookup",
                tolerance=2,
                what="where each point falls in light 0's map: x / R, y / R, depth (LAB_SHOW_SHADOW_LOOKUP defined)",
                hint="TODO 1-3, shadow_lookup: clip = shadow_matrix[face] * vec4(p, 1.0), ndc = clip.xyz / clip.w, "
                "texel coordinates (ndc.xy + 1) / 2 * R and window depth ndc.z / 2 + 0.5.",
            ),
            Stage(
                "shadow mask",
                45,
                VALUES,
                view="shadow",
                tolerance=1,
                what="how much of light 0 reaches each point (LAB_SHOW_SHADOW defined)",
                hint="TODO 4-6: the point's depth less the bias is compared with the stored depth (lit when <=), for "
                "the N x N texels around floor(x, y), and the results averaged.",
            ),
            Stage(
                "colour",
                25,
                VALUES,
                tolerance=COLOUR_TOLERANCE,
                what="the lit image, every light's diffuse and specular light scaled by its visibility",
                hint="The mask of light 0 is right but the image is not: every light's map is its own tile of the atlas, "
                "starting at shadow_tile[face].",
            ),
        ),
        mistakes=(
            _mistake(
                "bias-sign",
                "Your lit surfaces shadow themselves (shadow acne, here everywhere): the bias must "
                "move the point towards the light, reference depth = ndc.z / 2 + 0.5 - bias.",
            ),
            _mistake(
                "no-divide",
                "Your spot and point lights' shadows fall in the wrong places: a perspective map needs the "
                "divide by w, ndc = clip.xyz / clip.w (a directional light's orthographic map has "
                "w = 1).",
            ),
            _mistake(
                "comparison",
                "Your shadows are inside out: a point is lit when it is no farther from the light "
                "than what the map stores, reference depth <= stored depth.",
            ),
            _mistake(
                "pcf-divide", "Your filtered light goes above 1: the average of N x N comparisons divides by N * N."
            ),
            _mistake(
                "tile-offset",
                "Only your first light's shadows are right: the other faces are other tiles of "
                "the atlas, so add shadow_tile[face] to the texel.",
            ),
        ),
        scenes=shadow_scenes,
        hidden=shadow_hidden,
        prepare=prepare_shadows,
    )
)
