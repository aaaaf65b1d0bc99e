"""The staff side of the lab: checking the lab itself against a folder of solutions
(`shaderlab lab selftest --solutions DIR`), hidden scenes, and grading a folder of
submissions (`shaderlab lab grade`), one result per student and a summary table.

Solutions are not installed with the package: staff keep them in a folder of their own
(the project's are in tests/lab/solutions), NAME.glsl per exercise beside a mistakes.toml
that lists each typical mistake as a one-line change of the solution.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from shaderlab.io.atomic import write_text
from shaderlab.lab.feedback import failure_results
from shaderlab.lab.grading import Grader, LabError
from shaderlab.lab.model import EXERCISES, Exercise
from shaderlab.lab.sandbox import TIMEOUT, Limits, Worker
from shaderlab.lab.scenes import hidden_scenes, scene_paths  # noqa: F401  (staff's face)
from shaderlab.lab.submission import student_folder

STARTER_MAX = 10.0
"""An untouched starter must score at most this (out of 100)."""


# --- Mistakes as one-line changes ---------------------------------------------------------------------


@dataclass(frozen=True)
class MistakeEdit:
    """A typical mistake applied to a solution: the one line containing `find` gets
    `find` replaced by `replace`."""

    exercise: str
    mistake: str
    find: str
    replace: str

    def apply(self, solution: str, where: str = "the solution") -> str:
        lines = solution.splitlines(keepends=True)
        hits = [k for k, line in enumerate(lines) if self.find in line]
        if len(hits) != 1 or lines[hits[0]].count(self.find) != 1:
            raise LabError(
                f"mistake {self.exercise}/{self.mistake}: {self.find!r} must occur exactly once in "
                f"{where}, on one line; it occurs on {len(hits)} lines"
            )
        k = hits[0]
        lines[k] = lines[k].replace(self.find, self.replace)
        return "".join(lines)


def load_mistakes(path) -> dict:
    """{exercise name: [MistakeEdit, ...]} from a mistakes.toml."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise LabError(f"{path}: no such file (the typical mistakes, as one-line changes)") from None
    except tomllib.TOMLDecodeError as exc:
        raise LabError(f"{path}: not valid TOML: {exc}") from None
    out: dict[str, list[MistakeEdit]] = {}
    for name, entries in data.items():
        if name not in EXERCISES:
            raise LabError(f"{path}: [[{name}]] is not an exercise; known: {', '.join(EXERCISES)}")
        if not isinstance(entries, list):
            raise LabError(f"{path}: {name} must be [[{name}]] tables (mistake, find, replace), not {entries!r}")
        for k, entry in enumerate(entries):
            if not isinstance(entry, dict) or set(entry) != {"mistake", "find", "replace"}:
                raise LabError(f"{path}: [[{name}]] #{k + 1} needs exactly the keys mistake, find, replace")
            if not all(isinstance(entry[key], str) for key in entry):
                raise LabError(f"{path}: [[{name}]] #{k + 1}: mistake, find and replace must be strings")
            EXERCISES[name].mistake(entry["mistake"])  # known?
            out.setdefault(name, []).append(MistakeEdit(name, entry["mistake"], entry["find"], entry["replace"]))
    return out


# --- Self-test -------------------------------------------------------------------------------------


@dataclass
class Check:
    what: str
    ok: bool
    detail: str


@dataclass
class SelfTest:
    exercise: Exercise
    checks: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def add(self, what: str, ok: bool, detail: str):
        self.checks.append(Check(what, bool(ok), detail))

    def report(self) -> str:
        lines = [f"{self.exercise.name}: {'ok' if self.ok else 'FAILED'}"]
        lines += [f"  {'ok  ' if c.ok else 'FAIL'} {c.what}: {c.detail}" for c in self.checks]
        return "\n".join(lines)


