"""The mutation check (benchmarks/mutations.py) stays runnable: each mutant names a line
that occurs exactly once in its file, and each test file it runs exists. A refactor that
moves a mutated line must move the mutant with it, or the mutation score silently drops
the mutants that no longer apply (the script refuses to start instead, and this test says
so at the change that broke it, not at the next mutation run)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def load_mutations():
    spec = importlib.util.spec_from_file_location("benchmark_mutations", ROOT / "benchmarks" / "mutations.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["benchmark_mutations"] = module  # dataclasses look their module up while it loads
    spec.loader.exec_module(module)
    return module


MUTANTS = load_mutations().MUTANTS


@pytest.mark.parametrize("mutant", MUTANTS, ids=lambda m: f"{m.area}:{Path(m.path).name}:{m.original.strip()[:40]}")
def test_each_mutant_applies_and_its_tests_exist(mutant):
    text = (ROOT / mutant.path).read_text()
    assert text.count(mutant.original) == 1, f"the line must occur exactly once in {mutant.path}: {mutant.label}"
    assert mutant.mutated != mutant.original
    for test in mutant.tests:
        assert (ROOT / test.split("::")[0]).is_file(), f"{mutant.label}: no test file {test}"


def test_the_mutants_cover_every_area_the_script_names():
    areas = {m.area for m in MUTANTS}
    assert {"raster", "clip", "shading", "texture", "shadow", "compare", "lines", "glsl"} <= areas
