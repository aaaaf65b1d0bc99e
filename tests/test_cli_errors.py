"""The command line off the happy path: every problem is exit status 2 and one line on
stderr that names it, before any work where it can be found before; a failed write
keeps the previous file; nothing is written outside the directory named."""

from __future__ import annotations

import errno
import os

from PIL import Image

from shaderlab.cli.main import main
from shaderlab.data import BUNNY
from shaderlab.gl import resources

from .test_input_files import png_header_only


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shaderlab: error: "), err
    return lines[0]


def fails(capsys, argv, *fragments):
    assert main([str(a) for a in argv]) == 2
    line = one_error_line(capsys)
    for fragment in fragments:
        assert fragment in line, line
    return line


def test_output_names_checked_before_rendering(tmp_path, capsys):
    fails(capsys, ["render", BUNNY, "-o", tmp_path], f"{tmp_path} is a directory; give a file name")
    fails(capsys, ["render", BUNNY, "-o", tmp_path / "no" / "x.png"], "no directory")
    fails(capsys, ["render", BUNNY, "-o", tmp_path / "x.jpg"], "give a file name ending in .png")
    (tmp_path / "file").write_text("")
    fails(capsys, ["compare", "demo", "-o", tmp_path / "file"], "exists and is not a directory")
    assert sorted(os.listdir(tmp_path)) == ["file"]


def test_compare_stem_cannot_escape_the_output_directory(tmp_path, capsys):
    out = tmp_path / "out"
    for stem in ("../x", "sub/x", "/tmp/x"):
        fails(
            capsys,
            ["compare", "demo", "-o", out, "--stem", stem, "--size", "16x16"],
            "must be a plain file-name prefix",
        )
    assert os.listdir(tmp_path) == []


def test_reshaping_flags(tmp_path, capsys):
    out = tmp_path / "x.png"
    fails(capsys, ["render", BUNNY, "-o", out, "--simplify", "0"], "--simplify takes the fraction of faces", "got 0.0")
    fails(capsys, ["render", BUNNY, "-o", out, "--simplify", "1.5"], "in (0, 1]")
    fails(capsys, ["render", BUNNY, "-o", out, "--subdivide", "-1"], "--subdivide takes a number of levels >= 0")
    fails(
        capsys,
        ["render", BUNNY, "-o", out, "--subdivide", "10"],
        "3,674 faces subdivided 10 times make 3,852,468,224 faces",
        "over max_faces = 5,000,000",
    )
    fails(capsys, ["render", BUNNY, "-o", out, "--subdivide", "2", "--max-faces", "1000"], "over max_faces = 1,000")
    assert not out.exists()
    assert main(["render", str(BUNNY), "-o", str(out), "--simplify", "1", "--size", "16x16"]) == 0  # 1 is allowed


def test_frame_limits(tmp_path, capsys, monkeypatch):
    out = tmp_path / "x.png"
    fails(
        capsys,
        ["render", BUNNY, "-o", out, "--size", "16384x16384"],
        "a 16384×16384 frame is 268,435,456 samples, over RenderOptions.max_pixels = 16,777,216",
        "--max-pixels 268435456",
    )
    monkeypatch.setattr(resources, "available_memory", lambda: (2**30, "the process's RLIMIT_AS limit (ulimit -v)"))
    fails(
        capsys,
        ["render", BUNNY, "-o", out, "--size", "8192x8192", "--max-pixels", str(8192**2)],
        "a 8192×8192 frame needs about 4.00 GiB, but only 1.00 GiB can be allocated",
        "limited by the process's RLIMIT_AS limit (ulimit -v)",
    )
    assert not out.exists()


def test_bad_input_files(tmp_path, capsys):
    stl = tmp_path / "cut.stl"
    stl.write_bytes(b"\0" * 80 + (100).to_bytes(4, "little") + b"\0" * 500)
    fails(capsys, ["render", stl, "-o", tmp_path / "x.png"], "binary STL declares 100 triangles", "truncated")
    scene = tmp_path / "s.toml"
    scene.write_text('[mesh]\nshape = "cube"\n')
    fails(capsys, ["render", scene, "-o", tmp_path / "x.png"], "write [[mesh]] (double brackets)")
    png_header_only(tmp_path / "big.png", 10_000, 10_000)
    scene.write_text('[[mesh]]\nshape = "cube"\nuvs = "planar"\nmaterial = { texture = "big.png" }\n')
    fails(capsys, ["render", scene, "-o", tmp_path / "x.png"], "big.png", "over the texture size limit of 8192")


