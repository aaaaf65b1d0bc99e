"""Shared fixtures: one GL renderer for the session, and the parity assertion that writes
images when a comparison fails."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]   # tests/plugin runs pytest on small downstream projects

ARTIFACTS = Path(os.environ.get("SHADERLAB_ARTIFACTS", Path(__file__).resolve().parent.parent / "test-artifacts"))


@pytest.fixture(scope="session")
def renderer():
    """The GL renderer under test: $SHADERLAB_BACKEND (egl or osmesa) or the first that works.
    No GL at all is an error, not a skip: the parity suite is the point of the project."""
    from shaderlab import gl

    r = gl.Renderer(backend=os.environ.get("SHADERLAB_BACKEND") or None)
    print(f"\n{r.info.describe()}\nconventions profile: {r.profile}")
    yield r
    r.release()


def assert_parity(gpu, ref, name: str, depth_tolerance: int = 1, color_tolerance: int = 0):
    """Compare stage by stage; on failure write <name>_{gpu,reference,diff,side_by_side}.png
    and fail with the report, which names the first stage that differs."""
    from shaderlab import reference

    report = reference.compare(gpu, ref, depth_tolerance=depth_tolerance, color_tolerance=color_tolerance)
    if not report.passed:
        paths = report.write_images(ARTIFACTS, name)
        pytest.fail(f"{name}: {report.summary()}\nimages: {paths[-1]}", pytrace=False)
    return report
