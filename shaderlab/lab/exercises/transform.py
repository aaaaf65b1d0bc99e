"""Exercise "transform": the look-at view matrix, the perspective projection, and the
model-view-projection product in the vertex shader."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.data import BUNNY
from shaderlab.lab.exercises.common import DEPTH_TOLERANCE, camera, cube, options, orbit, sphere
from shaderlab.lab.model import COVERAGE, DEPTH, EXERCISES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.reference.pipeline import rasterize_scene, to_image
from shaderlab.scene import Camera, Material, Mesh, Scene


def camera_parameters(cam: Camera) -> dict:
    """eye, target, up, fov_y (degrees), aspect, near, far of a look-at perspective camera,
    read back from its matrices (so that any scene's camera, a staff scene file's too,
    can be handed to the exercise's look_at and perspective)."""
    view, p = np.asarray(cam.view), np.asarray(cam.projection)
    if not (p[3, 2] == -1 and p[3, 3] == 0 and p[0, 1] == p[0, 2] == p[1, 2] == 0 and abs(p[2, 2]) != 1):
        raise ValueError("the transform exercise needs a symmetric perspective camera (gluPerspective)")
    eye = np.linalg.inv(view)[:3, 3]
    f = p[1, 1]
    return {
        "eye": eye,
        "target": eye - TARGET_DISTANCE * view[2, :3],
        "up": world_up(view),
        "fov_y": float(np.degrees(2 * np.arctan(1 / f))),
        "aspect": float(f / p[0, 0]),
        "near": float(p[2, 3] / (p[2, 2] - 1)),
        "far": float(p[2, 3] / (p[2, 2] + 1)),
    }


TARGET_DISTANCE = 2.5
"""How far in front of the eye the grader puts the `target` it hands the student: not 1,
so that w = eye - target left unnormalised fails (at distance 1 it would pass)."""

UP_TILT, UP_LENGTH = 0.8, 1.7
"""The `up` handed to the student: any vector in the half-plane of the camera's v and w
axes (v side) gives the same look-at matrix, so the grader passes one tilted towards w
and longer than 1: a look_at that uses `up` as v, or leaves u unnormalised, then fails
(with up perpendicular to the view and of length 1, as a matrix read back gives, both
would pass)."""


def world_up(view) -> np.ndarray:
    v, w = np.asarray(view, float)[1, :3], np.asarray(view, float)[2, :3]
    return UP_LENGTH * (v + UP_TILT * w) / np.linalg.norm(v + UP_TILT * w)


def transform_uniforms(ctx) -> dict:
    scene = ctx.scene
    c = camera_parameters(scene.camera)
    out = {f"camera_{k}": tuple(float(x) for x in v) if isinstance(v, np.ndarray) else v for k, v in c.items()}
    out["lab_view"] = np.asarray(scene.camera.view, np.float32).T  # column-major for GLSL
    out["lab_projection"] = np.asarray(scene.camera.projection, np.float32).T
    return out


def perspective_f(f: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective's matrix with the focal factor f = 1 / tan(fov_y / 2) given directly."""
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3], m[3, 2] = (far + near) / (near - far), 2 * far * near / (near - far), -1.0
    return m


def transform_mistake_scene(scene: Scene, view: str, mistake: str) -> Scene | None:
    """The scene whose reference rendering is what the student's program draws in `view`
    ("colour": the whole transform; "look_at": the student's view matrix with the grader's
    projection; "perspective": the student's projection with the grader's view matrix)
    when it has `mistake`; None where the mistake changes nothing in that view."""
    V, P = np.asarray(scene.camera.view), np.asarray(scene.camera.projection)
    c = camera_parameters(scene.camera)
    wrong_view = {"look-at-transposed": V.T}.get(mistake)
    wrong_projection = {
        "perspective-transposed": P.T,
        "degrees": perspective_f(1 / np.tan(c["fov_y"] / 2), c["aspect"], c["near"], c["far"]),
        "aspect": perspective_f(P[1, 1], 1 / c["aspect"], c["near"], c["far"]),
        "depth-factor": P * np.where(np.arange(4)[:, None] * 4 + np.arange(4) == 11, 0.5, 1.0),
    }.get(mistake)
    if view == "look_at" and wrong_view is not None:
        return Scene(meshes=scene.meshes, camera=Camera(view=wrong_view, projection=P))
    if view == "perspective" and wrong_projection is not None:
        return Scene(meshes=scene.meshes, camera=Camera(view=V, projection=wrong_projection))
    if view != "colour":
        return None
    if wrong_view is not None or wrong_projection is not None:
        return Scene(
            meshes=scene.meshes,
            camera=Camera(
                view=V if wrong_view is None else wrong_view,
                projection=P if wrong_projection is None else wrong_projection,
            ),
        )
    if mistake == "order":  # model * view * projection * p
        meshes = tuple(m.with_(model=m.model @ V @ P) for m in scene.meshes)
        return Scene(meshes=meshes, camera=Camera())
    if mistake == "w-zero":  # vec4(position, 0.0): no matrix's last column acts

        def linear(m):
            out = np.array(m, float)
            out[:, 3] = (0.0, 0.0, 0.0, 1.0)
            return out

        P0 = P.copy()
        P0[:, 3] = 0.0
        meshes = tuple(m.with_(model=linear(m.model)) for m in scene.meshes)
        return Scene(meshes=meshes, camera=Camera(view=linear(V), projection=P0))
    return None


def _transform_geometry(mistake: str, kind: str):
    def make(case, view):
        scene = transform_mistake_scene(case.scene, view.name, mistake)
        if scene is None:
            return None
        opts = case.view_options(view)
        with np.errstate(divide="ignore", invalid="ignore"):  # a wrong matrix may put vertices at w = 0
            r = rasterize_scene(scene, opts)
        if kind == COVERAGE:
            return to_image(r.visible_triangle(), opts)
        return to_image(r.zbuffer.depth.astype(np.int64), opts)

    return make


def _transform_mistake(name: str, hint: str) -> Mistake:
    return Mistake(name, hint, ids=_transform_geometry(name, COVERAGE), depth=_transform_geometry(name, DEPTH))


def transform_scene(eye, target, fov_y, near, far, meshes, up=(0.0, 1.0, 0.0)) -> Scene:
    """The meshes seen by a look-at camera; an `up` off the vertical rolls it, so that the
    right axis u has a y component (upright, u.y = 0 and a mistake in it cannot show)."""
    return Scene(meshes=tuple(meshes), camera=camera(eye, target, fov_y=fov_y, near=near, far=far, up=up))


def transform_meshes(rng=None) -> list:
    """A bunny, a cube and a sphere, translated, rotated and scaled, partly behind one another."""
    jitter = (lambda s: rng.uniform(-s, s)) if rng is not None else (lambda s: 0.0)
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.5)))
    lo, hi = bunny.bounds
    centre = transforms.translate(*(-(lo + hi) / 2))
    size = 1.6 / float(np.max(hi - lo))
    return [
        bunny.with_(
            model=transforms.compose(
                transforms.translate(-0.6 + jitter(0.3), 0.1, jitter(0.3)),
                transforms.rotate_y(30 + jitter(40)),
                transforms.scale(size),
                centre,
            )
        ),
        cube(
            Material(color=(0.3, 0.6, 0.9)),
            transforms.compose(
                transforms.translate(0.9 + jitter(0.3), -0.2, -0.8 + jitter(0.3)),
                transforms.rotate((1, 1, 0), 35 + jitter(30)),
                transforms.scale(1.1, 0.8, 0.9),
            ),
        ),
        sphere(
            Material(color=(0.9, 0.35, 0.3)),
            transforms.compose(
                transforms.translate(0.2 + jitter(0.3), -0.55, 0.9 + jitter(0.2)), transforms.scale(0.45, 0.35, 0.45)
            ),
            subdivisions=1,
        ),
    ]


