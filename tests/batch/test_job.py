"""Items, the camera helpers, item keys and TOML manifests (their errors name file and key)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shaderlab import batch
from shaderlab.batch.job import ManifestError
from shaderlab.data import BUNNY
from shaderlab.scene import RenderOptions

from .conftest import small_job


def eye(camera):
    return np.linalg.inv(camera.view)[:3, 3]


def test_turntable_views_circle_the_target(bunny_scene):
    items = batch.turntable("t", bunny_scene, views=8, elevation=30.0, options=RenderOptions(width=40, height=20))
    assert [i.name for i in items] == [f"t_{k:03d}" for k in range(8)]
    centre = bunny_scene.bounds.mean(axis=0)
    offsets = np.array([eye(i.camera) - centre for i in items])
    distances = np.linalg.norm(offsets, axis=1)
    assert np.ptp(distances) < 1e-9 * distances[0]
    assert np.allclose(np.degrees(np.arcsin(offsets[:, 1] / distances)), 30.0)
    azimuths = np.degrees(np.arctan2(offsets[:, 0], offsets[:, 2])) % 360
    assert np.allclose(azimuths, np.arange(8) * 45.0)
    assert [i.meta["azimuth"] for i in items] == [45.0 * k for k in range(8)]
    assert items[0].camera.projection[1, 1] / items[0].camera.projection[0, 0] == pytest.approx(2.0)  # aspect 40/20
    with pytest.raises(ValueError, match="strictly between -90 and 90"):
        batch.turntable("t", bunny_scene, views=2, elevation=90.0)


def test_camera_grid_order_and_names(bunny_scene):
    items = batch.camera_grid("g", bunny_scene, azimuths=3, elevations=[-10.0, 40.0])
    assert [(i.meta["azimuth"], i.meta["elevation"]) for i in items] == [
        (0.0, -10.0),
        (120.0, -10.0),
        (240.0, -10.0),
        (0.0, 40.0),
        (120.0, 40.0),
        (240.0, 40.0),
    ]
    assert len({i.name for i in items}) == 6


def test_item_keys_follow_the_content(bunny_scene):
    a, b = small_job(bunny_scene, views=2)
    key = batch.item_key(a)
    assert batch.item_key(a) == key and batch.item_key(b) != key  # another camera
    assert (
        batch.item_key(batch.Item("other", a.scene, a.camera, a.options, a.outputs, a.formats)) == key
    )  # not the name
    for change in (dict(options=a.options.with_(shading="flat")), dict(outputs=("color",)), dict(formats=("png",))):
        fields = (
            dict(name=a.name, scene=a.scene, camera=a.camera, options=a.options, outputs=a.outputs, formats=a.formats)
            | change
        )
        assert batch.item_key(batch.Item(**fields)) != key, change
    # the same content loaded twice is the same scene
    from shaderlab.scene import Camera, Material, Mesh, PointLight, Scene

    mesh = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6)))
    again = Scene(meshes=(mesh,), lights=(PointLight(position=(0.3, 0.4, 0.5)),), camera=Camera.framing(mesh.bounds))
    assert batch.scene_key(again) == batch.scene_key(bunny_scene)
    moved = Scene(
        meshes=(mesh.with_(positions=mesh.positions + np.float32(1e-3)),), lights=again.lights, camera=again.camera
    )
    assert batch.scene_key(moved) != batch.scene_key(bunny_scene)


def test_item_names_and_duplicates(tmp_path, bunny_scene):
    for bad in ("", "../x", "a/b", ".hidden"):
        with pytest.raises(ValueError, match="plain file-name prefix"):
            batch.Item(bad, bunny_scene)
    items = small_job(bunny_scene, views=2)
    with pytest.raises(ValueError, match="two items are named 'bunny_000'"):
        batch.run(items + items[:1], tmp_path / "out", workers=0)
    assert not (tmp_path / "out").exists()  # refused before anything was made


def write(tmp_path, text: str, name: str = "job.toml"):
    (tmp_path / "bunny.obj").write_bytes(BUNNY.read_bytes())
    path = tmp_path / name
    path.write_text(text)
    return path


def test_manifest_makes_the_same_items_as_python(tmp_path):
    path = write(
        tmp_path,
        """
