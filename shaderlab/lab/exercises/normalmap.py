"""Exercise "normalmap": normal mapping in tangent space, the tangent frame built per pixel."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from shaderlab import transforms
from shaderlab.derived import mesh_tangents
from shaderlab.lab.exercises.common import (
    COLOUR_TOLERANCE,
    camera,
    floor,
    given_stages,
    grazing_light,
    options,
    orbit,
    phong_shade,
    random_color,
    sphere,
)
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.reference.render import sample_textures
from shaderlab.reference.shading import normalize
from shaderlab.scene import DirectionalLight, Material, PointLight, Scene, Texture
from shaderlab.shapes import spherical_uvs


def height_normal_map(height: np.ndarray, strength: float, name: str) -> Texture:
    """A tangent-space normal map of a height field (rows: v from the top of the picture,
    columns: u): m = normalize(−s·∂h/∂u, −s·∂h/∂v, 1), stored as (m + 1) / 2."""
    h = np.asarray(height, float)[::-1]  # row 0 at v = 0
    dv, du = np.gradient(h, 1.0 / h.shape[0], 1.0 / h.shape[1])
    m = normalize(np.stack([-strength * du, -strength * dv, np.ones_like(h)], axis=-1))
    return Texture(image=((m + 1) / 2)[::-1], filter="bilinear", wrap="repeat", name=name)


def ridges(size: int = 64) -> Texture:
    """Ridges across u only: m.y = 0 everywhere, so the bitangent plays no part."""
    u = (np.arange(size) + 0.5) / size
    return height_normal_map(np.tile(np.sin(2 * np.pi * 3 * u), (size, 1)), 0.08, "ridges")


def bumps(size: int = 64) -> Texture:
    """Round bumps on a diagonal slope: every direction of the tangent plane in use."""
    u, v = np.meshgrid((np.arange(size) + 0.5) / size, 1 - (np.arange(size) + 0.5) / size)
    h = 0.15 * u + 0.1 * v
    for cu, cv in ((0.3, 0.7), (0.72, 0.35), (0.75, 0.8)):
        h = h + 0.12 * np.exp(-((u - cu) ** 2 + (v - cv) ** 2) / 0.012)
    return height_normal_map(h, 0.9, "bumps")


def model_tangents(s) -> np.ndarray:
    """Every scene vertex's tangent (xyz, w) in model space: what the attribute holds."""
    return np.concatenate([mesh_tangents(m).astype(np.float64) for m in s.scene.meshes])


def frame(s, mistake: str | None = None):
    """The tangent frame (T, B) at each pixel of Surface s, with `mistake`."""
    tangent = s.interpolate(model_tangents(s) if mistake == "tangent-space" else s.world.tangents)
    t, w, n = normalize(tangent[:, :3]), tangent[:, 3:4], s.normal
    if mistake == "handedness":
        w = np.ones_like(w)
    b = w * (np.cross(t, n) if mistake == "bitangent-order" else np.cross(n, t))
    return t, b


def perturbed(s, mistake: str | None = None) -> np.ndarray:
    """texture.perturbed_normal, as the exercise writes it, with `mistake`."""
    t, b = frame(s, mistake)
    n = s.normal
    texel = sample_textures(s, "normal_map")[:, :3]
    m = texel if mistake == "no-remap" else 2.0 * texel - 1.0
    if mistake == "tbn-transposed":
        out = np.column_stack([(t * m).sum(1), (b * m).sum(1), (n * m).sum(1)])
    elif mistake == "swapped-tb":
        out = m[:, :1] * b + m[:, 1:2] * t + m[:, 2:3] * n
    else:
        out = m[:, :1] * t + m[:, 1:2] * b + m[:, 2:3] * n
    return out if mistake == "unnormalised" else normalize(out)


def _mistake(name: str, hint: str) -> Mistake:
    def shade(ctx):
        s = ctx.surface
        if ctx.view.name == "bitangent":
            return frame(s, name)[1] * 0.5 + 0.5
        normal = perturbed(s, name)
        if ctx.view.name == "normal":
            return normal * 0.5 + 0.5
        return phong_shade(s, normal=normal, color=s.material["color"] * s.texel[:, :3])

    return Mistake(name, hint, shade=shade)


def normalmap_scenes() -> list:
    stone = Material(color=(0.75, 0.72, 0.68), ka=0.15, kd=0.75, ks=0.35, shininess=24.0)
    ball = sphere(stone, subdivisions=1)  # coarse: v_normal is up to 5% short, so B needs the normalised n
    ball = ball.with_(
        uvs=spherical_uvs(ball.positions) * (2.0, 1.0),
        material=replace(stone, normal_map=bumps(), color=(0.5, 0.7, 0.9)),
    )
    mirrored = floor(replace(stone, normal_map=bumps()), size=4.0, y=-0.6, uv_scale=(-1.5, 1.5))
    return [
        LabScene(
            "a ridged floor, turned, under a point light",
            Scene(
                meshes=(
                    floor(replace(stone, normal_map=ridges()), size=4.0, y=-0.6, uv_scale=1.5).with_(
                        model=transforms.compose(
                            transforms.rotate_y(35), transforms.translate(0, -0.6, 0), transforms.rotate_x(-90)
                        )
                    ),
                ),
                lights=(PointLight((1.5, 1.2, 1.0)), grazing_light(150.0, intensity=0.6)),
                camera=camera((0.0, 2.0, 3.2), (0.0, -0.6, 0.0)),
            ),
            options(shading="phong"),
        ),
        LabScene(
            "a coarse bumpy sphere, uvs from longitude and latitude",
            Scene(
                meshes=(ball,),
                lights=(PointLight((2.5, 2.0, 3.0)), DirectionalLight((0.5, 0.2, -1.0), intensity=0.4)),
                camera=camera((0.0, 0.5, 3.6)),
            ),
            options(shading="phong"),
        ),
        LabScene(
            "a floor whose uvs are mirrored: a left-handed tangent frame (w = -1)",
            Scene(
                meshes=(mirrored,),
                lights=(PointLight((-1.0, 1.0, 1.2)),),
                camera=camera((0.3, 1.8, 3.0), (0.0, -0.6, 0.0)),
            ),
            options(shading="phong"),
        ),
    ]