def test_replacement_program_errors_are_one_line(tmp_path, capsys, monkeypatch):
    from shaderlab.cli import main as cli
    from shaderlab.gl.programs import SHADER_DIR
    from shaderlab.gl.render import Renderer

    path = tmp_path / "mine.glsl"
    path.write_text(
        (SHADER_DIR / "unlit.glsl")
        .read_text()
        .replace("uniform vec4 color;", "uniform vec3 color;")
        .replace("shaded = color * sample_color_texture(v_uv);", "shaded = vec4(color, 1);")
    )
    monkeypatch.setattr(cli, "_renderer", lambda args: Renderer(programs={"unlit": path}))
    fails(
        capsys,
        ["render", BUNNY, "-o", tmp_path / "x.png", "--shading", "unlit", "--size", "8x8"],
        "mine.glsl: `uniform vec3 color` should be `uniform vec4 color`",
    )


def test_a_full_disk_keeps_the_previous_png(tmp_path, capsys, monkeypatch):
    out = tmp_path / "x.png"
    assert main(["render", str(BUNNY), "-o", str(out), "--size", "32x32"]) == 0
    before = out.read_bytes()
    real = Image.Image.save

    def full(image, fp, format=None, **kw):
        real(image, fp, format=format, **kw)
        raise OSError(errno.ENOSPC, "No space left on device", os.fspath(out))

    monkeypatch.setattr(Image.Image, "save", full)
    capsys.readouterr()
    fails(capsys, ["render", BUNNY, "-o", out, "--size", "48x48"], f"{out}: No space left on device")
    assert out.read_bytes() == before and os.listdir(tmp_path) == ["x.png"]


def test_compare_of_a_scene_lost_to_the_depth_range_fails(tmp_path, capsys):
    """near = 1e-9 with the bunny 9 units away: every fragment rounds to the cleared depth,
    both frames are empty and equal, and that must not be reported as a pass."""
    scene = tmp_path / "far.toml"
    scene.write_text(
        f"[camera]\neye = [0.0, 2.0, 12.0]\ntarget = [0.0, 1.0, 0.0]\nnear = 1e-9\nfar = 100.0\n"
        f'[[mesh]]\nfile = "{BUNNY}"\n'
    )
    assert main(["compare", str(scene), "-o", str(tmp_path / "out"), "--size", "48x48"]) == 1
    out = capsys.readouterr().out
    assert "lost to the depth range:" in out and "FAILED: nothing was drawn" in out and "PASSED" not in out


def test_a_reader_that_stops_reading_ends_the_command_quietly(tmp_path):
    """`shaderlab lab list | head -3`: the pipe's reader is gone before the command writes;
    the command ends with 128 + SIGPIPE and writes nothing to stderr (it said "shaderlab lab:
    error: [Errno 32] Broken pipe"), and a render still writes its picture whole."""
    import subprocess
    import sys

    from shaderlab.cli.main import READER_GONE

    for argv in (["lab", "list"], ["render", str(BUNNY), "-o", "x.png", "--size", "16x16"]):
        read, write = os.pipe()
        os.close(read)  # no reader at all: the first write to stdout meets EPIPE
        done = subprocess.run(
            [sys.executable, "-m", "shaderlab.cli.main", *argv], stdout=write, stderr=subprocess.PIPE, cwd=tmp_path
        )
        os.close(write)
        assert (done.returncode, done.stderr) == (READER_GONE, b""), (argv, done.stderr.decode())
    with Image.open(tmp_path / "x.png") as picture:
        assert picture.size == (16, 16)


def test_a_broken_pipe_that_is_not_stdout_is_not_hidden(monkeypatch, capsys):
    """Only stdout's reader leaving ends a command quietly: a BrokenPipeError from any other
    pipe (a worker's, say) stays an error that is seen."""
    import pytest

    import shaderlab.cli.main as cli

    def broken(argv):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(cli, "_main", broken)
    with pytest.raises(BrokenPipeError):
        cli.main(["doctor"])
