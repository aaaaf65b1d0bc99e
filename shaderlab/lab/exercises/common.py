"""What every exercise uses: the image size, the tolerances, scene builders, the stages of
a lit exercise, and the lighting model with its typical mistakes (the reference's own
formulas with the one thing changed)."""

from __future__ import annotations

import dataclasses

import numpy as np

from shaderlab import shapes, transforms
from shaderlab.lab.model import COVERAGE, DEPTH, VALUES, Stage
from shaderlab.reference import shading
from shaderlab.reference.shading import dot, normalize
from shaderlab.scene import Camera, DirectionalLight, Mesh, RenderOptions, Scene

WIDTH, HEIGHT = 160, 120
"""Every built-in scene is rendered at this size: big enough for each mistake to show on
hundreds of pixels, small enough that a check takes a second or two."""

COLOUR_TOLERANCE = 3
"""Colour stages allow 3/255 per channel: the policy's Phong bound (2) and one more for a
student's float32 arithmetic in another order than the reference's float64."""

DEPTH_TOLERANCE = 1024
"""Depth stages allow 1024/2^24 (6e-5 of the range): far below what a wrong matrix does
(10^5 units and more), far above a driver's legal rounding or a student's float32 matrix
arithmetic (tens of units)."""


# --- Scene helpers -------------------------------------------------------------------------------


def camera(eye, target=(0.0, 0.0, 0.0), fov_y=40.0, near=0.5, far=30.0, up=(0.0, 1.0, 0.0)) -> Camera:
    return Camera.look_at(eye=eye, target=target, up=up, fov_y=fov_y, near=near, far=far, aspect=WIDTH / HEIGHT)


def options(**changes) -> RenderOptions:
    return RenderOptions(width=WIDTH, height=HEIGHT, background=(0.05, 0.05, 0.08, 1.0), **changes)


def sphere(material, model=None, subdivisions=2, radius=1.0, name="sphere") -> Mesh:
    p, f = shapes.icosphere(subdivisions, radius)
    return Mesh(p, f, material=material, model=np.eye(4) if model is None else model, name=name)


def floor(material, size=6.0, y=-1.0, uv_scale: float | tuple[float, float] = 1.0, n=4, name="floor") -> Mesh:
    """A square in the plane y = `y`, facing up, uvs (x, −z) scaled by `uv_scale`: one
    factor, or one for u and one for v (a negative one mirrors that axis)."""
    p, f = shapes.grid(n, n, size)
    uv = (p[:, :2] / size + 0.5) * uv_scale
    model = transforms.compose(transforms.translate(0, y, 0), transforms.rotate_x(-90))
    return Mesh(p, f, uvs=uv, material=material, model=model, name=name)


def cube(material, model=None, size=1.0, name="cube") -> Mesh:
    p, f = shapes.cube(size)
    return Mesh(p, f, material=material, model=np.eye(4) if model is None else model, name=name)


def baked(mesh: Mesh) -> Mesh:
    """The mesh with its model matrix applied to its vertices: the same surface, with the
    identity as model matrix (so a mistake in transforming vertices changes nothing)."""
    M = np.asarray(mesh.model, float)
    if mesh.normals is None:  # a Mesh computes the normals it was not given: only a bug leaves none
        raise ValueError(f"baked: mesh {mesh.name!r} has no normals to transform")
    normals = normalize(mesh.normals.astype(float) @ transforms.normal_matrix(M).T)
    return mesh.with_(positions=transforms.transform_points(M, mesh.positions), normals=normals, model=np.eye(4))


def with_materials(scene: Scene, **changes) -> Scene:
    """The scene with every material's fields replaced (ka=0.0, texture=...)."""
    meshes = tuple(m.with_(material=dataclasses.replace(m.material, **changes)) for m in scene.meshes)
    return Scene(meshes=meshes, lights=scene.lights, camera=scene.camera)


def orbit(rng, distance, elevation, azimuth, target=(0.0, 0.0, 0.0), jitter=15.0):
    """An eye position at a jittered azimuth and elevation (degrees) around target."""
    az = np.radians(azimuth + rng.uniform(-jitter, jitter))
    el = np.radians(np.clip(elevation + rng.uniform(-jitter / 2, jitter / 2), -80, 80))
    d = distance * rng.uniform(0.9, 1.1)
    t = np.asarray(target, float)
    return tuple(t + d * np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)]))


def back_light(eye, target=(0.0, 0.0, 0.0), intensity=0.5) -> DirectionalLight:
    """A directional light from behind the target, shining towards the eye (a little
    downwards): the rims the camera sees are lit at grazing angles and the faces it sees
    have n.l < 0, so a diffuse term without max(n.l, 0) or a highlight where n.l <= 0 shows."""
    d = np.asarray(eye, float) - np.asarray(target, float)
    return DirectionalLight(tuple(d / np.linalg.norm(d) + (0.0, -0.25, 0.0)), intensity=intensity)


def grazing_light(azimuth: float, elevation: float = 7.0, intensity=0.5) -> DirectionalLight:
    """A directional light from `azimuth` (degrees about +y), `elevation` degrees above the
    horizon: on a floor facing +y, n.l = sin(elevation), a grazing light, and the floor's
    bumps and slopes turned away from it have n.l < 0."""
    az, el = np.radians(azimuth), np.radians(elevation)
    return DirectionalLight((-np.cos(el) * np.sin(az), -np.sin(el), -np.cos(el) * np.cos(az)), intensity=intensity)


