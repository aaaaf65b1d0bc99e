import numpy as np
import pytest

from shaderlab.data import DATA_DIR
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.scene import DirectionalLight, PointLight


def test_demo_scene_file():
    scene, options = load_scene(DATA_DIR / "demo.toml")
    assert [m.name for m in scene.meshes] == ["bunny.obj", "grid", "cube", "icosphere"]
    assert scene.meshes[1].material.texture.filter == "trilinear" and scene.meshes[1].uvs.max() == 6.0
    assert isinstance(scene.lights[0], PointLight) and isinstance(scene.lights[1], DirectionalLight)
    assert (options.width, options.height, options.shading) == (640, 400, "phong")
    assert np.isclose(scene.camera.projection[1, 1] / scene.camera.projection[0, 0], 640 / 400)


def _write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_minimal_scene_frames_itself(tmp_path):
    scene, options = load_scene(_write(tmp_path, '[[mesh]]\nshape = "cube"\n'))
    assert len(scene.meshes) == 1 and options.shading == "unlit"


@pytest.mark.parametrize(
    "text, message",
    [
        ('[[mesh]]\nshape = "cube"\ncolour = 1\n', r"\[\[mesh\]\] #1: unknown key colour"),
        ('[[mesh]]\nshape = "dodecahedron"\n', "unknown shape 'dodecahedron'"),
        ('[[mesh]]\nfile = "missing.obj"\n', "mesh file not found"),
        ('[[mesh]]\nshape = "cube"\n[[light]]\ntype = "area"\n', r"\[\[light\]\] #1: type must be"),
        ('[[mesh]]\nshape = "cube"\n[render]\nshading = "toon"\n', "RenderOptions.shading"),
        ('[[mesh]]\nshape = "cube"\n[camera]\nfov_y = 30\n', r"\[camera\] needs 'eye'"),
        ("[camera]\neye = [0, 0, 3]\n", "no \\[\\[mesh\\]\\] tables"),
        ('[[mesh]\nshape = "cube"\n', "not valid TOML"),
        ('[[mesh]]\nshape = "cube"\nmaterial = { ks = -1 }\n', "Material.ks"),
    ],
)
def test_errors_name_the_file_and_the_place(tmp_path, text, message):
    with pytest.raises((SceneFileError, FileNotFoundError), match=message) as e:
        load_scene(_write(tmp_path, text))
    assert "scene.toml" in str(e.value) or "missing.obj" in str(e.value)


def test_a_scene_file_that_is_not_utf8_or_not_a_file_is_named(tmp_path):
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes('[[mesh]]\nshape = "cube"\nname = "caf\u00e9"\n'.encode("latin-1"))
    with pytest.raises(
        SceneFileError, match=r"latin1.toml: not a UTF-8 text file \(invalid continuation byte at byte 35\)"
    ):
        load_scene(latin1)
    with pytest.raises(FileNotFoundError, match="scene file not found: .*"):
        load_scene(tmp_path / "missing.toml")
    with pytest.raises(SceneFileError, match=rf"{tmp_path}: is a directory, not a scene file"):
        load_scene(tmp_path)


def test_textures_and_generated_uvs_in_scene_files(tmp_path):
    from PIL import Image

    Image.fromarray(np.full((8, 8, 3), 200, np.uint8)).save(tmp_path / "t.png")
    path = _write(
        tmp_path,
        '[[mesh]]\nshape = "icosphere"\nuvs = "spherical"\nuv_scale = 2.0\n'
        'material = { texture = { file = "t.png", filter = "nearest", wrap = "mirror" } }\n',
    )
    scene, _ = load_scene(path)
    mesh = scene.meshes[0]
    assert mesh.material.texture.filter == "nearest" and mesh.material.texture.wrap == "mirror"
    assert mesh.uvs.max() > 1.5
    with pytest.raises(SceneFileError, match="uvs must be one of"):
        load_scene(_write(tmp_path, '[[mesh]]\nshape = "cube"\nuvs = "cubic"\n'))
    with pytest.raises(FileNotFoundError, match="missing.png"):
        load_scene(
            _write(tmp_path, '[[mesh]]\nshape = "cube"\nuvs = "planar"\nmaterial = { texture = "missing.png" }\n')
        )
    with pytest.raises(SceneFileError, match="has no uvs"):
        load_scene(_write(tmp_path, '[[mesh]]\nshape = "cube"\nmaterial = { texture = "t.png" }\n'))


def test_spot_lights_and_shadows_in_scene_files(tmp_path):
    scene, options = load_scene(
        _write(
            tmp_path,
            '[render]\nshading = "phong"\nshadows = true\nshadow_filter = "pcf"\n'
            '[[mesh]]\nshape = "cube"\n[[light]]\ntype = "spot"\n'
            "position = [0, 3, 0]\nouter_angle = 25\n",
        )
    )
    assert options.shadows and options.shadow_filter == "pcf"
    assert type(scene.lights[0]).__name__ == "SpotLight" and scene.lights[0].outer_angle == 25
