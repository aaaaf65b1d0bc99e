"""Exercise "mipmap": the level of detail from screen-space derivatives, and trilinear
blending between the two mip levels around it."""

from __future__ import annotations

import numpy as np

from shaderlab import transforms
from shaderlab.data import BRICK
from shaderlab.derived import texture_levels
from shaderlab.lab.exercises.bilinear import prepare_textured, quad
from shaderlab.lab.exercises.common import camera, floor, given_stages, options, orbit, random_color
from shaderlab.lab.model import EXERCISES, VALUES, Exercise, LabScene, Mistake, Stage, View
from shaderlab.reference import shading
from shaderlab.reference.render import uv_derivatives
from shaderlab.reference.texture import sample_bilinear
from shaderlab.scene import Material, Scene, Texture

LOD_SCALE, LOD_LOW = 16.0, -4.0
"""The level view writes (clamp(λ, -4, 12) + 4) / 16 as a colour: one unorm8 unit is 1/16
of a level, and λ below 0 (a magnified texture) is seen too."""

LOD_TOLERANCE = 2
"""λ may differ by 2/255 · 16 = 0.125 of a level: a student's log2 and derivatives in
float32 against the reference's float64 differ by far less; the smallest listed mistake
(the size of level 1 instead of level 0) moves λ by a whole level."""

TRILINEAR_TOLERANCE = 4
"""The policy's trilinear bound (registry.TEXTURE_FILTERS): the sampler filters each
level in 8-bit fixed point on llvmpipe, the reference in float."""

LOD_MISTAKES = ("level-1-size", "size-swapped", "no-size", "log2-rho2", "min-axis")
BLEND_MISTAKES = ("blend-reversed", "no-blend")


def brick(wrap: str = "repeat", size=(512, 256)) -> Texture:
    """The brick picture's lower part, `size` texels: 512 × 256 so that width and height
    differ, 300 × 200 so that they are not powers of two either (levels 150 × 100, 75 × 50,
    37 × 25, ...: a level's size is not level 0's over 2^k)."""
    w, h = size
    image = Texture.load(BRICK).image[256 : 256 + h, :w]
    return Texture(image=image, filter="trilinear", wrap=wrap, name=f"brick {w}x{h}")


def lod(texture: Texture, ddx, ddy, mistake: str | None = None) -> np.ndarray:
    """λ = ½·log2 ρ², ρ the longer side of the footprint in texels (texture.level_of_detail
    with the exact log2), or with `mistake`."""
    w, h = texture.size
    sizes: dict[str | None, tuple[int, int]] = {
        "level-1-size": (max(w >> 1, 1), max(h >> 1, 1)),
        "size-swapped": (h, w),
        "no-size": (1, 1),
    }
    size = sizes.get(mistake, (w, h))
    a, b = ((ddx * size) ** 2).sum(axis=1), ((ddy * size) ** 2).sum(axis=1)
    rho2 = np.minimum(a, b) if mistake == "min-axis" else np.maximum(a, b)
    with np.errstate(divide="ignore"):
        lam = np.log2(rho2) if mistake == "log2-rho2" else 0.5 * np.log2(rho2)
    return np.clip(lam + texture.lod_bias, texture.min_lod, texture.max_lod)


def trilinear(texture: Texture, u, v, lam, mistake: str | None = None) -> np.ndarray:
    """texture.filter_trilinear with float weights, as the exercise writes it, with `mistake`."""
    levels = texture_levels(texture)
    last = len(levels) - 1
    l = np.clip(lam, 0, last)
    lower = np.floor(l).astype(int)
    upper = np.minimum(lower + 1, last)
    f = (l - lower)[:, None]
    out = np.zeros((len(u), 4))
    for k in np.unique(lower):
        sel = lower == k
        a = sample_bilinear(levels[k], u[sel], v[sel], texture.wrap)
        b = sample_bilinear(levels[upper[sel][0]], u[sel], v[sel], texture.wrap)
        if mistake == "no-blend":
            out[sel] = a
        elif mistake == "blend-reversed":
            out[sel] = b + f[sel] * (a - b)
        else:
            out[sel] = a + f[sel] * (b - a)
    return out


