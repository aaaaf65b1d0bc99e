"""Files users hand in: texture images at any depth, mesh files with their own normals,
truncated or hostile files, scene files with the wrong shape. Each ends in the right
data or an error that names the file and the problem."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest
import trimesh
from PIL import Image

from shaderlab import reference
from shaderlab.io.meshio import MeshFileError, read_mesh
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.scene import MAX_TEXTURE_SIZE, Mesh, RenderOptions, Scene, Texture

# --- Textures -----------------------------------------------------------------------------------


def test_16_bit_greyscale_keeps_its_levels(tmp_path):
    values = np.array([[0, 0x8000, 0xFFFF, 0x0101 * 37]], np.uint16)
    Image.fromarray(values).save(tmp_path / "g16.png")
    with Image.open(tmp_path / "g16.png") as saved:
        assert saved.mode.startswith("I")
    texture = Texture.load(tmp_path / "g16.png")
    assert texture.image[0, :, 0].tolist() == [0, 128, 255, 37]  # 0x8000 -> 128, not 255
    assert (texture.image[..., 3] == 255).all()
    assert Texture(values).image[0, :, 0].tolist() == [0, 128, 255, 37]


def png16(path, samples: np.ndarray, interlace: bool = False):
    """A 16-bit RGB or RGBA PNG of `samples` (H, W, 3|4) uint16, written by hand (Pillow
    writes none): each row with PNG's Sub filter, which subtracts the sample one pixel
    (6 or 8 bytes) to the left, so a decoder with the wrong pixel size decodes garbage."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    def rows(image):
        out = b""
        for row in image:
            raw = np.frombuffer(row.astype(">u2").tobytes(), np.uint8).astype(np.int64)
            bpp = 2 * image.shape[2]
            out += b"\x01" + bytes(((raw - np.concatenate([np.zeros(bpp, np.int64), raw[:-bpp]])) % 256).tolist())
        return out

    h, w, c = samples.shape
    passes = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2))
    parts = [samples[y::dy, x::dx] for x, y, dx, dy in passes] if interlace else [samples]  # Adam7
    data = b"".join(rows(p) for p in parts if p.size)
    ihdr = struct.pack(">IIBBBBB", w, h, 16, {3: 2, 4: 6}[c], 0, 0, int(interlace))
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(data)) + chunk(b"IEND", b"")
    )


@pytest.mark.parametrize("channels", [3, 4])
@pytest.mark.parametrize("interlace", [False, True])
def test_16_bit_rgb_and_rgba_pngs_are_rounded_like_grey_not_truncated(tmp_path, channels, interlace):
    """Pillow decodes 16-bit RGB(A) PNGs to their high bytes: 0x34FF became 52 where grey's
    rounding (and Texture's of a uint16 array) gives 53. Now every depth rounds alike."""
    samples = np.random.default_rng(channels).integers(0, 65536, (9, 11, channels)).astype(np.uint16)
    samples[0, 0, :3] = [0x34FF, 0x8000, 0x0180]  # round: 53, 128, 1; the high byte: 52, 128, 1
    png16(tmp_path / "c16.png", samples, interlace)
    with Image.open(tmp_path / "c16.png") as saved:
        assert saved.mode == ("RGB", "RGBA")[channels - 3]
    loaded = Texture.load(tmp_path / "c16.png").image
    assert loaded[0, 0, :3].tolist() == [53, 128, 1]
    assert np.array_equal(loaded, Texture(samples).image)
    Image.fromarray(samples[..., 0]).save(tmp_path / "g16.png")  # the same samples as grey
    assert np.array_equal(Texture.load(tmp_path / "g16.png").image[..., 0], loaded[..., 0])
    truncated = (samples >> 8).astype(np.uint8)
    assert not np.array_equal(loaded[..., :channels], truncated)  # the judge tells the two apart


def test_float_images_are_scaled_not_clipped_to_black(tmp_path):
    values = np.array([[0.0, 0.25, 0.5, 1.0, 1.7, -0.3]], np.float32)
    Image.fromarray(values).save(tmp_path / "f.tiff")
    with Image.open(tmp_path / "f.tiff") as saved:
        assert saved.mode == "F"
    assert Texture.load(tmp_path / "f.tiff").image[0, :, 0].tolist() == [0, 64, 128, 255, 255, 0]


def test_palette_and_grey_alpha_images(tmp_path):
    Image.fromarray(np.array([[10, 200]], np.uint8)).convert("P").save(tmp_path / "p.png")
    assert Texture.load(tmp_path / "p.png").image[0, :, 0].tolist() == [10, 200]
    Image.fromarray(np.array([[[10, 30], [200, 255]]], np.uint8), "LA").save(tmp_path / "la.png")
    assert Texture.load(tmp_path / "la.png").image[0].tolist() == [[10, 10, 10, 30], [200, 200, 200, 255]]


