"""No wrong program scores 100: mutants of each solution (shaderlab/lab/mutants.py), a
fixed-seed sample per exercise graded on the public and hidden scenes, and a hand-written
corpus of typical student mistakes (corpus.toml, written against the starters), each of
which must lose points on the public scenes and on the hidden ones.
benchmarks/lab_mutants.py runs every mutant and prints the kill rate."""

from __future__ import annotations

import tomllib

import pytest

from shaderlab.lab import EXERCISES, Grader
from shaderlab.lab.mutants import (
    EQUIVALENT,
    KILLED,
    STILLBORN,
    SURVIVED,
    Mutant,
    judge,
    mutants,
    reference_frames,
    run,
    todo_lines,
    why_equivalent,
)
from shaderlab.lab.staff import hidden_scenes

from .conftest import SOLUTIONS

HIDDEN_SEED = 2024
SAMPLE, SEED = 5, 1
"""5 mutants per exercise at seed 1: 40 in all, about 15 s on llvmpipe."""

CORPUS = tomllib.loads((SOLUTIONS / "corpus.toml").read_text())


@pytest.mark.parametrize("name", EXERCISES.names())
def test_every_observable_mutant_of_a_sample_is_killed(lab_renderer, name):
    ex = EXERCISES[name]
    verdicts = run(
        ex,
        SOLUTIONS / f"{name}.glsl",
        ex.scenes() + hidden_scenes(ex, HIDDEN_SEED),
        renderer=lab_renderer,
        sample=SAMPLE,
        seed=SEED,
    )
    assert len(verdicts) == SAMPLE
    survivors = [f"{v.mutant.describe()}: {v.detail}" for v in verdicts if v.kind == SURVIVED]
    assert survivors == []
    unexplained = [v.mutant.describe() for v in verdicts if v.kind == EQUIVALENT and not why_equivalent(name, v.mutant)]
    assert unexplained == []  # an equivalent nobody can say why of is a hole in the scenes
    assert any(v.kind == KILLED for v in verdicts)  # the sample is not all stillborn or equivalent


HOLES = [
    ("transform", "normalize removed", "vec3 w = (eye - target);"),  # a target 1 from the eye hid it
    ("transform", "sign flip", "(-u).y, v.y, w.y, 0.0,"),  # upright cameras (u.y = 0) hid it
    ("phong", "wrong variable", "float n_dot_l = dot(v_normal, l);"),  # fine spheres: within the budget
    ("shadow", "wrong variable", "shadow_bias(dot(v_normal, l))"),
    ("normalmap", "wrong variable", "cross(v_normal, t)"),
]
"""Mutants that survived or passed as equivalent in a full run of benchmarks/lab_mutants.py
until the scenes changed (a target at 2.5, rolled cameras, coarse spheres): each stays killed."""


@pytest.mark.parametrize("name, operator, mutated", HOLES, ids=[f"{n}-{m}" for n, _, m in HOLES])
def test_the_holes_a_full_run_found_stay_closed(lab_renderer, tmp_path, name, operator, mutated):
    ex = EXERCISES[name]
    (mutant,) = [
        m
        for m in mutants(ex, (SOLUTIONS / f"{name}.glsl").read_text())
        if m.operator == operator and mutated in m.mutated
    ]
    grader = Grader(ex, ex.scenes() + hidden_scenes(ex, HIDDEN_SEED), renderer=lab_renderer)
    try:
        verdict = judge(grader, mutant, reference_frames(grader, SOLUTIONS / f"{name}.glsl"), tmp_path)
    finally:
        grader.release()
    assert verdict.kind == KILLED, (mutant.describe(), verdict.kind, verdict.detail)


def test_mutants_are_made_only_where_the_student_writes():
    ex = EXERCISES["phong"]
    solution = (SOLUTIONS / "phong.glsl").read_text()
    written = {j + 1 for j in todo_lines(ex.starter.read_text(), solution)}
    found = mutants(ex, solution)
    assert {m.line for m in found} <= written and len(written) >= 5
    operators = {m.operator for m in found}
    assert {"operator swap", "sign flip", "constant off by one", "normalize removed", "wrong variable"} <= operators
    assert all(m.text != solution for m in found) and len({m.text for m in found}) == len(found)