def normalmap_hidden(rng) -> list:
    out = []
    for k in range(3):
        material = Material(color=random_color(rng, 0.5), ks=rng.uniform(0.2, 0.6), normal_map=bumps())
        scale = float(rng.uniform(1, 3))
        mesh = floor(material, size=4.0, y=-0.6, uv_scale=(-scale if k == 1 else scale, scale))
        mesh = mesh.with_(model=transforms.rotate_y(rng.uniform(0, 360)) @ mesh.model)
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(
                    meshes=(mesh,),
                    lights=(
                        PointLight(orbit(rng, 2.0, 45, 360 * rng.uniform(), jitter=0)),
                        grazing_light(360 * rng.uniform(), intensity=0.5),
                    ),
                    camera=camera(orbit(rng, 3.5, 40, 360 * rng.uniform()), (0.0, -0.6, 0.0)),
                ),
                options(shading="phong"),
                hidden=True,
            )
        )
    return out


def prepare_normal_map(scene, opts):
    if not any(m.material.normal_map is not None for m in scene.meshes):
        raise ValueError("the exercise needs a mesh with a normal map (material.normal_map)")
    return scene, opts.with_(shading="phong", shadows=False, color_space="linear", ssaa=1, msaa=0)


EXERCISES.register(
    Exercise(
        name="normalmap",
        title="Normal mapping in tangent space",
        summary="build the tangent frame T, B, n and take the map's tangent-space normal to world space",
        programs=("phong",),
        views=(
            View("colour", lambda ctx: shading.shade_phong(ctx.surface)),
            View("bitangent", lambda ctx: frame(ctx.surface)[1] * 0.5 + 0.5, defines={"LAB_SHOW_BITANGENT": 1}),
            View("normal", lambda ctx: ctx.surface.shading_normal * 0.5 + 0.5, defines={"LAB_SHOW_NORMAL": 1}),
        ),
        stages=given_stages()
        + (
            Stage(
                "bitangent",
                25,
                VALUES,
                view="bitangent",
                tolerance=COLOUR_TOLERANCE,
                what="your B at every pixel, as B / 2 + 1/2 (LAB_SHOW_BITANGENT defined)",
                hint="TODO 1-2: the tangent in world space is mat3(model) * tangent.xyz (it lies in the surface, like "
                "an edge), and B = tangent.w * cross(n, T).",
            ),
            Stage(
                "normal",
                45,
                VALUES,
                view="normal",
                tolerance=COLOUR_TOLERANCE,
                what="your shading normal at every pixel, as n / 2 + 1/2 (LAB_SHOW_NORMAL defined)",
                hint="TODO 3-4: m = 2 * texel - 1, and the world normal normalize(m.x T + m.y B + m.z n) = "
                "normalize(tbn * m) with tbn = mat3(T, B, n).",
            ),
            Stage(
                "colour",
                30,
                VALUES,
                tolerance=COLOUR_TOLERANCE,
                what="the image lit with your shading normal",
                hint="The normal is right but the image is not: light with the perturbed normal, "
                "phong_lighting(v_world, shading_normal, C).",
            ),
        ),
        mistakes=(
            _mistake(
                "tangent-space",
                "Your tangent is still in model space: it turns with the surface, "
                "mat3(model) * tangent.xyz (keep tangent.w).",
            ),
            _mistake(
                "handedness",
                "Your frame is wrong where the uvs are mirrored (tangent.w = -1): B = tangent.w * cross(n, T).",
            ),
            _mistake(
                "bitangent-order",
                "Your bitangent points the wrong way: B = cross(n, T) (times tangent.w), not "
                "cross(T, n): T, B, n must be right-handed.",
            ),
            _mistake("no-remap", "The map stores (m + 1) / 2 to fit [0, 1]: take m = 2 * texel - 1 before using it."),
            _mistake(
                "swapped-tb",
                "Your normal uses m.x along B and m.y along T: m.x goes with T (along u), m.y with B (along v).",
            ),
            _mistake(
                "tbn-transposed",
                "Your normal matches transpose(tbn) * m, which takes world vectors into "
                "tangent space: tbn = mat3(T, B, n) itself takes m from tangent to world space.",
            ),
            _mistake("unnormalised", "Your shading normal is not unit length: normalize(tbn * m)."),
        ),
        scenes=normalmap_scenes,
        hidden=normalmap_hidden,
        prepare=prepare_normal_map,
    )
)
