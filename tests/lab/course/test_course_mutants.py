"""The course graders against mutants of the solutions (shaderlab/lab/course/mutants.py): on
a fixed-seed sample, every mutant that the judge tells from the solution on some case must
score below 100. The full count is benchmarks/course_mutants.py's."""

from __future__ import annotations

import ast
from pathlib import Path

from shaderlab.lab.course import COURSE
from shaderlab.lab.course.mutants import KILLED, SURVIVED, mutants, run

SOLUTIONS = Path(__file__).resolve().parent / "solutions"
SAMPLE, SEED, HIDDEN = 2, 1, 2024
"""Two mutants per exercise: 28 gradings, about 30 s on one core."""


def test_a_fixed_sample_of_mutants_of_every_exercise_has_no_survivor():
    verdicts = {name: run(COURSE[name], SOLUTIONS / f"{name}.py", HIDDEN, SAMPLE, SEED) for name in COURSE.names()}
    survivors = [
        f"{name}: {v.mutant.describe()}: {v.detail}" for name, vs in verdicts.items() for v in vs if v.kind == SURVIVED
    ]
    assert not survivors, "mutants the grader lets through:\n" + "\n".join(survivors)
    assert all(len(vs) == SAMPLE for vs in verdicts.values())
    assert sum(v.kind == KILLED for vs in verdicts.values() for v in vs) >= len(
        COURSE
    )  # the sample is not all equivalent


def test_each_mutant_is_one_change_that_parses():
    source = (SOLUTIONS / "zbuffer.py").read_text()
    found = mutants(source)
    assert len(found) > 10
    original = ast.dump(ast.parse(source))
    for m in found:
        assert ast.dump(ast.parse(m.source)) != original, m.describe()
    assert any(m.before == "z[k] < depth[j[k], i[k]]" and m.after == "z[k] <= depth[j[k], i[k]]" for m in found)


def test_a_grader_that_passes_everything_shows_as_survivors_not_equivalents(monkeypatch):
    """The classifier is not foolable: with every case marked passed (a grader blind to
    every mistake), each zbuffer mutant scores 100, and those whose answers differ from the
    solution's are counted as survivors, the ties mutant among them."""
    from shaderlab.lab.course import grader

    def blind(exercise, path, **kw):
        result = grader.grade(exercise, path, **kw)
        for f in result.functions:
            for c in f.cases:
                c.passed = True
        return result

    monkeypatch.setattr("shaderlab.lab.course.mutants.grade", blind)
    verdicts = run(COURSE["zbuffer"], SOLUTIONS / "zbuffer.py", HIDDEN)
    assert not any(v.kind == KILLED for v in verdicts)
    ties = [v for v in verdicts if v.mutant.after == "z[k] <= depth[j[k], i[k]]"]
    assert ties and all(v.kind == SURVIVED for v in ties), [(v.kind, v.detail) for v in ties]
