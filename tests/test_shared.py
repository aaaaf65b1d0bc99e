"""Code the GPU side borrows from the reference, which parity cannot check (both sides get
the same numbers from it): the matrices, the light arrays, the SSAA resolve, the tangents,
the mip pyramid and the sRGB curve, each against values worked out by hand (or, for the
pyramid of a large random texture, a stored hash of the reference's output)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from shaderlab import derived, transforms
from shaderlab.derived import mvp_matrix, resolve_ssaa
from shaderlab.reference import shading
from shaderlab.scene import Camera, DirectionalLight, Frame, Mesh, PointLight, RenderOptions, Scene, SpotLight


def test_perspective_maps_near_and_far_to_the_ndc_depth_range():
    fov, aspect, near, far = 60.0, 1.5, 0.5, 20.0
    m = transforms.perspective(fov, aspect, near, far)
    t = 1 / np.tan(np.radians(fov) / 2)
    assert m[0, 0] == pytest.approx(t / aspect) and m[1, 1] == pytest.approx(t)
    for z_eye, z_ndc in ((-near, -1.0), (-far, 1.0)):
        clip = m @ [0.3, -0.2, z_eye, 1.0]
        assert clip[3] == pytest.approx(-z_eye) and clip[2] / clip[3] == pytest.approx(z_ndc)
    corner = m @ [np.tan(np.radians(fov) / 2) * aspect * 2.0, 0, -2.0, 1.0]  # the right edge of the view at z = -2
    assert corner[0] / corner[3] == pytest.approx(1.0)


def test_look_at_puts_the_eye_at_the_origin_looking_down_minus_z():
    eye, target = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, -4.0])
    v = transforms.look_at(eye, target)
    assert np.allclose(v @ [*eye, 1], [0, 0, 0, 1])
    assert np.allclose(v @ [*target, 1], [0, 0, -7, 1])
    assert np.allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3))  # a rotation


def test_mvp_is_the_product_rounded_once_and_reversed_depth_remaps_its_z_row():
    mesh = Mesh(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], model=transforms.translate(0.1, 0, 0))
    camera = Camera.look_at(eye=(0.3, 0.2, 3.0), fov_y=50.0)
    scene = Scene(meshes=(mesh,), camera=camera)
    expected = (camera.projection @ camera.view @ mesh.model).astype(np.float32)
    assert np.array_equal(mvp_matrix(scene, mesh), expected)
    reversed_ = mvp_matrix(scene, mesh, RenderOptions(depth_convention="reversed"))
    full = camera.projection @ camera.view @ mesh.model
    assert np.array_equal(reversed_[[0, 1, 3]], expected[[0, 1, 3]])
    assert np.array_equal(reversed_[2], (0.5 * (full[3] - full[2])).astype(np.float32))  # z' = (w − z)/2


def test_light_arrays_hold_what_the_glsl_uniforms_expect():
    lights = derived.LightArrays.from_lights(
        [
            PointLight(position=(1, 2, 3), color=(1, 0.5, 0.25), intensity=2, attenuation=(1, 0.1, 0.01)),
            DirectionalLight(direction=(0, -2, 0), intensity=0.5),
            SpotLight(position=(0, 4, 0), direction=(0, -3, 0), inner_angle=20, outer_angle=30),
        ]
    )
    assert lights.kind.tolist() == [derived.POINT, derived.DIRECTIONAL, derived.SPOT]
    assert np.allclose(lights.vector, [[1, 2, 3], [0, -2, 0], [0, 4, 0]])
    assert np.allclose(lights.radiance, [[2, 1, 0.5], [0.5, 0.5, 0.5], [1, 1, 1]])
    assert np.allclose(lights.attenuation, [[1, 0.1, 0.01], [1, 0, 0], [1, 0, 0]])
    assert np.allclose(lights.axis[2], [0, -1, 0])
    assert np.allclose(lights.cone[2], [np.cos(np.radians(20)), np.cos(np.radians(30))])
    assert (lights.cone[:2] < -1).all()  # not spot lights: every direction is inside the "cone"
    assert derived.LightArrays.from_lights([]).vector.shape == (0, 3)


def test_spot_factor_is_linear_in_cos_between_the_cones():
    inner, outer = np.cos(np.radians(20)), np.cos(np.radians(30))
    cosines = np.array([1.0, inner, (inner + outer) / 2, outer, 0.0])
    assert np.allclose(shading.spot_factor(cosines, inner, outer), [1, 1, 0.5, 0, 0])


def test_ssaa_resolve_picks_the_centre_sample_of_depth_ids_and_bounds():
    k = 3
    depth = np.arange(36, dtype=np.float32).reshape(6, 6) / 100
    frame = Frame(
        color=np.zeros((6, 6, 4), np.uint8),
        depth=depth,
        triangle_id=np.arange(36, dtype=np.int32).reshape(6, 6),
        depth_bound=np.arange(36).reshape(6, 6),
    )
    out = resolve_ssaa(frame, k)
    assert out.triangle_id.tolist() == [[7, 10], [25, 28]]  # sample (1, 1) of each 3×3 block
    assert out.depth_bound.tolist() == [[7, 10], [25, 28]] and np.allclose(out.depth, out.triangle_id / 100)
    color = np.zeros((2, 2, 4), np.uint8)
    color[0, 0] = [1, 2, 3, 255]  # mean 0.25, 0.5, 0.75, 63.75 -> ties to even
    mean = resolve_ssaa(
        Frame(color=color, depth=np.zeros((2, 2), np.float32), triangle_id=np.zeros((2, 2), np.int32)), 2
    )
    assert mean.color.tolist() == [[[0, 0, 1, 64]]]


def test_tangents_follow_increasing_u_and_flip_with_a_mirrored_map():
    p = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], float)
    faces = [[0, 1, 2], [0, 2, 3]]
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    t = derived.mesh_tangents(Mesh(positions=p, faces=faces, uvs=uv))
    assert np.allclose(t, [[1, 0, 0, 1]] * 4)
    rotated = derived.mesh_tangents(Mesh(positions=p, faces=faces, uvs=uv[:, ::-1] * [1, 1]))  # u along y
    assert np.allclose(rotated[:, :3], [[0, 1, 0]] * 4) and np.allclose(rotated[:, 3], -1)
    mirrored = derived.mesh_tangents(Mesh(positions=p, faces=faces, uvs=uv * [-1, 1]))  # u runs to −x
    assert np.allclose(mirrored, [[-1, 0, 0, -1]] * 4)


def test_mip_pyramid_by_hand():
    texels = np.zeros((2, 4, 4), np.uint8)
    texels[..., 0] = [[0, 4, 8, 12], [2, 6, 10, 15]]
    levels = derived.mip_chain(texels)
    assert [level.shape[:2] for level in levels] == [(2, 4), (1, 2), (1, 1)]
    assert levels[1][..., 0].tolist() == [[3, 11]]  # (0+4+2+6+2)//4 = 3, (8+12+10+15+2)//4 = 11
    assert levels[2][..., 0].tolist() == [[7]]  # a 1-texel side averaged with itself
    odd = np.zeros((3, 3, 4), np.uint8)
    odd[..., 1] = [[1, 2, 99], [3, 5, 99], [99, 99, 99]]  # the last row and column are left out
    assert derived.mip_chain(odd)[1][..., 1].tolist() == [[3]]  # (1+2+3+5+2)//4
    assert derived.storage_overhead(derived.mip_chain(np.zeros((512, 512, 4), np.uint8))) == pytest.approx(
        1 / 3, abs=1e-5
    )


MIP_HASH = "62a4f112751bda2856a9092a9d9097a97f307e0e269bd8272c4349a213b56f37"
"""SHA-256 of every level of the pyramid of a seeded 300×200 random texture, as the
reference computed it when the GPU read-back test (test_texture_parity) passed."""


def test_mip_pyramid_of_a_large_texture_matches_its_stored_hash():
    image = np.random.default_rng(2026).integers(0, 256, (200, 300, 4), dtype=np.uint8)
    levels = derived.mip_chain(image)
    assert [level.shape[:2] for level in levels] == [
        (200, 300),
        (100, 150),
        (50, 75),
        (25, 37),
        (12, 18),
        (6, 9),
        (3, 4),
        (1, 2),
        (1, 1),
    ]
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(level).tobytes() for level in levels)).hexdigest()
    assert digest == MIP_HASH


def test_srgb_curve_toe_and_knee():
    """12.92·c up to 0.0031308, then 1.055·c^(1/2.4) − 0.055; the two meet there (to 1e-7)."""
    toe = np.array([0.0, 0.001, 0.0031308])
    assert np.allclose(shading.linear_to_srgb(toe), 12.92 * toe)
    knee = 0.0031308
    assert abs(12.92 * knee - (1.055 * knee ** (1 / 2.4) - 0.055)) < 1e-7
    assert shading.linear_to_srgb(np.array([0.5]))[0] == pytest.approx(0.735356983, abs=1e-9)
    assert np.allclose(shading.linear_to_srgb(np.array([-1.0, 2.0])), [0.0, 1.0], atol=1e-15)  # clamped first


def test_shadow_comparison_ties_are_lit_at_zero_bias():
    """reference depth <= stored depth: a point exactly at the stored depth is lit, one a
    float32 step behind it is not (the test parity shares with shadow.glsl's texel_lit)."""
    from shaderlab.reference import shadow

    depth = np.full((1, 4, 4), 8388608, np.int64)
    smap = shadow.ShadowMap(
        depth=depth,
        matrices=np.eye(4, dtype=np.float32)[None],
        ambiguous=np.zeros((1, 4, 4), bool),
        point=False,
        depth_bound=np.ones((1, 4, 4), np.int64),
    )
    stored = shadow.stored_depth(smap, np.array([0]), np.array([1]), np.array([2]))
    behind = np.nextafter(stored, np.float32(1))
    assert shadow.texel_lit(
        smap, np.array([0, 0]), np.array([1, 1]), np.array([2, 2]), np.concatenate([stored, behind])
    ).tolist() == [1.0, 0.0]
