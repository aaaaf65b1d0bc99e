"""The reference's arrays a Grader keeps between files (grading.Case._kept): a warm grader,
one that has graded other files and prepared every array ahead of need, gives each file
the verdict of a grader that computes every array anew at each read; no submission can change what is kept; and
Grader.prepare computes everything a grade reads, so that a warm process's first failing
save computes no reference array."""

from __future__ import annotations

import pytest

from shaderlab.lab import EXERCISES, Grader
from shaderlab.lab.grading import Case
from shaderlab.lab.model import DEPTH
from shaderlab.lab.staff import load_mistakes

from .conftest import SOLUTIONS

MISTAKES = load_mistakes(SOLUTIONS / "mistakes.toml")
NAMES = ("phong", "transform")  # a values exercise and one whose mistakes are geometry (ids, depth)


def files(name: str, folder) -> list:
    """The solution, each typical mistake applied to it, and the starter."""
    solution = SOLUTIONS / f"{name}.glsl"
    out = [solution]
    for k, edit in enumerate(MISTAKES[name]):
        path = folder / f"edit{k}" / f"{name}.glsl"
        path.parent.mkdir()
        path.write_text(edit.apply(solution.read_text()))
        out.append(path)
    return out + [EXERCISES[name].starter]


def verdict(result) -> tuple:
    """Everything a student is told: score, error, every stage's counts, every hint."""
    stages = [
        (s.name, [(r.stage.name, r.status, r.points, r.compared, r.failing, r.max_error) for r in s.stages])
        for s in result.scenes
    ]
    hints = [(d.stage, d.mistake, d.hint, d.where) for d in result.diagnoses]
    return result.score, result.error, stages, hints


def kept(grader) -> dict:
    return {(case.name, key): value for case in grader.cases for key, value in case._kept_arrays.items()}


@pytest.mark.parametrize("name", NAMES)
def test_a_warm_grader_gives_each_file_the_fresh_verdict(lab_renderer, tmp_path, monkeypatch, name):
    ex = EXERCISES[name]
    paths = files(name, tmp_path)
    warm = Grader(ex, renderer=lab_renderer)
    for path in paths:  # every file once: the mistakes' images are kept from here on
        warm.grade(path)
    for _ in warm.prepare():
        pass
    for path in reversed(paths):
        with monkeypatch.context() as m:  # fresh: every reference array computed anew at each read
            m.setattr(Case, "_kept", lambda self, key, make: make())
            fresh = verdict(Grader(ex, renderer=lab_renderer).grade(path))
        assert verdict(warm.grade(path)) == fresh, path
    # the judge of this test is not foolable: a kept depth 1000 units off changes the verdict
    case, view = warm.cases[0], ex.stage_view(next(s for s in ex.stages if s.check == DEPTH))
    case._kept_arrays[("depth", view.name)] = case.reference_depth(view) + 1000
    assert verdict(warm.grade(paths[0])) != verdict(Grader(ex, renderer=lab_renderer).grade(paths[0]))


@pytest.mark.parametrize("name", NAMES)
def test_no_submission_can_change_the_kept_reference(graders, tmp_path, name):
    grader = graders(name)
    for _ in grader.prepare():
        pass
    before = {key: (None if a is None else a.tobytes()) for key, a in kept(grader).items()}
    assert sum(a is not None for a in before.values()) > 10  # ids, depth, expected, the mistakes' images...
    results = [grader.grade(path) for path in files(name, tmp_path)]
    after = kept(grader)
    assert {key: (None if a is None else a.tobytes()) for key, a in after.items()} == before
    for key, array in after.items():
        assert array is None or not array.flags.writeable, key
    # nor can a caller holding a result write into it
    view = EXERCISES[name].views[0]
    expected, _ = results[1].scenes[0].case.expected(view)
    with pytest.raises(ValueError, match="read-only"):
        expected[0, 0] = 0.5
    with pytest.raises(ValueError, match="read-only"):
        results[1].scenes[0].case.reference_ids(view)[...] = -1


@pytest.mark.parametrize("name", NAMES)
def test_prepare_computes_every_array_a_grade_reads(lab_renderer, tmp_path, name):
    grader = Grader(EXERCISES[name], renderer=lab_renderer)
    steps = sum(1 for _ in grader.prepare())
    assert steps > len(EXERCISES[name].mistakes)  # one piece per step: a waiting file is answered soon
    prepared = set(kept(grader))
    for path in files(name, tmp_path):
        grader.grade(path)
    assert set(kept(grader)) == prepared


def test_the_kept_uv_derivatives_are_a_fresh_computations_and_read_only():
    import numpy as np

    from shaderlab.lab.grading import Case
    from shaderlab.reference.render import uv_derivatives

    ex = EXERCISES["mipmap"]
    for lab_scene in ex.scenes():
        ctx = Case(ex, lab_scene, "llvmpipe").context(ex.view("level"))
        kept_once = uv_derivatives(ctx.exact, "texture")
        assert uv_derivatives(ctx.exact, "texture") is kept_once  # kept for the next mistake
        fresh = uv_derivatives(ctx.surface_for(ctx.scene, "exact"), "texture")  # another Surface
        assert fresh is not kept_once
        for a, b in zip(kept_once, fresh):
            assert np.array_equal(a, b, equal_nan=True)
        assert np.isfinite(kept_once[2][kept_once[0] >= 0]).all()  # derivatives where there is a texture
        with pytest.raises(ValueError, match="read-only"):
            kept_once[2][...] = 0.0
