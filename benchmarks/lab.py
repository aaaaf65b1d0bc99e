"""Shader-lab figures: how long `shaderlab lab check` takes on each exercise's solution, as
a student runs it (a fresh process: imports, GL context, the reference's results, the
starter's images for the diagnosis, then the student's), on the public scenes and with
the hidden ones added (`--hidden 1`), and where an in-process check spends its time.
Optionally the README picture: the feedback on a shadow test that forgets the divide by w.

    python benchmarks/lab.py [--picture docs/lab_feedback.png]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shaderlab.lab import EXERCISES, Grader

SOLUTIONS = Path(__file__).resolve().parents[1] / "tests" / "lab" / "solutions"
LIMIT = 10.0
"""The issue's bound: a check of a correct solution under 10 s per exercise."""


def machine_line() -> str:
    return (
        f"machine: {platform.platform()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )


def cli_seconds(name: str, *extra: str, repeat: int = 3) -> float:
    """Median wall time of `shaderlab lab check NAME SOLUTION --quiet` in a fresh process."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "shaderlab.cli.main",
                "lab",
                "check",
                name,
                str(SOLUTIONS / f"{name}.glsl"),
                "--quiet",
                *extra,
            ],
            capture_output=True,
            text=True,
        )
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"{name}: the solution did not score 100:\n{done.stdout}{done.stderr}")
    return statistics.median(times)


def in_process(name: str):
    """(first check, a further check) in seconds with one Grader: the first computes the
    reference's results and the starter's images, which later checks reuse."""
    with Grader(EXERCISES[name]) as grader:
        start = time.perf_counter()
        grader.grade(SOLUTIONS / f"{name}.glsl")
        first = time.perf_counter() - start
        start = time.perf_counter()
        grader.grade(SOLUTIONS / f"{name}.glsl")
        return first, time.perf_counter() - start, grader.driver


def picture(path: str):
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--picture", default=None, help="write the README's feedback picture here")
    args = parser.parse_args()
    print(machine_line())
    print(f"{'exercise':10}  {'check (public)':>15}  {'with --hidden':>14}  {'in process: first':>18}  {'again':>6}")
    worst = 0.0
    for name in EXERCISES:
        public, hidden = cli_seconds(name), cli_seconds(name, "--hidden", "1")
        first, again, driver = in_process(name)
        worst = max(worst, public, hidden)
        print(f"{name:10}  {public:13.2f} s  {hidden:12.2f} s  {first:16.2f} s  {again:4.2f} s")
    print(
        f"driver: {driver}; slowest check {worst:.2f} s ({'under' if worst < LIMIT else 'OVER'} the {LIMIT:g} s bound)"
    )
    if args.picture:
        picture(args.picture)


if __name__ == "__main__":
    main()
