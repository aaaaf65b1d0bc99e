import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from shaderlab.cli.main import main
from shaderlab.data import BUNNY


def test_demo_writes_a_png(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "-o", str(out), "--size", "160x100"]) == 0
    image = np.asarray(Image.open(out))
    assert image.shape == (100, 160, 4) and image[..., :3].std() > 10
    assert "160x100 phong" in capsys.readouterr().out


def test_render_mesh_on_both_backends_gives_the_same_ids_picture(tmp_path):
    for backend in ("gpu", "reference"):
        assert (
            main(
                [
                    "render",
                    str(BUNNY),
                    "-o",
                    str(tmp_path / f"{backend}.png"),
                    "--size",
                    "96x96",
                    "--backend",
                    backend,
                    "--shading",
                    "unlit",
                ]
            )
            == 0
        )
    a, b = (np.asarray(Image.open(tmp_path / f"{k}.png")) for k in ("gpu", "reference"))
    assert np.array_equal(a, b)


def test_compare_writes_three_images_and_passes(tmp_path, capsys):
    assert main(["compare", "demo", "-o", str(tmp_path), "--size", "120x80"]) == 0
    out = capsys.readouterr().out
    assert "PASSED" in out and "coverage mismatches: 0" in out
    for name in ("gpu", "reference", "diff", "side_by_side"):
        assert (tmp_path / f"compare_{name}.png").exists()


def test_simplify_and_subdivide(tmp_path, capsys):
    assert main(["render", str(BUNNY), "-o", str(tmp_path / "s.png"), "--size", "64x64", "--simplify", "0.1"]) == 0
    import re

    faces = int(re.search(r"3674 -> (\d+) faces", capsys.readouterr().out).group(1))
    assert 330 <= faces <= 367  # 10% of the faces, or a few fewer where a collapse removes two
    assert main(["render", str(BUNNY), "-o", str(tmp_path / "d.png"), "--size", "64x64", "--subdivide", "1"]) == 0
    assert "3674 -> 14696 faces" in capsys.readouterr().out


def test_errors_are_one_line_with_exit_code_2(tmp_path, capsys):
    assert main(["render", str(tmp_path / "nope.obj")]) == 2
    assert "error: mesh file not found" in capsys.readouterr().err
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    assert main(["render", str(bad)]) == 2
    assert "bad.obj:2: face index 2 is out of range" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["render", str(BUNNY), "--size", "big"])


def test_shadows_and_ssaa_flags(tmp_path, capsys):
    assert main(["compare", "demo", "-o", str(tmp_path), "--size", "96x64", "--shadows", "pcf", "--ssaa", "2"]) == 0
    assert "PASSED" in capsys.readouterr().out


def test_render_writes_the_outputs_asked_for_beside_the_png(tmp_path, capsys, renderer):
    """--outputs: id and depth outputs as 16-bit PNGs beside the colour PNG, the float
    outputs (no PNG form) in out.npz with every output asked for; the same mesh ids from
    the GPU and the reference; an unknown name refused before any work, nothing written."""
    for backend in ("gpu", "reference"):
        assert (
            main(
                [
                    "demo",
                    "-o",
                    str(tmp_path / f"{backend}.png"),
                    "--size",
                    "64x40",
                    "--backend",
                    backend,
                    "--profile",
                    renderer.profile.name,
                    "--outputs",
                    "mesh_id,depth,normal",
                ]
            )
            == 0
        )
        printed = capsys.readouterr().out
        for suffix in (".mesh_id.png", ".depth.png", ".npz"):
            assert f"{backend}{suffix}" in printed
    ids = [np.asarray(Image.open(tmp_path / f"{b}.mesh_id.png")) for b in ("gpu", "reference")]
    assert ids[0].dtype == np.uint16 and set(np.unique(ids[0])) == {
        0,
        1,
        2,
        3,
        4,
    }  # id + 1: the floor, cube, bunny, sphere
    assert np.array_equal(ids[0], ids[1])
    with np.load(tmp_path / "gpu.npz") as npz:
        assert sorted(npz) == ["color", "depth", "mesh_id", "normal"]
        assert npz["normal"].shape == (40, 64, 3) and npz["normal"].dtype == np.float32
        assert np.array_equal(npz["mesh_id"] + 1, ids[0])
        assert np.array_equal(npz["color"], np.asarray(Image.open(tmp_path / "gpu.png")))
    assert main(["demo", "-o", str(tmp_path / "x.png"), "--outputs", "depth,normals"]) == 2
    assert "--outputs: unknown output 'normals'; choose from color, depth" in capsys.readouterr().err
    assert not list(tmp_path.glob("x*"))
    assert main(["demo", "-o", str(tmp_path / "n.png"), "--size", "8x8", "--npz"]) == 0
    with np.load(tmp_path / "n.npz") as npz:
        assert sorted(npz) == ["color"]


