"""Reproducers of the second hostile run (issue 23) against the model's readers and limits:
special files where a file is expected, files far larger than their worth, shape
parameters that would allocate without end, TOML nested past the parser's stack, a scale
of 0, and images whose header declares a decompression bomb. Each must end at once in an
error of the reader's own type that names the file (and line or key) and the fix."""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.batch.job import ManifestError, load_manifest
from shaderlab.cli.main import main
from shaderlab.io.files import MAX_FILE_BYTES, read_regular
from shaderlab.io.images import open_image
from shaderlab.io.meshio import MeshFileError, read_mesh
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.io.tomlfile import MAX_TOML_DEPTH
from shaderlab.scene import Mesh, RenderOptions, Scene, Texture
from shaderlab.testing.imagediff import read_png

from .test_input_files import png_header_only


def promptly(call, *fifos, seconds: float = 10.0):
    """call() in a thread; if it has not returned within `seconds` (a reader blocked on a
    FIFO), the FIFOs are opened for writing and closed, which ends the wait, and the test
    fails. Returns what call() returned or raises what it raised."""
    outcome = {}

    def target():
        try:
            outcome["value"] = call()
        except BaseException as exc:  # handed to the test's thread
            outcome["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        for fifo in fifos:
            try:
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass
        thread.join(5)
        pytest.fail(f"still reading after {seconds} s: it waited on a FIFO")
    if "error" in outcome:
        raise outcome["error"]
    return outcome.get("value")


# --- special files --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["m.obj", "m.stl", "m.ply"])
def test_a_fifo_as_a_mesh_is_refused_at_once(tmp_path, name):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    with pytest.raises(MeshFileError, match=rf"{fifo}: is a FIFO \(named pipe\), not a mesh file"):
        promptly(lambda: read_mesh(fifo), fifo)


def test_a_fifo_as_a_texture_scene_or_manifest_scene_is_refused_at_once(tmp_path):
    fifo = tmp_path / "t.png"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match=rf"{fifo}: is a FIFO \(named pipe\), not a texture file"):
        promptly(lambda: Texture.load(fifo), fifo)
    scene = tmp_path / "s.toml"
    os.mkfifo(scene)
    with pytest.raises(SceneFileError, match=rf"{scene}: is a FIFO \(named pipe\), not a scene file"):
        promptly(lambda: load_scene(scene), scene)
    (tmp_path / "textured.toml").write_text(
        '[[mesh]]\nshape = "cube"\nuvs = "planar"\nmaterial = { texture = "t.png" }\n'
    )
    with pytest.raises(SceneFileError, match=r"t\.png: is a FIFO"):
        promptly(lambda: load_scene(tmp_path / "textured.toml"), fifo)
    mesh = tmp_path / "pipe.obj"
    os.mkfifo(mesh)
    job = tmp_path / "job.toml"
    job.write_text('[[item]]\nname = "a"\nscene = "pipe.obj"\n')
    with pytest.raises(ManifestError, match=r"\[\[item\]\] #1 \('a'\): scene 'pipe.obj': .*pipe\.obj: is a FIFO"):
        promptly(lambda: load_manifest(job), mesh)
    manifest = tmp_path / "fifo.toml"
    os.mkfifo(manifest)
    with pytest.raises(ManifestError, match=r"fifo\.toml: is a FIFO \(named pipe\), not a batch manifest"):
        promptly(lambda: load_manifest(manifest), manifest)


@pytest.mark.parametrize("name", ["zero.obj", "zero.stl"])
def test_dev_zero_as_a_mesh_is_refused_without_reading_it(tmp_path, name):
    link = tmp_path / name
    os.symlink("/dev/zero", link)
    with pytest.raises(MeshFileError, match=rf"{link}: is a character device, not a mesh file"):
        promptly(lambda: read_mesh(link))


def test_the_command_line_refuses_special_files_in_one_line(tmp_path, capsys):
    fifo = tmp_path / "pipe.obj"
    os.mkfifo(fifo)
    assert promptly(lambda: main(["render", str(fifo), "-o", str(tmp_path / "x.png")]), fifo) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"shaderlab: error: {fifo}: is a FIFO (named pipe), not a mesh file; give the path of a regular file"
    ]
    assert not (tmp_path / "x.png").exists()


def test_a_2_gb_sparse_file_is_refused_from_its_size_before_reading(tmp_path, monkeypatch):
    big = tmp_path / "big.stl"
    with open(big, "wb") as f:
        f.truncate(2 << 30)  # two gigabytes of hole: nothing on disk
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, *a, **k: opened.append(os.fspath(path)) or real_open(path, *a, **k))
    with pytest.raises(
        MeshFileError,
        match=rf"big\.stl: 2,147,483,648 bytes is over the size limit of {MAX_FILE_BYTES:,} bytes for a mesh file, "
        r"refused before reading it; pass max_bytes=2147483648",
    ):
        read_mesh(big)
    (tmp_path / "big.obj").symlink_to(big)
    with pytest.raises(MeshFileError, match=r"big\.obj: 2,147,483,648 bytes is over the size limit"):
        read_mesh(tmp_path / "big.obj")
    with pytest.raises(ValueError, match=r"big\.png: 2,147,483,648 bytes is over the size limit"):
        os.symlink(big, tmp_path / "big.png")
        Texture.load(tmp_path / "big.png")
    assert not opened, opened  # refused from stat alone: the file was never opened, so never read


