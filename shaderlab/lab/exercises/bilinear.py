"""Exercise "bilinear": nearest and bilinear texture filtering written by hand with
texelFetch, on magnified textures with every wrap mode."""

from __future__ import annotations

import numpy as np

from shaderlab import shapes, transforms
from shaderlab.derived import texture_levels
from shaderlab.lab.exercises.common import COLOUR_TOLERANCE, camera, given_stages, options, orbit
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference.render import texture_lookups
from shaderlab.reference.texture import wrap_index
from shaderlab.scene import Material, Mesh, Scene, Texture

EDGE_MARGIN = 2e-3
"""Nearest sampling is compared only where the sample point is more than this many texels
from a texel boundary: float32 interpolation of uv may put it on either side there."""


def palette_texture(wrap: str, seed: int = 7, size=(8, 6)) -> Texture:
    """A small texture of distinct colours (W × H texels), so that every texel, its place
    and its neighbours can be told apart when magnified."""
    w, h = size
    image = np.random.default_rng(seed).integers(20, 256, (h, w, 3)).astype(np.uint8)
    return Texture(image=image, filter="nearest", wrap=wrap, name=f"palette {w}x{h}")


def quad(material, uv_lo, uv_hi, model=None, name="quad") -> Mesh:
    """A 2×2 square in the z = 0 plane facing +z, uvs from uv_lo (bottom left) to uv_hi."""
    p, f = shapes.grid(2, 2, 2.0)
    t = (p[:, :2] + 1.0) / 2.0
    uv = np.asarray(uv_lo) + t * (np.asarray(uv_hi) - np.asarray(uv_lo))
    return Mesh(p, f, uvs=uv, material=material, model=np.eye(4) if model is None else model, name=name)


def textured_cube(material, uv_lo, uv_hi, model) -> Mesh:
    """A cube whose every face carries uvs from uv_lo to uv_hi."""
    p, f = shapes.cube(1.4)
    corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1]] * 6, float)
    uv = np.asarray(uv_lo) + corners * (np.asarray(uv_hi) - np.asarray(uv_lo))
    return Mesh(p, f, uvs=uv, material=material, model=model, name="cube")


def with_filter(scene: Scene, filter: str) -> Scene:
    meshes = tuple(
        m.with_(
            material=m.material.__class__(**{**m.material.__dict__, "texture": m.material.texture.with_(filter=filter)})
        )
        if m.material.texture is not None
        else m
        for m in scene.meshes
    )
    return Scene(meshes=meshes, lights=scene.lights, camera=scene.camera)


def bilinear(level: np.ndarray, u, v, wrap: str, mistake: str | None = None) -> np.ndarray:
    """texture.sample_bilinear with float weights, step by step as the exercise writes it,
    with `mistake`."""
    h, w = level.shape[:2]
    if mistake == "v-flipped":
        v = 1.0 - v
    offset = 0.0 if mistake == "centre-offset" else 0.5
    x, y = u * w - offset, v * h - offset
    base = np.trunc if mistake == "truncation" else np.floor
    i, j = base(x).astype(np.int64), base(y).astype(np.int64)
    a, b = (x - i)[:, None], (y - j)[:, None]
    if mistake == "weights-swapped":
        a, b = 1.0 - a, 1.0 - b
    elif mistake == "no-interpolation":
        a, b = np.round(a), np.round(b)
    if mistake == "wrap-ignored":
        wrap = "repeat"

    def texel(di, dj):
        return level[wrap_index(j + dj, h, wrap), wrap_index(i + di, w, wrap)].astype(np.float64) / 255.0

    bottom = texel(0, 0) + a * (texel(1, 0) - texel(0, 0))
    top = texel(0, 1) + a * (texel(1, 1) - texel(0, 1))
    return bottom + b * (top - bottom)


def nearest(level: np.ndarray, u, v, wrap: str, mistake: str | None = None) -> np.ndarray:
    h, w = level.shape[:2]
    rounding = np.round if mistake == "nearest-round" else np.floor
    i, j = rounding(u * w).astype(np.int64), rounding(v * h).astype(np.int64)
    return level[wrap_index(j, h, wrap), wrap_index(i, w, wrap)].astype(np.float64) / 255.0


def filtered(s, sampler, mistake=None) -> np.ndarray:
    """The unlit colour C · texel at the pixels of Surface s, each mesh's texture sampled
    with `sampler` (bilinear or nearest above)."""
    which, uv, _ = texture_lookups(s, "texture")
    texel = np.ones((len(s), 4))
    for k in np.unique(which[which >= 0]):
        sel = which == k
        texture = s.scene.meshes[k].material.texture
        texel[sel] = sampler(texture_levels(texture)[0], uv[sel, 0], uv[sel, 1], texture.wrap, mistake)
    return s.material["color"] * texel[:, :3]


def near_texel_edge(ctx) -> np.ndarray:
    which, uv, _ = texture_lookups(ctx.surface, "texture")
    out = np.zeros(len(ctx.surface), bool)
    for k in np.unique(which[which >= 0]):
        sel = which == k
        w, h = ctx.scene.meshes[k].material.texture.size
        xy = uv[sel] * (w, h)
        out[sel] = (np.abs(xy - np.round(xy)) < EDGE_MARGIN).any(axis=1)
    return out


NEAREST_MISTAKES = ("nearest-round",)


def _mistake(name: str, hint: str) -> Mistake:
    def shade(ctx):
        if (ctx.view.name == "nearest") != (name in NEAREST_MISTAKES):
            return None
        return filtered(ctx.surface, nearest if name in NEAREST_MISTAKES else bilinear, name)

    return Mistake(name, hint, shade=shade)


