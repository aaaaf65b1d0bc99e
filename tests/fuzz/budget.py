"""How long the fuzz tests run.

    (default, and CI=true)   each fuzz test runs its `examples` random cases, derandomized
                             in CI (the same cases every run, so a red CI reproduces):
                             about a minute for the whole fuzz suite on 2 cores
    SHADERLAB_FUZZ=long      each fuzz test keeps drawing new cases until its share of
                             SHADERLAB_FUZZ_SECONDS (default 600) is spent

A failure is shrunk by hypothesis to a small reproducer, printed with the failure; save
it as an explicit test in tests/fuzz/test_regressions.py.
"""

from __future__ import annotations

import os
import time

from hypothesis import HealthCheck, settings

LONG = os.environ.get("SHADERLAB_FUZZ") == "long"
CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
FUZZ_TESTS = 10
"""The fuzz tests in this package: each gets an equal share of the long run."""
LONG_SECONDS = float(os.environ.get("SHADERLAB_FUZZ_SECONDS", 600))

_common = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    print_blob=True,
)


def run(test, examples: int):
    """Run the @given-decorated `test` (a closure over its fixtures) for `examples` cases,
    or, with SHADERLAB_FUZZ=long, again and again with fresh cases for its time share."""
    if not LONG:
        settings(max_examples=examples, derandomize=CI, database=None if CI else settings().database, **_common)(test)()
        return
    deadline = time.monotonic() + LONG_SECONDS / FUZZ_TESTS
    test = settings(max_examples=examples, **_common)(test)
    rounds = 0
    while time.monotonic() < deadline:
        test()  # each call draws fresh random cases
        rounds += 1
    print(f"{test.__name__}: {rounds} rounds of {examples} cases")