def transform_scenes() -> list:
    meshes = transform_meshes()
    return [
        LabScene(
            "three objects seen from the front",
            transform_scene((0.0, 0.6, 5.0), (0.0, 0.0, 0.0), 40.0, 0.5, 20.0, meshes),
            options(shading="unlit"),
        ),
        LabScene(
            "from above and to the left, rolled, wide angle, near plane cutting the sphere",
            transform_scene((-2.5, 3.0, 2.2), (0.2, -0.3, 0.0), 70.0, 2.9, 9.0, meshes, up=(0.4, 1.0, 0.1)),
            options(shading="unlit"),
        ),
        LabScene(
            "from low and behind, telephoto",
            transform_scene((3.0, -0.3, -9.0), (0.0, 0.0, 0.0), 18.0, 4.0, 40.0, meshes),
            options(shading="unlit"),
        ),
    ]


def transform_hidden(rng) -> list:
    out = []
    for k in range(3):
        meshes = transform_meshes(rng)
        eye = orbit(rng, rng.uniform(4.0, 8.0), 25, 120 * k + 30, jitter=40)
        d = float(np.linalg.norm(eye))
        fov = float(rng.uniform(25, 65))
        out.append(
            LabScene(
                f"hidden {k + 1}",
                transform_scene(
                    eye,
                    tuple(rng.uniform(-0.3, 0.3, 3)),
                    fov,
                    max(0.3, d - 2.5),
                    d + 3.0,
                    meshes,
                    up=(rng.uniform(-0.4, 0.4), 1.0, rng.uniform(-0.4, 0.4)),  # rolled a little
                ),
                options(shading="unlit"),
                hidden=True,
            )
        )
    return out


