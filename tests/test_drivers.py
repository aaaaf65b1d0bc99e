"""The parity suite on the other drivers this machine has, each in its own process (so that
the environment variables choosing the driver take effect before any GL library loads):
llvmpipe over OSMesa, softpipe over EGL, and llvmpipe and softpipe over GLX (the native
backend) under the session's virtual X server (conftest.x_display). The main run covers
llvmpipe over EGL (or whatever driver $SHADERLAB_BACKEND and $GALLIUM_DRIVER give it).
Every run compares under the driver's own profile and under exact, with the same bounds
as every other run (the bounds live at the test sites, not per backend), and runs the
fault-injection tests.

Each run prints the driver it got, its probes and its skips (features the driver lacks,
found by a probe, with the reason), and its result line. A configuration whose driver is
not there (no OSMesa library; a Mesa without softpipe; no Xvfb) is skipped with what it
got instead. The frames are the same size on every driver: softpipe takes about 1.6×
llvmpipe's time (53 s against 34 s for tests/parity on a 2-core machine). Every
configuration runs the whole parity suite: the four runs take about three and a half
minutes on a 2-core machine. Deselect with -m "not drivers"."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from . import xvfb
from .conftest import ARTIFACTS

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Configuration:
    environment: dict  # the variables that choose the backend and driver
    renderer: str  # the GL_RENDERER substring the run must get
    tests: tuple = ("tests/parity",)
    x_server: bool = False  # needs $DISPLAY: the session's virtual X server


CONFIGURATIONS = {
    "llvmpipe-osmesa": Configuration({"SHADERLAB_BACKEND": "osmesa"}, "llvmpipe"),
    "softpipe-egl": Configuration({"SHADERLAB_BACKEND": "egl", "GALLIUM_DRIVER": "softpipe"}, "softpipe"),
    "llvmpipe-glx": Configuration({"SHADERLAB_BACKEND": "native"}, "llvmpipe", x_server=True),
    "softpipe-glx": Configuration(
        {"SHADERLAB_BACKEND": "native", "GALLIUM_DRIVER": "softpipe"}, "softpipe", x_server=True
    ),
}

RUN_REPORT = "driver parity run"
"""The name of the user property that carries each run's result and skips to the process that
reports (pytest-xdist's controller too), which prints them at the end of the session
(conftest.pytest_terminal_summary)."""

WHICH_DRIVER = (
    "from shaderlab import gl; from shaderlab.gl.context import create_context; "
    "import os; ctx, info = create_context(os.environ.get('SHADERLAB_BACKEND') or None); "
    "print(info.renderer); ctx.release()"
)


def _environment(changes: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("GALLIUM_DRIVER", "SHADERLAB_BACKEND", "DISPLAY")}
    env.update(changes)
    return env


@pytest.mark.drivers
@pytest.mark.parametrize("name", list(CONFIGURATIONS))
def test_parity_suite_on_driver(name, request):
    lines = []  # what the session's summary prints for this run
    request.node.user_properties.append((RUN_REPORT, lines))
    configuration = CONFIGURATIONS[name]
    changes, expected = dict(configuration.environment), configuration.renderer
    if configuration.x_server:
        if not xvfb.installed():
            lines.append(f"{name}: skipped, {xvfb.NOT_INSTALLED}")
            pytest.skip(lines[-1])
        changes["DISPLAY"] = request.getfixturevalue("x_display")
    env = _environment(changes)
    found = subprocess.run([sys.executable, "-c", WHICH_DRIVER], env=env, cwd=ROOT, capture_output=True, text=True)
    if found.returncode != 0 or expected not in found.stdout.lower():
        detail = found.stdout.strip() or found.stderr.strip().splitlines()[-1:]
        lines.append(f"{name}: skipped, this machine gives {detail!r} for {changes}, not {expected}")
        pytest.skip(lines[-1])
    env["SHADERLAB_ARTIFACTS"] = str(ARTIFACTS / name)
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", *configuration.tests],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    out = run.stdout.strip().splitlines()
    skips = [line for line in out if line.startswith("SKIPPED")]
    which = "" if configuration.tests == ("tests/parity",) else f", {len(configuration.tests)} parity files"
    lines.append(f"{name} ({found.stdout.strip()}{which}): {out[-1] if out else run.stderr.strip()}")
    lines.extend(f"  {line}" for line in skips)
    print("\n" + "\n".join(lines))
    assert run.returncode == 0, f"{name}: the parity suite failed:\n" + "\n".join(out[-60:]) + run.stderr[-2000:]
