"""The lab's trust boundary (docs/ARCHITECTURE.md, "The shader lab's trust boundary"): a
submission is data. It cannot read a byte outside its own file and the exercise's
includes, cannot score by pointing at another file, cannot write outside -o, and every
way it can fail (missing, not text, a NUL byte, a compile error, a crash, a timeout) ends
in a valid results.json with score 0 and the reason."""

from __future__ import annotations

import csv
import json
import os

import pytest

from shaderlab.cli.main import main
from shaderlab.lab import EXERCISES, LabError
from shaderlab.lab.sandbox import Limits
from shaderlab.lab.staff import student_folder
from shaderlab.lab.submission import MAX_BYTES, SubmissionError, allowed_includes, read_submission

from ..refused_spawn import refused_spawn
from .conftest import SOLUTIONS, endless_loop
from .test_lab_cli import gradescope_problems

SECRET = "hunter2_API_KEY"


def with_line(name: str, line: str, where: str = "#if defined VERTEX_SHADER") -> str:
    text = (SOLUTIONS / f"{name}.glsl").read_text()
    assert text.count(where) == 1
    return text.replace(where, f"{line}\n{where}")


@pytest.fixture
def secret(tmp_path):
    """A file the grader can read and the student must not: GLSL-looking, so that a
    compiler would quote its identifiers."""
    path = tmp_path / "secret" / "keys.glsl"
    path.parent.mkdir()
    path.write_text(f"float x = {SECRET};\n")
    return path


# --- Reading: what is refused before any byte reaches the compiler -----------------------------------


def test_includes_resolve_only_to_the_starters_own(tmp_path, secret):
    allowed = allowed_includes(EXERCISES["flat"].starter)
    assert allowed == {"lighting.glsl"}
    assert allowed_includes(EXERCISES["phong"].starter) == set()  # lighting.glsl would be the answer
    work = tmp_path / "work"
    work.mkdir()
    (work / "helper.glsl").write_text("// beside the submission\n")
    refused = {
        "absolute": f'#include "{secret}"',
        "parent": '#include "../secret/keys.glsl"',
        "dots": '#include ".."',
        "beside": '#include "helper.glsl"',
        "another project file": '#include "shadow.glsl"',
        "angle brackets": "#include <lighting.glsl>",
        "spaced": '  #  include   "/etc/hostname"',
    }
    for what, line in refused.items():
        path = work / f"{what.replace(' ', '_')}.glsl"
        path.write_text(with_line("flat", line))
        with pytest.raises(SubmissionError, match=r"\.glsl:\d+: this #include is not allowed") as info:
            read_submission(path, allowed)
        assert SECRET not in str(info.value), what
    ok = work / "ok.glsl"
    ok.write_text(with_line("flat", '#include "lighting.glsl"'))  # the control: the starter's include is read
    assert '#include "lighting.glsl"' in read_submission(ok, allowed)


def test_links_special_files_and_non_text_are_refused(tmp_path):
    solution = SOLUTIONS / "transform.glsl"  # no include
    cases = {}
    link = tmp_path / "mallory.glsl"
    link.symlink_to(solution)
    cases[link] = "symbolic link"
    fifo = tmp_path / "fifo.glsl"
    os.mkfifo(fifo)
    cases[fifo] = "not a regular file"  # and opening it does not block
    folder = tmp_path / "folder.glsl"
    folder.mkdir()
    cases[folder] = "a folder"
    nul = tmp_path / "nul.glsl"
    nul.write_bytes(b"#version 330 core\n// ok\nvoid main() {}\0 and what a C reader would never see\n")
    cases[nul] = r"nul.glsl:3: a NUL byte"
    latin = tmp_path / "latin.glsl"
    latin.write_bytes("// caf\u00e9\n".encode("latin-1"))
    cases[latin] = r"latin.glsl:1: not a text file"
    big = tmp_path / "big.glsl"
    big.write_bytes(b"//" + b"x" * MAX_BYTES)
    cases[big] = "at most"
    cases[tmp_path / "missing.glsl"] = "no such file"
    for path, message in cases.items():
        with pytest.raises(SubmissionError, match=message):
            read_submission(path)
    assert read_submission(solution) == solution.read_text()  # the control


def test_student_folders_are_injective_and_stay_inside():
    names = ["..", ".", "a b", "a_b", "a%20b", "a/b", "Ünï", "x" * 3, ""]
    folders = [student_folder(n) for n in names]
    assert len(set(folders)) == len(folders)
    for f in folders:
        assert "/" not in f and f.strip(".") == f.replace(".", "") and f not in (".", "..")
    assert student_folder("alice") == "alice"