EXERCISES.register(
    Exercise(
        name="transform",
        title="Vertex transform: model, view, projection",
        summary="build the look-at view matrix and the perspective projection, and compose them with the model matrix",
        programs=("unlit",),
        views=(
            View("colour", lambda ctx: shading.shade_unlit(ctx.surface)),
            View(
                "look_at",
                lambda ctx: shading.shade_unlit(ctx.surface),
                defines={"LAB_CHECK_LOOK_AT": 1},
                answers=("lab_projection",),
            ),
            View(
                "perspective",
                lambda ctx: shading.shade_unlit(ctx.surface),
                defines={"LAB_CHECK_PERSPECTIVE": 1},
                answers=("lab_view",),
            ),
        ),
        stages=(
            Stage(
                "view matrix",
                25,
                COVERAGE,
                view="look_at",
                what="what your look_at shows through the grader's projection",
                hint="TODO 1, look_at: the rotation's rows are u (right), v (up), w = normalize(eye - target) "
                "(backward), the last column (-u.eye, -v.eye, -w.eye, 1). GLSL's mat4(...) is filled column by "
                "column.",
            ),
            Stage(
                "projection",
                25,
                COVERAGE,
                view="perspective",
                what="what your perspective shows through the grader's view matrix",
                hint="TODO 2, perspective: f = 1 / tan(fov_y / 2) with fov_y in radians; the x scale is f / aspect; "
                "column 2 is (0, 0, (far + near) / (near - far), -1), column 3 (0, 0, 2 far near / (near - far), 0).",
            ),
            Stage(
                "coverage",
                25,
                COVERAGE,
                what="the triangle drawn at every pixel with your whole transform",
                hint="TODO 3: gl_Position = projection * view * model * vec4(position, 1.0): the model matrix acts "
                "first, so it stands next to the vertex.",
            ),
            Stage(
                "depth",
                25,
                DEPTH,
                tolerance=DEPTH_TOLERANCE,
                what="window depth with your whole transform",
                hint="The depth row of the projection: z_clip = (far + near) / (near - far) * z + "
                "2 far near / (near - far) * w, and w_clip = -z.",
            ),
        ),
        mistakes=(
            _transform_mistake(
                "look-at-transposed",
                "Your view matrix is the transpose of the right one: GLSL's mat4(...) takes COLUMNS, so "
                "write u, v, w as the first elements of columns 0, 1, 2 (mat4(u.x, v.x, w.x, 0.0, ...)).",
            ),
            _transform_mistake(
                "perspective-transposed",
                "Your projection is the transpose of the right one: in GLSL's column-major mat4(...), -1 is "
                "the last element of column 2 (w_clip = -z) and 2 far near / (near - far) the third of column 3.",
            ),
            _transform_mistake(
                "degrees",
                "Your field of view is far too wide: tan() takes radians, and camera_fov_y is in degrees "
                "(radians(camera_fov_y)).",
            ),
            _transform_mistake(
                "aspect",
                "Your image is stretched: x is scaled by f / aspect with aspect = width / height (you "
                "divide the other way).",
            ),
            _transform_mistake(
                "depth-factor",
                "Your depths are off (and the near plane has moved): the third element of column 3 of the "
                "projection is 2 * far * near / (near - far), with the factor 2.",
            ),
            _transform_mistake(
                "order",
                "Your transform applies the matrices in the wrong order: with column vectors the matrix "
                "nearest the vertex acts first, so gl_Position = projection * view * model * p.",
            ),
            _transform_mistake(
                "w-zero",
                "Your objects have lost their translations: a point has w = 1 (vec4(position, 1.0)); "
                "w = 0 makes it a direction, which translations do not move.",
            ),
        ),
        scenes=transform_scenes,
        hidden=transform_hidden,
        prepare=lambda scene, opts: (
            camera_parameters(scene.camera) and scene,
            opts.with_(shading="unlit", ssaa=1, msaa=0),
        ),
        uniforms=transform_uniforms,
    )
)
