"""Shared fixtures: one GL renderer for the session, and the parity assertion (through
shaderlab's pytest plugin, whose report holds the images of a failed comparison)."""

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
    print(f"\n{r.info.describe()}\nconventions profile: {r.profile.name}")
    for result in r.probes:
        print(f"probe {result.line()}")
    yield r
    r.release()


def assert_parity(gpu, ref, name: str, depth_tolerance: int = 1, color_tolerance: int = 0):
    """Compare stage by stage through shaderlab's pytest plugin: a failure names the first
    stage that differs, and its images (GPU, reference, amplified diff, ambiguity overlay)
    go into the plugin's report ([tool.shaderlab] report in pyproject.toml), which a
    failing CI run uploads. Every comparison, passing too, is in its summary.json."""
    from shaderlab.gl.pytest_plugin import assert_frames_match

    return assert_frames_match(gpu, ref, name=name, depth_tolerance=depth_tolerance,
                               color_tolerance=color_tolerance)
