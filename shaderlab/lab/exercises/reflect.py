"""Exercise "reflect": the global model's mirror and refraction terms, looked up in a cube map.

The student writes the reflected direction reflect(−v, n) by hand, the refracted one
(Snell's law, the normal and η flipped from inside, total internal reflection) and
Schlick's Fresnel weight on the optically thinner side; the given code weighs the two
lookups as the project's phong program does. Graded against reference/environment.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from shaderlab import transforms
from shaderlab.lab.exercises.common import COLOUR_TOLERANCE, camera, floor, given_stages, options, orbit, sphere
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import environment, shading
from shaderlab.reference.render import environment_ambiguous_rows
from shaderlab.reference.shading import dot, normalize, output_color, phong_lighting
from shaderlab.scene import CubeMap, DirectionalLight, Material, PointLight, Scene


def room(size: int = 16) -> CubeMap:
    """Six faces of different hues, each a gradient along s and t with a checker on top:
    a wrong direction reads another face, or another place on the right one."""
    s, t = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size)
    check = ((np.floor(s * 4) + np.floor(t * 4)) % 2)[..., None]
    hues = np.array([[1, 0.3, 0.2], [0.2, 0.8, 0.3], [0.9, 0.9, 0.8], [0.3, 0.25, 0.2], [0.2, 0.4, 1], [0.9, 0.7, 0.1]])
    faces = [(0.25 + 0.5 * s[..., None] * hue + 0.25 * t[..., None]) * (0.7 + 0.3 * check) for hue in hues]
    rgba = [np.concatenate([np.clip(f, 0, 1), np.ones((size, size, 1))], axis=-1) for f in faces]
    return CubeMap(faces=(np.stack(rgba) * 255).round().astype(np.uint8), filter="nearest")


def directions(s, mistake: str | None = None):
    """(r, t, F, k) at the pixels of Surface s as the exercise computes them, with `mistake`."""
    ior = s.material["ior"]
    v = normalize(s.eye - s.position)
    normal = s.shading_normal
    inside = dot(normal, v) < 0
    n = np.where(inside[:, None], -normal, normal)
    eta = np.where(inside, ior, 1 / ior)
    if mistake == "eta-not-inverted":
        eta = np.where(inside, 1 / ior, ior)
    cos_i = dot(n, v)
    k = 1 - eta * eta * (1 - cos_i * cos_i)
    r = 2 * dot(normal, v)[:, None] * normal - v
    if mistake == "reflect-sign":
        r = -r
    t = np.where((k >= 0)[:, None], -eta[:, None] * v + (eta * cos_i - np.sqrt(np.maximum(k, 0)))[:, None] * n, 0.0)
    f0 = ((ior - 1) / (ior + 1)) ** 2
    thin = cos_i if mistake == "fresnel-thick-side" else np.where(eta <= 1, cos_i, np.sqrt(np.maximum(k, 0)))
    schlick = f0 + (1 - f0) * (1 - np.clip(thin, 0, 1)) ** 5
    if mistake == "fresnel-swapped":
        schlick = 1 - schlick
    fresnel = np.where(k < 0, 1.0, schlick)
    return r, t, fresnel, k


def colour(s, mistake: str | None = None) -> np.ndarray:
    """The image: w_local · Phong + (k_r + k_t F) E(r) + k_t (1 − F) E(t) (E(t) only where
    t exists), as shading.shade_phong makes it, with the exercise's directions."""
    m = s.material
    r, t, fresnel, k = directions(s, mistake)
    material = dict(m, color=m["color"] * s.texel[:, :3])
    lit = phong_lighting(s.position, s.shading_normal, s.eye, material, s.lights, s.blinn, None)
    w_local, w_r, w_t = environment.environment_weights(m["reflectivity"], m["transmission"], fresnel)
    cube, background = s.scene.environment, s.options.background
    out = w_local[:, None] * lit + w_r[:, None] * environment.environment_radiance(cube, background, r)
    through = (w_t > 0) & (k >= 0)
    if through.any():
        out[through] += w_t[through, None] * environment.environment_radiance(cube, background, t[through])
    return output_color(out, s.options.color_space)