def random_color(rng, lo=0.3):
    return tuple(rng.uniform(lo, 0.95, 3))


def prepare_mode(mode: str, **forced):
    """A staff scene file's (scene, options) with the exercise's shading mode and size."""

    def prepare(scene: Scene, opts: RenderOptions):
        if not scene.lights:
            raise ValueError("the exercise needs at least one light")
        return scene, opts.with_(shading=mode, color_space="linear", ssaa=1, msaa=0, **forced)

    return prepare


# --- The lighting model, and its typical mistakes ---------------------------------------------------

LIGHTING_MISTAKES = ("view-vector", "reflect-sign", "half-vector", "diffuse-max", "back-specular", "ambient-color")


def lighting(
    position, normal, eye, material, lights, blinn: bool, mistake: str | None = None, visibility=None
) -> np.ndarray:
    """shading.phong_lighting, term by term, except that the normal is used as given (the
    GLSL twin does not normalise it either) and that `mistake` (None or one of
    LIGHTING_MISTAKES; any other name is an error, not a silent no-op) changes the one
    thing it names."""
    if mistake is not None and mistake not in LIGHTING_MISTAKES:
        raise ValueError(f"no lighting mistake {mistake!r}; known: {', '.join(LIGHTING_MISTAKES)}")
    p, n = np.asarray(position, float), np.asarray(normal, float)
    v = normalize(np.asarray(eye, float) - p)
    if mistake == "view-vector":
        v = -v
    total = np.zeros_like(p)
    for k in range(len(lights.kind)):
        l, attenuation = shading.light_direction(lights, k, p)
        radiance = lights.radiance[k] * attenuation[:, None]
        n_dot_l = dot(n, l)
        if mistake == "ambient-color":
            ambient = material["ka"][:, None] * radiance
        else:
            ambient = shading.ambient_term(material["ka"], material["color"], radiance)
        if mistake == "diffuse-max":
            diffuse = material["kd"][:, None] * material["color"] * radiance * n_dot_l[:, None]
        else:
            diffuse = shading.diffuse_term(material["kd"], material["color"], radiance, n_dot_l)
        if blinn:
            cosine = dot(n, l + v if mistake == "half-vector" else normalize(l + v))
        else:
            r = 2.0 * n_dot_l[:, None] * n - l
            cosine = dot(-r if mistake == "reflect-sign" else r, v)
        highlight = np.power(np.maximum(cosine, 0.0), material["shininess"])
        if mistake != "back-specular":
            highlight = np.where(n_dot_l > 0, highlight, 0.0)
        lit = diffuse + (material["ks"] * highlight)[:, None] * radiance
        if visibility is not None:
            lit = lit * visibility[:, k : k + 1]
        total += ambient + lit
    return total


def phong_shade(s, normal=None, position=None, mistake=None, color=None, visibility=None) -> np.ndarray:
    """What a Phong fragment program writes at the pixels of Surface s: `lighting` of the
    position and normal (s.position and s.shading_normal unless given), clamped."""
    material = s.material if color is None else dict(s.material, color=color)
    lit = lighting(
        s.position if position is None else position,
        s.shading_normal if normal is None else normal,
        s.eye,
        material,
        s.lights,
        s.blinn,
        mistake,
        visibility,
    )
    return np.clip(lit, 0.0, 1.0)


def only(term: str):
    """A scene transform keeping one term of the Phong model: ambient, diffuse or specular."""
    keep = {"ambient": "ka", "diffuse": "kd", "specular": "ks"}[term]
    zero = {k: 0.0 for k in ("ka", "kd", "ks") if k != keep}
    return lambda scene: with_materials(scene, **zero)


def coverage_stage(hint: str, weight: float = 0, view: str | None = None) -> Stage:
    return Stage(
        "coverage", weight, COVERAGE, view=view, what="the triangle drawn at every pixel (given code)", hint=hint
    )


GIVEN_COVERAGE = (
    "Coverage comes from the vertex stage and frag_triangle_id, which are given: restore "
    "gl_Position = mvp * vec4(position, 1.0) and frag_triangle_id = triangle_offset + gl_PrimitiveID."
)
GIVEN_DEPTH = "Depth comes from gl_Position, which is given: restore gl_Position = mvp * vec4(position, 1.0)."


def given_stages() -> tuple:
    """The coverage and depth checks of an exercise whose vertex stage is given: no points,
    but a failure stops the grading of what depends on it."""
    return (
        coverage_stage(GIVEN_COVERAGE),
        Stage("depth", 0, DEPTH, tolerance=DEPTH_TOLERANCE, what="window depth (given code)", hint=GIVEN_DEPTH),
    )


def term_stages(weights=(15, 25, 25), hints=None) -> tuple:
    """Stages comparing the images lit by one term of the Phong model each."""
    hints = hints or {}
    return tuple(
        Stage(
            term,
            w,
            VALUES,
            view=term,
            tolerance=COLOUR_TOLERANCE,
            what=f"the image lit by the {term} term only ({others})",
            hint=hints.get(term, ""),
        )
        for term, w, others in zip(
            ("ambient", "diffuse", "specular"), weights, ("k_d = k_s = 0", "k_a = k_s = 0", "k_a = k_d = 0")
        )
    )