def level_view(s, mistake: str | None = None) -> np.ndarray:
    """(clamp(λ, -4, 12) + 4) / 16 at every pixel of Surface s (the colour the level view writes)."""
    which, _, ddx, ddy = uv_derivatives(s, "texture")
    out = np.zeros(len(s))
    for k in np.unique(which[which >= 0]):
        sel = which == k
        out[sel] = lod(s.scene.meshes[k].material.texture, ddx[sel], ddy[sel], mistake)
    return ((np.clip(out, LOD_LOW, LOD_LOW + LOD_SCALE) - LOD_LOW) / LOD_SCALE)[:, None]


def colour_view(s, mistake: str | None = None, fixed_lod: float | None = None) -> np.ndarray:
    """C · the trilinear texel at λ (the pixel's own, or `fixed_lod`) at every pixel of s."""
    which, uv, ddx, ddy = uv_derivatives(s, "texture")
    texel = np.ones((len(s), 4))
    for k in np.unique(which[which >= 0]):
        sel = which == k
        texture = s.scene.meshes[k].material.texture
        if fixed_lod is None:
            lam = lod(texture, ddx[sel], ddy[sel], mistake if mistake in LOD_MISTAKES else None)
        else:
            lam = np.full(int(sel.sum()), float(fixed_lod))
        texel[sel] = trilinear(texture, uv[sel, 0], uv[sel, 1], lam, mistake if mistake in BLEND_MISTAKES else None)
    return s.material["color"] * texel[:, :3]


DEFAULT_FILTER_LOD = 2.4
"""The λ at which the filter is checked alone, where a scene names none."""


def filter_lod(ctx) -> float:
    return float(ctx.case.lab_scene.parameters.get("lod", DEFAULT_FILTER_LOD))


def filter_view(ctx, mistake: str | None = None) -> np.ndarray:
    return colour_view(ctx.exact, mistake, fixed_lod=filter_lod(ctx))


def _mistake(name: str, hint: str) -> Mistake:
    def shade(ctx):
        if ctx.view.name == "level":
            return level_view(ctx.exact, name) if name in LOD_MISTAKES else None
        if ctx.view.name == "filter":
            return filter_view(ctx, name) if name in BLEND_MISTAKES else None
        return colour_view(ctx.exact, name)

    return Mistake(name, hint, shade=shade)


def mipmap_scenes() -> list:
    tan = Material(color=(1.0, 0.85, 0.7), texture=brick())
    return [
        LabScene(
            "a brick floor receding to the horizon",
            Scene(
                meshes=(floor(tan, size=16.0, y=-0.5, uv_scale=40.0),),
                camera=camera((0.0, 0.35, 4.0), (0.0, 0.0, -4.0), near=0.1, far=40.0),
            ),
            options(shading="unlit"),
            parameters={"lod": 1.3},
        ),
        LabScene(
            "a wall seen from the side: footprints long in one direction",
            Scene(
                meshes=(
                    quad(
                        Material(color=(0.8, 0.9, 1.0), texture=brick("mirror", (300, 200))),
                        (0.0, 0.0),
                        (4.0, 3.0),
                        transforms.compose(transforms.rotate_y(-72), transforms.scale(3.0, 1.2, 1.0)),
                    ),
                ),
                camera=camera((0.0, 0.2, 3.5)),
            ),
            options(shading="unlit"),
            parameters={"lod": 3.7},
        ),
        LabScene(
            "a tilted square, magnified in front and minified behind",
            Scene(
                meshes=(
                    quad(
                        Material(color=(1.0, 1.0, 1.0), texture=brick()),
                        (0.0, 0.0),
                        (0.5, 1.5),
                        transforms.compose(transforms.rotate_x(-80), transforms.scale(1.6, 3.0, 1.0)),
                    ),
                ),
                camera=camera((0.0, 0.5, 2.3), (0.0, -0.3, 0.0), near=0.1),
            ),
            options(shading="unlit"),
            parameters={"lod": 12.0},
        ),
    ]