def selftest(
    exercise: Exercise, solutions, seed: int = 0, backend: str | None = None, tmp=None, scene_files=()
) -> SelfTest:
    """Check an exercise end to end on this machine's driver: the starter scores at most
    STARTER_MAX and its first hint is its first failing stage's; the solution scores 100
    on the public and hidden scenes; every typical mistake, applied to the solution,
    produces its own hint and a score strictly between the starter's and 100."""
    solutions = Path(solutions)
    solution = solutions / f"{exercise.name}.glsl"
    if not solution.is_file():
        raise LabError(f"{solution}: no solution for exercise {exercise.name!r} in {solutions}")
    edits = load_mistakes(solutions / "mistakes.toml").get(exercise.name, [])
    test = SelfTest(exercise)
    tmp = Path(tmp) if tmp else Path(os.environ.get("TMPDIR", "/tmp")) / f"shaderlab-selftest-{os.getpid()}"
    tmp.mkdir(parents=True, exist_ok=True)
    public = exercise.scenes()
    with Grader(exercise, public, backend=backend) as grader:
        starter = grader.grade(exercise.starter)
        first = starter.first_failure
        test.add(
            "starter scores low",
            starter.error is None and starter.score <= STARTER_MAX,
            f"{starter.score:g}/100" + (f", {starter.error}" if starter.error else ""),
        )
        test.add(
            "starter's first hint says what to do first",
            bool(starter.diagnoses)
            and first is not None
            and starter.diagnoses[0].stage == first[0]
            and starter.diagnoses[0].mistake is None,
            f"first failing stage {first and first[0]!r}; first hint: "
            f"{starter.diagnoses[0].hint if starter.diagnoses else None!r}",
        )
        result = grader.grade(solution)
        test.add("solution scores 100 on the public scenes", result.score == 100.0, _summary(result))
        hidden = Grader(exercise, hidden_scenes(exercise, seed, scene_files), renderer=grader.renderer)
        result = hidden.grade(solution)
        test.add(f"solution scores 100 on the hidden scenes (seed {seed})", result.score == 100.0, _summary(result))
        listed = {e.mistake for e in edits}
        missing = [m.name for m in exercise.mistakes if m.name not in listed]
        test.add(
            "every typical mistake has a one-line change in mistakes.toml",
            not missing,
            f"missing: {', '.join(missing)}" if missing else f"{len(listed)} mistakes",
        )
        text = solution.read_text()
        for k, edit in enumerate(edits):
            path = tmp / f"{exercise.name}_{k}_{edit.mistake}.glsl"
            path.write_text(edit.apply(text, str(solution)))
            r = grader.grade(path)
            ok = edit.mistake in r.mistakes and starter.score < r.score < 100.0
            test.add(
                f"mistake {edit.mistake}",
                ok,
                f"{r.score:g}/100, hints for: {', '.join(d.mistake or d.stage for d in r.diagnoses) or 'none'}"
                + (f"; {r.error}" if r.error else ""),
            )
            path.unlink()
    return test


def _summary(result) -> str:
    if result.error:
        return f"0/100: {result.error}"
    failing = [f"{s.name}: {r.stage.name}" for s in result.scenes for r in s.stages if not r.passed]
    return f"{result.score:g}/100" + (f"; failing {'; '.join(failing)}" if failing else "")


# --- Grading a folder of submissions -------------------------------------------------------------------


def submissions(folder) -> list:
    """(student, GLSL file) for every submission in `folder`: each .glsl entry directly in
    it (the student is the file's stem), and each sub-folder holding one .glsl file (the
    student is the folder's name); (student, entry, problem) for a sub-folder with none or
    several, or one that is a symbolic link. Links and special files named .glsl are listed
    too: grading refuses them with the reason (submission.read_submission)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise LabError(f"{folder}: no such folder of submissions")
    out, problems = [], []
    for entry in sorted(folder.iterdir()):
        if entry.suffix == ".glsl" and not (entry.is_dir() and not entry.is_symlink()):
            out.append((entry.stem, entry))
        elif entry.is_symlink() and entry.is_dir():
            problems.append(
                (entry.name, entry, f"{entry} is a symbolic link to a folder (submit the files themselves)")
            )
        elif entry.is_dir():
            files = sorted(
                Path(root) / name
                for root, _, names in os.walk(entry)  # links to folders are not followed
                for name in names
                if name.endswith(".glsl")
            )
            if len(files) == 1:
                out.append((entry.name, files[0]))
            else:
                problems.append((entry.name, entry, f"{len(files)} .glsl files in {entry} (one expected)"))
    return out + problems


def grade_folder(
    exercise: Exercise,
    folder,
    output,
    hidden_seed: int | None = None,
    scene_files=(),
    limits: Limits | None = None,
    backend: str | None = None,
    echo=print,
) -> list:
    """Grade every submission in `folder` in a child process (sandbox.Worker: a shader that
    loops forever, allocates without end or crashes the driver costs that student a zero,
    not the batch), writing OUTPUT/STUDENT/results.json (Gradescope's format) and
    index.html, and OUTPUT/summary.csv. Returns the summary rows."""
    limits = limits or Limits()
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    rows = []
    with Worker(exercise, limits, hidden_seed, scene_files, backend) as worker:
        for entry in submissions(folder):
            student, path = entry[0], entry[1]
            target = output / student_folder(student)
            target.mkdir(exist_ok=True)
            results = target / "results.json"
            if len(entry) == 3:
                _write_failure(results, exercise, f"submission not graded: {entry[2]}")
                rows.append(_row(student, path, results, "no file"))
                continue
            outcome = worker.check(path, results, target)
            status = outcome.status if outcome.status != TIMEOUT else f"timed out after {limits.seconds:g} s"
            row = _row(student, path, results, status)
            rows.append(row)
            echo(f"{student}: {row['score']} ({status})")
    summary = output / "summary.csv"
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]) if rows else ["student"])
    writer.writeheader()
    writer.writerows(rows)
    write_text(summary, buffer.getvalue(), parents=True)
    return rows


def _row(student, path, results: Path, status: str) -> dict:
    data = json.loads(results.read_text()) if results.is_file() else {}
    extra = data.get("extra_data", {})
    return {
        "student": student,
        "folder": results.parent.name,
        "file": str(path),
        "score": data.get("score", 0.0),
        "status": status,
        "first_failing_stage": extra.get("first_failing_stage") or "",
        "mistakes": " ".join(extra.get("mistakes", [])),
    }


def _write_failure(results: Path, exercise: Exercise, message: str):
    write_text(results, json.dumps(failure_results(exercise, message), indent=2) + "\n", parents=True)
