"""Fault injection: the tolerances are not loose. Each test perturbs one side on purpose by
a small, named amount and checks that `compare` then fails, and at the stage the fault
belongs to, while the same comparison without the fault passes. Every fault runs under
the driver's own profile and under exact (the `profile` fixture), on every driver the
suite runs on (tests/test_drivers.py).

The faults: the fill rule flipped for horizontal edges, a depth bias of 10⁻⁵, colour +3 on
one triangle, texture coordinates offset by half a texel, the shadow bias doubled.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import conventions, derived, reference, shapes
from shaderlab.data import BUNNY
from shaderlab.reference import shading, shadow, softpipe
from shaderlab.reference.render import surface_points
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, RenderOptions, Scene, Texture

from .test_shadow_parity import MARGIN, _plane_and
from .test_texture_parity import IMAGE, plane_scene

COLOR_BOUND = 1
"""The colour bound the faults must break: the largest difference the parity tests measure
on untextured shading (Gouraud and Phong, CLAIMS in test_shading_parity)."""
TEXTURE_BOUND = 2
"""...and on bilinear textures under either profile (1 measured; 2 is the policy's)."""

SHADOW_BOUND = 11
"""...and on shadowed Phong (PCF under exact on softpipe, test_shadow_parity.PCF)."""

SIZE = 64


def _compare(gpu, ref, color_tolerance=COLOR_BOUND):
    return reference.compare(gpu, ref, color_tolerance=color_tolerance)


def _assert_fault_caught(renderer, render_gpu, render_clean, render_faulty, stage, color_tolerance=COLOR_BOUND):
    gpu = render_gpu()
    clean = _compare(gpu, render_clean(), color_tolerance)
    assert clean.passed, f"without the fault the comparison must pass:\n{clean.summary()}"
    faulty = _compare(gpu, render_faulty(), color_tolerance)
    print(f"fault caught at {faulty.first_failure} ({renderer.info.renderer})")
    stages = (stage,) if isinstance(stage, str) else stage
    assert faulty.first_failure in stages, f"the fault must fail at {stage}:\n{faulty.summary()}"
    return faulty


def squares_scene() -> Scene:
    """A 3×3 grid of squares, 12 pixels on a side, vertices on pixel centres (exact under
    every arithmetic), so whole rows and columns of centres lie on shared edges."""
    c = lambda i: (i + 0.5) * 2.0 / SIZE - 1.0  # noqa: E731  pixel centre -> NDC, exact in float32
    points = [[c(8 + 12 * i), c(8 + 12 * j), 0.0] for j in range(4) for i in range(4)]
    faces = []
    for j in range(3):
        for i in range(3):
            a, b, d = 4 * j + i, 4 * j + i + 1, 4 * (j + 1) + i
            faces += [[a, b, d + 1], [a, d + 1, d]]
    mesh = Mesh(positions=points, faces=faces)
    return Scene(meshes=(mesh,), camera=Camera(view=np.eye(4), projection=np.eye(4)))


@pytest.fixture
def flipped_fill_rule(monkeypatch, profile):
    """The reference's rule for horizontal edges reversed: under edge functions the top
    edge owns its centres instead of the bottom one; under softpipe's scanlines a centre
    exactly on a bottom edge is no longer drawn."""

    def flip():
        if profile.coverage == "softpipe_scanline":
            monkeypatch.setattr(softpipe, "first_row", lambda y: np.floor(y) + 1)
            return
        rule = conventions.FILL_RULES[profile.fill_rule]
        owns = rule.owns
        flipped = dataclasses.replace(rule, owns=lambda dx, dy: np.where(dy == 0, dx < 0, owns(dx, dy)))
        monkeypatch.setitem(conventions.FILL_RULES._entries, rule.name, flipped)

    return flip


def test_fill_rule_flipped_for_horizontal_edges_fails_at_coverage(renderer, profile, flipped_fill_rule):
    scene = squares_scene()
    options = RenderOptions(width=SIZE, height=SIZE, profile=profile)

    def faulty():
        flipped_fill_rule()
        return reference.render(scene, options)

    report = _assert_fault_caught(
        renderer,
        lambda: renderer.render(scene, options),
        lambda: reference.render(scene, options),
        faulty,
        ("coverage", "triangle_id"),
    )
    assert report.coverage_mismatch + report.id_mismatch >= 36  # a row of centres along each horizontal edge


def test_depth_bias_of_1e5_fails_at_depth(renderer, profile):
    """Window depth + 10⁻⁵ (168 units) on the reference side, through its projection:
    z_clip + 2·10⁻⁵·w. x, y and w are untouched, so coverage and ids stay equal."""
    bunny = Mesh.load(BUNNY)
    camera = Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0))
    biased = camera.projection.copy()
    biased[2] += 2e-5 * biased[3]
    scene = Scene(meshes=(bunny,), camera=camera)
    faulty_scene = Scene(meshes=(bunny,), camera=Camera(view=camera.view, projection=biased))
    options = RenderOptions(width=128, height=128, profile=profile)
    report = _assert_fault_caught(
        renderer,
        lambda: renderer.render(scene, options),
        lambda: reference.render(scene, options),
        lambda: reference.render(faulty_scene, options),
        "depth",
    )
    print(f"depth bias: {report.depth_over_tolerance} of {report.depth_compared} pixels beyond the bound")