# --- End to end: every failure path writes results.json ---------------------------------------------------


def check(tmp_path, name: str, path, *extra) -> tuple:
    out = tmp_path / f"results-{len(list(tmp_path.glob('results-*')))}.json"
    code = main(["lab", "check", name, str(path), "--json", str(out), "--quiet", *extra])
    data = json.loads(out.read_text())
    assert gradescope_problems(data) == []
    return code, data


def test_every_failure_path_writes_results_json_with_score_0_and_the_reason(tmp_path, secret, capsys):
    nul = tmp_path / "nul.glsl"
    nul.write_bytes((SOLUTIONS / "transform.glsl").read_bytes().replace(b"void main() {", b"void main() {\0", 1))
    latin = tmp_path / "latin.glsl"
    latin.write_bytes(b"// \xe9\n" + (SOLUTIONS / "transform.glsl").read_bytes())
    broken = tmp_path / "broken.glsl"
    broken.write_text((SOLUTIONS / "transform.glsl").read_text().replace("return view;", "return view"))
    leak = tmp_path / "leak.glsl"
    leak.write_text(with_line("transform", f'#include "{secret}"'))
    link = tmp_path / "link.glsl"
    link.symlink_to(SOLUTIONS / "transform.glsl")
    fifo = tmp_path / "fifo.glsl"
    os.mkfifo(fifo)
    expected = {
        tmp_path / "missing.glsl": (2, "no such file"),
        nul: (2, "NUL byte"),
        latin: (2, "not a text file"),
        leak: (2, "not allowed"),
        link: (2, "symbolic link"),
        fifo: (2, "not a regular file"),
        broken: (1, "error"),
    }
    for path, (code, reason) in expected.items():
        got, data = check(tmp_path, "transform", path)
        assert (got, data["score"]) == (code, 0.0), path
        assert reason in data["output"] and reason in data["tests"][0]["output"], (path, data["output"])
        assert SECRET not in json.dumps(data)
    assert f"{broken}:" in json.loads((tmp_path / "results-6.json").read_text())["output"]  # the student's path
    assert SECRET not in capsys.readouterr().err


def huge_array(tmp_path):
    path = tmp_path / "huge.glsl"
    path.write_text(
        (SOLUTIONS / "transform.glsl")
        .read_text()
        .replace(
            "void main() {\n    frag_color = color;",
            "void main() {\n    float big[200000000];\n    big[triangle_offset] = 1.0;\n"
            "    frag_color = color * big[gl_PrimitiveID];",
        )
    )
    return path


def long_loop(tmp_path):
    path = tmp_path / "slow.glsl"
    path.write_text(
        (SOLUTIONS / "transform.glsl")
        .read_text()
        .replace(
            "void main() {\n    frag_color = color;",
            "void main() {\n    float a = 0.0;\n    " + endless_loop("a += sin(a + 1.0);", never="a > 1e30") + "\n"
            "    frag_color = color + vec4(a * 1e-30);",
        )
    )
    return path


def test_a_crash_and_a_timeout_cost_the_student_a_zero_with_the_reason(tmp_path):
    # 1500 MiB: well above what grading the transform exercise needs (its solution scores 100
    # under it, below), far below the 200M-float array's 800 MB per fragment thread
    code, data = check(tmp_path, "transform", huge_array(tmp_path), "--memory", "1500")
    assert (code, data["score"]) == (1, 0.0) and "process ended" in data["output"] and "memory" in data["output"]
    code, data = check(tmp_path, "transform", SOLUTIONS / "transform.glsl", "--memory", "1500")
    assert (code, data["score"]) == (0, 100.0)
    code, data = check(tmp_path, "transform", long_loop(tmp_path), "--timeout", "8")
    assert (code, data["score"]) == (1, 0.0) and "stopped after 8 s" in data["output"]


