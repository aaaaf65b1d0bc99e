"""`shaderlab lab autograder NAME -o DIR`: the zip a course uploads, run as Gradescope runs it
(its run_autograder in a scratch tree laid out as /autograder: submission/ in, results/results.json
out), and results.json written on every path."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest

from shaderlab.cli.main import main

from .conftest import SOLUTIONS
from .test_lab_cli import gradescope_problems

BIN = Path(sys.executable).parent / "shaderlab"


@pytest.fixture(scope="module")
def autograder(tmp_path_factory):
    out = tmp_path_factory.mktemp("zip")
    assert main(["lab", "autograder", "transform", "-o", str(out), "--hidden", "5"]) == 0
    path = out / "transform-autograder.zip"
    with zipfile.ZipFile(path) as z:
        assert sorted(z.namelist()) == ["run_autograder", "setup.sh"]
        for info in z.infolist():
            assert stat.S_IMODE(info.external_attr >> 16) & 0o111  # executable
        texts = {n: z.read(n).decode() for n in z.namelist()}
    return texts


def gradescope(tmp_path, texts, submission: dict, shaderlab=BIN):
    """Lay out ROOT as Gradescope does, run ROOT/run_autograder, return results.json."""
    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    for name, text in submission.items():
        (root / "submission" / name).write_text(text)
    script = root / "run_autograder"
    script.write_text(texts["run_autograder"])
    script.chmod(0o755)
    env = {**os.environ, "SHADERLAB_AUTOGRADER_ROOT": str(root), "SHADERLAB_BIN": str(shaderlab)}
    done = subprocess.run([str(script)], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    data = json.loads((root / "results" / "results.json").read_text())
    assert gradescope_problems(data) == []
    return data


def test_setup_pins_this_version(autograder):
    assert f"shaderlab=={version('shaderlab')}" in autograder["setup.sh"]
    assert "apt-get install" in autograder["setup.sh"] and "libegl" in autograder["setup.sh"]
    assert "lab check transform" in autograder["run_autograder"] and "--hidden 5" in autograder["run_autograder"]


@pytest.mark.skipif(shutil.which("bash") is None or not BIN.is_file(), reason="needs bash and the shaderlab command")
def test_run_autograder_grades_the_submission_and_always_writes_results(tmp_path, autograder):
    solution = (SOLUTIONS / "transform.glsl").read_text()
    data = gradescope(tmp_path / "a", autograder, {"my_transform.glsl": solution})
    assert data["score"] == 100.0 and any(t["name"].startswith("hidden") for t in data["tests"])
    starter = gradescope(
        tmp_path / "b", autograder, {"transform.glsl": solution.replace("return view;", "return view")}
    )
    assert starter["score"] == 0.0 and "error" in starter["output"]
    nothing = gradescope(tmp_path / "c", autograder, {"notes.txt": "I could not do it"})
    assert nothing["score"] == 0.0 and "no such file" in nothing["output"]
    broken = gradescope(tmp_path / "d", autograder, {"t.glsl": solution}, shaderlab=tmp_path / "missing")
    assert broken["score"] == 0.0 and "could not run" in broken["output"]
