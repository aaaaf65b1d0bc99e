"""Texture parity per filter: ids and depth first (the raster core), then colour, each test
asserting the figures measured for it, per profile (tests/parity/claims.py). Nearest
filters are exact outside texel (and mip-level) boundaries, which are excused; the exact
profile does not model a driver's level-of-detail approximation (the specification allows
ρ anywhere between the larger and the sum of the footprint's components), so under it the
mipmapped filters are held to the differences measured, not to the driver profiles' ones."""

import dataclasses

import numpy as np
import pytest

from shaderlab import derived, reference, shapes
from shaderlab.data import BUNNY
from shaderlab.reference.render import texture_coordinates
from shaderlab.registry import TEXTURE_FILTERS, WRAP_MODES
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene, Texture

from ..conftest import assert_parity
from .claims import claim_for, table

TEXEL_EPSILON = 1e-3  # texels: where u·W is this close to an integer, rounding may pick either texel
LEVEL_EPSILON = 1 / 64  # where λ is this close to a level switch, either level is legitimate


def uv_grid(size=256, cells=8):
    """A checkerboard whose cells also carry their u and v in the green and blue channels."""
    y, x = np.mgrid[0:size, 0:size]
    check = (x * cells // size + y * cells // size) % 2
    return np.stack(
        [check * 200 + 30, x * 255 // (size - 1), y * 255 // (size - 1), np.full_like(x, 255)], axis=-1
    ).astype(np.uint8)


IMAGE = uv_grid()


def plane_scene(texture, shading_material=None):
    p = np.array([[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]], float)
    uv = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    m = Mesh(
        positions=p,
        faces=[[0, 1, 2], [0, 2, 3]],
        uvs=uv,
        material=shading_material or Material(color=(1, 1, 1), texture=texture),
    )
    return Scene(
        meshes=(m,), camera=Camera.look_at(eye=(0, 0.35, 2.6), target=(0, 0, -0.5), fov_y=50.0, aspect=256 / 192)
    )


def bunny_scene(texture):
    bunny = Mesh.load(BUNNY)
    m = bunny.with_(uvs=shapes.spherical_uvs(bunny.positions), material=Material(color=(1, 1, 1), texture=texture))
    return Scene(meshes=(m,), camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0), aspect=256 / 192))


def boundary_mask(scene, options, texture):
    """Pixels whose nearest texel (or nearest mip level) a rounding difference could change."""
    uv, lod = texture_coordinates(scene, options)
    level = np.zeros(lod.shape, int)
    near_switch = np.zeros(lod.shape, bool)
    if texture.filter == "nearest_mipmap":
        last = len(derived.texture_levels(texture)) - 1
        with np.errstate(invalid="ignore"):
            level = np.where(lod > 0.5, np.clip(np.ceil(lod + 0.5) - 1, 0, last), 0).astype(int)
            near_switch = np.abs(lod - 0.5 - np.round(lod - 0.5)) < LEVEL_EPSILON
    w, h = texture.size
    scale = np.stack([w / 2.0**level, h / 2.0**level], axis=-1)
    x = uv * np.floor(scale)
    with np.errstate(invalid="ignore"):
        near_edge = (np.abs(x - np.round(x)) < TEXEL_EPSILON).any(axis=-1)
    return near_edge | near_switch


# Each row: (max colour difference, % of pixels exactly equal at least, % ambiguous at most),
# measured on llvmpipe and softpipe with their own profiles and under exact (the "exact" row
# is the worse of the two drivers under exact, and holds for any other driver).
FILTERS = {
    "plane": {
        "nearest": table(
            {
                "llvmpipe": (0, 100.0, 0.1),
                "softpipe": (0, 100.0, 0.1),
                "exact/llvmpipe": (0, 100.0, 0.1),
                "exact": (0, 100.0, 0.7),
            }
        ),
        "bilinear": table(
            {
                "llvmpipe": (1, 99.97, 0.05),
                "softpipe": (1, 99.97, 0.05),
                "exact/llvmpipe": (1, 99.59, 0.05),
                "exact": (1, 99.59, 0.6),
            }
        ),
        "bicubic": table(
            {
                "llvmpipe": (1, 99.96, 0.05),
                "softpipe": (1, 99.96, 0.05),
                "exact/llvmpipe": (1, 99.96, 0.05),
                "exact": (1, 99.96, 0.6),
            }
        ),
        "nearest_mipmap": table(
            {
                "llvmpipe": (0, 100.0, 1.35),
                "softpipe": (0, 100.0, 1.1),
                "exact/llvmpipe": (0, 100.0, 1.2),
                "exact": (8, 97.63, 1.75),
            }
        ),
        "trilinear": table(
            {
                "llvmpipe": (1, 99.95, 0.05),
                "softpipe": (1, 99.98, 0.05),
                "exact/llvmpipe": (5, 80.71, 0.05),
                "exact": (21, 80.71, 0.6),
            }
        ),
    },
    "bunny": {
        "nearest": table(
            {
                "llvmpipe": (0, 100.0, 0.35),
                "softpipe": (0, 100.0, 0.35),
                "exact/llvmpipe": (0, 100.0, 0.35),
                "exact": (0, 100.0, 2.35),
            }
        ),
        "bilinear": table(
            {
                "llvmpipe": (0, 100.0, 0.25),
                "softpipe": (1, 99.99, 0.25),
                "exact/llvmpipe": (1, 99.74, 0.25),
                "exact": (1, 99.74, 2.3),
            }
        ),
        "bicubic": table(
            {
                "llvmpipe": (0, 100.0, 0.25),
                "softpipe": (1, 99.99, 0.25),
                "exact/llvmpipe": (1, 99.99, 0.25),
                "exact": (1, 99.99, 2.3),
            }
        ),
        "nearest_mipmap": table(
            {
                "llvmpipe": (0, 100.0, 1.0),
                "softpipe": (0, 100.0, 0.9),
                "exact/llvmpipe": (0, 100.0, 0.95),
                "exact": (4, 99.46, 2.85),
            }
        ),
        "trilinear": table(
            {
                "llvmpipe": (1, 99.99, 0.25),
                "softpipe": (0, 100.0, 0.25),
                "exact/llvmpipe": (4, 95.63, 0.25),
                "exact": (19, 95.63, 2.3),
            }
        ),
    },
}
"""256×192, unlit. Under exact the mipmapped filters differ most: the reference's λ is
½·log2 ρ², llvmpipe's a piecewise-linear log2 and softpipe's a max-of-components ρ; the
nearest-mipmap switch and the trilinear blend follow them (up to 21 units on softpipe's
grazing plane)."""

