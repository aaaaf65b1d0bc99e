"""Exercise "gouraud": lighting per vertex (Gouraud) against lighting per pixel (Phong), with
one program compiled both ways."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.data import BUNNY
from shaderlab.lab.exercises.common import (
    COLOUR_TOLERANCE,
    back_light,
    baked,
    camera,
    cube,
    floor,
    given_stages,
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
from shaderlab.reference.shading import normalize
from shaderlab.scene import DirectionalLight, Material, Mesh, PointLight, Scene


def vertex_outputs(s, mistake: str | None = None):
    """The world positions and normals (V, 3) the exercise's vertex shader computes for
    every vertex of the scene (the normal not yet normalised), with `mistake`."""
    positions, normals = [], []
    for mesh in s.scene.meshes:
        M = np.asarray(mesh.model, float)
        p = mesh.positions.astype(float)
        positions.append(p if mistake == "model-position" else transforms.transform_points(M, p))
        n = mesh.normals.astype(float)
        if mistake == "normal-matrix":
            n = n @ M[:3, :3].T
        elif mistake != "untransformed-normal":
            n = n @ transforms.normal_matrix(M).T
        normals.append(n)
    return np.concatenate(positions), np.concatenate(normals)


def gouraud_variant(s, mistake: str | None = None) -> np.ndarray:
    """Per-vertex lighting of the pixel's triangle, interpolated: shading.shade_gouraud
    with `mistake` in the vertex shader."""
    positions, normals = vertex_outputs(s, mistake)
    if mistake != "vertex-unnormalised":
        normals = normalize(normals)
    corners = s.faces.ravel()
    material = {k: np.repeat(v, 3, axis=0) for k, v in s.material.items()}
    colors = lighting(positions[corners], normals[corners], s.eye, material, s.lights, s.blinn).reshape(-1, 3, 3)
    return np.clip(np.einsum("nv,nvc->nc", s.barycentrics, colors), 0.0, 1.0)


def phong_variant(s, mistake: str | None = None) -> np.ndarray:
    """Per-pixel lighting of the interpolated vertex outputs: shading.shade_phong with
    `mistake`."""
    positions, normals = vertex_outputs(s, mistake)
    n = s.interpolate(normals if mistake == "vertex-unnormalised" else normalize(normals))
    if mistake != "pixel-unnormalised":
        n = normalize(n)
    return np.clip(lighting(s.interpolate(positions), n, s.eye, s.material, s.lights, s.blinn), 0.0, 1.0)


def _mistake(name: str, hint: str, views=("gouraud", "phong")) -> Mistake:
    def shade(ctx):
        if ctx.view.name not in views:
            return None
        return (gouraud_variant if ctx.view.name == "gouraud" else phong_variant)(ctx.surface, name)

    return Mistake(name, hint, shade=shade)


def placed(mesh: Mesh, translate, rotate_axis, degrees, scale) -> Mesh:
    return mesh.with_(
        model=transforms.compose(
            transforms.translate(*translate), transforms.rotate(rotate_axis, degrees), transforms.scale(*scale)
        )
    )


def gouraud_scenes() -> list:
    shiny = Material(color=(0.35, 0.6, 0.85), ka=0.15, kd=0.6, ks=0.8, shininess=40.0)
    warm = Material(color=(0.85, 0.55, 0.3), ka=0.2, kd=0.7, ks=0.5, shininess=16.0)
    bunny = Mesh.load(BUNNY, material=Material(color=(0.8, 0.75, 0.7), ks=0.4, shininess=24.0))
    lo, hi = bunny.bounds
    return [
        LabScene(
            "a cube lit by a point light close to its face: a highlight no vertex sees",
            Scene(
                meshes=(placed(cube(shiny), (0.0, 0.0, 0.0), (0, 1, 0), 20.0, (1.6, 1.2, 1.0)),),
                lights=(
                    PointLight((0.4, 0.5, 1.6), intensity=0.9),
                    DirectionalLight((-0.5, -0.6, -1.0), intensity=0.3),
                ),
                camera=camera((0.8, 1.2, 4.2)),
            ),
            options(shading="gouraud"),
        ),
        LabScene(
            "a coarse ellipsoid, turned and stretched, under two lights",
            Scene(
                meshes=(placed(sphere(warm, subdivisions=1), (0.3, 0.0, 0.0), (1, 0, 1), 30.0, (1.5, 0.8, 1.0)),),
                lights=(PointLight((3.0, 3.0, 3.0)), DirectionalLight((1.0, -0.2, -0.4), intensity=0.4)),
                camera=camera((0.0, 0.8, 4.5)),
            ),
            options(shading="gouraud"),
        ),
        LabScene(
            "the bunny on a floor, both already in world space (model matrices: the identity)",
            Scene(
                meshes=(
                    baked(
                        bunny.with_(
                            model=transforms.compose(
                                transforms.rotate_y(-20),
                                transforms.scale(1.8 / np.max(hi - lo)),
                                transforms.translate(*(-(lo + hi) / 2)),
                            )
                        )
                    ),
                    baked(floor(Material(color=(0.5, 0.55, 0.5), ks=0.1), y=-0.8)),
                ),
                lights=(PointLight((2.0, 3.0, 2.5)), grazing_light(-60.0, intensity=0.5)),
                camera=camera((0.5, 1.0, 3.6), (0.0, -0.1, 0.0)),
            ),
            options(shading="gouraud"),
        ),
    ]


def gouraud_hidden(rng) -> list:
    out = []
    for k in range(3):
        material = Material(
            color=random_color(rng),
            ka=0.15,
            kd=rng.uniform(0.5, 0.8),
            ks=rng.uniform(0.4, 0.9),
            shininess=float(rng.choice([16.0, 32.0, 64.0])),
        )
        shape = cube(material) if k == 0 else sphere(material, subdivisions=1 + k % 2)
        mesh = placed(
            shape,
            tuple(rng.uniform(-0.3, 0.3, 3)),
            tuple(rng.uniform(-1, 1, 3) + (0, 0, 0.1)),
            rng.uniform(0, 90),
            tuple(rng.uniform(0.7, 1.5, 3)),
        )
        light = PointLight(orbit(rng, 2.5, 30, 360 * rng.uniform(), jitter=0), color=random_color(rng, 0.7))
        eye = orbit(rng, 4.5, 20, 360 * rng.uniform())
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(meshes=(mesh,), lights=(light, back_light(eye, intensity=0.4)), camera=camera(eye)),
                options(shading="gouraud", specular=("phong", "blinn-phong")[k % 2]),
                hidden=True,
            )
        )
    return out


EXERCISES.register(
    Exercise(
        name="gouraud",
        title="Gouraud versus Phong shading",
        summary="the same lighting per vertex (colours interpolated) and per pixel (normals interpolated)",
        programs=("gouraud", "phong"),
        views=(
            View("gouraud", lambda ctx: shading.shade_gouraud(ctx.surface), defines={"PER_VERTEX": 1}),
            View("phong", lambda ctx: shading.shade_phong(ctx.surface), shading="phong"),
        ),
        stages=given_stages()
        + (
            Stage(
                "gouraud",
                45,
                VALUES,
                view="gouraud",
                tolerance=COLOUR_TOLERANCE,
                what="lit at the vertices, colours interpolated (PER_VERTEX defined)",
                hint="TODO 1-3, in the vertex shader: world = (model * vec4(position, 1.0)).xyz, "
                "n = normalize(normal_matrix * normal), then v_color = phong_lighting(world, n, material_color.rgb); "
                "the rasterizer interpolates v_color.",
            ),
            Stage(
                "phong",
                55,
                VALUES,
                view="phong",
                tolerance=COLOUR_TOLERANCE,
                what="lit at every pixel, positions and normals interpolated",
                hint="TODO 4, in the fragment shader: phong_lighting(v_world, normalize(v_normal), material_color.rgb), "
                "with the vertex shader passing the world position and normal on.",
            ),
        ),
        mistakes=(
            _mistake(
                "model-position",
                "Your lighting uses the vertex in model space: lights and the eye are in world space, "
                "so transform it, (model * vec4(position, 1.0)).xyz.",
            ),
            _mistake(
                "untransformed-normal",
                "Your normals are still in model space: turn them with the object, normal_matrix * normal.",
            ),
            _mistake(
                "normal-matrix",
                "Your normals are transformed with mat3(model), which tilts them on a stretched "
                "object: normals take the inverse transpose, normal_matrix * normal.",
            ),
            _mistake(
                "vertex-unnormalised",
                "normal_matrix * normal is not a unit vector when the object is scaled: "
                "normalize it in the vertex shader.",
            ),
            _mistake(
                "pixel-unnormalised",
                "The interpolated normal is shorter than 1 between the vertices: normalize "
                "v_normal before lighting the pixel.",
                views=("phong",),
            ),
        ),
        scenes=gouraud_scenes,
        hidden=gouraud_hidden,
        prepare=prepare_mode("gouraud", shadows=False),
    )
)