def test_the_judge_tells_survivors_from_equivalents(graders, tmp_path):
    """The judge itself: a mutant that changes nothing is equivalent, one that does not
    compile stillborn, one that fails killed, and a real difference the grader lets
    through a survivor."""
    text = (SOLUTIONS / "mipmap.glsl").read_text()
    grader = graders("mipmap")
    solution = grader.evaluate(SOLUTIONS / "mipmap.glsl").scenes

    def mutant(old, new):
        assert text.count(old) == 1
        return Mutant(0, "test", old, new, text.replace(old, new))

    same = judge(grader, mutant("max(dot(dx, dx), dot(dy, dy))", "max(dot(dy, dy), dot(dx, dx))"), solution, tmp_path)
    assert same.kind == EQUIVALENT and same.detail == "identical image"
    broken = judge(grader, mutant("float rho2 = max(", "float rho2 = max(("), solution, tmp_path)
    assert broken.kind == STILLBORN
    killed = judge(grader, mutant("return mix(a, b, l - lower);", "return mix(b, a, l - lower);"), solution, tmp_path)
    assert killed.kind == KILLED
    # a difference on a few pixels, within the grader's pixel budget, scores 100: a survivor
    corner = mutant(
        "    frag_color = color * filter_trilinear(v_uv, lod);\n",
        "    frag_color = color * filter_trilinear(v_uv, lod) + (gl_FragCoord.x + gl_FragCoord.y < 4.0 ? 0.5 : 0.0);\n",
    )
    survivor = judge(grader, corner, solution, tmp_path)
    assert survivor.kind == SURVIVED and survivor.score == 100.0


def test_an_equivalent_is_explained_only_by_a_reason_that_holds():
    """Commutative swaps and symmetric functions explain themselves; a swap of a - b, a
    max() turned into min(), or a line the table does not name, is not explained."""
    ex = EXERCISES["mipmap"]
    found = mutants(ex, (SOLUTIONS / "mipmap.glsl").read_text())

    def one(operator, original, mutated):
        (m,) = [m for m in found if m.operator == operator and original in m.original and mutated in m.mutated]
        return why_equivalent("mipmap", m)

    assert one("swapped operands", "0.5 * log2(rho2)", "log2(rho2) * 0.5") == "a * b = b * a"
    assert one("swapped arguments", "max(dot(dx, dx)", "max(dot(dy, dy), dot(dx, dx))").startswith("max()")
    assert one("swapped operands", "return mix(a, b, l - lower)", "lower - l") is None
    assert one("function swap", "float rho2 = max(", "float rho2 = min(") is None
    assert one("swapped arguments", "return mix(a, b, l - lower)", "mix(b, a,") is None
    assert one("wrong variable", "float lower = floor(l)", "floor(lod)") is not None  # the table names it
    (lod,) = [m for m in found if m.operator == "wrong variable" and "floor(lod)" in m.mutated]
    assert why_equivalent("phong", lod) is None  # each exercise's table is its own


CASES = [(name, entry) for name, entries in CORPUS.items() for entry in entries]


def corpus_program(name: str, entry: dict) -> str:
    """The starter with the student's edits: each `find` occurs exactly once."""
    text = EXERCISES[name].starter.read_text()
    for find, replace in entry["edits"]:
        assert text.count(find) == 1, (entry["name"], find)
        text = text.replace(find, replace)
    return text


@pytest.mark.parametrize("name, entry", CASES, ids=[f"{n}-{e['name']}" for n, e in CASES])
def test_each_typical_mistake_of_the_corpus_loses_points(graders, tmp_path, name, entry):
    path = tmp_path / f"{name}.glsl"
    path.write_text(corpus_program(name, entry))
    for seed in (None, HIDDEN_SEED):
        result = graders(name, seed).grade(path)
        assert result.error is None, result.error
        assert result.score < 100.0, (entry["name"], "hidden" if seed else "public")


def test_the_corpus_is_beyond_the_one_line_mistakes():
    assert len(CASES) >= 10 and {n for n, _ in CASES} >= {"transform", "mipmap", "phong"}
    for _, entry in CASES:
        assert entry["why"] and entry["edits"]


@pytest.mark.parametrize("name", EXERCISES.names())
def test_each_readme_states_its_partial_credit_and_the_points_the_grader_gives(name):
    """The README's table of points is the grader's: a student reading it knows what each
    stage is worth, and the README says how the points are shared (per scene and stage)."""
    ex = EXERCISES[name]
    readme = ex.instructions.read_text()
    assert "**Partial credit.**" in readme
    rows = [line.split("|")[1:3] for line in readme.splitlines() if line.startswith("| ") and "---" not in line]
    table = {stage.strip(): float(points) for stage, points in rows[1:]}  # rows[0]: the header
    weights = {s.name: float(s.weight) for s in ex.stages}
    for names, points in table.items():  # "coverage, depth | 0" names two stages
        for stage in names.split(", "):
            assert weights.pop(stage) == points, (name, stage)
    assert weights == {}, f"{name}: stages missing from the README's table: {sorted(weights)}"
