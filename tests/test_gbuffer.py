"""The G-buffer helpers: linear depth from the depth buffer under both depth conventions,
and the point cloud from depth, against the position output (reference frames: the math,
not a driver)."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import conventions, gbuffer, reference
from shaderlab.io import scenefile


@pytest.fixture(scope="module")
def demo():
    scene, options = scenefile.demo_scene(aspect=1.6)
    return scene, options.with_(width=96, height=60)


def _eye_depth(scene, position):
    """−z in eye space of world positions (H, W, 3): what linear_depth must give."""
    p = np.concatenate([position.astype(np.float64), np.ones(position.shape[:2] + (1,))], axis=2)
    return -(p @ scene.camera.view.T)[..., 2]


@pytest.mark.parametrize("convention", list(conventions.DEPTH_CONVENTIONS))
def test_linear_depth_and_point_cloud_agree_with_the_position_output(demo, convention):
    scene, options = demo
    options = options.with_(depth_convention=convention, outputs=("color", "depth", "triangle_id", "position"))
    frame = reference.render(scene, options)
    drawn = frame.covered
    depth = gbuffer.linear_depth(frame, scene.camera, options)
    assert np.isnan(depth[~drawn]).all() and not np.isnan(depth[drawn]).any()
    expected = _eye_depth(scene, frame.position)[drawn]
    # Bound: the stored depth is 24-bit, so d is off by up to half a unit plus the rounding of the
    # plane (one unit: compare's depth bound), i.e. 1.5/(2^24 - 1) in window depth; eye z moves by
    # dz/dd times that, dz/dd = z^2 (f - n)/(f n) / window scale for a perspective camera (n = 0.1,
    # f = 20 here). The position output itself is float32 (u·|p|).
    near, far = 0.1, 20.0
    scale = conventions.DEPTH_CONVENTIONS[convention].window_z[0]
    dz_dd = expected**2 * (far - near) / (far * near) / (2 * scale)
    bound = 1.5 / conventions.DEPTH_MAX * dz_dd + 2.0**-22 * np.abs(expected)
    error = np.abs(depth[drawn] - expected)
    assert (error <= bound).all(), (error / bound).max()
    assert 1e-3 < (error / bound).max() <= 1.0  # the bound is tight enough to mean something
    points, colors = gbuffer.point_cloud(frame, scene.camera, options, colors=True)
    assert points.shape == (int(drawn.sum()), 3) and colors.shape == (len(points), 4)
    assert np.array_equal(colors, frame.color[drawn])
    # each point lies on the pixel's view ray, off along it by the depth error above
    along = np.linalg.norm(points - frame.position[drawn], axis=1)
    assert (along <= bound * 2).all()  # |ray| / |view-axis component| ≤ 2 at a 40° field of view


def test_linear_depth_is_exact_for_known_planes():
    from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

    square = Mesh(
        positions=[[-5, -5, -3.0], [5, -5, -3.0], [5, 5, -3.0], [-5, 5, -3.0]],
        faces=[[0, 1, 2], [0, 2, 3]],
        material=Material(),
    )
    camera = Camera.look_at(eye=(0, 0, 0), target=(0, 0, -1), near=0.5, far=10.0)
    for convention in conventions.DEPTH_CONVENTIONS:
        options = RenderOptions(width=8, height=8, depth_convention=convention, outputs=("depth",))
        frame = reference.render(Scene(meshes=(square,), camera=camera), options)
        assert np.allclose(gbuffer.linear_depth(frame, camera, options), 3.0, rtol=0, atol=3.0**2 * 2e-6)


def test_linear_depth_asks_for_depth(demo):
    scene, options = demo
    frame = reference.render(scene, options.with_(outputs=("color",)))
    with pytest.raises(ValueError, match="has no depth"):
        gbuffer.linear_depth(frame, scene.camera, options)
