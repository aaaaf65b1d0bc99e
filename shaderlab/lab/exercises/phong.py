"""Exercise "phong": the Phong lighting model, term by term, per pixel."""

from __future__ import annotations

import numpy as np

from shaderlab.lab.exercises.common import (
    COLOUR_TOLERANCE,
    LIGHTING_MISTAKES,
    camera,
    floor,
    given_stages,
    grazing_light,
    only,
    options,
    orbit,
    phong_shade,
    prepare_mode,
    random_color,
    sphere,
    term_stages,
)
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.scene import DirectionalLight, Material, PointLight, Scene, SpotLight


def phong_variant(s, mistake: str | None = None) -> np.ndarray:
    """What the exercise's program writes at the pixels of Surface s with `mistake`."""
    normal = s.interpolate(s.world.normals) if mistake == "unnormalised-normal" else s.normal
    return phong_shade(s, normal=normal, mistake=mistake if mistake in LIGHTING_MISTAKES else None)


def _phong_mistake(name: str, hint: str) -> Mistake:
    return Mistake(name, hint, shade=lambda ctx: phong_variant(ctx.surface, name))


def phong_scenes() -> list:
    red = Material(color=(0.85, 0.3, 0.2), ka=0.2, kd=0.7, ks=0.6, shininess=24.0)
    grey = Material(color=(0.6, 0.62, 0.65), ka=0.2, kd=0.7, ks=0.3, shininess=8.0)
    gold = Material(color=(0.9, 0.7, 0.25), ka=0.25, kd=0.6, ks=0.7, shininess=48.0)
    return [
        LabScene(
            "sphere on a floor, point light above right",
            Scene(
                meshes=(sphere(red), floor(grey)),
                lights=(PointLight((3.0, 4.0, 3.0)),),
                camera=camera((0.0, 1.5, 5.5), (0.0, -0.2, 0.0)),
            ),
            options(shading="phong"),
        ),
        LabScene(
            "back-lit sphere: a light behind it, a fill light and a headlight in front",
            Scene(
                meshes=(sphere(gold),),
                lights=(
                    DirectionalLight((0.2, -0.3, 1.0), intensity=0.9),
                    PointLight((-3.0, 1.0, 4.0), intensity=0.35),
                    PointLight((0.0, 0.4, 4.2), intensity=0.3),
                ),
                camera=camera((0.0, 0.4, 4.2)),
            ),
            options(shading="phong"),
        ),
        LabScene(
            "Blinn-Phong: two coloured lights and a spot light",
            Scene(
                meshes=(
                    sphere(  # coarse: the interpolated normal is up to 5% short, so n.l needs the normalised n
                        Material(color=(0.3, 0.55, 0.9), ka=0.15, kd=0.65, ks=0.8, shininess=40.0), subdivisions=1
                    ),
                    floor(grey),
                ),
                lights=(
                    PointLight((-3.0, 2.5, 2.0), color=(1.0, 0.55, 0.4)),
                    PointLight((3.0, 1.5, 2.5), color=(0.45, 0.7, 1.0)),
                    SpotLight(
                        (0.0, 4.0, 1.0), direction=(0.0, -1.0, -0.2), inner_angle=15.0, outer_angle=28.0, intensity=0.8
                    ),
                ),
                camera=camera((1.0, 2.0, 5.0), (0.0, -0.3, 0.0)),
            ),
            options(shading="phong", specular="blinn-phong"),
        ),
    ]