def near_critical(ctx) -> np.ndarray:
    """Pixels within the reference's band of the critical angle, where float32 may flip k's sign."""
    return np.abs(directions(ctx.surface)[3]) < environment.TIR_BAND


def _mistake(name: str, hint: str) -> Mistake:
    def shade(ctx):
        s = ctx.surface
        r, t, fresnel, _ = directions(s, name)
        shown = {"reflected": r * 0.5 + 0.5, "refracted": t * 0.5 + 0.5, "fresnel": fresnel[:, None]}
        return shown[ctx.view.name] if ctx.view.name in shown else colour(s, name)

    return Mistake(name, hint, shade=shade)


GLASS = Material(color=(0.9, 0.95, 1.0), ka=0.05, kd=0.2, ks=0.6, shininess=64.0, transmission=0.85, ior=1.5)
MIRROR = Material(color=(0.8, 0.8, 0.85), ka=0.05, kd=0.3, ks=0.5, shininess=48.0, reflectivity=0.7)
TILE = Material(color=(0.6, 0.55, 0.5), ka=0.15, kd=0.7, ks=0.2, reflectivity=0.25)


def pane(material, angle: float, model=None):
    """A glass square (a floor turned upright): seen from behind, the ray leaves the glass,
    η = ior, and past the critical angle is totally reflected."""
    mesh = floor(material, size=2.4, y=0.0, n=6, name="pane")  # in the xy plane, its normal +z, before its model
    turn = transforms.rotate_y(angle)
    return mesh.with_(model=turn if model is None else model @ turn)


def reflect_scenes() -> list:
    cube = room()
    return [
        LabScene(
            "a mirror sphere and a glass sphere over a reflective floor",
            Scene(
                meshes=(
                    sphere(MIRROR, model=transforms.translate(-1.1, 0, 0)),
                    sphere(GLASS, model=transforms.translate(1.1, 0, 0)),
                    floor(TILE),
                ),
                lights=(PointLight((2.0, 4.0, 3.0)),),
                camera=camera((0.0, 1.2, 5.5), (0.0, -0.2, 0.0)),
                environment=cube,
            ),
            options(shading="phong"),
        ),
        LabScene(
            "a glass pane seen from behind (its normal faces away): light leaving glass, part of it past the critical angle",
            Scene(
                meshes=(pane(GLASS, 142.0),),
                lights=(DirectionalLight((0.3, -0.5, -1.0)),),
                camera=camera((0.5, 0.3, 3.0)),
                environment=cube,
            ),
            options(shading="phong"),
        ),
        LabScene(
            "a denser glass sphere (ior 2.4), close up",
            Scene(
                meshes=(sphere(replace(GLASS, ior=2.4, transmission=0.6, reflectivity=0.2)),),
                lights=(PointLight((-2.0, 2.0, 3.0)),),
                camera=camera((0.4, 0.6, 3.2)),
                environment=cube,
            ),
            options(shading="phong"),
        ),
    ]


def reflect_hidden(rng) -> list:
    out = []
    for k in range(3):
        glass = replace(GLASS, ior=float(rng.uniform(1.2, 2.0)), transmission=float(rng.uniform(0.5, 0.9)))
        meshes = (
            sphere(glass, model=transforms.translate(0.9, 0, 0)),
            pane(glass, float(rng.uniform(120, 240)), model=transforms.translate(-0.9, 0, -0.5)),
            floor(replace(TILE, reflectivity=float(rng.uniform(0.1, 0.5)))),
        )
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(
                    meshes=meshes,
                    lights=(PointLight(orbit(rng, 4.0, 50, 360 * rng.uniform())),),
                    camera=camera(orbit(rng, 5.0, 20, 360 * rng.uniform()), (0.0, -0.2, 0.0)),
                    environment=room(),
                ),
                options(shading="phong"),
                hidden=True,
            )
        )
    return out


def prepare_reflect(scene, opts):
    if scene.environment is None:
        raise ValueError("the exercise needs an environment: a [environment] cube map in the scene file")
    if not all(m.material.global_terms for m in scene.meshes):
        raise ValueError(
            "the exercise needs every mesh reflective or transmissive (material reflectivity or transmission)"
        )
    return scene, opts.with_(shading="phong", shadows=False, color_space="linear", ssaa=1, msaa=0)