def png_header_only(path, width: int, height: int):
    """A PNG that declares width × height but holds almost no data: a decompression bomb
    as far as its header goes."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")
    )


def test_a_decompression_bomb_is_refused_from_its_header(tmp_path):
    png_header_only(tmp_path / "big.png", 9000, 9000)  # under Pillow's own limit, over ours
    with pytest.raises(
        ValueError,
        match=r"big\.png: 9000×9000 texels is over the texture size limit of 8192 "
        r"per side .* pass max_size=9000",
    ):
        Texture.load(tmp_path / "big.png")
    png_header_only(tmp_path / "bomb.png", 100_000, 100_000)  # over Pillow's
    with pytest.raises(ValueError, match=r"bomb\.png: .*decompression bomb.*MAX_IMAGE_PIXELS"):
        Texture.load(tmp_path / "bomb.png", max_size=100_000)
    with pytest.raises(ValueError, match=r"bomb\.png: the image is over the texture size limit of 8192 per side"):
        Texture.load(tmp_path / "bomb.png")


def test_texture_size_limit_is_named_and_can_be_raised():
    wide = np.zeros((1, MAX_TEXTURE_SIZE + 1, 3), np.uint8)
    with pytest.raises(ValueError, match=rf"{MAX_TEXTURE_SIZE + 1}×1 texels is over the texture size limit"):
        Texture(wide)
    assert Texture(wide, max_size=MAX_TEXTURE_SIZE + 1).size == (MAX_TEXTURE_SIZE + 1, 1)


def test_broken_and_odd_texture_files(tmp_path):
    (tmp_path / "junk.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(ValueError, match=r"junk\.png: cannot read this texture image"):
        Texture.load(tmp_path / "junk.png")
    good = tmp_path / "good.png"
    Image.fromarray(np.full((64, 64, 3), 7, np.uint8)).save(good)
    (tmp_path / "cut.png").write_bytes(good.read_bytes()[:80])
    with pytest.raises(ValueError, match=r"cut\.png: cannot read this texture image"):
        Texture.load(tmp_path / "cut.png")
    with pytest.raises(ValueError, match="is a directory"):
        Texture.load(tmp_path)
    with pytest.raises(ValueError, match="must be uint8, uint16, or finite floats"):
        Texture(np.zeros((2, 2), np.int32))


# --- Meshes -------------------------------------------------------------------------------------

TRIANGLE_OBJ = """v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
vt 1 0
vt 0 1
vn 0.6 0 0.8
vn 0 0.6 0.8
vn 0 0 1
f 1/1/1 2/2/2 3/3/3
"""


def test_obj_normals_and_uvs_in_the_file_are_used(tmp_path):
    (tmp_path / "t.obj").write_text(TRIANGLE_OBJ)
    mesh = Mesh.load(tmp_path / "t.obj")
    assert np.allclose(mesh.normals, [[0.6, 0, 0.8], [0, 0.6, 0.8], [0, 0, 1]])  # not the face normal (0, 0, 1)
    assert np.allclose(mesh.uvs, [[0, 0], [1, 0], [0, 1]])


def test_obj_corners_with_their_own_normals_become_vertices(tmp_path):
    """A cube corner shared by faces with different normals (v//vn) is one vertex per normal."""
    text = (
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nvn 0 0 -1\nvn 0 -1 0\n"
        "f 1//1 3//1 2//1\nf 1//1 4//1 3//1\nf 1//2 2//2 5//2\n"
    )
    (tmp_path / "c.obj").write_text(text)
    data = read_mesh(tmp_path / "c.obj")
    assert len(data.positions) == 7 and len(data.faces) == 3  # vertices 1 and 2 each twice
    assert np.allclose(data.normals[data.faces[2]], [0, -1, 0])
    assert np.allclose(
        data.positions[data.faces],
        [[[0, 0, 0], [1, 1, 0], [1, 0, 0]], [[0, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 0, 0], [1, 0, 0], [0, 0, 1]]],
    )


def test_obj_polygons_are_fanned_and_negative_indices_count_back(tmp_path):
    (tmp_path / "q.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n")
    assert read_mesh(tmp_path / "q.obj").faces.tolist() == [[0, 1, 2], [0, 2, 3]]


@pytest.mark.parametrize(
    "text, message",
    [
        ("v 0 0 0\nv 1 0\nf 1 2 3\n", r":2: vertex needs 3 coordinates"),
        ("v 0 0 0\nv 1 0 nan\n", r":2: vertex is NaN or infinite"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", r":4: face index 'x' is not an integer"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", r":4: face index 1 is out of range .* 0 texture coordinates"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n", r":4: face corner '1/2/3/4' is not v, v/vt, v//vn or v/vt/vn"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 x\n", r":4: normal is not numeric"),
        ("# nothing\n", r"no vertices \('v' lines\)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", r"the file holds no triangles"),
    ],
)
def test_bad_obj_lines_are_named(tmp_path, text, message):
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(MeshFileError, match=rf"bad\.obj{message}" if message.startswith(":") else message):
        read_mesh(tmp_path / "bad.obj")


def test_ply_and_gltf_normals_are_kept_and_transformed(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=1)
    normals = np.asarray(sphere.vertex_normals).copy()
    ply = trimesh.Trimesh(vertices=sphere.vertices, faces=sphere.faces, vertex_normals=normals, process=False)
    ply.export(tmp_path / "s.ply")
    assert np.allclose(read_mesh(tmp_path / "s.ply").normals, normals, atol=1e-6)
    scene = trimesh.Scene()
    scene.add_geometry(sphere, transform=np.diag([2.0, 1.0, 1.0, 1.0]))  # stretched along x
    scene.export(tmp_path / "s.glb")
    data = read_mesh(tmp_path / "s.glb")
    expected = data.positions * [0.25, 1, 1]  # the normal of x²/4 + y² + z² = 1
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.allclose(data.normals, expected, atol=1e-5)


def test_stl_binary_ascii_and_truncated(tmp_path):
    box = trimesh.creation.box()
    box.export(tmp_path / "b.stl")
    data = read_mesh(tmp_path / "b.stl")
    assert len(data.positions) == 8 and len(data.faces) == 12  # corners merged: a closed box
    (tmp_path / "a.stl").write_text(trimesh.exchange.stl.export_stl_ascii(box))
    assert len(read_mesh(tmp_path / "a.stl").faces) == 12
    raw = (tmp_path / "b.stl").read_bytes()
    (tmp_path / "cut.stl").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(
        MeshFileError,
        match=r"cut\.stl: binary STL declares 12 triangles \(684 bytes\) but the "
        r"file has 342 bytes: it is truncated",
    ):
        read_mesh(tmp_path / "cut.stl")
    (tmp_path / "tiny.stl").write_bytes(b"\x00" * 10)
    with pytest.raises(MeshFileError, match=r"tiny\.stl: 10 bytes is too short"):
        read_mesh(tmp_path / "tiny.stl")
    (tmp_path / "dir.obj").mkdir()
    with pytest.raises(MeshFileError, match=r"dir\.obj: is a directory"):
        read_mesh(tmp_path / "dir.obj")


# --- Scenes -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        ('[mesh]\nshape = "cube"\n', r"\[mesh\] is a single table; write \[\[mesh\]\] \(double brackets\)"),
        ('[[mesh]]\nshape = "cube"\n[light]\ntype = "point"\n', r"\[light\] is a single table; write \[\[light\]\]"),
        ('camera = 3\n[[mesh]]\nshape = "cube"\n', r"'camera' must be a table"),
        ("mesh = [1, 2]\n", r"'mesh' must be a list of tables"),
        ("[[mesh]]\nshape = 7\n", r"\[\[mesh\]\] #1: shape must be a string, got 7"),
        ('[[mesh]]\nshape = "cube"\nmaterial = 3\n', r"\[\[mesh\]\] #1: 'material' must be a table"),
        ('[render]\nshading = ["phong"]\n[[mesh]]\nshape = "cube"\n', r"\[render\]: shading must be a string"),
    ],
)
def test_scene_files_of_the_wrong_shape_say_how_to_fix_them(tmp_path, text, message):
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(SceneFileError, match=rf"s\.toml: {message}"):
        load_scene(tmp_path / "s.toml")


# --- Degenerate scenes on both sides ------------------------------------------------------------


def test_empty_meshes_and_empty_scenes_render_the_background_on_both_sides(renderer):
    empty = Mesh(positions=[[0, 0, 0]], faces=np.zeros((0, 3), int))
    triangle = Mesh(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]])
    for scene in (Scene(), Scene(meshes=(empty,)), Scene(meshes=(empty, triangle, empty))):
        for shading in ("unlit", "phong"):
            options = RenderOptions(
                width=16, height=16, shading=shading, profile=renderer.profile, background=(0.2, 0.4, 0.6, 1.0)
            )
            gpu, ref = renderer.render(scene, options), reference.render(scene, options)
            assert reference.compare(gpu, ref, color_tolerance=2).passed
            if scene.triangle_count == 0:
                assert (ref.color == [51, 102, 153, 255]).all() and (ref.triangle_id == -1).all()
                assert (gpu.triangle_id == -1).all()
            else:  # the triangle keeps id 0: empty meshes have no triangles to count
                assert np.array_equal(gpu.triangle_id, ref.triangle_id) and (ref.triangle_id == 0).any()
        assert np.array_equal(renderer.coverage_count(scene, options), reference.coverage_count(scene, options))