def bilinear_scenes() -> list:
    def unlit(color, texture: Texture) -> Material:
        return Material(color=color, texture=texture, ka=0.0, kd=0.0, ks=0.0)

    return [
        LabScene(
            "a magnified 8x6 texture, uvs from -0.25 to 1.25, repeated",
            Scene(
                meshes=(
                    quad(
                        unlit((1, 1, 1), palette_texture("repeat")),
                        (-0.25, -0.25),
                        (1.25, 1.25),
                        transforms.rotate_z(8),
                    ),
                ),
                camera=camera((0.0, 0.0, 3.3)),
            ),
            options(shading="unlit"),
        ),
        LabScene(
            "a plane tilted away, uvs from -1 to 2, mirrored repeat",
            Scene(
                meshes=(
                    quad(
                        unlit((0.9, 1.0, 0.8), palette_texture("mirror", seed=11)),
                        (-1.0, -1.0),
                        (2.0, 2.0),
                        transforms.rotate_x(-55),
                    ),
                ),
                camera=camera((0.0, 0.6, 2.6), (0.0, 0.1, 0.0)),
            ),
            options(shading="unlit"),
        ),
        LabScene(
            "a cube, uvs from -0.5 to 1.5 on every face, clamped to the edge",
            Scene(
                meshes=(
                    textured_cube(
                        unlit((1, 1, 1), palette_texture("clamp", 3, (5, 7))),
                        (-0.5, -0.5),
                        (1.5, 1.5),
                        transforms.rotate((1, 1, 0), 35),
                    ),
                ),
                camera=camera((0.0, 0.0, 4.0)),
            ),
            options(shading="unlit"),
        ),
    ]


def bilinear_hidden(rng) -> list:
    out = []
    for k, wrap in enumerate(("repeat", "mirror", "clamp")):
        size = tuple(int(n) for n in rng.integers(3, 12, 2))
        texture = palette_texture(wrap, int(rng.integers(1000)), size)
        lo = rng.uniform(-1.0, 0.2, 2)
        mesh = quad(
            Material(color=(1, 1, 1), texture=texture),
            tuple(lo),
            tuple(lo + rng.uniform(1.0, 2.5, 2)),
            transforms.compose(transforms.rotate_z(rng.uniform(-30, 30)), transforms.rotate_x(rng.uniform(-50, 0))),
        )
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(meshes=(mesh,), camera=camera(orbit(rng, 3.0, 10, 0, jitter=20))),
                options(shading="unlit"),
                hidden=True,
            )
        )
    return out


def prepare_textured(filter: str):
    def prepare(scene, opts):
        if not any(m.material.texture is not None for m in scene.meshes):
            raise ValueError("the exercise needs a mesh with a colour texture (material.texture)")
        return with_filter(scene, filter), opts.with_(shading="unlit", ssaa=1, msaa=0)

    return prepare


EXERCISES.register(
    Exercise(
        name="bilinear",
        title="Texture mapping: nearest and bilinear filtering with texelFetch",
        summary="find the texel under uv, then blend the four nearest texel centres",
        programs=("unlit",),
        views=(
            View("bilinear", lambda ctx: filtered(ctx.exact, bilinear)),
            View(
                "nearest", lambda ctx: filtered(ctx.exact, nearest), defines={"LAB_NEAREST": 1}, excused=near_texel_edge
            ),
        ),
        stages=given_stages()
        + (
            Stage(
                "nearest",
                30,
                VALUES,
                view="nearest",
                tolerance=1,
                what="sample_nearest: the texel under each pixel's uv (LAB_NEAREST defined)",
                hint="TODO 1, sample_nearest: texel (i, j) = floor(uv * size) covers uv; wrap both indices, then "
                "texelFetch.",
            ),
            Stage(
                "bilinear",
                70,
                VALUES,
                view="bilinear",
                tolerance=COLOUR_TOLERANCE,
                what="sample_bilinear: the four texels around uv, blended",
                hint="TODO 2-5, sample_bilinear: xy = uv * size - 0.5 measures from texel centres; the four texels "
                "are floor(xy) + (0 or 1) (wrapped); blend along x with the weight fract(xy).x, then along y.",
            ),
        ),
        mistakes=(
            _mistake(
                "nearest-round",
                "Your nearest texel is off by half a texel: texel i covers [i, i + 1) in texel "
                "units, so i = floor(u * width), not round().",
            ),
            _mistake(
                "centre-offset",
                "Your bilinear image is shifted by half a texel: texel centres are at i + 0.5, so "
                "measure from them, xy = uv * size - 0.5.",
            ),
            _mistake(
                "truncation",
                "Where uv * size - 0.5 is negative your texels are wrong: int() and ivec2() round "
                "towards zero; use floor() for the lower-left texel.",
            ),
            _mistake(
                "weights-swapped",
                "Your blend weights are the wrong way round: the right (upper) texel's weight is "
                "how far xy is past the left (lower) one, f = xy - floor(xy), and "
                "mix(left, right, f.x).",
            ),
            _mistake(
                "no-interpolation",
                "Your bilinear filter does not blend: its weights are 0 or 1, so it picks a "
                "texel. The weights are the fractions f = xy - floor(xy).",
            ),
            _mistake(
                "v-flipped",
                "Your texture is upside down: v = 0 is the BOTTOM row of texels (texel row 0), as "
                "texelFetch counts them; do not flip v.",
            ),
            _mistake(
                "wrap-ignored",
                "Your bilinear filter ignores the wrap mode outside [0, 1]: pass color_texture_wrap on to wrap_index.",
            ),
        ),
        scenes=bilinear_scenes,
        hidden=bilinear_hidden,
        prepare=prepare_textured("nearest"),
    )
)