def test_the_size_limit_can_be_raised_and_a_file_that_grows_past_it_is_caught(tmp_path):
    obj = tmp_path / "t.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(MeshFileError, match=r"t\.obj: 32 bytes is over the size limit of 10 bytes"):
        read_mesh(obj, max_bytes=10)
    assert len(read_mesh(obj, max_bytes=32).faces) == 1
    proc = "/proc/self/status"  # a regular file whose stat size (0) says nothing of its contents
    if os.path.exists(proc):
        with pytest.raises(ValueError, match=r"holds more than the size limit of 16 bytes"):
            read_regular(proc, "status", max_bytes=16)


# --- shape parameters -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "keys, message",
    [
        (
            'shape = "icosphere"\nsubdivisions = 20',
            "subdivisions must be an integer in 0..8 (MAX_SUBDIVISIONS), got 20",
        ),
        (
            'shape = "icosphere"\nsubdivisions = -1',
            "subdivisions must be an integer in 0..8 (MAX_SUBDIVISIONS), got -1",
        ),
        ('shape = "icosphere"\nsubdivisions = 2.5', "subdivisions must be an integer in 0..8"),
        ('shape = "grid"\nnx = 100000', "nx must be an integer in 1..2,048 (MAX_GRID_SIDE), got 100000"),
        ('shape = "grid"\nny = 0', "ny must be an integer in 1..2,048"),
        ('shape = "fan"\nsegments = 100000000', "segments must be an integer in 3..1,000,000 (MAX_FAN_SEGMENTS)"),
        ('shape = "fern"\ncount = 1000000000', "count must be an integer in 1..5,000,000 (MAX_POINTS), got 1000000000"),
        ('shape = "fern"\nseed = -1', "seed must be an integer in 0.."),
        (
            'shape = "curve"\ncontrol_points = [[0, 0], [1, 1]]\nsamples = 1000000000',
            "samples must be an integer in 2..1,000,000 (MAX_SAMPLES), got 1000000000",
        ),
        ('shape = "terrain"\nlevels = 12', "levels must be an integer in 0..10 (MAX_TERRAIN_LEVELS), got 12"),
        ('shape = "lsystem"\nsystem = "koch_curve"\niterations = 1000000000', "iterations must be an integer in 0..64"),
        ('shape = "koch_snowflake"\nlevel = 30', "level must be an integer in 0..10, got 30"),
        ('shape = "teapot"\nlevel = 100000', "tessellation level must be an integer in 1..64, got 100000"),
        ('shape = "icosphere"\nradius = nan', "radius must be a finite number > 0, got nan"),
    ],
)
def test_every_shape_parameter_is_bounded_and_the_error_names_the_key_and_the_limit(tmp_path, keys, message):
    (tmp_path / "s.toml").write_text(f"[[mesh]]\n{keys}\n")
    with pytest.raises(SceneFileError) as caught:  # unbounded, these allocate until numpy's MemoryError
        load_scene(tmp_path / "s.toml")
    assert str(caught.value).startswith(f"{tmp_path / 's.toml'}: [[mesh]] #1: shape ") and message in str(caught.value)


# --- TOML depth -----------------------------------------------------------------------------------


