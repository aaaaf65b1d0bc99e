"""Shading parity per mode: ids and depth (the raster core), then colour outside ambiguous
pixels, each test asserting the figures measured for its mode, per profile (CLAIMS).
Parametrised over every registered shading mode (registry.SHADING_MODES); a mode without
figures of its own is held to the Phong mode's."""

import numpy as np
import pytest

from shaderlab import reference, shapes
from shaderlab import transforms as T
from shaderlab.data import BUNNY
from shaderlab.registry import SHADING_MODES
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene

from ..conftest import assert_parity
from .claims import Claim, claim_for


def _scenes():
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.55), ks=0.4, shininess=24))
    key = PointLight(position=(6, 10, 12), intensity=0.9)
    fill = DirectionalLight(direction=(1, -0.3, -0.6), color=(0.35, 0.45, 0.9), intensity=0.6)
    yield (
        "bunny",
        Scene(meshes=(bunny,), lights=(key, fill), camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0))),
    )
    p, f = shapes.icosphere(3)
    sphere = Mesh(positions=p, faces=f, material=Material(color=(0.3, 0.6, 0.9), ks=0.6, shininess=64))
    yield (
        "icosphere",
        Scene(meshes=(sphere,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.look_at(eye=(0.4, 0.3, 3.2))),
    )
    p, f = shapes.cube(1.2)
    cube = Mesh(
        positions=p,
        faces=f,
        material=Material(color=(0.9, 0.4, 0.3), ks=0.5, shininess=16),
        model=T.compose(T.rotate_y(35), T.rotate_x(25)),
    )
    yield (
        "cube",
        Scene(
            meshes=(cube,),
            lights=(PointLight(position=(3, 2, 5), attenuation=(1, 0.05, 0.01)),),
            camera=Camera.look_at(eye=(0.0, 0.5, 3.5)),
        ),
    )
    rng = np.random.default_rng(4)
    lights = tuple(
        PointLight(
            position=rng.uniform(-5, 5, 3) + [0, 3, 3],
            color=rng.uniform(0.2, 1, 3),
            intensity=0.35,
            attenuation=(1, 0.02, 0.01),
        )
        for _ in range(7)
    )
    lights += (DirectionalLight(direction=(0, -1, -0.2), intensity=0.3),)
    p, f = shapes.icosphere(3, 0.6)
    meshes = (
        Mesh(
            positions=p,
            faces=f,
            material=Material(color=(0.8, 0.8, 0.8), ks=0.5, shininess=40),
            model=T.translate(-0.7, 0, 0),
        ),
        bunny.with_(model=T.compose(T.translate(0.7, -0.5, 0), T.scale(0.12))),
    )
    yield "eight_lights", Scene(meshes=meshes, lights=lights, camera=Camera.look_at(eye=(0, 0.4, 3.4)))


SCENES = dict(_scenes())

MATCHED, EXACT_LLVMPIPE, EXACT = 0.5, 0.5, 4.0
"""The ambiguous share (%) of these scenes: measured at most 0.45% with the driver's own
profile or under exact on llvmpipe; 3.8% under exact on softpipe, whose 4 reported
subpixel bits widen the edge band."""


def _claims(color: int, equal: float) -> dict:
    return {
        "llvmpipe": Claim(color, equal, MATCHED),
        "softpipe": Claim(color, equal, MATCHED),
        "exact/llvmpipe": Claim(color, equal, EXACT_LLVMPIPE, depth=None),
        "exact": Claim(color, equal, EXACT, depth=None),
    }


CLAIMS = {
    "unlit": _claims(0, 100.0),  # measured: every pixel equal, on every scene, driver and profile
    "flat": _claims(0, 100.0),  # the same: lit once per triangle in float32 on both sides, equal
    "gouraud": _claims(1, 99.99),  # max 1, at least 99.994% of the pixels equal
    "phong": _claims(1, 99.99),  # max 1, at least 99.991% equal (the policy's bound is 2)
}
"""Per mode, the worst over the four scenes at 200×160, on llvmpipe (EGL, OSMesa) and
softpipe, with their own profiles and with exact; ids and depth as in the raster tests
(bit-equal with the driver's profile, within the derived bound under exact)."""


def claims_of(mode: str) -> dict:
    return CLAIMS.get(mode, CLAIMS["phong"])


@pytest.mark.parametrize("mode", SHADING_MODES.names())
@pytest.mark.parametrize("name", list(SCENES))
def test_shading_parity(renderer, profile, name, mode):
    options = RenderOptions(width=200, height=160, shading=mode, profile=profile)
    scene = SCENES[name]
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert_parity(gpu, ref, f"shading_{name}_{mode}_{profile.name}", claim_for(claims_of(mode), renderer, profile))


VARIANTS = {"blinn-phong": _claims(1, 99.98), "srgb": _claims(1, 99.99)}
"""Measured, Gouraud and Phong on the bunny: max 1 for both; at least 99.988% equal with
Blinn-Phong (Phong on llvmpipe), 99.996% with sRGB output."""


@pytest.mark.parametrize("variant", [{"specular": "blinn-phong"}, {"color_space": "srgb"}])
def test_specular_model_and_srgb_parity(renderer, profile, variant):
    scene = SCENES["bunny"]
    (value,) = variant.values()
    for mode in ("gouraud", "phong"):
        options = RenderOptions(width=160, height=160, shading=mode, profile=profile, **variant)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        assert_parity(gpu, ref, f"shading_{mode}_{value}_{profile.name}", claim_for(VARIANTS[value], renderer, profile))


def test_flat_one_colour_per_triangle_on_the_gpu(renderer):
    scene = SCENES["icosphere"]
    gpu = renderer.render(scene, RenderOptions(width=160, height=160, shading="flat"))
    hit = gpu.triangle_id >= 0
    ids, colors = gpu.triangle_id[hit], gpu.color[hit].astype(np.int64)
    key = colors[:, 0] << 16 | colors[:, 1] << 8 | colors[:, 2]
    per_triangle = {t: np.unique(key[ids == t]) for t in np.unique(ids)}
    assert all(len(v) == 1 for v in per_triangle.values())


TOE = _claims(0, 100.0)
"""A dimly lit bunny (intensity 0.004) with sRGB output: most of it in the curve's linear
toe (encoded values up to 12.92·0.0031308 = 0.0405, 10 units), where 12.92·c multiplies
the float32 differences. Measured: 93.7% of the pixels in the toe, every pixel equal on
llvmpipe and softpipe under either profile."""


def test_srgb_linear_toe(renderer, profile):
    bunny = SCENES["bunny"].meshes[0]
    scene = Scene(
        meshes=(bunny,), lights=(PointLight(position=(6, 10, 12), intensity=0.004),), camera=SCENES["bunny"].camera
    )
    options = RenderOptions(width=160, height=160, shading="phong", profile=profile, color_space="srgb")
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    hit = ref.triangle_id >= 0
    in_toe = (ref.color[..., :3].max(axis=2) <= 10)[hit].mean()
    print(f"measured sRGB toe: {100 * in_toe:.1f}% of the bunny's pixels in the linear toe")
    assert in_toe > 0.5
    assert_parity(gpu, ref, f"srgb_toe_{profile.name}", claim_for(TOE, renderer, profile))
