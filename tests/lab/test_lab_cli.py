"""`shaderlab lab`: list, start, check (text, --html, --json in Gradescope's format), grade a
folder of submissions, and the staff's selftest."""

from __future__ import annotations

import csv
import json

import pytest

from shaderlab.cli.main import main
from shaderlab.lab import EXERCISES

from .conftest import SOLUTIONS

# Gradescope's results.json, as documented at
# https://gradescope-autograders.readthedocs.io/en/latest/specs/ ("Output format").
VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}
FORMATS = {"text", "html", "simple_format", "md", "ansi"}
TOP_LEVEL = {
    "score": (int, float),
    "execution_time": (int, float),
    "output": str,
    "output_format": str,
    "test_output_format": str,
    "test_name_format": str,
    "visibility": str,
    "stdout_visibility": str,
    "extra_data": dict,
    "tests": list,
    "leaderboard": list,
}
TEST = {
    "score": (int, float),
    "max_score": (int, float),
    "status": str,
    "name": str,
    "name_format": str,
    "number": str,
    "output": str,
    "output_format": str,
    "tags": list,
    "visibility": str,
    "extra_data": dict,
}


def gradescope_problems(data) -> list:
    """What in `data` departs from Gradescope's documented results.json structure."""
    problems = []
    if not isinstance(data, dict):
        return ["not a JSON object"]
    for key, value in data.items():
        if key not in TOP_LEVEL:
            problems.append(f"unknown top-level key {key!r}")
        elif not isinstance(value, TOP_LEVEL[key]) or isinstance(value, bool):
            problems.append(f"{key} has type {type(value).__name__}")
    if "score" not in data and not all("score" in t for t in data.get("tests", [])):
        problems.append("a score is needed at the top or on every test")
    for key in ("visibility", "stdout_visibility"):
        if key in data and data[key] not in VISIBILITY:
            problems.append(f"{key} {data[key]!r}")
    for key in ("output_format", "test_output_format", "test_name_format"):
        if key in data and data[key] not in FORMATS:
            problems.append(f"{key} {data[key]!r}")
    for k, test in enumerate(data.get("tests", [])):
        for key, value in test.items():
            if key not in TEST:
                problems.append(f"tests[{k}]: unknown key {key!r}")
            elif not isinstance(value, TEST[key]) or isinstance(value, bool):
                problems.append(f"tests[{k}].{key} has type {type(value).__name__}")
        if test.get("status", "passed") not in ("passed", "failed"):
            problems.append(f"tests[{k}].status {test['status']!r}")
        if test.get("visibility", "visible") not in VISIBILITY:
            problems.append(f"tests[{k}].visibility {test['visibility']!r}")
        if "score" in test and "max_score" in test and not 0 <= test["score"] <= test["max_score"]:
            problems.append(f"tests[{k}]: score {test['score']} outside 0..{test['max_score']}")
        if not all(isinstance(t, str) for t in test.get("tags", [])):
            problems.append(f"tests[{k}].tags must be strings")
    return problems


def test_the_validator_catches_departures():
    assert gradescope_problems({"score": 1.0, "tests": []}) == []
    assert gradescope_problems(
        {"score": "1", "tests": [{"status": "ok", "visibility": "public", "mark": 1, "score": 3, "max_score": 2}]}
    ) == [
        "score has type str",
        "tests[0]: unknown key 'mark'",
        "tests[0].status 'ok'",
        "tests[0].visibility 'public'",
        "tests[0]: score 3 outside 0..2",
    ]


def test_list_names_every_exercise(capsys):
    assert main(["lab", "list"]) == 0
    out = capsys.readouterr().out
    assert all(f"{name} " in out for name in EXERCISES)


def test_start_copies_the_starter_and_instructions_and_never_overwrites(tmp_path, capsys):
    target = tmp_path / "work"
    assert main(["lab", "start", "mipmap", str(target)]) == 0
    assert (target / "mipmap.glsl").read_text() == EXERCISES["mipmap"].starter.read_text()
    assert "## Conventions" in (target / "README.md").read_text()
    (target / "mipmap.glsl").write_text("my work")
    assert main(["lab", "start", "mipmap", str(target)]) == 2
    assert "already exist" in capsys.readouterr().err
    assert (target / "mipmap.glsl").read_text() == "my work"
    assert main(["lab", "start", "mipmap", str(target), "--force"]) == 0
    with pytest.raises(SystemExit):
        main(["lab", "start", "no-such-exercise"])


