"""Parity cases that random scenes broke (issue 10), each pinned at what is measured
(on llvmpipe, and per profile where the figures differ): bicubic wrapping where tap
indices go negative, Phong under non-uniform scale and non-unit normals, and sRGB output
of filtered textures."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference, shapes, transforms
from shaderlab.comparison import color_bound
from shaderlab.registry import SHADING_MODES, TEXTURE_FILTERS
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene, Texture

from ..conftest import assert_parity


@pytest.mark.parametrize("wrap", ["repeat", "mirror"])
@pytest.mark.parametrize("size", [(37, 23), (5, 3)])
def test_bicubic_wraps_negative_tap_indices_like_the_reference(renderer, wrap, size):
    """uv from −1.3 to 1.7 on a non-power-of-two texture: taps at negative indices. GLSL's
    % is undefined for negative operands; before texture.glsl's positive_mod, llvmpipe
    fetched wrong texels (210 units off, 15% of pixels equal). Measured now: max 0 or 1
    (the fixed-point weights), 99.91% to 100% of pixels exactly equal."""
    w, h = size
    image = np.random.default_rng(w).integers(0, 256, (h, w, 3), dtype=np.uint8)
    quad = Mesh(
        positions=[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
        faces=[[0, 1, 2], [0, 2, 3]],
        uvs=[[-1.3, -2.2], [1.7, -2.2], [1.7, 0.9], [-1.3, 0.9]],
        material=Material(texture=Texture(image, filter="bicubic", wrap=wrap)),
    )
    scene = Scene(meshes=(quad,))
    options = RenderOptions(width=96, height=96, profile=renderer.profile)
    report = assert_parity(
        renderer.render(scene, options),
        reference.render(scene, options),
        f"bicubic_negative_{wrap}_{w}x{h}",
        color_tolerance=TEXTURE_FILTERS["bicubic"].color_bound,
    )
    assert report.color_max_diff <= 1 and report.color_exact_fraction >= 0.999


def _sphere_scene(mesh):
    return Scene(meshes=(mesh,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(mesh.bounds))


@pytest.mark.parametrize("case", ["non-uniform scale", "non-unit normals"])
def test_phong_interpolates_unit_vertex_normals_on_both_sides(renderer, case):
    """Rule: each vertex's world normal is normalised before it is interpolated, and the
    interpolated one again per pixel, on both sides. Before, the GPU interpolated
    normal_matrix·n unnormalised: 38 units off under scale (3, 0.4, 1), 31 with normals
    of length 0.2..5. Measured now: max 0 in both cases."""
    p, f = shapes.icosphere(subdivisions=2)
    if case == "non-uniform scale":
        mesh = Mesh(
            positions=p, faces=f, model=transforms.scale(3.0, 0.4, 1.0), material=Material(ks=0.8, shininess=40)
        )
    else:
        unit = Mesh(positions=p, faces=f).normals
        mesh = Mesh(
            positions=p,
            faces=f,
            normals=unit * np.linspace(0.2, 5, len(p))[:, None],
            material=Material(ks=0.8, shininess=40),
        )
    scene = _sphere_scene(mesh)
    options = RenderOptions(width=160, height=120, shading="phong", profile=renderer.profile)
    report = assert_parity(
        renderer.render(scene, options),
        reference.render(scene, options),
        f"phong_{case.replace(' ', '_')}",
        color_tolerance=SHADING_MODES["phong"].color_bound,
    )
    assert report.color_max_diff == 0


def textured_sphere(seed: int) -> Scene:
    """The random scene family in which a Gouraud + sRGB + bilinear frame was seen 3 units
    off against a bound of 2 (seeds 4 and 71 of the first 80)."""
    rng = np.random.default_rng(seed)
    p, f = shapes.icosphere(subdivisions=2)
    image = rng.integers(0, 256, (int(rng.integers(2, 40)), int(rng.integers(2, 40)), 3), dtype=np.uint8)
    texture = Texture(image, filter="bilinear", wrap=str(rng.choice(["repeat", "mirror", "clamp"])))
    uvs = shapes.spherical_uvs(p) * rng.uniform(0.5, 4)
    material = Material(
        texture=texture,
        color=tuple(rng.uniform(0, 1, 3)),
        ka=rng.uniform(0, 0.3),
        kd=rng.uniform(0, 1),
        ks=rng.uniform(0, 1),
        shininess=rng.uniform(1, 64),
    )
    mesh = Mesh(positions=p, faces=f, uvs=uvs, material=material)
    light = PointLight(position=tuple(rng.uniform(-5, 5, 3)), intensity=rng.uniform(0.1, 2))
    return Scene(
        meshes=(mesh,), lights=(light,), camera=Camera.framing(mesh.bounds, direction=tuple(rng.normal(size=3)))
    )


# Measured per profile: the largest colour difference, and how many pixels the scalar
# bound of 2 fails. Only llvmpipe's profile models its 8-bit filter; under exact the
# reference filters in float, and so does softpipe (its shader filter, gl/probes.py).
SRGB_MEASURED = {
    "llvmpipe": {4: (3, 1), 71: (4, 1)},
    "softpipe": {4: (0, 0), 71: (0, 0)},
    "exact": {4: (0, 0), 71: (0, 0)},
}


@pytest.mark.parametrize("seed", [4, 71])
def test_srgb_output_of_a_filtered_texture_has_a_per_pixel_bound(renderer, profile, seed):
    """The cause: llvmpipe's 8-bit bilinear filter rounds a texel one unit differently
    where a coordinate falls on a 1/256 boundary (legal: the filter's bound is 2). In
    linear output both frames are equal at 8 bits there (the difference is under one
    unit), but the sRGB curve's slope, up to 12.92 in its toe, turns it into 3 and 4
    units. So the bound is carried through the curve per pixel (compare.srgb_bounds): a
    linear error of one unit becomes up to 14 units in the darkest pixels, and stays the
    flat bound of 2 above encoded 100. On softpipe, and under exact, both frames are equal."""
    measured, scalar_fails = SRGB_MEASURED[profile.name][seed]
    scene = textured_sphere(seed)
    options = RenderOptions(width=64, height=64, shading="gouraud", color_space="srgb", profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    linear = options.with_(color_space="linear")
    assert (
        reference.compare(
            renderer.render(scene, linear), reference.render(scene, linear), color_tolerance=2
        ).color_max_diff
        <= 1
    )
    flat_bound = color_bound(scene, options)
    assert flat_bound == 2
    assert reference.compare(gpu, ref, color_tolerance=flat_bound).color_over_tolerance == scalar_fails
    bounds = color_bound(scene, options, ref)
    report = assert_parity(gpu, ref, f"srgb_bilinear_{seed}", color_tolerance=bounds)
    assert report.color_max_diff == measured
    if measured:
        diff = np.abs(gpu.color.astype(int) - ref.color.astype(int))
        at = np.unravel_index(np.argmax(diff), diff.shape)
        assert diff[at] <= bounds[at] and bounds[at] >= 5  # the dark pixel gets the toe's allowance
    bright = ref.color[..., :3] >= 100  # above encoded 100 the curve is flatter than 1
    assert (bounds[..., :3][bright] == flat_bound).all() and bounds.max() <= 14
    assert (bounds[~ref.covered] == flat_bound).all()
