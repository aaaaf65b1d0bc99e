"""Cases the fuzz found and shrank, kept as explicit tests.

The first two are legal differences, not bugs: places where the lighting model itself is
discontinuous or undefined, so a float32 and a float64 evaluation of the same formula may
land on opposite sides. Each test pins that the difference is confined to the
singularity (the same scene moved off it by a hair matches), which is why the random
scenes are drawn in general position (scenes.GENERIC). The third was a reference bug."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference, shapes, transforms
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene

SPECULAR_ONLY = Material(color=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=1.0, shininess=1.0)


def color_diff(renderer, scene, options):
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert np.array_equal(gpu.triangle_id, ref.triangle_id)
    return np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=2), gpu, ref


def test_the_specular_cutoff_at_n_dot_l_zero_is_a_knife_edge(renderer):
    """Shrunk from a random scene: a cube turned 1° about x (its matrix carrying 1e-25
    remnants of zero rotations about y and z), lit along −y. On the +x face n·l is
    −4·10⁻²⁷: no highlight, says the float64 reference... or a full one, since the
    specular term jumps from 0 to k_s·(r·v)^p where n·l turns positive, and the GPU's
    float32 takes the other side. Without the remnants n·l is exactly 0 on both."""
    noisy = np.array(
        [
            [1.0, -4.2235601359886051e-27, -2.4196759813599227e-25, 0.0],
            [0.0, 9.9984769515639127e-01, -1.7452406437283512e-02, 0.0],
            [2.4200445658690537e-25, 1.7452406437283512e-02, 9.9984769515639127e-01, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    p, f = shapes.cube(size=1.0)
    lights = (PointLight(position=(0.0, 0.0, 3.0)), DirectionalLight(direction=(0.0, -1.0, 0.0)))
    camera = Camera.look_at(eye=(3.0, 0.0, 0.0), fov_y=30.0, near=0.05, far=8.0)
    options = RenderOptions(width=4, height=4, shading="gouraud", profile=renderer.profile)

    def scene(model):
        return Scene(
            meshes=(Mesh(positions=p, faces=f, material=SPECULAR_ONLY, model=model),), lights=lights, camera=camera
        )

    diff, gpu, _ = color_diff(renderer, scene(noisy), options)
    # Which side of the knife edge the GPU's float32 takes depends on the CPU, the LLVM
    # build and the vector width (49 units on one machine, 0 on another): assert only where
    # a difference may be, the +x face whose n·l is the 1e-27, and that it vanishes off it.
    assert set(np.unique(gpu.triangle_id[diff > 0])) <= {2, 3}
    normal = transforms.normal_matrix(noisy) @ [1.0, 0.0, 0.0]
    assert abs(normal @ [0.0, 1.0, 0.0]) < 1e-20
    clean, _, _ = color_diff(renderer, scene(transforms.rotate_x(1.0)), options)
    assert clean.max() == 0


def test_blinn_phong_is_undefined_where_the_light_is_straight_behind_the_eye(renderer):
    """Shrunk from a random scene: a quad seen from below along the very line a directional
    light shines along from above, so l + v ≈ 0 and the half vector h = normalize(l + v)
    is noise in float32 (at one pixel, by as much as 247 units). Moving the eye a degree off that line
    makes both sides equal."""
    p = np.array([[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [-0.5, 0.5, 0.0], [0.5, 0.5, 0.0]])
    mesh = Mesh(
        positions=p,
        faces=[[0, 1, 3], [0, 3, 2]],
        material=SPECULAR_ONLY,
        model=np.array(
            [
                [0.9994009513705089, -0.01623436989043372, 0.03056441777594184, 0.0],
                [0.01692116868300493, 0.9996070521589112, -0.02234760221082288, 0.25],
                [-0.03018960831350787, 0.02285140057923062, 0.999282943435664, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        ),
    )
    light = DirectionalLight(direction=(0.0131, 0.0173, -0.9903))
    options = RenderOptions(width=5, height=5, shading="phong", specular="blinn-phong", profile=renderer.profile)
    view = np.array(
        [
            [-9.9991251732689845e-01, 0.0, -1.3227157403799221e-02, 9.5020501269435934e-19],
            [-2.3101575708451021e-04, 9.9984747069553059e-01, 1.7463733148151944e-02, 2.7494192973227908e-19],
            [1.3225139874680315e-02, 1.7465261055875529e-02, -9.9976000136610044e-01, -3.0000000000000004],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    projection = transforms.perspective(30.0, 1.0, 0.05, 8.0)

    def scene(view):
        return Scene(meshes=(mesh,), lights=(light,), camera=Camera(view=view, projection=projection))

    diff, _, _ = color_diff(renderer, scene(view), options)
    # The noise's size is the driver's float32 rounding (247 units on llvmpipe, 239 on
    # softpipe on one machine; another CPU or vector width rounds otherwise): assert only
    # that it stays at the one pixel where l + v vanishes, and vanishes off that line.
    assert (diff > 0).sum() <= 1
    eye = np.linalg.inv(view)[:3, 3]
    toward_light = -np.array(light.direction) / np.linalg.norm(light.direction)
    assert np.linalg.norm(toward_light + eye / np.linalg.norm(eye)) < 1e-2  # v ≈ −l at the quad
    assert color_diff(renderer, scene(view @ transforms.rotate_y(1.0)), options)[0].max() == 0


def test_a_png_with_a_truncated_header_chunk_names_the_file(tmp_path):
    """Shrunk from a mangled 16-bit PNG: Pillow raises a bare ValueError("Truncated IHDR
    chunk") from Image.open, which Texture.load let through without the file's name."""
    from shaderlab.scene import Texture

    path = tmp_path / "g16.png"
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\x00IHDR\x00\x00\x00\x03\x00\x00\x00\x04\x10\x00\x00\x00\x00>"
        b"\xd6\x06\x98\x00\x00\x00\x14IDATx\x9cc\x9c\xe3\xc0\xc0\xc0\xc0\xc0\xc4\xc0\x80I\x01\x00\x17"
        b"\x80\x00\xe4@\xe1\x02F\x00\x00\x00\x00IEND\xaeB`\x82"
    )
    with pytest.raises(ValueError, match=rf"{path}: cannot read this texture image \(ValueError: Truncated IHDR"):
        Texture.load(path)