def _triangles(colors):
    rng = np.random.default_rng(3)
    meshes = []
    for k, color in enumerate(colors):
        p = rng.uniform(-0.9, 0.9, (3, 2))
        meshes.append(
            Mesh(positions=np.column_stack([p, [0.1 * k] * 3]), faces=[[0, 1, 2]], material=Material(color=color))
        )
    return Scene(meshes=tuple(meshes), camera=Camera(view=np.eye(4), projection=np.eye(4)))


def test_colour_plus_3_on_one_triangle_fails_at_colour(renderer, profile):
    colors = [(0.2, 0.5, 0.7), (0.6, 0.3, 0.2), (0.4, 0.8, 0.3)]
    brighter = list(colors)
    brighter[1] = tuple(c + 3 / 255 for c in colors[1])
    options = RenderOptions(width=SIZE, height=SIZE, shading="unlit", profile=profile)
    scene = _triangles(colors)
    report = _assert_fault_caught(
        renderer,
        lambda: renderer.render(scene, options),
        lambda: reference.render(scene, options),
        lambda: reference.render(_triangles(brighter), options),
        "color",
    )
    assert report.color_max_diff >= 3  # 3/255 added before rounding: 3, or 4 where it crosses a half


def test_texcoords_offset_by_half_a_texel_fail_at_colour(renderer, profile):
    texture = Texture(image=IMAGE, filter="bilinear")
    scene = plane_scene(texture)
    mesh = scene.meshes[0]
    shifted = Scene(meshes=(mesh.with_(uvs=mesh.uvs + 0.5 / IMAGE.shape[1]),), camera=scene.camera)
    options = RenderOptions(width=128, height=96, shading="unlit", profile=profile)
    _assert_fault_caught(
        renderer,
        lambda: renderer.render(scene, options),
        lambda: reference.render(scene, options),
        lambda: reference.render(shifted, options),
        "color",
        TEXTURE_BOUND,
    )


def test_shadow_bias_doubled_fails_at_colour(renderer, profile):
    """A box standing on a plane under a light 20° above it, hard shadows with a constant
    bias of 0.001 and no slope term: too little for the lit plane at that angle, which shows
    acne on the GPU and the reference alike; doubled on the reference side, most of the acne
    goes (6,525 pixels change, by up to 52 units). Pixels whose comparison is within MARGIN
    of its threshold, or reads an ambiguous texel, are excused on both runs."""
    p, f = shapes.cube(0.6)
    light = DirectionalLight(direction=(np.cos(np.radians(20.0)), -np.sin(np.radians(20.0)), 0.0))
    scene, options = _plane_and(p + [0, 0.3, 0], f, light, resolution=512, shadow_bias=0.001, shadow_slope_bias=0.0)
    options = options.with_(width=200, height=200, profile=profile)
    position, normal = surface_points(scene, options)
    hit = ~np.isnan(position[..., 0])
    to_light, _ = shading.light_direction(derived.LightArrays.from_lights([light]), 0, position[hit])
    smap = shadow.render_shadow_map(scene, light, options)
    close = np.zeros(hit.shape, bool)
    close[hit] = shadow.comparison_margin(smap, light, position[hit], normal[hit], to_light, options) < MARGIN

    def excused(frame):
        return dataclasses.replace(frame, ambiguous=frame.ambiguous | close)

    report = _assert_fault_caught(
        renderer,
        lambda: renderer.render(scene, options),
        lambda: excused(reference.render(scene, options)),
        lambda: excused(reference.render(scene, options.with_(shadow_bias=2 * options.shadow_bias))),
        "color",
        color_tolerance=SHADOW_BOUND,
    )
    print(f"shadow bias doubled: {report.color_over_tolerance} pixels beyond the bound")
