"""The scene files' patch and terrain shapes: teapot, bezier_patch, terrain."""

import numpy as np
import pytest

from shaderlab.curves import PatchMesh
from shaderlab.io.scenefile import SceneFileError, load_scene


def scene(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return load_scene(path)


def test_teapot_bezier_patch_and_terrain(tmp_path):
    s, _ = scene(
        tmp_path,
        """
[[mesh]]
shape = "teapot"
level = 5
scale = 0.5
material = { color = [0.9, 0.5, 0.2] }

[[mesh]]
shape = "bezier_patch"
control_points = [[[0, 0, 0], [1, 0, 0]], [[0, 0, 1], [1, 1, 1]]]
level = 3

[[mesh]]
shape = "terrain"
levels = 3
seed = 7
height = 0.25
""",
    )
    teapot, patch, terrain = s.meshes
    assert isinstance(teapot, PatchMesh) and teapot.level == 5 and len(teapot.patches) == 32
    assert teapot.name == "teapot" and teapot.material.color[:3] == (0.9, 0.5, 0.2)
    assert np.allclose(teapot.model[:3, :3], np.eye(3) * 0.5)
    assert isinstance(patch, PatchMesh) and patch.positions.shape == (16, 3)
    assert np.allclose(patch.patches[0, -1, -1], [1, 1, 1])  # a bilinear net, elevated to bicubic
    assert terrain.positions.shape == (81, 3) and np.isclose(np.abs(terrain.positions[:, 1]).max(), 0.25)


@pytest.mark.parametrize(
    "text, message",
    [
        ('[[mesh]]\nshape = "teapot"\nlevel = 0\n', "level must be an integer in 1..64"),
        ('[[mesh]]\nshape = "teapot"\nlevels = 3\n', r"\[\[mesh\]\] #1: unknown key levels"),
        ('[[mesh]]\nshape = "bezier_patch"\ncontrol_points = [[1, 2], [3, 4]]\n', "control_points must have shape"),
        ('[[mesh]]\nshape = "bezier_patch"\ncontrol_points = [[[0, 0], [1, 0]], [[0, 1], [1, 1]]]\n', "3-D points"),
        ('[[mesh]]\nshape = "terrain"\nroughness = -1\n', "roughness must be in"),
    ],
)
def test_bad_shape_parameters_name_the_file(tmp_path, text, message):
    with pytest.raises(SceneFileError, match=message) as e:
        scene(tmp_path, text)
    assert "scene.toml" in str(e.value)
