"""Shader-lab figures: how long a student waits for a grade, per exercise.

- cold: `shaderlab lab check NAME SOLUTION --quiet` in a fresh process (imports, the grading
  child's start, GL context, probes, the reference's results, the starter's images), as a
  student runs it from a shell;
- warm: a grading process already started (`lab grade`'s sandbox.Worker, and the studio's
  worker, which also encodes every picture and the inspector's values), re-grading the
  same file, and each of the exercise's typical mistakes (tests/lab/solutions/mistakes.toml)
  applied to the solution as an edit. The first edit is shown apart: it is when the
  reference computes the mistakes' images for the hints, which later edits reuse. The
  studio's child computes them while the student edits; its first edit comes PAUSE s after
  the last grade (a student's edit takes longer), lab grade's back to back.

Each figure is the median of --repeat runs (the first edit: one run per started process).
Optionally the README picture: the feedback on a shadow test that forgets the divide by w.

    python benchmarks/lab.py [NAME ...] [--repeat 3] [--picture docs/lab_feedback.png]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402

SOLUTIONS = Path(__file__).resolve().parents[1] / "tests" / "lab" / "solutions"
WARM_LIMIT = 1.0
"""Issue 25's bound: a re-grade with a warm grading process under 1 s per exercise."""

PAUSE = 3.0
"""Seconds between the studio's last grade and its first edit."""


def cold_seconds(name: str, repeat: int) -> float:
    """Median wall time of `shaderlab lab check NAME SOLUTION --quiet` in a fresh process."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "shaderlab.cli.main", "lab", "check", name, str(SOLUTIONS / f"{name}.glsl")]
            + ["--quiet"],
            capture_output=True,
            text=True,
        )
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"{name}: the solution did not score 100:\n{done.stdout}{done.stderr}")
    return statistics.median(times)


def edits(name: str, folder: Path) -> list:
    """The solution with each typical mistake of the exercise, one file each."""
    from shaderlab.lab.staff import load_mistakes

    solution = (SOLUTIONS / f"{name}.glsl").read_text()
    out = []
    for k, edit in enumerate(load_mistakes(SOLUTIONS / "mistakes.toml").get(name, [])):
        path = folder / f"edit{k}" / f"{name}.glsl"
        path.parent.mkdir()
        path.write_text(edit.apply(solution))
        out.append(path)
    return out


def warm_seconds(grade, name: str, edited: list, repeat: int, pause: float = 0.0) -> tuple:
    """(same file, first edit `pause` s after the last grade, later edits) in seconds, the
    first grade of the solution not counted. Raises if a grade does not come back as a grade."""

    def timed(path) -> float:
        start = time.perf_counter()
        grade(path)
        return time.perf_counter() - start

    solution = SOLUTIONS / f"{name}.glsl"
    grade(solution)  # the start: context, reference, starter
    same = statistics.median(timed(solution) for _ in range(repeat))
    time.sleep(pause)
    first = timed(edited[0]) if edited else float("nan")
    later = [timed(edited[1 + k % (len(edited) - 1)]) for k in range(repeat)] if len(edited) > 1 else [float("nan")]
    return same, first, statistics.median(later)


def sandbox_grade(worker, name):
    def grade(path):
        outcome = worker.check(path)
        if not outcome.graded:
            raise SystemExit(f"{name}: {path} was not graded: {outcome.text}")

    return grade


def studio_grade(worker, name):
    def grade(path):
        snapshot = worker.grade(path, {})
        if snapshot.status != "graded":
            raise SystemExit(f"{name}: {path} was not graded: {snapshot.text}")

    return grade


def picture(path: str):
    from shaderlab.lab import EXERCISES, Grader
    from shaderlab.lab.feedback import hint_for, stage_picture, text_report

    text = (SOLUTIONS / "shadow.glsl").read_text().replace("vec3 ndc = clip.xyz / clip.w;", "vec3 ndc = clip.xyz;")
    with tempfile.TemporaryDirectory() as tmp, Grader(EXERCISES["shadow"]) as grader:
        mine = Path(tmp) / "shadow.glsl"
        mine.write_text(text)
        result = grader.grade(mine)
        scene = result.scenes[1]
        stage = next(r for r in scene.stages if r.stage.name == "colour")
        stage_picture(result, scene, stage, hint_for(result, scene, stage)).save(path)
        print(text_report(result).replace(str(mine), "shadow.glsl"))
    print(f"wrote {path}")


def main():
    from shaderlab.lab import EXERCISES
    from shaderlab.lab.sandbox import Worker
    from shaderlab.lab.studio.worker import Worker as StudioWorker

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="exercises (default: all)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per median (default 3)")
    parser.add_argument("--picture", default=None, help="write the README's feedback picture here")
    args = parser.parse_args()
    names = args.names or list(EXERCISES)
    print(machine_line())
    print(
        f"seconds, median of {args.repeat} runs; warm: a grading process already started "
        f"(the studio's first edit {PAUSE:g} s after its last grade)"
    )
    print(f"{'':10}  {'cold':>6}  {'lab grade worker (warm)':^26}  {'studio worker (warm)':^26}")
    print(
        f"{'exercise':10}  {'check':>6}  {'same':>8}{'1st edit':>9}{'edits':>9}  {'same':>8}{'1st edit':>9}{'edits':>9}"
    )
    worst, driver = 0.0, ""
    for name in names:
        cold = cold_seconds(name, args.repeat)
        with tempfile.TemporaryDirectory() as tmp:
            edited = edits(name, Path(tmp))
            with Worker(EXERCISES[name]) as worker:
                lab = warm_seconds(sandbox_grade(worker, name), name, edited, args.repeat)
                driver = worker.driver
            studio_worker = StudioWorker(name)
            try:
                studio = warm_seconds(studio_grade(studio_worker, name), name, edited, args.repeat, PAUSE)
            finally:
                studio_worker.stop()
        worst = max(worst, *(t for t in lab + studio if t == t))
        cells = "".join(f"{t:8.2f} " for t in lab) + " " + "".join(f"{t:8.2f} " for t in studio)
        print(f"{name:10}  {cold:6.2f}  {cells}", flush=True)
    verdict = "under" if worst < WARM_LIMIT else "OVER"
    print(f"driver: {driver}; slowest warm re-grade {worst:.2f} s ({verdict} the {WARM_LIMIT:g} s bound)")
    if args.picture:
        picture(args.picture)


if __name__ == "__main__":
    main()