def test_check_reports_writes_html_and_gradescope_json(tmp_path, capsys):
    mistaken = tmp_path / "flat.glsl"
    mistaken.write_text(
        (SOLUTIONS / "flat.glsl")
        .read_text()
        .replace("vec3 centre = (v_world[0] + v_world[1] + v_world[2]) / 3.0;", "vec3 centre = v_world[0];")
    )
    out_json = tmp_path / "results" / "results.json"
    assert (
        main(
            [
                "lab",
                "check",
                "flat",
                str(mistaken),
                "--json",
                str(out_json),
                "--html",
                str(tmp_path / "html"),
                "--hidden",
                "3",
            ]
        )
        == 1
    )
    text = capsys.readouterr().out
    assert "Score: 33.3 / 100" in text and "First failing stage: centroid" in text and "first vertex" in text
    data = json.loads(out_json.read_text())
    assert gradescope_problems(data) == []
    assert data["score"] == 33.3 and data["extra_data"]["mistakes"] == ["vertex-0"]
    assert sum(t.get("score", 0) for t in data["tests"]) == pytest.approx(33.33, abs=0.01)  # 4 decimals each
    assert sum(t.get("max_score", 0) for t in data["tests"]) == pytest.approx(100.0, abs=0.01)
    hidden = [t for t in data["tests"] if t["name"].startswith("hidden")]
    assert len(hidden) == 3 * 5 and {t["visibility"] for t in hidden} == {"after_published"}
    assert {t["visibility"] for t in data["tests"] if t not in hidden} == {"visible"}
    assert {t["status"] for t in data["tests"] if "max_score" not in t} == {"passed"}  # coverage, depth: checks
    # the top-level output, which students always see, shows what the visible tests show
    output = data["output"]
    assert "first vertex" in output and "3 hidden scenes" in output
    for k in (1, 2, 3):
        assert f"hidden {k}" not in output and f"\n  {3 + k}. " not in output
    assert all("first vertex" in t["output"] for t in hidden if t["tags"] == ["centroid"])  # hints live there
    assert (
        main(
            [
                "lab",
                "check",
                "flat",
                str(mistaken),
                "--json",
                str(out_json),
                "--hidden",
                "3",
                "--hidden-visibility",
                "visible",
                "--quiet",
            ]
        )
        == 1
    )
    assert "hidden 1" in json.loads(out_json.read_text())["output"]  # the control: shown when visible
    page = (tmp_path / "html" / "index.html").read_text()
    assert "Score: 33.3 / 100" in page and "scene1_centroid.png" in page and "Scene 4" not in page
    assert (tmp_path / "html" / "scene1_centroid.png").stat().st_size > 1000


def test_check_exit_codes(tmp_path, capsys):
    assert main(["lab", "check", "flat", str(SOLUTIONS / "flat.glsl"), "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    broken = tmp_path / "flat.glsl"
    broken.write_text((SOLUTIONS / "flat.glsl").read_text().replace("g_lit = lit;", "g_lit = lit"))
    out_json = tmp_path / "results.json"
    assert main(["lab", "check", "flat", str(broken), "--json", str(out_json)]) == 1
    assert f"{broken}:" in capsys.readouterr().out
    data = json.loads(out_json.read_text())
    assert gradescope_problems(data) == [] and data["score"] == 0.0 and data["tests"][0]["name"] == "compile"
    assert main(["lab", "check", "flat", str(tmp_path / "missing.glsl")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_staff_scene_files_become_hidden_scenes(tmp_path, capsys):
    scene = tmp_path / "spot.toml"
    scene.write_text(
        "[camera]\neye = [0.0, 2.0, 4.0]\n[render]\nwidth = 96\nheight = 72\n"
        '[[mesh]]\nshape = "icosphere"\nsubdivisions = 1\n[[light]]\ntype = "point"\n'
        "position = [2.0, 3.0, 2.0]\n"
    )
    out_json = tmp_path / "r.json"
    assert (
        main(
            [
                "lab",
                "check",
                "flat",
                str(SOLUTIONS / "flat.glsl"),
                "--scenes",
                str(tmp_path),
                "--json",
                str(out_json),
                "--quiet",
            ]
        )
        == 0
    )
    names = [t["name"] for t in json.loads(out_json.read_text())["tests"]]
    assert any(n.startswith("hidden scene 4 (hidden spot)") for n in names)
    (tmp_path / "dark.toml").write_text('[[mesh]]\nshape = "cube"\n')
    assert main(["lab", "check", "flat", str(SOLUTIONS / "flat.glsl"), "--scenes", str(tmp_path / "dark.toml")]) == 2
    assert "needs at least one light" in capsys.readouterr().err


def test_grade_a_folder_one_result_each_and_a_summary(tmp_path):
    submissions = tmp_path / "submissions"
    (submissions / "bob").mkdir(parents=True)
    (submissions / "alice.glsl").write_text((SOLUTIONS / "flat.glsl").read_text())
    (submissions / "bob" / "flat.glsl").write_text(EXERCISES["flat"].starter.read_text())
    (submissions / "carol").mkdir()  # nothing submitted
    out = tmp_path / "out"
    assert main(["lab", "grade", "flat", str(submissions), "-o", str(out)]) == 0
    rows = {r["student"]: r for r in csv.DictReader((out / "summary.csv").open())}
    assert {k: (float(r["score"]), r["status"]) for k, r in rows.items()} == {
        "alice": (100.0, "graded"),
        "bob": (0.0, "graded"),
        "carol": (0.0, "no file"),
    }
    assert rows["bob"]["first_failing_stage"] == "face normal"
    for student in rows:
        assert gradescope_problems(json.loads((out / student / "results.json").read_text())) == []
    assert (out / "alice" / "index.html").is_file()


def test_a_submission_that_hangs_is_stopped(tmp_path):
    submissions = tmp_path / "s"
    submissions.mkdir()
    (submissions / "dave.glsl").write_text((SOLUTIONS / "flat.glsl").read_text())
    out = tmp_path / "out"
    assert main(["lab", "grade", "flat", str(submissions), "-o", str(out), "--timeout", "0.05"]) == 0
    row = next(csv.DictReader((out / "summary.csv").open()))
    assert row["status"].startswith("timed out") and float(row["score"]) == 0.0
    assert "loop forever" in json.loads((out / "dave" / "results.json").read_text())["output"]


def test_selftest_checks_the_lab_against_the_solutions(capsys):
    assert main(["lab", "selftest", "flat", "--solutions", str(SOLUTIONS)]) == 0
    out = capsys.readouterr().out
    assert "flat: ok" in out and "mistake vertex-0" in out
