"""Shared fixtures: one GL renderer for the session, and the parity assertion (through
shaderlab's pytest plugin, whose report holds the images of a failed comparison)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]  # tests/plugin runs pytest on small downstream projects

ARTIFACTS = Path(os.environ.get("SHADERLAB_ARTIFACTS", Path(__file__).resolve().parent.parent / "test-artifacts"))


DRIVER_RUNS: list = []
"""The lines of each per-driver parity run (tests/test_drivers.py), gathered from the test
reports, which pytest-xdist carries from its workers with their user properties."""


def pytest_runtest_logreport(report):
    if report.when == "call":
        DRIVER_RUNS.extend(
            line for name, lines in report.user_properties if name == "driver parity run" for line in lines
        )


def pytest_terminal_summary(terminalreporter):
    """The per-driver parity runs (tests/test_drivers.py): what each got, passed and skipped."""
    if DRIVER_RUNS:
        terminalreporter.section("parity on the other drivers")
        for line in DRIVER_RUNS:
            terminalreporter.write_line(line)


def pytest_collection_modifyitems(items):
    """The per-driver parity runs first: each takes about a minute in a process of its own, so
    under pytest-xdist they start while the other tests fill the remaining worker, instead
    of leaving one worker busy after the rest are done."""
    items.sort(key=lambda item: item.get_closest_marker("drivers") is None)


def pytest_configure(config):
    _isolate_caches(config)
    config.addinivalue_line(
        "markers", "drivers: runs the parity suite on another GL driver in a subprocess (tests/test_drivers.py)"
    )


CACHE_OWNER = "_SHADERLAB_TEST_CACHES_OWNER"


def _isolate_caches(config):
    """Every test process, and every process a test starts (CLI runs, the other drivers'
    parity runs, xdist workers, which inherit the environment), probes into one fresh
    folder of this session, never the user's cache: a result must not depend on what an
    earlier run or another checkout left there. Cold at the start of a session, warm after
    the first renderer of each driver. The parity runs share their reference frames in a
    folder beside it (tests/parity/reference_cache.py)."""
    import shutil
    import tempfile

    if os.environ.get(CACHE_OWNER):  # an xdist worker or a nested pytest: its parent's folders
        return
    folder = tempfile.mkdtemp(prefix="shaderlab-test-caches-")
    os.environ["SHADERLAB_CACHE_DIR"] = folder
    os.environ["SHADERLAB_TEST_REFERENCE_FRAMES"] = os.path.join(folder, "reference-frames")
    os.environ[CACHE_OWNER] = str(os.getpid())
    config.add_cleanup(lambda: shutil.rmtree(folder, ignore_errors=True))


@pytest.fixture(scope="session")
def renderer():
    """The GL renderer under test: $SHADERLAB_BACKEND (egl, native or osmesa) or the first that works.
    No GL at all is an error, not a skip: the parity suite is the point of the project."""
    from shaderlab import gl

    r = gl.Renderer(backend=os.environ.get("SHADERLAB_BACKEND") or None)
    print(f"\n{r.info.describe()}\nconventions profile: {r.profile.name}")
    for result in r.probes:
        print(f"probe {result.line()}")
    yield r
    r.release()


@pytest.fixture(scope="session")
def x_display():
    """The DISPLAY of a virtual X server started for the session (tests/xvfb.py), for the
    native backend's GLX; stopped at the end. Skipped, saying so, only where Xvfb is not
    installed; a failure under CI, which installs it (.ci/run), so that the GLX runs
    cannot quietly go missing there."""
    import os

    from . import xvfb

    if not xvfb.installed():
        if os.environ.get("CI"):
            pytest.fail(xvfb.NOT_INSTALLED + " (CI installs it: .ci/run)")
        pytest.skip(xvfb.NOT_INSTALLED)
    with xvfb.virtual_display() as display:
        yield display


@pytest.fixture(scope="session", params=["driver", "exact"])
def profile(request, renderer):
    """The conventions profile a parity test compares against: the one the driver matches,
    then `exact` (the specification's arithmetic, with the derived depth bound), each taken
    from the live context (Renderer.profile_named)."""
    if request.param == "exact" and renderer.profile.name == "exact":
        pytest.skip(f"{renderer.info.renderer} has no profile of its own: its 'driver' run is the exact one")
    return renderer.profile if request.param == "driver" else renderer.profile_named("exact")


def assert_parity(gpu, ref, name: str, claim=None, depth_tolerance: int | None = None, color_tolerance: int = 0):
    """Compare stage by stage through shaderlab's pytest plugin: a failure names the first
    stage that differs, and its images (GPU, reference, amplified diff, ambiguity overlay)
    go into the plugin's report ([tool.shaderlab] report in pyproject.toml), which a
    failing CI run uploads. Every comparison, passing too, is in its summary.json. With a
    parity.claims.Claim, colour is compared within its bound and its other figures are
    asserted too; depth within one unit, or the derived bound under exact. Prints what was
    measured (the claims and the README come from these lines)."""
    from shaderlab.testing.plugin import assert_frames_match

    if claim is not None:
        color_tolerance = claim.color
    report = assert_frames_match(gpu, ref, name=name, depth_tolerance=depth_tolerance, color_tolerance=color_tolerance)
    print(
        f"measured {name}: colour max {report.color_max_diff}, {100 * report.color_exact_fraction:.3f}% equal, "
        f"ambiguous {100 * report.ambiguous_fraction:.3f}%, depth max {report.depth_max_diff} "
        f"(bound {'derived, up to ' if report.depth_tolerance_derived else ''}{report.depth_tolerance}), "
        f"ids {report.id_mismatch + report.coverage_mismatch} outside / "
        f"{report.id_mismatch_ambiguous + report.coverage_mismatch_ambiguous} inside ambiguous"
    )
    if claim is not None:
        from .parity.claims import check

        check(report, claim, name)
    return report