EXERCISES.register(
    Exercise(
        name="reflect",
        title="Reflection and refraction with an environment map",
        summary="reflect(-v, n) by hand, Snell's law with total internal reflection, Schlick's Fresnel weight, "
        "and the cube map looked up along both",
        programs=("phong",),
        views=(
            View(
                "colour",
                lambda ctx: shading.shade_phong(ctx.surface),
                excused=lambda ctx: environment_ambiguous_rows(ctx.surface),
            ),
            View(
                "reflected",
                lambda ctx: directions(ctx.surface)[0] * 0.5 + 0.5,
                defines={"LAB_SHOW_REFLECTED": 1},
            ),
            View(
                "refracted",
                lambda ctx: directions(ctx.surface)[1] * 0.5 + 0.5,
                defines={"LAB_SHOW_REFRACTED": 1},
                excused=near_critical,
            ),
            View(
                "fresnel",
                lambda ctx: directions(ctx.surface)[2][:, None],
                defines={"LAB_SHOW_FRESNEL": 1},
                channels=1,
                excused=near_critical,
            ),
        ),
        stages=given_stages()
        + (
            Stage(
                "reflected",
                25,
                VALUES,
                view="reflected",
                tolerance=COLOUR_TOLERANCE,
                what="your mirror direction at every pixel, as r / 2 + 1/2 (LAB_SHOW_REFLECTED defined)",
                hint="TODO 1: r = reflect(-v, n) = 2 (n.v) n - v, v the unit vector towards the eye.",
            ),
            Stage(
                "refracted",
                25,
                VALUES,
                view="refracted",
                tolerance=COLOUR_TOLERANCE,
                what="your refracted direction, as t / 2 + 1/2, 0 under total internal reflection (LAB_SHOW_REFRACTED)",
                hint="TODO 2-3: from inside (n.v < 0) flip n and take eta = ior, else eta = 1/ior; "
                "k = 1 - eta^2 (1 - cos^2); t = -eta v + (eta cos - sqrt(k)) n, and vec3(0) when k < 0.",
            ),
            Stage(
                "fresnel",
                20,
                VALUES,
                view="fresnel",
                tolerance=COLOUR_TOLERANCE,
                what="your Fresnel weight F in frag_color.r (LAB_SHOW_FRESNEL defined)",
                hint="TODO 4: F = F0 + (1 - F0)(1 - cos)^5, F0 = ((ior - 1)/(ior + 1))^2, the cosine on the thinner "
                "side (cos_i entering, sqrt(k) leaving), and F = 1 under total internal reflection.",
            ),
            Stage(
                "colour",
                30,
                VALUES,
                tolerance=COLOUR_TOLERANCE,
                what="the image: the local light and the environment along your r and t, weighted by your F",
                hint="The directions and F are right but the image is not: the given weights are "
                "environment_weights(reflectivity, transmission, F), the transmitted term only where k >= 0.",
            ),
        ),
        mistakes=(
            _mistake(
                "reflect-sign",
                "Your mirror direction points into the surface: reflect(v, n) mirrors the vector towards the eye; "
                "the ray arrives along -v, so r = reflect(-v, n) = 2 (n.v) n - v.",
            ),
            _mistake(
                "eta-not-inverted",
                "Your refraction bends the wrong way: entering glass from air eta = 1/ior (the ratio of the "
                "indices, outside over inside), leaving it (n.v < 0) eta = ior.",
            ),
            _mistake(
                "fresnel-swapped",
                "Your F is the transmitted share, not the reflected one: F grows towards 1 at grazing angles "
                "(Schlick: F0 + (1 - F0)(1 - cos)^5), and F = 1 under total internal reflection.",
            ),
            _mistake(
                "fresnel-thick-side",
                "Leaving the glass, Schlick's cosine is the one on the thinner side: sqrt(k) (the outgoing "
                "angle), not n.v inside.",
            ),
        ),
        scenes=reflect_scenes,
        hidden=reflect_hidden,
        prepare=prepare_reflect,
    )
)