def mipmap_hidden(rng) -> list:
    out = []
    # magnified (lambda < 0), in between, and beyond the last level at the horizon; the
    # filter alone at a lambda below 0, in between and past the last level
    uv_scales, lods = ((0.3, 0.8), (4, 16), (40, 80)), ((-2.0, -0.2), (0.2, 8.8), (9.2, 14.0))
    for k in range(3):
        size = (300, 200) if k == 1 else (512, 256)
        material = Material(color=random_color(rng, 0.6), texture=brick(("repeat", "mirror", "repeat")[k], size))
        mesh = floor(material, size=16.0, y=-0.5, uv_scale=float(rng.uniform(*uv_scales[k])))
        mesh = mesh.with_(model=transforms.rotate_y(rng.uniform(0, 90)) @ mesh.model)
        out.append(
            LabScene(
                f"hidden {k + 1}",
                Scene(
                    meshes=(mesh,),
                    camera=camera(
                        orbit(rng, 3.0, 12, 360 * rng.uniform(), jitter=0), (0.0, -0.3, 0.0), near=0.1, far=40.0
                    ),
                ),
                options(shading="unlit"),
                hidden=True,
                parameters={"lod": float(rng.uniform(*lods[k]))},
            )
        )
    return out


EXERCISES.register(
    Exercise(
        name="mipmap",
        title="Mipmapping: the level of detail from derivatives, and trilinear blending",
        summary="choose the mip level from how many texels a pixel covers, and blend the two levels around it",
        programs=("unlit",),
        views=(
            View("colour", lambda ctx: shading.shade_unlit(ctx.exact)),
            View("level", lambda ctx: level_view(ctx.exact), defines={"LAB_SHOW_LOD": 1}, channels=1),
            View("filter", filter_view, defines={"LAB_CHECK_FILTER": 1}, answers=("lab_lod",)),
        ),
        uniforms=lambda ctx: {"lab_lod": filter_lod(ctx)},
        stages=given_stages()
        + (
            Stage(
                "texture level",
                35,
                VALUES,
                view="level",
                tolerance=LOD_TOLERANCE,
                unit=LOD_SCALE / 255,
                unit_name="levels",
                what="your level of detail lambda at every pixel (LAB_SHOW_LOD defined)",
                hint="TODO 1-4, level_of_detail: lambda = log2(rho) with rho the longer of |dFdx(uv * size)| and "
                "|dFdy(uv * size)|, size = textureSize(color_texture, 0): the footprint in texels of level 0. "
                "With rho squared, lambda = 0.5 * log2(rho^2).",
            ),
            Stage(
                "filter",
                35,
                VALUES,
                view="filter",
                tolerance=TRILINEAR_TOLERANCE,
                what="your filter_trilinear alone, at the grader's lambda (LAB_CHECK_FILTER defined)",
                hint="TODO 5-7, filter_trilinear: clamp lambda to [0, last level], sample the levels floor(lambda) and "
                "floor(lambda) + 1 with textureLod, and mix them by lambda - floor(lambda).",
            ),
            Stage(
                "colour",
                30,
                VALUES,
                tolerance=TRILINEAR_TOLERANCE,
                what="the trilinear colour at your own lambda",
                hint="The level and the filter each pass but not together: filter_trilinear must be given the lambda "
                "of level_of_detail, for the same uv.",
            ),
        ),
        mistakes=(
            _mistake(
                "level-1-size",
                "Your lambda is one level too low: rho must be measured in texels of level 0, "
                "textureSize(color_texture, 0).",
            ),
            _mistake(
                "size-swapped",
                "Your lambda uses the texture's width for v and its height for u: size.x is the "
                "width (along u), size.y the height (along v).",
            ),
            _mistake(
                "no-size",
                "Your lambda measures the footprint in texture coordinates, not in texels: multiply uv "
                "by the texture's size before taking dFdx and dFdy.",
            ),
            _mistake(
                "log2-rho2",
                "Your lambda is twice what it should be: it is log2(rho), and from rho squared "
                "that is 0.5 * log2(rho^2).",
            ),
            _mistake(
                "min-axis",
                "Your lambda takes the shorter side of the footprint: where it is long and thin the "
                "texture aliases. Take the longer one, max(dot(dx, dx), dot(dy, dy)).",
            ),
            _mistake(
                "blend-reversed",
                "Your blend between the levels is reversed: lambda just above a whole number k "
                "should look like level k, mix(level k, level k + 1, lambda - k).",
            ),
            _mistake(
                "no-blend",
                "Your filter does not blend between the two levels, so the level changes show as "
                "bands: mix the lower and upper level by lambda - floor(lambda).",
            ),
        ),
        scenes=mipmap_scenes,
        hidden=mipmap_hidden,
        prepare=prepare_textured("trilinear"),
    )
)
