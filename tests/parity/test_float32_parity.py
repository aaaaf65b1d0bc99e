"""Float32 is a boundary (issue 23, item 4): every lighting value the scene model accepts
renders the same on both sides, and what float32 cannot carry is refused by the model.

The GPU lights in float32, the reference in float64. Before: intensity = 1e308 and
attenuation = (1e-308, 0, 0) rendered black on the GPU (inf·0 = NaN) where the reference
was white; shininess = 0 gave 31 where the reference gave 255 (GLSL leaves pow(0, 0)
undefined); flat shading lost its diffuse term from coordinates of ~1e10 (the float32 cross
product of the edges overflowed)."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference, shapes
from shaderlab.registry import SHADING_MODES
from shaderlab.scene import (
    ATTENUATION_RANGE,
    MAX_LIGHTS,
    MAX_MATERIAL,
    MAX_RADIANCE,
    Camera,
    Material,
    Mesh,
    PointLight,
    RenderOptions,
    Scene,
    SpotLight,
)

from ..conftest import assert_parity

LIT_MODES = ["flat", "gouraud", "phong"]


def sphere_scene(material, lights, scale: float = 1.0) -> Scene:
    p, f = shapes.icosphere(subdivisions=2)
    mesh = Mesh(positions=p * scale, faces=f, material=material)
    return Scene(meshes=(mesh,), lights=lights, camera=Camera.framing(mesh.bounds))


def render_both(renderer, scene, shading, name):
    options = RenderOptions(width=64, height=64, shading=shading, profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    report = assert_parity(gpu, ref, name, color_tolerance=SHADING_MODES[shading].color_bound)
    return gpu, ref, report


@pytest.mark.parametrize("shading", LIT_MODES)
def test_shininess_zero_is_a_constant_highlight_on_both_sides(renderer, shading):
    """max(r·v, 0)^0 = 1 wherever the light is in front, including where r·v <= 0, which is
    where GLSL's pow(0, 0) is undefined. The reference's highlight there is k_s·I = 0.6, so
    a GPU that took pow(0, 0) as anything but 1 differs by far more than the bound."""
    material = Material(color=(0.2, 0.2, 0.2), ka=0.0, kd=0.0, ks=0.6, shininess=0.0)
    scene = sphere_scene(material, (PointLight(position=(0.0, 0.0, 5.0)),))
    _, ref, report = render_both(renderer, scene, shading, f"shininess_0_{shading}")
    lit = ref.color[..., 0][ref.triangle_id >= 0]
    assert np.any(lit == 153)  # 0.6 · 255: the constant highlight is in the frame being judged
    assert report.color_max_diff <= SHADING_MODES[shading].color_bound


@pytest.mark.parametrize("shading", LIT_MODES)
def test_the_largest_accepted_lighting_values_render_alike(renderer, shading):
    """Every bound at once: MAX_LIGHTS lights of MAX_RADIANCE behind the smallest accepted
    attenuation, and a material at MAX_MATERIAL. The reference is white where lit; so must
    the GPU be (a NaN renders black). A negative colour makes the other extreme: black."""
    lights = tuple(
        PointLight(position=(k - 8.0, 3.0, 5.0), intensity=MAX_RADIANCE, attenuation=(ATTENUATION_RANGE[0], 0, 0))
        for k in range(MAX_LIGHTS)
    )
    for sign, expect in ((1, 255), (-1, 0)):
        colour = (sign * MAX_MATERIAL,) * 3
        material = Material(color=colour, ka=MAX_MATERIAL, kd=MAX_MATERIAL, ks=MAX_MATERIAL, shininess=MAX_MATERIAL)
        gpu, ref, report = render_both(renderer, sphere_scene(material, lights), shading, f"extremes_{shading}_{sign}")
        covered = ref.triangle_id >= 0
        assert covered.any() and np.all(ref.color[covered][:, :3] == expect)
        assert np.all(gpu.color[covered][:, :3] == expect) and report.color_max_diff == 0


def test_flat_shading_keeps_its_diffuse_term_at_large_coordinates(renderer):
    """A sphere of radius 1e12 (inside MAX_COORDINATE = 1e15): the edges are ~1e11, whose
    float32 cross product overflowed to inf and normalised to NaN: the GPU frame lost the
    diffuse term (ambient only). The light is scaled with the scene."""
    scale = 1e12
    material = Material(ka=0.1, kd=0.9, ks=0.0)
    light = PointLight(position=(2 * scale, 3 * scale, 4 * scale))
    scene = sphere_scene(material, (light,), scale=scale)
    gpu, ref, report = render_both(renderer, scene, "flat", "flat_large_coordinates")
    covered = ref.triangle_id >= 0
    assert ref.color[covered][:, 0].max() > 3 * ref.color[covered][:, 0].min()  # the diffuse term is there
    assert report.color_max_diff <= SHADING_MODES["flat"].color_bound


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: PointLight(intensity=1e308), r"PointLight: color × intensity reaches 1e\+308, over MAX_RADIANCE"),
        (lambda: PointLight(color=(1e13, 0, 0)), r"PointLight: color × intensity reaches 1e\+13"),
        (lambda: PointLight(attenuation=(1e-308, 0, 0)), r"each non-zero coefficient must be within \[1e-12, 1e\+12\]"),
        (lambda: SpotLight(attenuation=(1, 0, 1e13)), r"SpotLight.attenuation .* within \[1e-12, 1e\+12\]"),
        (lambda: SpotLight(inner_angle=20, outer_angle=20.00001), r"too close: cos\(inner\) - cos\(outer\)"),
        (lambda: Material(shininess=1e-40), r"Material.shininess must be within \[0 or 1e-12, 1e\+06\]"),
        (lambda: Material(kd=1e300), r"Material.kd must be within \[0, 1e\+06\]"),
        (lambda: Material(color=(1e7, 0, 0)), r"Material.color .* beyond ±1e\+06"),
    ],
)
def test_what_float32_cannot_carry_is_refused_by_the_model(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_the_bounds_themselves_are_accepted():
    PointLight(intensity=MAX_RADIANCE, attenuation=(ATTENUATION_RANGE[0], 0, ATTENUATION_RANGE[1]))
    Material(ka=MAX_MATERIAL, shininess=0.0)
    SpotLight(inner_angle=0.0, outer_angle=1.0)
