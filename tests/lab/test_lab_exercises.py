"""Every exercise, end to end on this driver: the untouched starter scores low and its first
hint says what to do first; the solution scores 100 on the public and the hidden scenes;
each typical mistake, applied to the solution as a one-line change, produces its own hint
and a score strictly between the starter's and 100 (the staff's `lab selftest`, with the
project's solutions)."""

from __future__ import annotations

import re

import pytest

from shaderlab.lab import EXERCISES
from shaderlab.lab.staff import STARTER_MAX, load_mistakes

from .conftest import SOLUTIONS

MISTAKES = load_mistakes(SOLUTIONS / "mistakes.toml")
HIDDEN_SEED = 2024


@pytest.mark.parametrize("name", EXERCISES.names())
def test_the_starter_scores_low_and_says_what_to_do_first(graders, name):
    result = graders(name).grade(EXERCISES[name].starter)
    assert result.error is None
    assert result.score <= STARTER_MAX
    assert result.score == 0.0  # measured: every starter scores 0
    first = result.first_failure[0]
    assert first == next(s.name for s in EXERCISES[name].stages if s.weight)  # the first stage with points
    hint = result.diagnoses[0]
    assert hint.stage == first and hint.mistake is None and re.match(r"TODO \d", hint.hint)
    assert result.mistakes == []  # no mistake is guessed from an untouched starter


@pytest.mark.parametrize("name", EXERCISES.names())
def test_the_solution_scores_100_on_public_and_hidden_scenes(graders, name):
    for seed in (None, HIDDEN_SEED):
        result = graders(name, seed).grade(SOLUTIONS / f"{name}.glsl")
        assert result.error is None
        failing = [(s.name, r.describe()) for s in result.scenes for r in s.stages if not r.passed]
        assert failing == [] and result.score == 100.0
        assert result.diagnoses == []
        if seed is not None:
            assert all(s.hidden for s in result.scenes) and len(result.scenes) >= 3


@pytest.mark.parametrize("name", EXERCISES.names())
def test_every_mistake_has_its_one_line_change(name):
    listed = [e.mistake for e in MISTAKES[name]]
    assert sorted(listed) == sorted(m.name for m in EXERCISES[name].mistakes)
    assert len(listed) >= 3


CASES = [(name, edit) for name in EXERCISES.names() for edit in MISTAKES[name]]


@pytest.mark.parametrize("name, edit", CASES, ids=[f"{n}-{e.mistake}" for n, e in CASES])
def test_each_mistake_gets_its_own_hint_and_a_score_in_between(graders, tmp_path, name, edit):
    solution = (SOLUTIONS / f"{name}.glsl").read_text()
    mistaken = edit.apply(solution)
    changed = [(a, b) for a, b in zip(solution.splitlines(), mistaken.splitlines()) if a != b]
    assert len(changed) == 1 and len(solution.splitlines()) == len(mistaken.splitlines())
    path = tmp_path / f"{name}.glsl"
    path.write_text(mistaken)
    grader = graders(name)
    starter = grader.grade(EXERCISES[name].starter).score
    result = grader.grade(path)
    assert result.error is None
    assert edit.mistake in result.mistakes, [d.hint for d in result.diagnoses]
    assert result.mistakes == [edit.mistake]  # and no other
    assert starter < result.score < 100.0
    hint = EXERCISES[name].mistake(edit.mistake).hint
    assert any(d.hint == hint for d in result.diagnoses)


def todo_numbers(text: str) -> set:
    """The TODO numbers a text mentions, ranges ("TODO 1-3") included."""
    out = set()
    for a, b in re.findall(r"TODO (\d+)(?:-(\d+))?", text):
        out |= set(range(int(a), int(b or a) + 1))
    return out


def interface(text: str) -> list:
    keep = ("uniform ", "layout(", "in ", "out ", "flat ", "#if", "#elif", "#include", "#define")
    return [line.strip() for line in text.splitlines() if line.strip().startswith(keep) or "given" in line]


@pytest.mark.parametrize("name", EXERCISES.names())
def test_instructions_starter_and_solution_agree(name):
    ex = EXERCISES[name]
    readme, starter = ex.instructions.read_text(), ex.starter.read_text()
    solution = (SOLUTIONS / f"{name}.glsl").read_text()
    assert "## Conventions" in readme and f"shaderlab lab check {name} {name}.glsl" in readme
    assert all(stage.name in readme for stage in ex.stages)
    todos = todo_numbers(starter)
    assert todos == set(range(1, len(todos) + 1)) and len(todos) >= 3
    assert todo_numbers(readme) == todos == todo_numbers(solution)
    assert interface(starter) == interface(solution)  # the same interface, the same given code
    for view in ex.views:  # every define the grader sets is read by the file
        assert all(f"defined {d}" in starter for d in view.defines)
