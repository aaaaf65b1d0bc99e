"""The package's front door: `from shaderlab import ...` as the README's first example
writes it gives the picture a newcomer hopes for (framed, lit, shaded), at parity; the
trimesh bridge; and an extra's absence named in one line."""

from __future__ import annotations

import sys

import numpy as np
import pytest

FRONT_DOOR = """
from shaderlab import Camera, Material, Mesh, PointLight, RenderOptions, Scene, compare, reference, render
from shaderlab.data import BUNNY

mesh = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6)))
scene = Scene(meshes=(mesh,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(mesh))
options = RenderOptions(width=128, height=128, shading="phong")
gpu = render(scene, options)
ref = reference.render(scene, options)
report = compare(gpu, ref, color_tolerance=2)  # Phong's bound: float32 lighting may round either way
"""


def test_the_front_door_example_is_framed_lit_shaded_and_at_parity():
    namespace: dict = {}
    exec(FRONT_DOOR, namespace)
    gpu, report = namespace["gpu"], namespace["report"]
    assert report.passed, report.summary()
    covered = gpu.triangle_id >= 0
    # framed: the bunny fills a good part of the frame and touches no border
    assert 0.15 < covered.mean() < 0.7
    assert not (covered[0].any() or covered[-1].any() or covered[:, 0].any() or covered[:, -1].any())
    # lit and shaded: the surface's brightness varies, from shade to highlight
    luminance = gpu.color[covered][:, :3].astype(float).mean(axis=1)
    assert luminance.max() - luminance.min() > 100
    assert np.all(gpu.color[~covered][:, 3] == 0) or np.all(gpu.color[~covered] == gpu.color[0, 0])


def test_camera_framing_takes_a_mesh_a_scene_or_a_box():
    from shaderlab import Camera, Mesh, Scene
    from shaderlab.data import BUNNY

    mesh = Mesh.load(BUNNY)
    by_box = Camera.framing(mesh.bounds)
    for target in (mesh, Scene(meshes=(mesh,))):
        camera = Camera.framing(target)
        assert np.array_equal(camera.view, by_box.view) and np.array_equal(camera.projection, by_box.projection)


def test_camera_framing_refuses_what_it_cannot_frame():
    """A box of the wrong shape, not finite or inside out, a zero direction or a field of view
    out of range is named (it was "not enough values to unpack" for an empty point array)."""
    from shaderlab import Camera

    unit = [[0.0, 0, 0], [1, 1, 1]]
    for box in (np.zeros((0, 3)), [[0.0, 0, 0], [1, 1, np.inf]], [[1.0, 1, 1], [0, 0, 0]], np.zeros((3, 3))):
        with pytest.raises(ValueError, match=r"a \(2, 3\) box of finite min and max corners"):
            Camera.framing(box)
    with pytest.raises(ValueError, match="direction must be a non-zero vector"):
        Camera.framing(unit, direction=(0, 0, 0))
    for fov_y, aspect in ((0.0, 1.0), (180.0, 1.0), (40.0, 0.0)):
        with pytest.raises(ValueError, match=r"fov_y must lie in \(0, 180\)"):
            Camera.framing(unit, fov_y=fov_y, aspect=aspect)
    Camera.framing([[0.0, 0, 0], [0, 0, 0]])  # a single point is framed (as a tiny sphere)


def test_a_mesh_goes_to_trimesh_and_back_unchanged():
    trimesh = pytest.importorskip("trimesh")
    from shaderlab import Mesh
    from shaderlab.data import BUNNY

    mesh = Mesh.load(BUNNY)
    tm = mesh.to_trimesh()
    assert isinstance(tm, trimesh.Trimesh)
    back = Mesh.from_trimesh(tm, material=mesh.material)
    assert np.array_equal(back.positions, mesh.positions) and np.array_equal(back.faces, mesh.faces)
    assert np.allclose(back.normals, mesh.normals)
    box = Mesh.from_trimesh(trimesh.creation.box())
    assert len(box.faces) == 12 and box.uvs is None


def test_a_missing_extra_is_named_with_its_pip_command(monkeypatch):
    from shaderlab import Mesh
    from shaderlab.data import BUNNY
    from shaderlab.extras import MissingExtra

    monkeypatch.setitem(sys.modules, "trimesh", None)  # as if not installed: importing it fails
    with pytest.raises(MissingExtra, match=r"shaderlab\[formats\]") as caught:
        Mesh.load(BUNNY).to_trimesh()
    assert "\n" not in str(caught.value)


def test_the_face_is_lazy_and_names_what_it_lacks():
    import shaderlab

    assert {"Scene", "Mesh", "render", "compare", "gl", "reference"} <= set(dir(shaderlab))
    with pytest.raises(AttributeError, match="no attribute 'Sceen'"):
        shaderlab.Sceen  # noqa: B018