outputs = ["color", "depth"]
[render]
width = 48
height = 32
[[turntable]]
name = "spin"
scene = "bunny.obj"
views = 4
elevation = 10.0
[[grid]]
name = "grid"
scene = "bunny.obj"
azimuths = [0.0, 90.0]
elevations = [0.0, 45.0]
formats = ["npz"]
[[item]]
name = "front"
scene = "bunny.obj"
camera = { eye = [0.0, 0.1, 0.5], target = [0.0, 0.1, 0.0] }
render = { shading = "flat", width = 16, height = 16 }
""",
    )
    items = batch.load_manifest(path)
    assert [i.name for i in items] == [
        "front",
        "spin_000",
        "spin_001",
        "spin_002",
        "spin_003",
        "grid_000",
        "grid_001",
        "grid_002",
        "grid_003",
    ]
    front = items[0]
    assert (front.options.width, front.options.shading, front.outputs) == (16, "flat", ("color", "depth"))
    assert np.allclose(eye(front.camera), [0.0, 0.1, 0.5])
    spin = items[1:5]
    assert spin[0].options.shading == "phong" and (spin[0].options.width, spin[0].options.height) == (48, 32)
    python = batch.turntable(
        "spin", spin[0].scene, views=4, elevation=10.0, options=spin[0].options, outputs=("color", "depth")
    )
    assert [batch.item_key(i) for i in python] == [batch.item_key(i) for i in spin]
    assert items[5].formats == ("npz",) and items[5].meta == {"azimuth": 0.0, "elevation": 0.0}
    assert spin[0].scene is spin[3].scene  # loaded once for all the views


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "[[turntable]]\nname = 'a'\nscene = 'bunny.obj'\nviews = 2\ncolour = 1\n",
            r"job.toml: \[\[turntable\]\] #1 \('a'\): unknown key colour",
        ),
        (
            "[[item]]\nname = 'a'\nscene = 'bunny.obj'\n[[item]]\nname = 'b'\nscene = 'bunny.obj'\nrender = { widht = 3 }\n",
            r"\[\[item\]\] #2 \('b'\) render: unknown key widht",
        ),
        (
            "[[item]]\nname = 'a'\nscene = 'nowhere.obj'\n",
            r"\[\[item\]\] #1 \('a'\): scene 'nowhere.obj': .*nowhere.obj",
        ),
        ("[[item]]\nname = 'a'\nscene = 'bunny.obj'\noutputs = ['colour']\n", r"\('a'\): unknown output 'colour'"),
        (
            "[[item]]\nname = 'a'\nscene = 'bunny.obj'\n\n[[item]]\nname = 'a'\nscene = 'bunny.obj'\n",
            r"job.toml: two items are named 'a'",
        ),
        (
            "[[item]]\nname = 'a'\nscene = 'bunny.obj'\ncamera = { target = [0, 0, 0] }\n",
            r"camera must be a table with eye",
        ),
        ("[item]\nname = 'a'\n", r"\[item\] is a single table; write \[\[item\]\]"),
        ("[[grid]]\nname = 'g'\nscene = 'bunny.obj'\nazimuths = 2\n", r"a grid needs azimuths .* and elevations"),
        ("[[turntable]]\nname = 'a'\nscene = 'bunny.obj'\nviews = 0\n", r"views must be a positive integer"),
        ("[[item]]\nname = 'a'\nscene = 'bunny.obj'\nrender = { width = -1 }\n", r"RenderOptions.width"),
        ("[[item]]\nname = 'a'\n", r"#1 \('a'\): needs scene"),
        ("outputs = ['color']\n", r"no \[\[item\]\], \[\[turntable\]\] or \[\[grid\]\] tables"),
        ("[[item]]\nname = 'a'\nscene = 'bunny.obj'\nviews = [\n]]\n", r"job.toml: not valid TOML: .*at line 5"),
    ],
)
def test_manifest_errors_name_file_and_key(tmp_path, text, message):
    with pytest.raises(ManifestError, match=message):
        batch.load_manifest(write(tmp_path, text))


def test_orbit_camera_frames_the_whole_box(bunny_scene):
    """Every corner of the box projects inside the view, from any direction."""
    lo, hi = bunny_scene.bounds
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for azimuth in range(0, 360, 30):
        for elevation in (-60.0, 0.0, 75.0):
            camera = batch.orbit_camera(bunny_scene.bounds, azimuth, elevation, aspect=1.5)
            clip = corners @ (camera.projection @ camera.view).T
            ndc = clip[:, :3] / clip[:, 3:]
            assert np.all(np.abs(ndc) <= 1.0), (azimuth, elevation)
    assert math.isfinite(batch.orbit_camera(bunny_scene.bounds, 0, 0, distance=5.0).view[2, 3])
