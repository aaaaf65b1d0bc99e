"""`shaderlab lab` for the course's Python exercises: list, start and check. cli/lab.py
hands a NAME that is a course exercise to these functions and keeps the GLSL lab's own.

`check --html DIR` also lets the student's functions draw the exercise's picture
(lab/course/pictures.py) and writes DIR/index.html. `check` writes --json (Gradescope's results.json) on every path, a missing file and a
grader fault included, and exits 0 at 100 points, 1 below and 2 on a usage error.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

EXIT_FULL, EXIT_PARTIAL, EXIT_USAGE = 0, 1, 2


def names() -> tuple[str, ...]:
    from shaderlab.lab.course import COURSE

    return COURSE.names()


def is_course(name) -> bool:
    return name in names()


def list_lines() -> list:
    from shaderlab.lab.course import COURSE

    width = max(len(n) for n in COURSE.names())
    return [f"{ex.name.ljust(width)}  {ex.title} (Python)\n{' ' * width}  {ex.summary}" for ex in COURSE.values()]


def start(args) -> int:
    from shaderlab.lab.course import COURSE

    ex = COURSE[args.name]
    target = Path(args.directory or ex.name)
    files = {ex.starter: target / f"{ex.name}.py", ex.instructions: target / "README.md"}
    existing = [str(t) for t in files.values() if t.exists()]
    if existing and not args.force:
        print(
            f"shaderlab lab: error: {', '.join(existing)} already exist; choose another folder, or --force",
            file=sys.stderr,
        )
        return EXIT_USAGE
    target.mkdir(parents=True, exist_ok=True)
    for source, destination in files.items():
        shutil.copyfile(source, destination)
    print(
        f"{ex.title}: wrote {files[ex.starter]} and {files[ex.instructions]}.\n"
        f"Read the instructions, fill in the TODOs, then run:\n"
        f"  shaderlab lab check {ex.name} {files[ex.starter]}"
    )
    return EXIT_FULL


HIDDEN_SEED_VARIABLE = "SHADERLAB_HIDDEN_SEED"


def hidden_seed(args) -> int | None:
    """--hidden SEED, else the SHADERLAB_HIDDEN_SEED variable: /proc/PID/cmdline is readable by
    every user (the child as nobody included), /proc/PID/environ only by the same user."""
    if args.hidden is not None:
        return args.hidden
    value = os.environ.get(HIDDEN_SEED_VARIABLE)
    if value is None:
        return None
    try:
        return int(value)
    except ValueError:
        raise OSError(f"{HIDDEN_SEED_VARIABLE}={value!r} is not an integer seed") from None


def check(args) -> int:
    from shaderlab.lab.course import COURSE, grade, write_results
    from shaderlab.lab.course.grader import failure_results

    ex = COURSE[args.name]
    visibility = getattr(args, "hidden_visibility", "after_published")
    if not Path(args.file).is_file():
        message = f"{args.file}: no such file; give the path of your {ex.name}.py"
        if args.json:
            write_results(failure_results(ex.name, message), args.json)
        print(f"shaderlab lab: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    try:
        result = grade(
            ex,
            args.file,
            hidden=hidden_seed(args),
            picture=bool(getattr(args, "html", None)),
            gl_backend=getattr(args, "gl_backend", None),
        )
    except Exception as exc:  # a grader fault: the student still gets a results.json saying so
        message = f"the grader failed on this submission ({type(exc).__name__}: {exc}); tell the course staff"
        if args.json:
            write_results(failure_results(ex.name, message), args.json)
        raise
    if getattr(args, "html", None):
        from shaderlab.lab.course.report import write_html

        write_html(result, args.html)
    if not args.quiet:
        print(result.text())
        if getattr(args, "html", None):
            print(f"\nPictures: {Path(args.html) / 'index.html'}")
    if args.json:
        write_results(result, args.json, visibility)
    return EXIT_FULL if result.score == 100 else EXIT_PARTIAL


def grade(args) -> int:
    """Staff: grade a folder of Python submissions (lab/course/staff.py)."""
    from shaderlab.lab.course import COURSE
    from shaderlab.lab.course.staff import grade_folder

    rows = grade_folder(COURSE[args.name], args.submissions, args.output, hidden_seed(args))
    print(f"{len(rows)} submissions; summary: {Path(args.output) / 'summary.csv'}")
    return EXIT_FULL
