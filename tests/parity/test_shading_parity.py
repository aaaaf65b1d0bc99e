"""Shading parity per mode: ids and depth exact (the raster core), then colour within the
mode's bound outside ambiguous pixels: unlit 0, flat and Gouraud 1, Phong 2 (unorm8 units).
Parametrised over every registered shading mode (registry.SHADING_MODES)."""

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.reference import shapes, transforms as T
from shaderlab.reference.data import BUNNY
from shaderlab.reference.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene

from shaderlab.reference.registry import SHADING_MODES

from ..conftest import assert_parity



def _scenes():
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.55), ks=0.4, shininess=24))
    key = PointLight(position=(6, 10, 12), intensity=0.9)
    fill = DirectionalLight(direction=(1, -0.3, -0.6), color=(0.35, 0.45, 0.9), intensity=0.6)
    yield "bunny", Scene(meshes=(bunny,), lights=(key, fill),
                         camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)))
    p, f = shapes.icosphere(3)
    sphere = Mesh(positions=p, faces=f, material=Material(color=(0.3, 0.6, 0.9), ks=0.6, shininess=64))
    yield "icosphere", Scene(meshes=(sphere,), lights=(PointLight(position=(2, 3, 4)),),
                             camera=Camera.look_at(eye=(0.4, 0.3, 3.2)))
    p, f = shapes.cube(1.2)
    cube = Mesh(positions=p, faces=f, material=Material(color=(0.9, 0.4, 0.3), ks=0.5, shininess=16),
                model=T.compose(T.rotate_y(35), T.rotate_x(25)))
    yield "cube", Scene(meshes=(cube,), lights=(PointLight(position=(3, 2, 5), attenuation=(1, 0.05, 0.01)),),
                        camera=Camera.look_at(eye=(0.0, 0.5, 3.5)))
    rng = np.random.default_rng(4)
    lights = tuple(PointLight(position=rng.uniform(-5, 5, 3) + [0, 3, 3], color=rng.uniform(0.2, 1, 3),
                              intensity=0.35, attenuation=(1, 0.02, 0.01)) for _ in range(7))
    lights += (DirectionalLight(direction=(0, -1, -0.2), intensity=0.3),)
    p, f = shapes.icosphere(3, 0.6)
    meshes = (Mesh(positions=p, faces=f, material=Material(color=(0.8, 0.8, 0.8), ks=0.5, shininess=40),
                   model=T.translate(-0.7, 0, 0)),
              bunny.with_(model=T.compose(T.translate(0.7, -0.5, 0), T.scale(0.12))))
    yield "eight_lights", Scene(meshes=meshes, lights=lights, camera=Camera.look_at(eye=(0, 0.4, 3.4)))


SCENES = dict(_scenes())


@pytest.mark.parametrize("mode", SHADING_MODES.names())
@pytest.mark.parametrize("name", list(SCENES))
def test_shading_parity(renderer, name, mode):
    options = RenderOptions(width=200, height=160, shading=mode, profile=renderer.profile)
    scene = SCENES[name]
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    report = assert_parity(gpu, ref, f"shading_{name}_{mode}", color_tolerance=SHADING_MODES[mode].color_bound)
    print(f"{name:>12} {mode:>8}: max colour diff {report.color_max_diff}, "
          f"{100 * report.color_exact_fraction:.3f}% exactly equal, ambiguous {report.ambiguous_fraction:.3%}")


@pytest.mark.parametrize("variant", [{"specular": "blinn-phong"}, {"color_space": "srgb"}])
def test_specular_model_and_srgb_parity(renderer, variant):
    scene = SCENES["bunny"]
    for mode in ("gouraud", "phong"):
        options = RenderOptions(width=160, height=160, shading=mode, profile=renderer.profile, **variant)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = assert_parity(gpu, ref, f"shading_{mode}_{'_'.join(variant.values())}", color_tolerance=SHADING_MODES[mode].color_bound)
        print(f"{mode} {variant}: max colour diff {report.color_max_diff}, {100 * report.color_exact_fraction:.3f}% equal")


def test_flat_one_colour_per_triangle_on_the_gpu(renderer):
    scene = SCENES["icosphere"]
    gpu = renderer.render(scene, RenderOptions(width=160, height=160, shading="flat"))
    hit = gpu.triangle_id >= 0
    ids, colors = gpu.triangle_id[hit], gpu.color[hit].astype(np.int64)
    key = colors[:, 0] << 16 | colors[:, 1] << 8 | colors[:, 2]
    per_triangle = {t: np.unique(key[ids == t]) for t in np.unique(ids)}
    assert all(len(v) == 1 for v in per_triangle.values())
