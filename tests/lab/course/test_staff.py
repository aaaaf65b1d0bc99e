"""`shaderlab lab grade` for the course's Python exercises: one results.json per student
in an injectively named folder, a summary.csv, and a bad entry costs only its student."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

from shaderlab.lab.course import COURSE
from shaderlab.lab.course.staff import grade_folder

SOLUTIONS = Path(__file__).resolve().parent / "solutions"


def _submissions(tmp_path) -> Path:
    folder = tmp_path / "subs"
    (folder / "carol").mkdir(parents=True)
    (folder / "dave").mkdir()
    (folder / "erin").mkdir()
    shutil.copyfile(SOLUTIONS / "zbuffer.py", folder / "a b.py")
    shutil.copyfile(COURSE["zbuffer"].starter, folder / "a_b.py")
    shutil.copyfile(SOLUTIONS / "zbuffer.py", folder / "carol" / "zbuffer.py")
    (folder / "carol" / "helper.py").write_text("X = 1\n")  # NAME.py picked among several
    (folder / "dave" / "one.py").write_text("x = (\n")  # does not load
    (folder / "erin" / "notes.txt").write_text("no code\n")
    return folder


def test_grade_writes_one_result_per_student_in_injective_folders_and_a_summary(tmp_path):
    out = tmp_path / "out"
    rows = grade_folder(COURSE["zbuffer"], _submissions(tmp_path), out, hidden=7, echo=lambda *_: None)
    by_student = {r["student"]: r for r in rows}
    assert set(by_student) == {"a b", "a_b", "carol", "dave", "erin"}
    # "a b" and "a_b" would share a folder under a lossy encoding
    assert by_student["a b"]["folder"] != by_student["a_b"]["folder"]
    scores = {s: json.loads((out / r["folder"] / "results.json").read_text())["score"] for s, r in by_student.items()}
    assert scores == {"a b": 100, "a_b": 0, "carol": 100, "dave": 0, "erin": 0}
    assert "SyntaxError" in by_student["dave"]["first_failing"]
    assert "0 .py files" in by_student["erin"]["first_failing"] and by_student["erin"]["status"] == "no file"
    assert "TODO" in by_student["a_b"]["hints"]
    hidden = json.loads((out / by_student["carol"]["folder"] / "results.json").read_text())
    assert any("hidden" in t["name"] for t in hidden["tests"])
    with open(out / "summary.csv", newline="") as f:
        assert {r["student"]: float(r["score"]) for r in csv.DictReader(f)} == scores


def test_the_installed_command_grades_a_course_folder(tmp_path):
    shaderlab = Path(sys.executable).with_name("shaderlab")
    folder = _submissions(tmp_path)
    run = subprocess.run(
        [str(shaderlab), "lab", "grade", "zbuffer", str(folder), "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "5 submissions" in run.stdout
    assert (tmp_path / "out" / "a%20b" / "results.json").is_file()
