"""Exercise "flat": flat shading in a geometry shader, one lighting evaluation per triangle."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.data import BUNNY
from shaderlab.lab.exercises.common import (
    COLOUR_TOLERANCE,
    DEPTH,
    DEPTH_TOLERANCE,
    GIVEN_DEPTH,
    back_light,
    camera,
    coverage_stage,
    cube,
    floor,
    grazing_light,
    lighting,
    options,
    orbit,
    prepare_mode,
    random_color,
    sphere,
)
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.scene import DirectionalLight, Material, Mesh, PointLight, Scene

CENTRE_SCALE = 0.25
"""The centroid view writes centre · 1/4 + 1/2: world positions within ±2 fit in [0, 1]."""


def flat_variant(s, view: str = "colour", mistake: str | None = None) -> np.ndarray:
    """What the exercise's geometry shader gives each visible pixel's triangle, with
    `mistake`: its face normal (view "normal", as n/2 + 1/2), its centroid ("centre") or the
    Phong model evaluated once with them ("colour", shading.shade_flat)."""
    visible, inverse = np.unique(s.triangle, return_inverse=True)
    faces = s.world.faces[visible]
    p = s.world.positions
    a, b, c = (p[faces[:, k]] for k in range(3))
    n = np.cross(c - a, b - a) if mistake == "normal-inward" else np.cross(b - a, c - a)
    if mistake != "unnormalised-normal":
        n = shading.normalize(n)
    at = a if mistake == "vertex-0" else (a + b + c) / 3
    if view == "normal":
        return (n * 0.5 + 0.5)[inverse]
    if view == "centre":
        return (at * CENTRE_SCALE + 0.5)[inverse]
    material = {k: v[visible] for k, v in s.world.material.items()}
    return np.clip(lighting(at, n, s.eye, material, s.lights, s.blinn), 0.0, 1.0)[inverse]


def _mistake(name: str, hint: str) -> Mistake:
    return Mistake(name, hint, shade=lambda ctx: flat_variant(ctx.surface, ctx.view.name, name))


def flat_scenes() -> list:
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.5), ks=0.3, shininess=16.0))
    lo, hi = bunny.bounds
    return [
        LabScene(
            "a coarse sphere and a cube under a point light",
            Scene(
                meshes=(
                    sphere(
                        Material(color=(0.9, 0.4, 0.3), ks=0.5, shininess=12.0),
                        subdivisions=1,
                        model=transforms.translate(-0.7, 0.0, 0.0),
                    ),
                    cube(
                        Material(color=(0.3, 0.6, 0.9)),
                        transforms.compose(transforms.translate(1.0, -0.2, -0.3), transforms.rotate((1, 1, 0), 30)),
                    ),
                ),
                lights=(PointLight((2.5, 3.0, 3.0)),),
                camera=camera((0.0, 1.0, 4.5)),
            ),
            options(shading="flat"),
        ),
        LabScene(
            "the bunny, lit from the left and from behind",
            Scene(
                meshes=(
                    bunny.with_(
                        model=transforms.compose(
                            transforms.scale(1.8 / np.max(hi - lo)), transforms.translate(*(-(lo + hi) / 2))
                        )
                    ),
                ),
                lights=(DirectionalLight((1.0, -0.4, -0.3)), PointLight((0.5, 1.0, -3.0), intensity=0.6)),
                camera=camera((0.3, 0.4, 3.2)),
            ),
            options(shading="flat"),
        ),
        LabScene(
            "big triangles of a floor and a stretched sphere, the light close",
            Scene(
                meshes=(
                    floor(Material(color=(0.6, 0.65, 0.6), ks=0.4, shininess=8.0), size=5.0, n=3),
                    sphere(
                        Material(color=(0.9, 0.8, 0.3), ks=0.6, shininess=20.0),
                        subdivisions=1,
                        model=transforms.compose(transforms.translate(0.0, -0.4, 0.0), transforms.scale(1.4, 0.6, 0.9)),
                    ),
                ),
                lights=(PointLight((0.5, 0.6, 1.2), intensity=0.9), grazing_light(-120.0, intensity=0.5)),
                camera=camera((0.0, 1.6, 3.8), (0.0, -0.6, 0.0)),
            ),
            options(shading="flat", specular="blinn-phong"),
        ),
    ]


def flat_hidden(rng) -> list:
    out = []
    for k in range(3):
        mesh = sphere(
            Material(color=random_color(rng), ks=rng.uniform(0.2, 0.7)),
            subdivisions=int(rng.integers(0, 3)),
            model=transforms.compose(
                transforms.rotate(tuple(rng.uniform(-1, 1, 3) + (0, 0.1, 0)), rng.uniform(0, 180)),
                transforms.scale(*rng.uniform(0.7, 1.3, 3)),
            ),
        )
        light = PointLight(orbit(rng, 3.0, 40, 360 * rng.uniform(), jitter=0))
        eye = orbit(rng, 4.0, 20, 360 * rng.uniform())
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(meshes=(mesh,), lights=(light, back_light(eye, intensity=0.4)), camera=camera(eye)),
                options(shading="flat"),
                hidden=True,
            )
        )
    return out


EXERCISES.register(
    Exercise(
        name="flat",
        title="Flat shading in a geometry shader",
        summary="the face normal from a cross product, the lighting once at the centroid, in a geometry shader",
        programs=("flat",),
        views=(
            View("colour", lambda ctx: shading.shade_flat(ctx.surface)),
            View("normal", lambda ctx: flat_variant(ctx.surface, "normal"), defines={"LAB_SHOW_NORMAL": 1}),
            View("centre", lambda ctx: flat_variant(ctx.surface, "centre"), defines={"LAB_SHOW_CENTRE": 1}),
        ),
        stages=(
            coverage_stage(
                "Coverage and ids come from the geometry shader's EmitVertex loop, which is given: emit the "
                "three vertices with gl_Position = gl_in[i].gl_Position and gl_PrimitiveID = gl_PrimitiveIDIn."
            ),
            Stage("depth", 0, DEPTH, tolerance=DEPTH_TOLERANCE, what="window depth (given code)", hint=GIVEN_DEPTH),
            Stage(
                "face normal",
                25,
                VALUES,
                view="normal",
                tolerance=COLOUR_TOLERANCE,
                what="your face normal, as n / 2 + 1/2 (LAB_SHOW_NORMAL defined)",
                hint="TODO 1: n = normalize(cross(v_world[1] - v_world[0], v_world[2] - v_world[0])), the unit normal "
                "on the side from which the vertices run counter-clockwise.",
            ),
            Stage(
                "centroid",
                25,
                VALUES,
                view="centre",
                tolerance=COLOUR_TOLERANCE,
                what="your centroid, as centre / 4 + 1/2 (LAB_SHOW_CENTRE defined)",
                hint="TODO 2: the centroid is the mean of the three world positions, (v0 + v1 + v2) / 3.",
            ),
            Stage(
                "colour",
                50,
                VALUES,
                tolerance=COLOUR_TOLERANCE,
                what="the triangle lit once",
                hint="TODO 3: light the triangle once, phong_lighting(centre, n, material_color.rgb).",
            ),
        ),
        mistakes=(
            _mistake(
                "normal-inward",
                "Your faces are lit from inside: cross(v1 - v0, v2 - v0) points outward for "
                "counter-clockwise vertices; swapping the edges turns it inward.",
            ),
            _mistake(
                "unnormalised-normal",
                "Your face normal is not unit length (its length is twice the triangle's "
                "area): normalize the cross product.",
            ),
            _mistake(
                "vertex-0",
                "Your triangles are lit at their first vertex: flat shading lights the centroid, (v0 + v1 + v2) / 3.",
            ),
        ),
        scenes=flat_scenes,
        hidden=flat_hidden,
        prepare=prepare_mode("flat"),
    )
)