def test_deeply_nested_toml_is_refused_with_its_line_not_a_recursion_error(tmp_path, capsys):
    deep = "[" * 5000 + "]" * 5000
    scene = tmp_path / "deep.toml"
    scene.write_text(f'# a scene\n[[mesh]]\nshape = "cube"\nrotate = {deep}\n')
    message = rf"deep\.toml:4: arrays and tables nest more than {MAX_TOML_DEPTH} deep"
    with pytest.raises(SceneFileError, match=message):
        load_scene(scene)
    job = tmp_path / "job.toml"
    job.write_text(f'outputs = "color"\n[[item]]\nname = "a"\nscene = "demo"\nformats = {{ a = {deep} }}\n')
    with pytest.raises(ManifestError, match=r"job\.toml:5: arrays and tables nest more than"):
        load_manifest(job)
    assert main(["render", str(scene), "-o", str(tmp_path / "x.png")]) == 2
    assert main(["batch", str(job), "-o", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("shaderlab: error: ") for line in lines), lines
    assert not (tmp_path / "out").exists()


def test_dotted_keys_nested_deeply_are_refused_with_the_key_path(tmp_path):
    scene = tmp_path / "dotted.toml"
    scene.write_text("a" + ".a" * 3000 + " = 1\n")
    with pytest.raises(SceneFileError, match=r"dotted\.toml: a\.a\.a\.a\.a\.a\.\.\.: tables and arrays nest more"):
        load_scene(scene)


def test_brackets_in_strings_and_comments_are_not_nesting(tmp_path):
    scene = tmp_path / "s.toml"
    text = '[[mesh]]\nshape = "cube"\nname = "' + "[" * 100 + '"  # ' + "{" * 100 + "\n"
    scene.write_text(text + "[[light]]\ntype = 'point'  # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n")
    found, _ = load_scene(scene)
    assert found.meshes[0].name == "[" * 100


# --- a scale of 0 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("scale", ["0", "[1, 0, 1]", "0.0"])
def test_a_scale_of_zero_is_refused_naming_the_key(tmp_path, scale):
    (tmp_path / "s.toml").write_text(f'[[mesh]]\nshape = "cube"\nscale = {scale}\n')
    with pytest.raises(SceneFileError, match=r"s\.toml: \[\[mesh\]\] #1: scale = .* is 0 along some axis"):
        load_scene(tmp_path / "s.toml")


def test_a_singular_model_matrix_is_refused_by_the_scene_model_for_both_sides():
    """Before, the reference drew the flattened mesh and the GPU failed with a bare
    "Singular matrix"; now neither renderer is handed one."""
    triangle = dict(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]])
    for model in (np.diag([0.0, 1, 1, 1]), np.diag([1.0, 1, 0, 1]), np.zeros((4, 4))):
        with pytest.raises(ValueError, match=r"mesh 'mesh': model: the matrix is singular .* non-zero scale"):
            Mesh(**triangle, model=model)
    mesh = Mesh(**triangle, model=np.diag([1e-3, 1e-3, 1e-3, 1]))  # small but invertible: drawn
    frame = reference.render(Scene(meshes=(mesh,)), RenderOptions(width=8, height=8))
    assert frame.color is not None


# --- images that declare too much -----------------------------------------------------------------


def test_an_image_header_over_the_limit_is_refused_before_decoding(tmp_path):
    """The baselines' case: 20 KB that declares 13000² (4.7 GB and 26 s to decode before),
    and a decompression bomb past Pillow's own limit (a raw DecompressionBombError before)."""
    png_header_only(tmp_path / "wide.png", 13000, 13000)  # a header and no pixel data: only the header is read
    with pytest.raises(ValueError, match=r"wide\.png: its header declares 13000×13000 = 169,000,000 pixels, over"):
        with open_image(tmp_path / "wide.png", "baseline"):
            pass
    png_header_only(tmp_path / "bomb.png", 100_000, 100_000)
    with pytest.raises(ValueError, match=r"bomb\.png: declares more pixels than Pillow will decode"):
        with open_image(tmp_path / "bomb.png", "baseline", max_pixels=None):
            pass
    png_header_only(tmp_path / "ok.png", 8, 8)
    with open_image(tmp_path / "ok.png", "baseline") as image:
        assert image.size == (8, 8)
    os.mkfifo(tmp_path / "pipe.png")
    with pytest.raises(ValueError, match=r"pipe\.png: is a FIFO"):
        promptly(lambda: open_image(tmp_path / "pipe.png").__enter__(), tmp_path / "pipe.png")
    # the baselines' reader goes through it
    with pytest.raises(ValueError, match=r"wide\.png: its header declares 13000×13000 = 169,000,000 pixels"):
        read_png(tmp_path / "wide.png")
    with pytest.raises(ValueError, match=r"bomb\.png: declares more pixels than Pillow will decode"):
        read_png(tmp_path / "bomb.png", max_pixels=None)
    with pytest.raises(ValueError, match=r"pipe\.png: is a FIFO"):
        promptly(lambda: read_png(tmp_path / "pipe.png"), tmp_path / "pipe.png")


# --- long names -----------------------------------------------------------------------------------


def test_a_long_legal_output_name_is_written_and_an_illegal_one_refused_before_rendering(tmp_path, capsys):
    """`render -o` with a 249-character name (legal: NAME_MAX is 255) failed after rendering,
    because its temporary name `.NAME.random.partial` was too long."""
    legal = tmp_path / ("r" * 245 + ".png")
    assert main(["render", "demo", "-o", str(legal), "--backend", "reference", "--size", "8x8"]) == 0
    assert legal.is_file() and [p.name for p in tmp_path.iterdir()] == [legal.name]
    capsys.readouterr()
    too_long = tmp_path / ("r" * 252 + ".png")
    assert main(["render", "demo", "-o", str(too_long), "--backend", "reference", "--size", "8x8"]) == 2
    err = capsys.readouterr()
    assert "the file name is 256 bytes long, over this file system's limit" in err.err and not err.out