def test_a_grader_process_that_died_while_idle_is_replaced_not_blamed_on_the_next_student(tmp_path):
    """`lab grade` keeps one child for a folder. Where it ends between two submissions (an
    OOM kill from outside, a staff member's kill), the next submission is graded by a new
    child, and its results.json says 100, where a BrokenPipeError once ended the batch."""
    import signal

    from shaderlab.lab.sandbox import Worker

    with Worker(EXERCISES["flat"], Limits(seconds=60)) as worker:
        assert worker.check(SOLUTIONS / "flat.glsl").score == 100.0
        first = worker._process
        os.kill(first.pid, signal.SIGKILL)
        first.join(10)
        out = tmp_path / "results.json"
        outcome = worker.check(SOLUTIONS / "flat.glsl", json_path=out)
        assert (outcome.status, outcome.score) == ("graded", 100.0), outcome.text
        assert json.loads(out.read_text())["score"] == 100.0
        assert worker._process is not first


def test_a_grader_process_that_cannot_start_says_why(tmp_path, monkeypatch):
    """Where the grader's process cannot be started (a fork limit, no file descriptors left)
    that error is what the staff see: closing the worker does not join a process that never
    ran (an AssertionError once hid it), and the pipe to it is closed."""
    from shaderlab.lab import sandbox

    context, pipes = refused_spawn(11, "Resource temporarily unavailable")
    monkeypatch.setattr(sandbox.multiprocessing, "get_context", lambda method: context)
    with pytest.raises(OSError, match="Resource temporarily unavailable"):
        with sandbox.Worker(EXERCISES["flat"]) as worker:
            worker.check(SOLUTIONS / "flat.glsl", json_path=tmp_path / "results.json")
    assert pipes and all(end.closed for ends in pipes for end in ends)


@pytest.mark.skipif(not os.path.exists("/proc/self/limits"), reason="reads the child's limits from /proc")
def test_the_studio_grades_under_lab_checks_memory_limit(tmp_path):
    from shaderlab.lab.sandbox import MEMORY_MB
    from shaderlab.lab.studio.worker import Worker

    def address_space_limit(worker) -> str:
        limits = open(f"/proc/{worker._process.pid}/limits").read()
        return next(line.split()[3] for line in limits.splitlines() if line.startswith("Max address space"))

    default = Worker("transform")
    try:
        assert default.grade(SOLUTIONS / "transform.glsl", {}).score == 100.0
        assert address_space_limit(default) == str(MEMORY_MB << 20)  # lab check's own default
    finally:
        default.stop()
    worker = Worker("transform", memory_mb=1500)  # the bound of the lab check test above
    try:
        snapshot = worker.grade(huge_array(tmp_path), {})
        assert snapshot.score == 0.0 and snapshot.status in ("crashed", "refused") and "memory" in snapshot.text
        assert worker.grade(SOLUTIONS / "transform.glsl", {}).score == 100.0  # a fresh child, the same limit
        assert address_space_limit(worker) == str(1500 << 20)
    finally:
        worker.stop()


def test_limits_are_checked():
    for bad in ({"seconds": 0}, {"seconds": float("nan")}, {"memory_mb": -1}):
        with pytest.raises(LabError, match="limit"):
            Limits(**bad)


def test_grading_a_folder_refuses_links_and_never_writes_outside_o(tmp_path):
    subs = tmp_path / "subs"
    (subs / "eve").mkdir(parents=True)
    solution = SOLUTIONS / "transform.glsl"
    (subs / "mallory.glsl").symlink_to(solution)  # a link to a solution
    (subs / "eve" / "transform.glsl").symlink_to(solution)  # the same, inside a student's folder
    (subs / "trudy").symlink_to(SOLUTIONS)  # a student folder that is a link
    for name in ("...glsl", "a b.glsl", "a_b.glsl"):
        (subs / name).write_text(solution.read_text())
    out = tmp_path / "deep" / "out"
    assert main(["lab", "grade", "transform", str(subs), "-o", str(out)]) == 0
    rows = {r["student"]: r for r in csv.DictReader((out / "summary.csv").open())}
    assert {k: float(r["score"]) for k, r in rows.items()} == {
        "..": 100.0,
        "a b": 100.0,
        "a_b": 100.0,
        "eve": 0.0,
        "mallory": 0.0,
        "trudy": 0.0,
    }
    assert len({r["folder"] for r in rows.values()}) == len(rows)
    for student, row in rows.items():
        data = json.loads((out / row["folder"] / "results.json").read_text())
        assert gradescope_problems(data) == [] and data["score"] == float(row["score"])
        if data["score"] == 0.0:
            assert "symbolic link" in data["output"], student
    assert sorted(p.name for p in (tmp_path / "deep").iterdir()) == ["out"]  # nothing beside -o
    assert {p.name for p in out.iterdir()} == {r["folder"] for r in rows.values()} | {"summary.csv"}