WRAPS = {
    "nearest": table(
        {
            "llvmpipe": (0, 100.0, 2.25),
            "softpipe": (0, 100.0, 2.25),
            "exact/llvmpipe": (0, 100.0, 2.25),
            "exact": (0, 100.0, 2.25),
        }
    ),
    "bilinear": table(
        {
            "llvmpipe": (1, 96.8, 0.6),
            "softpipe": (0, 100.0, 0.6),
            "exact/llvmpipe": (1, 95.85, 0.6),
            "exact": (1, 95.85, 0.6),
        }
    ),
    "bicubic": table(
        {
            "llvmpipe": (1, 99.56, 0.6),
            "softpipe": (1, 99.28, 0.6),
            "exact/llvmpipe": (1, 99.56, 0.6),
            "exact": (1, 99.56, 0.6),
        }
    ),
}
"""160×160, a 64² texture over uv in [-1.3, 2.2] × [-0.7, 1.6], the worst of repeat, mirror, clamp."""

LOD = table(
    {
        "llvmpipe": (1, 99.95, 0.05),
        "softpipe": (1, 99.76, 0.05),
        "exact/llvmpipe": (4, 71.64, 0.05),
        "exact": (17, 71.64, 0.6),
    }
)
"""The trilinear plane with lod_bias 1.5 and −0.75 and with min_lod 1, max_lod 2.5, the worst of the three."""

TEXTURED = {
    "flat": table(
        {
            "llvmpipe": (1, 99.98, 0.65),
            "softpipe": (1, 99.98, 0.65),
            "exact/llvmpipe": (3, 86.7, 0.65),
            "exact": (22, 86.7, 5.2),
        }
    ),
    "gouraud": table(
        {
            "llvmpipe": (1, 99.98, 0.65),
            "softpipe": (1, 99.99, 0.65),
            "exact/llvmpipe": (3, 87.01, 0.65),
            "exact": (22, 87.01, 5.2),
        }
    ),
    "phong": table(
        {
            "llvmpipe": (2, 99.96, 0.65),
            "softpipe": (1, 99.98, 0.65),
            "exact/llvmpipe": (8, 67.75, 0.65),
            "exact": (22, 67.75, 5.2),
        }
    ),
}
"""A trilinear-textured icosphere at 192², a bilinear normal map under Phong."""

NORMAL_MAPPED = table(
    {
        "llvmpipe": (1, 99.98, 0.65),
        "softpipe": (0, 100.0, 0.65),
        "exact/llvmpipe": (7, 74.83, 0.65),
        "exact": (7, 74.83, 5.2),
    }
)


