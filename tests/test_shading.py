"""Analytic checks of the lighting model that need no GPU."""

import numpy as np
import pytest

from shaderlab import derived, reference, shapes
from shaderlab import transforms as T
from shaderlab.conventions import to_unorm8
from shaderlab.reference import shading
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene


def _sphere_facing_camera(material, lights, size=101, subdivisions=4):
    """An icosphere with a vertex exactly on the axis towards a distant camera on +z, so
    that the centre pixel sees the point whose normal points at the camera."""
    p, f = shapes.icosphere(subdivisions)
    top = p[0] / np.linalg.norm(p[0])
    axis = np.cross(top, [0, 0, 1.0])
    angle = np.degrees(np.arccos(np.clip(top @ [0, 0, 1.0], -1, 1)))
    p = T.transform_points(T.rotate(axis, angle), p)
    p[0] = [0, 0, 1.0]
    camera = Camera.look_at(eye=(0, 0, 40.0), target=(0, 0, 0), fov_y=4.0, near=30, far=50)
    scene = Scene(meshes=(Mesh(positions=p, faces=f, material=material),), lights=lights, camera=camera)
    return scene, RenderOptions(width=size, height=size, shading="phong")


def test_sphere_lit_head_on_gives_ka_kd_ks_at_its_centre():
    m = Material(color=(1, 1, 1), ka=0.1, kd=0.5, ks=0.3, shininess=20)
    light = DirectionalLight(direction=(0, 0, -1), color=(1.0, 0.8, 0.6), intensity=0.9)
    scene, options = _sphere_facing_camera(m, (light,))
    frame = reference.render(scene, options)
    centre = frame.color[50, 50, :3]
    radiance = np.array(light.color) * light.intensity
    expected = to_unorm8(np.clip((m.ka + m.kd + m.ks) * radiance, 0, 1))  # n·l = 1 and r·v = 1 there
    assert centre.tolist() == expected.tolist()


def test_surface_facing_away_gets_ambient_only():
    m = Material(color=(0.6, 0.5, 0.4), ka=0.3, kd=0.6, ks=0.8, shininess=8)
    light = DirectionalLight(direction=(0, 0, 1), intensity=1.0)  # from behind the sphere
    scene, options = _sphere_facing_camera(m, (light,))
    frame = reference.render(scene, options)
    covered = frame.triangle_id >= 0
    expected = to_unorm8(m.ka * np.array(m.color[:3]))
    assert (frame.color[covered][:, :3] == expected).all()


def test_no_specular_when_the_light_is_behind():
    n = np.array([[0, 0, 1.0]])
    lights = derived.LightArrays.from_lights([DirectionalLight(direction=(0, 0, 1))])
    material = {
        "color": np.ones((1, 3)),
        "ka": np.zeros(1),
        "kd": np.zeros(1),
        "ks": np.ones(1),
        "shininess": np.ones(1),
    }
    # the eye sits exactly where the mirror direction would point if the light counted
    lit = shading.phong_lighting([[0, 0, 0]], n, (0, 0, -5), material, lights)
    assert np.allclose(lit, 0)


@pytest.mark.parametrize("specular", ["phong", "blinn-phong"])
def test_highlight_sits_where_r_dot_v_is_one(specular):
    """A distant camera and a directional light 30 degrees off axis: the brightest pixel
    of a specular-only sphere is where its normal is the half vector of l and v."""
    m = Material(color=(1, 1, 1), ka=0, kd=0, ks=1, shininess=200)
    light_dir = np.array([np.sin(np.radians(30)), 0, np.cos(np.radians(30))])  # towards the light
    scene, options = _sphere_facing_camera(m, (DirectionalLight(direction=-light_dir),), size=201, subdivisions=5)
    frame = reference.render(scene, options.with_(specular=specular))
    h = light_dir + [0, 0, 1]
    h /= np.linalg.norm(h)  # the sphere point whose normal is h
    mvp = scene.camera.projection @ scene.camera.view
    ndc = T.transform_points(mvp, h[None])[0]
    expected = ((ndc[0] + 1) * 100.5 - 0.5, (1 - ndc[1]) * 100.5 - 0.5)  # (column, row), row 0 at the top
    intensity = frame.color[..., 0].astype(float)
    row, col = np.unravel_index(np.argmax(intensity), intensity.shape)
    assert abs(col - expected[0]) <= 1.5 and abs(row - expected[1]) <= 1.5


def test_point_light_attenuation():
    lights = derived.LightArrays.from_lights([PointLight(position=(0, 0, 2), attenuation=(1, 0.5, 0.25))])
    material = {
        "color": np.ones((1, 3)),
        "ka": np.ones(1),
        "kd": np.zeros(1),
        "ks": np.zeros(1),
        "shininess": np.ones(1),
    }
    lit = shading.phong_lighting([[0, 0, 0]], [[0, 0, 1.0]], (0, 0, 5), material, lights)
    assert np.allclose(lit, 1 / (1 + 0.5 * 2 + 0.25 * 4))


def test_srgb_transfer_function():
    c = np.array([0.0, 0.002, 0.0031308, 0.18, 0.5, 1.0])
    s = shading.linear_to_srgb(c)
    assert np.allclose(s[[0, 5]], [0, 1]) and np.isclose(s[1], 0.02584)
    assert np.isclose(s[3], 0.46135, atol=1e-4) and np.isclose(s[4], 0.73536, atol=1e-4)
    assert np.all(np.diff(s) > 0)


def test_flat_shading_one_colour_per_triangle():
    p, f = shapes.icosphere(2)
    scene = Scene(
        meshes=(Mesh(positions=p, faces=f),),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0, 0, 3.5)),
    )
    frame = reference.render(scene, RenderOptions(width=128, height=128, shading="flat"))
    ids = frame.triangle_id[frame.triangle_id >= 0]
    colors = frame.color[frame.triangle_id >= 0]
    for t in np.unique(ids):
        assert len(np.unique(colors[ids == t], axis=0)) == 1


def test_lights_and_materials_are_validated():
    with pytest.raises(ValueError, match="Material.ks"):
        Material(ks=-1)
    with pytest.raises(ValueError, match="attenuation"):
        PointLight(attenuation=(0, 0, 0))
    with pytest.raises(ValueError, match="direction"):
        DirectionalLight(direction=(0, 0, 0))
    with pytest.raises(ValueError, match="at most 16 lights"):
        Scene(lights=[PointLight()] * 17)
    with pytest.raises(ValueError, match="shading"):
        RenderOptions(shading="toon")