def phong_hidden(rng) -> list:
    out = []
    for k in range(3):
        material = Material(
            color=random_color(rng),
            ka=rng.uniform(0.1, 0.3),
            kd=rng.uniform(0.5, 0.8),
            ks=rng.uniform(0.3, 0.8),
            shininess=float(rng.choice([8.0, 16.0, 32.0, 64.0])),
        )
        lights: tuple = (
            PointLight(orbit(rng, 5.0, 40, 60 + 120 * k, jitter=30), color=random_color(rng, 0.6)),
            DirectionalLight(tuple(rng.uniform(-1, 1, 3) + (0, -0.5, 0)), intensity=rng.uniform(0.3, 0.7)),
            grazing_light(360 * rng.uniform(), intensity=0.4),
        )
        eye = orbit(rng, 5.0, 20, 360 * rng.uniform())
        # a headlight: l = v, so r.v = cos 2θ reaches -1 at the silhouette, where n.l > 0
        # still: pow(r.v, p) of that negative base shows there (NaN, or on softpipe |r.v|^p)
        lights += (PointLight(eye, intensity=0.3),)
        scene = Scene(
            meshes=(sphere(material), floor(Material(color=random_color(rng), ks=0.2))),
            lights=lights,
            camera=camera(eye, (0.0, -0.3, 0.0)),
        )
        out.append(
            LabScene(
                f"hidden {k + 1}",
                scene,
                options(shading="phong", specular=("phong", "blinn-phong")[k % 2]),
                hidden=True,
            )
        )
    return out


PHONG_HINTS = {
    "ambient": "TODO 1, ambient_term: I_ambient = k_a * C * I_a, for every light, lit side or not.",
    "diffuse": "TODO 2, diffuse_term: I_diffuse = k_d * C * I_d * max(n.l, 0), with n and l unit vectors pointing "
    "away from the surface.",
    "specular": "TODO 3, specular_term: k_s * I_s * max(r.v, 0)^p with r = reflect(-l, n) = 2(n.l)n - l and v the "
    "unit vector from the surface towards the eye; Blinn-Phong uses max(n.h, 0)^p with "
    "h = normalize(l + v); no highlight where n.l <= 0.",
}


EXERCISES.register(
    Exercise(
        name="phong",
        title="The Phong lighting model",
        summary="ambient, diffuse and specular terms per pixel (and Blinn-Phong's half vector)",
        programs=("phong",),
        views=(
            View("colour", lambda ctx: shading.shade_phong(ctx.surface)),
            View("ambient", lambda ctx: shading.shade_phong(ctx.surface), scene=only("ambient")),
            View("diffuse", lambda ctx: shading.shade_phong(ctx.surface), scene=only("diffuse")),
            View("specular", lambda ctx: shading.shade_phong(ctx.surface), scene=only("specular")),
        ),
        stages=given_stages()
        + term_stages(hints=PHONG_HINTS)
        + (
            Stage(
                "colour",
                35,
                VALUES,
                tolerance=COLOUR_TOLERANCE,
                what="the full image: the sum of the three terms over every light",
                hint="TODO 4, phong_lighting: add ambient + diffuse + specular of every light, with v computed once "
                "per pixel and l for each light; TODO 5: normalise the interpolated normal.",
            ),
        ),
        mistakes=(
            _phong_mistake(
                "unnormalised-normal",
                "The interpolated normal is shorter than 1 between the vertices: normalize(v_normal) before "
                "lighting (TODO 5).",
            ),
            _phong_mistake(
                "reflect-sign",
                "Your highlight matches r = reflect(l, n), which points away from the mirror direction. "
                "reflect(I, N) reflects an incoming direction I: the light arrives along -l, so "
                "r = reflect(-l, n) = 2(n.l)n - l.",
            ),
            _phong_mistake(
                "view-vector",
                "Your highlight matches v = normalize(p - eye_position), which points from the eye to the "
                "surface. Every vector in the model points away from the surface: v = normalize(eye_position - p).",
            ),
            _phong_mistake(
                "diffuse-max",
                "Where the light is behind the surface n.l < 0, and your diffuse term subtracts light there "
                "(darker than the ambient term alone): use max(n.l, 0).",
            ),
            _phong_mistake(
                "back-specular",
                "Your highlights appear where the light is behind the surface (n.l <= 0), at the rim facing "
                "away from it: return no specular term there.",
            ),
            _phong_mistake(
                "ambient-color", "Your ambient term is not tinted by the surface colour: I_ambient = k_a * C * I_a."
            ),
            _phong_mistake(
                "half-vector",
                "Your Blinn-Phong highlight matches an unnormalised half vector l + v: h = normalize(l + v).",
            ),
        ),
        scenes=phong_scenes,
        hidden=phong_hidden,
        prepare=prepare_mode("phong", shadows=False),
    )
)