@pytest.mark.parametrize("filter", TEXTURE_FILTERS.names())
@pytest.mark.parametrize("scene_name", ["plane", "bunny"])
def test_filter_parity(renderer, profile, scene_name, filter):
    texture = Texture(image=IMAGE, filter=filter, wrap="repeat")
    scene = (plane_scene if scene_name == "plane" else bunny_scene)(texture)
    options = RenderOptions(width=256, height=192, shading="unlit", profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    if filter.startswith("nearest"):  # exact outside texel boundaries: fold those into the ambiguous mask
        ref = dataclasses.replace(ref, ambiguous=ref.ambiguous | boundary_mask(scene, options, texture))
    assert_parity(
        gpu,
        ref,
        f"texture_{scene_name}_{filter}_{profile.name}",
        claim_for(FILTERS[scene_name][filter], renderer, profile),
    )


@pytest.mark.parametrize("wrap", WRAP_MODES.names())
@pytest.mark.parametrize("filter", ["nearest", "bilinear", "bicubic"])
def test_wrap_modes(renderer, profile, wrap, filter):
    texture = Texture(image=IMAGE[::4, ::4], filter=filter, wrap=wrap)  # 64x64
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float) * 0.9
    uv = np.array([[-1.3, -0.7], [2.2, -0.7], [2.2, 1.6], [-1.3, 1.6]])
    scene = Scene(
        meshes=(
            Mesh(
                positions=p, faces=[[0, 1, 2], [0, 2, 3]], uvs=uv, material=Material(color=(1, 1, 1), texture=texture)
            ),
        )
    )
    options = RenderOptions(width=160, height=160, shading="unlit", profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    if filter.startswith("nearest"):
        ref = dataclasses.replace(ref, ambiguous=ref.ambiguous | boundary_mask(scene, options, texture))
    assert_parity(gpu, ref, f"wrap_{wrap}_{filter}_{profile.name}", claim_for(WRAPS[filter], renderer, profile))


@pytest.mark.parametrize("size", [(512, 512), (300, 200)])
def test_mip_pyramid_read_back_from_the_gpu(renderer, size):
    image = np.random.default_rng(1).integers(0, 256, (size[1], size[0], 4), dtype=np.uint8)
    texture = Texture(image=image, filter="trilinear")
    levels = derived.texture_levels(texture)
    with renderer.ctx:
        gl_texture = renderer.textures.get(texture)
        for k, level in enumerate(levels):
            h, w = level.shape[:2]
            data = np.frombuffer(gl_texture.read(level=k), np.uint8).reshape(h, w, 4)
            assert np.array_equal(data, level), f"level {k} ({w}x{h}) differs"
    print(f"{size}: {len(levels)} levels equal; storage overhead {derived.storage_overhead(levels):.4f}")


def test_lod_bias_and_range(renderer, profile):
    for change in ({"lod_bias": 1.5}, {"lod_bias": -0.75}, {"min_lod": 1.0, "max_lod": 2.5}):
        texture = Texture(image=IMAGE, filter="trilinear", **change)
        scene = plane_scene(texture)
        options = RenderOptions(width=256, height=192, shading="unlit", profile=profile)
        assert_parity(
            renderer.render(scene, options),
            reference.render(scene, options),
            f"lod_{'_'.join(change)}_{profile.name}",
            claim_for(LOD, renderer, profile),
        )


def _bumps(size=128):
    """A tangent-space normal map of a grid of round bumps."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size * 8 * np.pi
    gx, gy = 0.6 * np.cos(x) * np.sin(y), 0.6 * np.sin(x) * np.cos(y)
    n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.concatenate([np.rint((n + 1) / 2 * 255), np.full((size, size, 1), 255)], axis=-1).astype(np.uint8)


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_textured_and_normal_mapped_shading(renderer, profile, mode):
    from shaderlab import shapes

    p, f = shapes.icosphere(4)
    color = Texture(image=IMAGE, filter="trilinear")
    normal_map = Texture(image=_bumps(), filter="bilinear") if mode == "phong" else None
    mesh = Mesh(
        positions=p,
        faces=f,
        uvs=shapes.spherical_uvs(p),
        material=Material(color=(1, 1, 1), texture=color, normal_map=normal_map, ks=0.5, shininess=32),
    )
    scene = Scene(
        meshes=(mesh,),
        lights=(PointLight(position=(3, 2, 4)), DirectionalLight(direction=(-1, -0.2, -1), intensity=0.4)),
        camera=Camera.look_at(eye=(0.2, 0.5, 3.0), fov_y=45.0),
    )
    options = RenderOptions(width=192, height=192, shading=mode, profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert_parity(gpu, ref, f"textured_{mode}_{profile.name}", claim_for(TEXTURED[mode], renderer, profile))


def test_normal_mapped_phong_passes_the_phong_bound(renderer, profile):
    from shaderlab import shapes

    p, f = shapes.icosphere(4)
    mesh = Mesh(
        positions=p,
        faces=f,
        uvs=shapes.spherical_uvs(p),
        material=Material(
            color=(0.8, 0.6, 0.4), normal_map=Texture(image=_bumps(), filter="bilinear"), ks=0.5, shininess=32
        ),
    )
    scene = Scene(
        meshes=(mesh,), lights=(PointLight(position=(3, 2, 4)),), camera=Camera.look_at(eye=(0.2, 0.5, 3.0), fov_y=45.0)
    )
    options = RenderOptions(width=192, height=192, shading="phong", profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    flat = reference.render(
        Scene(
            meshes=(mesh.with_(material=Material(color=(0.8, 0.6, 0.4), ks=0.5, shininess=32)),),
            lights=scene.lights,
            camera=scene.camera,
        ),
        options,
    )
    assert np.abs(flat.color.astype(int) - ref.color.astype(int)).max() > 40  # the map does perturb
    assert_parity(gpu, ref, f"normal_mapped_phong_{profile.name}", claim_for(NORMAL_MAPPED, renderer, profile))
