"""Hypothesis strategies for random scenes and render options: a few meshes (random
triangles, built-in shapes) under random transforms, materials with and without
textures, lights of every kind, a camera around the origin and every shading option."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from shaderlab import shapes, transforms
from shaderlab.registry import SHADING_MODES, WRAP_MODES
from shaderlab.scene import (
    COLOR_SPACES,
    SPECULAR_MODELS,
    Camera,
    DirectionalLight,
    Material,
    Mesh,
    PointLight,
    RenderOptions,
    Scene,
    SpotLight,
    Texture,
)

GENERIC = np.array([0.0131, 0.0173, 0.0097])
"""Added to every drawn angle and direction. The lighting model is discontinuous where
n·l = 0 (no highlight once the light is behind the surface: a jump of k_s·(r·v)^p), so an
axis-aligned light on an axis-aligned face makes float32 and float64 disagree on the sign
of a 1e-27 and light a face on one side only (test_regressions.py keeps that case). A
shrinker drives floats to 0 and 1, straight onto such knife edges; this offset, which it
cannot remove, keeps the random scenes in general position. The eye gets another one: with
the same, an eye drawn along a light's line sees l + v = 0, where Blinn-Phong's half
vector is undefined (kept in test_regressions.py too)."""
GENERIC_EYE = np.array([-0.0089, 0.0211, 0.0157])

FILTERS = ("bilinear", "bicubic", "trilinear")
"""Filters compared by the fuzz: nearest filters are exact only away from texel and mip
boundaries, which random views hit everywhere (the texture parity tests excuse them)."""


def unit(lo=0.0, hi=1.0):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def vec3(lo, hi):
    return st.tuples(unit(lo, hi), unit(lo, hi), unit(lo, hi))


@st.composite
def textures(draw):
    h, w = draw(st.integers(1, 12)), draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**16))
    image = np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)
    return Texture(
        image,
        filter=draw(st.sampled_from(FILTERS)),
        wrap=draw(st.sampled_from(WRAP_MODES.names())),
        lod_bias=draw(st.sampled_from([0.0, 0.0, -0.5, 1.5])),
    )


@st.composite
def materials(draw, textured: bool):
    return Material(
        color=draw(vec3(0, 1)),
        ka=draw(unit(0, 0.4)),
        kd=draw(unit(0, 1)),
        ks=draw(unit(0, 1)),
        shininess=draw(unit(1, 96)),
        texture=draw(textures()) if textured else None,
    )


@st.composite
def geometry(draw):
    kind = draw(st.sampled_from(["triangles", "icosphere", "cube", "grid"]))
    if kind == "triangles":
        n = draw(st.integers(1, 6))
        positions = np.array(draw(st.lists(vec3(-1.5, 1.5), min_size=3 * n, max_size=3 * n)), np.float64)
        return positions, np.arange(3 * n).reshape(n, 3)
    if kind == "icosphere":
        return shapes.icosphere(subdivisions=draw(st.integers(0, 1)))
    if kind == "cube":
        return shapes.cube(size=draw(unit(0.5, 2)))
    return shapes.grid(nx=draw(st.integers(1, 4)), ny=draw(st.integers(1, 4)), size=draw(unit(1, 3)))


@st.composite
def models(draw):
    scale = draw(st.sampled_from(["uniform", "non-uniform", "mirror"]))
    s = draw(unit(0.4, 1.6))
    sx, sy, sz = {
        "uniform": (s, s, s),
        "non-uniform": (s, draw(unit(0.3, 2)), draw(unit(0.3, 2))),
        "mirror": (-s, s, s),
    }[scale]
    rx, ry, rz = np.array(draw(vec3(-180, 180))) + 100 * GENERIC
    return transforms.compose(
        transforms.translate(*draw(vec3(-0.8, 0.8))),
        transforms.rotate_z(rz),
        transforms.rotate_y(ry),
        transforms.rotate_x(rx),
        transforms.scale(sx, sy, sz),
    )


@st.composite
def meshes(draw, index: int):
    positions, faces = draw(geometry())
    textured = draw(st.booleans())
    uvs = (
        np.array(
            draw(
                st.lists(st.tuples(unit(-1.5, 2.5), unit(-1.5, 2.5)), min_size=len(positions), max_size=len(positions))
            )
        )
        if textured
        else None
    )
    return Mesh(
        positions=positions,
        faces=faces,
        uvs=uvs,
        material=draw(materials(textured)),
        model=draw(models()),
        name=f"fuzz{index}",
    )


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(["point", "directional", "spot"]))
    color, intensity = draw(vec3(0.2, 1)), draw(unit(0.2, 1.5))
    if kind == "directional":
        direction = draw(vec3(-1, 1).filter(lambda d: np.linalg.norm(d) > 0.1))
        return DirectionalLight(direction=tuple(np.array(direction) + GENERIC), color=color, intensity=intensity)
    position = tuple(np.array(draw(vec3(-5, 5).filter(lambda p: np.linalg.norm(p) > 2.5))) + GENERIC)
    attenuation = draw(st.sampled_from([(1.0, 0.0, 0.0), (1.0, 0.1, 0.02)]))
    if kind == "point":
        return PointLight(position=position, color=color, intensity=intensity, attenuation=attenuation)
    inner = draw(unit(5, 40))
    return SpotLight(
        position=position,
        direction=tuple(-np.asarray(position)),
        color=color,
        intensity=intensity,
        attenuation=attenuation,
        inner_angle=inner,
        outer_angle=inner + draw(unit(2, 30)),
    )


@st.composite
def cameras(draw, aspect: float):
    direction = np.array(draw(vec3(-1, 1).filter(lambda d: np.linalg.norm(d) > 0.2))) + GENERIC_EYE
    distance = draw(unit(2.5, 7))
    eye = direction / np.linalg.norm(direction) * distance
    up = (0.0, 0.0, 1.0) if abs(eye[0]) < 1e-3 and abs(eye[2]) < 1e-3 else (0.0, 1.0, 0.0)
    return Camera.look_at(
        eye=tuple(eye),
        target=(0.0, 0.0, 0.0),
        up=up,
        fov_y=draw(unit(30, 70)),
        near=draw(st.sampled_from([0.05, 0.5, 1.5])),
        far=draw(st.sampled_from([8.0, 50.0])),
        aspect=aspect,
    )


@st.composite
def cases(draw, profile: str, shadows: bool = False):
    """(Scene, RenderOptions) with the reference following `profile`."""
    width, height = draw(st.integers(4, 40)), draw(st.integers(4, 40))
    shading = draw(st.sampled_from(SHADING_MODES.names()))
    scene = Scene(
        meshes=tuple(draw(meshes(k)) for k in range(draw(st.integers(1, 3)))),
        lights=tuple(draw(st.lists(lights(), min_size=0, max_size=3))),
        camera=draw(cameras(width / height)),
    )
    options = RenderOptions(
        width=width,
        height=height,
        shading=shading,
        profile=profile,
        specular=draw(st.sampled_from(SPECULAR_MODELS)),
        color_space=draw(st.sampled_from(COLOR_SPACES)),
        background=draw(st.tuples(unit(), unit(), unit(), st.just(1.0))),
        cull_back_faces=draw(st.booleans()),
        ssaa=draw(st.sampled_from([1, 1, 1, 2])),
    )
    if shadows and SHADING_MODES[shading].shadows and scene.lights:
        options = options.with_(
            shadows=True,
            shadow_resolution=draw(st.sampled_from([16, 32, 64])),
            shadow_filter=draw(st.sampled_from(["hard", "pcf2x2", "pcf"])),
        )
    return scene, options
