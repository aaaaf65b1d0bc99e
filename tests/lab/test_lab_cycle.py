"""The whole cycle a course runs, with the installed command from a scratch directory: the
student starts an exercise, edits it to the solution and checks it; the staff grades a
folder of two students' files. Once for a Python exercise and once for a GLSL one."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import SOLUTIONS
from .course.test_course import SOLUTIONS as PY_SOLUTIONS

SHADERLAB = Path(sys.executable).with_name("shaderlab")


def _lab(*args, cwd):
    return subprocess.run([str(SHADERLAB), "lab", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


# (exercise, the file `lab start` writes, the solution, an edit a student gets wrong: old, new,
# and a word summary.csv's hints or first failing column must then hold)
CYCLES = [
    ("zbuffer", "zbuffer.py", PY_SOLUTIONS / "zbuffer.py", ("z[k] < depth", "z[k] <= depth"), "strictly"),
    ("flat", "flat.glsl", SOLUTIONS / "flat.glsl", None, "face normal"),
]


@pytest.mark.parametrize("name, file, solution, edit, word", CYCLES, ids=[c[0] for c in CYCLES])
def test_start_check_grade_from_a_scratch_directory(tmp_path, name, file, solution, edit, word):
    assert SHADERLAB.is_file(), f"{SHADERLAB}: the installed command is missing; pip install -e . into this venv"
    start = _lab("start", name, cwd=tmp_path)
    assert start.returncode == 0, start.stderr
    mine = tmp_path / name / file
    starter = mine.read_text()
    assert "TODO" in starter and (tmp_path / name / "README.md").is_file()

    first = _lab("check", name, str(mine), cwd=tmp_path)
    assert first.returncode == 1, first.stdout + first.stderr  # the starter does not pass
    mine.write_text(solution.read_text())  # the student's edit
    second = _lab("check", name, str(mine), "--json", "results.json", cwd=tmp_path)
    assert second.returncode == 0, second.stdout + second.stderr
    assert json.loads((tmp_path / "results.json").read_text())["score"] == 100

    # The staff's side: alice hands in the solution; bob the starter, or the solution with
    # one typical mistake, in a folder of his own
    submissions = tmp_path / "submissions"
    (submissions / "bob").mkdir(parents=True)
    (submissions / f"alice{mine.suffix}").write_text(solution.read_text())
    wrong = starter if edit is None else solution.read_text().replace(*edit)
    assert wrong != solution.read_text()
    (submissions / "bob" / file).write_text(wrong)
    graded = _lab("grade", name, "submissions", "-o", "out", cwd=tmp_path)
    assert graded.returncode == 0, graded.stdout + graded.stderr
    rows = {r["student"]: r for r in csv.DictReader((tmp_path / "out" / "summary.csv").open())}
    assert set(rows) == {"alice", "bob"}
    assert float(rows["alice"]["score"]) == 100
    assert float(rows["bob"]["score"]) < 100
    assert word in " ".join(rows["bob"].values()), rows["bob"]
    for student, row in rows.items():
        data = json.loads((tmp_path / "out" / student / "results.json").read_text())
        assert data["score"] == float(row["score"]), student
        assert data["tests"] and all(t["score"] <= t["max_score"] for t in data["tests"] if "max_score" in t)
    assert (mine.read_text(), (submissions / "bob" / file).read_text()) == (solution.read_text(), wrong)
