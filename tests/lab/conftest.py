"""The lab's fixtures: one LabRenderer for the session (on $SHADERLAB_BACKEND, like the
parity suite), and one Grader per exercise and scene set, so that the reference's results
are computed once for all the checks of an exercise."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

SOLUTIONS = Path(__file__).resolve().parent / "solutions"


def endless_loop(step: str, never: str, repeats: int = 64) -> str:
    """A GLSL loop that ends only when `never` (a condition that is false, though the
    compiler cannot know it) holds, for the tests of time limits.

    llvmpipe does not run it forever: it stops all of one invocation's loops after 65,535
    iterations in all (`python benchmarks/loop_cap.py`: an endless loop, or two nested ones,
    counts 65,535 and the draw returns; softpipe runs on). So the body repeats `step` (which the compiler
    cannot fold away: each feeds the next and the output) `repeats` times, making even the
    cut loop last minutes, far past any limit a test sets, on any machine. With one step the
    phong check took 11 s here: a 12 s limit was met or missed by the machine's load."""
    body = " ".join([step] * repeats)
    return f"for (int i = 0; i < 1; i += int({never})) {{ {body} }}"


@pytest.fixture(scope="session")
def lab_renderer():
    from shaderlab.lab import LabRenderer

    r = LabRenderer(backend=os.environ.get("SHADERLAB_BACKEND") or None)
    yield r
    r.release()


@pytest.fixture(scope="session")
def graders(lab_renderer):
    """graders(exercise name, hidden seed or None) -> a Grader kept for the session."""
    from shaderlab.lab import EXERCISES, Grader
    from shaderlab.lab.staff import hidden_scenes

    made = {}

    def get(name: str, seed: int | None = None):
        if (name, seed) not in made:
            ex = EXERCISES[name]
            scenes = ex.scenes() if seed is None else hidden_scenes(ex, seed)
            made[name, seed] = Grader(ex, scenes, renderer=lab_renderer)
        return made[name, seed]

    return get


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A test that meets a driver which cannot draw an exercise's scene even with
    shaderlab's own program (grading.DriverProblem: the lab refuses to grade there) is
    reported as skipped with the lab's message, not as a failure of the lab."""
    from shaderlab.lab import DriverProblem

    outcome = yield
    report = outcome.get_result()
    if call.excinfo is not None and call.excinfo.errisinstance(DriverProblem):
        report.outcome = "skipped"
        report.longrepr = (str(item.path), item.location[1] or 0, f"Skipped: {call.excinfo.value}")
