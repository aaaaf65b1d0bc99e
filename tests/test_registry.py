"""The registries are what every side reads: a shading mode registered here, outside the
package, is picked up by the CLI, by compare's bounds, by the renderers on both sides and
by the parity tests' parametrisation. The mode is docs/ARCHITECTURE.md's worked example,
executed as written there."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from shaderlab.cli import main as cli
from shaderlab.comparison import color_bound
from shaderlab.data import BUNNY
from shaderlab.io import scenefile
from shaderlab.registry import SHADING_MODES, Registry
from shaderlab.scene import Scene

ROOT = Path(__file__).resolve().parents[1]


def example(marker: str) -> str:
    """The fenced code block after `<!-- example: MARKER -->` in docs/ARCHITECTURE.md."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    m = re.search(rf"<!-- example: {re.escape(marker)} -->\n```\w*\n(.*?)```", text, re.S)
    assert m, f"docs/ARCHITECTURE.md has no example {marker!r}"
    return m.group(1)


@pytest.fixture
def normals_mode(tmp_path, monkeypatch):
    """The worked example's mode, registered as the document says (program path relative
    to the working directory), and unregistered afterwards."""
    (tmp_path / "normals.glsl").write_text(example("normals.glsl"))
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(example("register"), "ARCHITECTURE.md", "exec"), namespace)
    try:
        yield SHADING_MODES["normals"]
    finally:
        SHADING_MODES.unregister("normals")


def test_the_cli_compare_and_both_renderers_pick_up_a_new_mode(normals_mode, tmp_path, capsys):
    args = cli.parser().parse_args(["render", "demo", "--shading", "normals"])
    assert args.shading == "normals"
    scene, options = scenefile.demo_scene(96 / 60)
    untextured = Scene(meshes=scene.meshes[:1], camera=scene.camera)
    assert color_bound(untextured, options.with_(shading="normals")) == 1
    assert color_bound(scene, options.with_(shading="normals")) == 4  # the demo's ground is trilinear

    bunny = str(BUNNY)
    assert cli.main(["compare", bunny, "--shading", "normals", "--size", "96x60", "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "PASSED" in out and "over bound 1" in out
    assert cli.main(["compare", "demo", "--shading", "normals", "--size", "96x60", "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "PASSED" in out and "over bound 4" in out  # the demo's trilinear ground
    ref_png, gpu_png = tmp_path / "ref.png", tmp_path / "gpu.png"
    assert (
        cli.main(
            ["render", bunny, "--shading", "normals", "--size", "96x60", "--backend", "reference", "-o", str(ref_png)]
        )
        == 0
    )
    assert cli.main(["render", bunny, "--shading", "normals", "--size", "96x60", "-o", str(gpu_png)]) == 0

    import numpy as np
    from PIL import Image

    ref, gpu = (np.asarray(Image.open(p)).astype(int) for p in (ref_png, gpu_png))
    covered = ref[..., :3].sum(axis=2) > 30
    assert np.abs(ref - gpu).max() <= 1
    # it is the normal: up-facing surfaces are green, n·(0, 1, 0) > 0.9 somewhere
    assert (ref[covered][:, 1] > 0.95 * 255).any()


def test_every_output_of_a_new_mode_comes_out_of_both_renderers(normals_mode, tmp_path, capsys):
    """`shaderlab render --outputs` with every registered output, the G-buffer included, on
    the GPU and the reference: both write each one, with no NaN where they drew (on the
    GPU, include/outputs.glsl wrote them) and NaN where they did not, and where both drew the
    same triangle they agree within each output's bound (comparison.output_bound; the
    parity test, tests/parity/test_runtime_mode_parity.py, judges them stage by stage)."""
    import numpy as np

    from shaderlab.comparison import output_bound
    from shaderlab.registry import OUTPUTS, outputs_of

    frames = {}
    for backend in ("gpu", "reference"):
        out = tmp_path / f"{backend}.png"
        args = ["render", "demo", "--shading", "normals", "--size", "96x60", "--outputs", ",".join(outputs_of("local"))]
        assert cli.main([*args, "--npz", "--backend", backend, "-o", str(out)]) == 0
        with np.load(tmp_path / f"{backend}.npz") as npz:
            frames[backend] = dict(npz)
    capsys.readouterr()
    gpu, ref = frames["gpu"], frames["reference"]
    assert set(gpu) == set(ref) == set(outputs_of("local"))
    drawn = gpu["triangle_id"] >= 0
    same = drawn & (gpu["triangle_id"] == ref["triangle_id"])
    assert same.mean() > 0.5 and drawn.sum() - same.sum() < 0.02 * drawn.sum()  # edges aside, the same triangles
    for name in outputs_of("local"):
        if OUTPUTS[name].kind != "float":
            continue
        for side, frame in frames.items():  # values where it drew, NaN elsewhere
            hit = frame["triangle_id"] >= 0
            assert not np.isnan(frame[name][hit]).any(), f"{name}: NaN on the {side} side where it drew"
            assert np.isnan(frame[name][~hit]).all(), name
        bound = output_bound(name, ref[name], same)
        assert np.abs(gpu[name][same] - ref[name][same]).max() <= bound, name
    assert (gpu["mesh_id"][same] == ref["mesh_id"][same]).all()


def test_a_scene_file_accepts_a_new_mode(normals_mode, tmp_path):
    from shaderlab.io.scenefile import load_scene

    path = tmp_path / "normals.toml"
    path.write_text(f'[render]\nshading = "normals"\n\n[[mesh]]\nfile = "{BUNNY.as_posix()}"\n')
    _, options = load_scene(path)
    assert options.shading == "normals"


def test_an_unknown_mode_is_refused_with_the_known_ones():
    with pytest.raises(SystemExit):
        cli.parser().parse_args(["render", "demo", "--shading", "normals"])
    from shaderlab.scene import RenderOptions

    with pytest.raises(
        ValueError, match="RenderOptions.shading must be one of unlit, flat, gouraud, phong; got 'normals'"
    ):
        RenderOptions(shading="normals")


def test_the_parity_parametrisation_collects_a_new_mode(tmp_path):
    """pytest -p loads a plugin before collection: one that registers the mode makes the
    shading parity tests collect a case for it on every parity scene."""
    (tmp_path / "normals.glsl").write_text(example("normals.glsl"))
    (tmp_path / "normals_mode.py").write_text(example("register"))
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--collect-only",
            "-q",
            "-p",
            "normals_mode",
            "tests/parity/test_shading_parity.py",
        ],
        cwd=ROOT,
        env={**__import__("os").environ, "PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    collected = [line for line in result.stdout.splitlines() if "test_shading_parity[" in line]
    with_mode = [line for line in collected if "-normals]" in line]
    # 4 scenes per mode, each under the driver's profile and exact (SHADING_MODES here lacks the plugin's mode)
    assert len(with_mode) == 8 and len(collected) == 8 * len(SHADING_MODES) + 8


def test_registry_behaviour():
    r = Registry("thing")

    class Thing:
        def __init__(self, name):
            self.name = name

    a = r.register(Thing("a"))
    with pytest.raises(ValueError, match="thing 'a' is already registered"):
        r.register(Thing("a"))
    with pytest.raises(ValueError, match="unknown thing 'b'; choose one of a"):
        r["b"]
    with r.registered(Thing("b")):
        assert r.names() == ("a", "b") and "b" in r
    assert r.names() == ("a",) and "b" not in r
    replacement = Thing("a")
    with r.replaced(replacement):
        assert r["a"] is replacement
    assert r["a"] is a
    with pytest.raises(ValueError, match="field must be one of a; got 3"):
        r.check(3, "field")
