"""Grading a folder of Python submissions (`shaderlab lab grade NAME SUBMISSIONS -o OUT`):
OUT/STUDENT/results.json per student (Gradescope's format) and OUT/summary.csv.

The folder holds STUDENT.py files, or STUDENT/ folders each with one .py file (NAME.py
among several), as Gradescope's bulk export does. Each is graded in its own contained
child (sandbox.py), so a submission that loops or allocates without end costs that
student a zero with the reason, not the batch. Results folders are named with the shader
lab's injective encoding (lab/submission.py: student_folder).
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from shaderlab.io.atomic import write_text
from shaderlab.lab.course.grader import CourseResult, failure_results, grade, write_results
from shaderlab.lab.course.model import Exercise
from shaderlab.lab.submission import student_folder  # one encoding for both labs


def submissions(folder, exercise: Exercise) -> list:
    """(student, .py file) per submission; (student, entry, problem) where a sub-folder has
    no .py file, several without one named NAME.py, or is a symbolic link."""
    folder = Path(folder)
    if not folder.is_dir():
        raise OSError(f"{folder}: no such folder of submissions")
    out: list[tuple] = []  # (student, path) or (student, path, why it cannot be graded)
    for entry in sorted(folder.iterdir()):
        if entry.is_symlink() and entry.is_dir():
            out.append((entry.name, entry, f"{entry} is a symbolic link to a folder (submit the files themselves)"))
        elif entry.is_dir():
            files = sorted(Path(root) / n for root, _, names in os.walk(entry) for n in names if n.endswith(".py"))
            named = [f for f in files if f.name == f"{exercise.name}.py"]
            if len(files) == 1 or len(named) == 1:
                out.append((entry.name, (named or files)[0]))
            else:
                out.append((entry.name, entry, f"{len(files)} .py files in {entry} (one, or {exercise.name}.py)"))
        elif entry.suffix == ".py":
            out.append((entry.stem, entry))
    return out


def grade_folder(exercise: Exercise, folder, output, hidden: int | None = None, echo=print) -> list:
    """Grade every submission in `folder`; returns the summary rows (also in summary.csv)."""
    output = Path(output)
    rows: list = []
    seen: dict[str, str] = {}
    for entry in submissions(folder, exercise):
        student, path = entry[0], entry[1]
        name = student_folder(student)
        if name in seen:  # "a.py" beside a folder "a/": one student twice, both refused
            raise OSError(f"{path} and {seen[name]} are both submissions of {student!r}; keep one")
        seen[name] = path
        results = output / name / "results.json"
        if len(entry) == 3:
            message = f"submission not graded: {entry[2]}"
            write_results(failure_results(exercise.name, message), results)
            rows.append(_row(student, name, path, 0.0, "no file", message))
            continue
        if not path.is_file() or path.is_symlink():
            message = f"submission not graded: {path} is not a plain file"
            write_results(failure_results(exercise.name, message), results)
            rows.append(_row(student, name, path, 0.0, "not a file", message))
            continue
        try:
            result = grade(exercise, path, hidden=hidden)
        except Exception as exc:  # a grader fault on one file: say so, go on with the others
            message = f"the grader failed on this submission ({type(exc).__name__}: {exc}); tell the course staff"
            write_results(failure_results(exercise.name, message), results)
            rows.append(_row(student, name, path, 0.0, "grader fault", message))
            continue
        write_results(result, results)
        hints = " | ".join(f"{f.name}: {h}" for f in result.functions for h in f.hints)
        rows.append(_row(student, name, path, result.score, _status(result), _first_failing(result), hints))
        echo(f"{student}: {result.score:g} ({rows[-1]['status']})")
    buffer = io.StringIO()
    fields = ["student", "folder", "file", "score", "status", "first_failing", "hints"]
    writer = csv.DictWriter(buffer, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    write_text(output / "summary.csv", buffer.getvalue(), parents=True)
    return rows


def _status(result: CourseResult) -> str:
    return "not graded" if result.error else "graded"


def _first_failing(result: CourseResult) -> str:
    if result.error:
        return result.error
    for f in result.functions:
        for c in f.cases:
            if not c.passed:
                return f"{f.name}, a {c.kind} case: {c.message}"
    return ""


def _row(student, folder, path, score, status, first_failing, hints="") -> dict:
    return {
        "student": student,
        "folder": folder,
        "file": str(path),
        "score": score,
        "status": status,
        "first_failing": first_failing,
        "hints": hints,
    }