def test_a_float_image_with_nan_texels_names_the_file_and_the_problem(tmp_path):
    """Shrunk from a mangled float TIFF: one texel became NaN, and the error named neither
    the path nor the NaN ("image must be ... floats; got float32")."""
    from PIL import Image

    from shaderlab.scene import Texture

    values = np.full((3, 3), 0.25, np.float32)
    values[1, 1] = np.nan
    Image.fromarray(values).save(tmp_path / "f.tiff")
    with pytest.raises(ValueError, match=rf"{tmp_path / 'f.tiff'}: texture 'f.tiff': 1 texel values are NaN"):
        Texture.load(tmp_path / "f.tiff")


@pytest.mark.parametrize("bias", [0.0, 1.5, 16.0])
def test_a_footprint_of_no_extent_magnifies_whatever_the_bias(renderer, bias):
    """Shrunk from a random scene (a reference bug): a trilinear texture whose uvs are
    the same at every vertex, so du/dx = dv/dy = 0 and λ = log2 0 + bias = −∞. The
    reference's fast_log2 read 0 as −2, so a bias of 1.5 blended in level 1 (205 against
    the GPU's 194 in blue); both drivers magnify (bilinear on level 0) for every bias."""
    from shaderlab.reference.texture import Texture

    texture = Texture(
        image=np.array([[[95, 130, 194, 255], [217, 207, 235, 255]]], np.uint8),
        filter="trilinear",
        wrap="mirror",
        lod_bias=bias,
    )
    mesh = Mesh(
        positions=[[0, 0, 0], [0, 0, 1], [1, 0, 0]],
        faces=[[0, 1, 2]],
        uvs=[[0, 0]] * 3,
        material=Material(color=(0, 0, 1), ka=0, kd=0, ks=0, texture=texture),
    )
    camera = Camera.look_at(eye=(0.3, 3.0, 0.3), target=(0.3, 0.0, 0.3), up=(0, 0, 1), fov_y=30.0)
    options = RenderOptions(width=4, height=4, shading="unlit", profile=renderer.profile)
    diff, gpu, _ = color_diff(renderer, Scene(meshes=(mesh,), camera=camera), options)
    drawn = gpu.triangle_id >= 0
    assert drawn.sum() == 3 and diff.max() == 0
    assert (gpu.color[drawn][:, 2] == 194).all()  # level 0's texel, unblended
