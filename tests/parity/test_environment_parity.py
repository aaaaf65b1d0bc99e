"""Environment-mapping parity: a mirror sphere, a glass sphere seen through and from
behind (total internal reflection), and the skybox, per cube-map filter, on every driver.
Outside the ambiguous band (directions near a cube edge, a texel boundary, a level switch,
a seamless footprint's corner, the critical angle: reference.environment.lookup_ambiguous)
the face and texel chosen are equal, so nearest filters differ only by the Phong part's
rounding; each test asserts what was measured (tests/parity/claims.py)."""

import numpy as np
import pytest

from shaderlab import reference, shapes
from shaderlab.reference import environment
from shaderlab.scene import Camera, CubeMap, Material, Mesh, PointLight, RenderOptions, Scene

from ..conftest import assert_parity
from .claims import claim_for, table


def checker_faces(size=32):
    """Six faces, each its own colour, checkered in 2×2-texel squares, green rising along s
    and blue along t: a wrong face, orientation or texel shows."""
    colours = [(255, 60, 60), (60, 255, 255), (60, 255, 60), (255, 60, 255), (60, 60, 255), (255, 255, 60)]
    y, x = np.mgrid[0:size, 0:size]
    check = ((x // 2 + y // 2) % 2)[..., None]
    faces = []
    for base in colours:
        img = np.where(check, np.array(base), np.array(base) // 3).astype(np.int64)
        img[..., 1] = np.clip(img[..., 1] + x * 96 // size, 0, 255)
        img[..., 2] = np.clip(img[..., 2] + y * 96 // size, 0, 255)
        faces.append(np.dstack([img, np.full((size, size), 255)]).astype(np.uint8))
    return np.stack(faces)


FACES = checker_faces()


def spheres_scene(filter):
    p, f = shapes.icosphere(3)
    mirror = Mesh(positions=p * 0.8 + [-0.9, 0, 0], faces=f, material=Material(reflectivity=0.9), name="mirror")
    glass = Mesh(positions=p * 0.8 + [0.9, 0, 0], faces=f, material=Material(transmission=0.95, ior=1.5), name="glass")
    return Scene(
        meshes=(mirror, glass),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0, 0.5, 4), target=(0, 0, 0), fov_y=45, aspect=4 / 3),
        environment=CubeMap(faces=FACES, filter=filter),
    )


# (max colour difference outside ambiguous pixels, % of them exactly equal, % ambiguous at most),
# measured on llvmpipe (EGL, OSMesa) and softpipe; the ambiguous shares are the same on both.
SPHERES = {
    "nearest": table({"llvmpipe": (0, 100.0, 5.1), "softpipe": (0, 100.0, 5.1), "exact": (0, 100.0, 5.1)}),
    "bilinear": table({"llvmpipe": (1, 99.85, 0.4), "softpipe": (1, 99.85, 0.4), "exact": (1, 99.85, 0.4)}),
    "nearest_mipmap": table(
        {
            "llvmpipe": (0, 100.0, 7.1),
            "softpipe": (0, 100.0, 7.1),
            "exact/llvmpipe": (0, 100.0, 7.1),
            "exact": (59, 99.8, 7.1),
        }
    ),
    "trilinear": table(
        {
            "llvmpipe": (1, 99.85, 0.9),
            "softpipe": (1, 99.85, 0.9),
            "exact/llvmpipe": (1, 99.85, 0.9),
            "exact": (37, 98.0, 0.9),
        }
    ),
}
"""160×120 Phong, a 32² checker cube; the skybox fills most of the frame. The nearest
filters are exact outside the band (the face and texel chosen equal), the linear ones
within one unit. Under exact, whose dFdx is the fine one, softpipe's coarse derivatives
(Profile.shader_derivatives) move the mipmapped lookups' level: up to 59 units there."""


@pytest.mark.parametrize("filter", list(SPHERES))
def test_mirror_glass_and_skybox(renderer, profile, filter):
    scene = spheres_scene(filter)
    options = RenderOptions(width=160, height=120, shading="phong", profile=profile.name)
    ref = reference.render(scene, options)
    gpu = renderer.render(scene, options)
    assert_parity(gpu, ref, f"environment {filter} {profile.name}", claim_for(SPHERES[filter], renderer, profile))


def test_a_wrong_face_table_fails(renderer, monkeypatch):
    """The judge is not fooled by a reference that mirrors a face: +x's sc taken as +rz
    instead of the specification's −rz differs from the driver at most of that face's
    pixels, outside the ambiguous band."""
    scene = spheres_scene("nearest")
    options = RenderOptions(width=160, height=120, shading="phong", profile=renderer.profile.name)
    gpu = renderer.render(scene, options)
    flipped = environment._SC.copy()
    flipped[0, 1] = -flipped[0, 1]
    monkeypatch.setattr(environment, "_SC", flipped)
    ref = reference.render(scene, options)
    assert not reference.compare(gpu, ref).passed


def test_the_gpu_refuses_per_vertex_terms(renderer):
    scene = spheres_scene("nearest")
    for render in (renderer.render, reference.render):
        with pytest.raises(ValueError, match="lights per pixel"):
            render(scene, RenderOptions(width=16, height=16, shading="gouraud"))