def test_ids_beyond_a_16_bit_png_need_npz(tmp_path, capsys):
    """235,136 triangles: their ids do not fit a 16-bit PNG. Without --npz the command is
    refused before any file is written; with it the ids go to the NPZ only, and it says so."""
    args = [
        "render",
        str(BUNNY),
        "--subdivide",
        "3",
        "--size",
        "32x32",
        "-o",
        str(tmp_path / "b.png"),
        "--outputs",
        "triangle_id",
    ]
    assert main(args) == 2
    assert "output 'triangle_id' reaches" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    assert main(args + ["--npz"]) == 0
    assert "triangle_id: no 16-bit PNG" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.npz", "b.png"]
    with np.load(tmp_path / "b.npz") as npz:
        assert npz["triangle_id"].max() > 65534


def test_the_script_freezes_what_main_leaves_and_main_does_not(tmp_path):
    """run(), the `shaderlab` script's entry point, returns main's status and leaves every object
    frozen out of the collector, so the exit does not sweep them; main(), which a long-lived
    process may call, freezes nothing."""
    code = (
        "import gc, sys; from shaderlab.cli.main import main, run\n"
        "assert main(sys.argv[1:]) == 0 and gc.get_freeze_count() == 0, 'main froze'\n"
        "assert run(sys.argv[1:]) == 0 and gc.get_freeze_count() > 0, 'run did not freeze'\n"
        "assert run(['render', 'no-such.obj', '-o', 'y.png']) == 2"
    )
    argv = ["render", str(BUNNY), "-o", "x.png", "--size", "8x8", "--backend", "reference"]
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr


NOT_FOR_A_RENDER = (
    *("shaderlab.lab", "shaderlab.batch", "shaderlab.reference", "shaderlab.testing", "trimesh", "scipy"),
    # what scene files are built from, and the ray tracer with its BVH
    *("shaderlab.io.scenefile", "shaderlab.io.tomlfile", "tomllib", "shaderlab.fractals", "shaderlab.gl.raytrace"),
    "shaderlab.bvh",
    "shaderlab.comparison",  # the probes' judges use it, and with a warm probe cache no probe runs
    *("importlib.resources", "zipfile"),  # the package's shaders and data are files beside its modules
)
"""What `shaderlab render mesh.obj` on the GPU does not need (with the probe cache warm):
every one would add to each fresh process's time to its first image (benchmarks/startup.py)."""


def _modules_after(tmp_path, *argv) -> set:
    """The modules a fresh process holds after running `shaderlab ARGV`."""
    code = (
        "import sys; from shaderlab.cli.main import main; assert main(sys.argv[1:]) == 0; print(*sorted(sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.strip().splitlines()[-1].split())


def test_a_gpu_render_imports_neither_the_lab_nor_batch_nor_the_reference(tmp_path):
    render = ("render", str(BUNNY), "-o", "x.png", "--size", "32x32")
    _modules_after(tmp_path, *render)  # the probe cache warm, as after a first render
    loaded = _modules_after(tmp_path, *render)
    assert "shaderlab.gl.render" in loaded and (tmp_path / "x.png").is_file()
    assert sorted(m for m in loaded if m.startswith(NOT_FOR_A_RENDER)) == []
    # the check sees them where a command does need them
    lab = _modules_after(tmp_path, "lab", "list")
    assert any(m.startswith("shaderlab.lab") for m in lab)
    scene = _modules_after(tmp_path, "render", "demo", "-o", "d.png", "--size", "32x32")
    assert {"shaderlab.io.scenefile", "tomllib"} <= scene
    reference = _modules_after(
        tmp_path, "render", str(BUNNY), "-o", "y.png", "--size", "32x32", "--backend", "reference"
    )
    assert "shaderlab.reference.render" in reference


# Every option with choices, in every subcommand's parser, as a fresh process builds it for
# that subcommand: a choice list read from a registry before the module that fills it was
# imported comes out empty (`shaderlab fractal mandelbrot` once answered "invalid choice:
# 'mandelbrot' (choose from )"), which in-process tests cannot see once any test has imported it.
EMPTY_CHOICES = r"""
import argparse, json, sys
from shaderlab.cli.main import parser

def empty(p, path):
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from empty(sub, path + [name])
        elif action.choices is not None and not list(action.choices):
            yield " ".join(path + [action.dest])

command = sys.argv[1]
sub = next(a for a in parser(command)._actions if isinstance(a, argparse._SubParsersAction))
print(json.dumps({"empty": sorted(empty(sub.choices[command], [command])), "commands": sorted(sub.choices)}))
"""


def test_every_subcommand_offers_its_choices_in_a_fresh_process():
    def fresh(command):
        done = subprocess.run([sys.executable, "-c", EMPTY_CHOICES, command], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    commands = fresh("render")["commands"]
    assert {"render", "demo", "compare", "fractal", "lab", "batch", "doctor"} <= set(commands)
    for command in commands:
        assert fresh(command)["empty"] == [], f"shaderlab {command}: options with no choices"
