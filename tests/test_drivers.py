"""The parity suite on the other drivers this machine has, each in its own process (so that
the environment variables choosing the driver take effect before any GL library loads):
llvmpipe over OSMesa, and softpipe over EGL. The main run covers llvmpipe over EGL (or
whatever driver $SHADERLAB_BACKEND and $GALLIUM_DRIVER give it). Every run compares under
the driver's own profile and under exact, and runs the fault-injection tests.

Each run prints the driver it got, its probes and its skips (features the driver lacks,
found by a probe, with the reason), and its result line. A configuration whose driver is
not there (no OSMesa library; a Mesa without softpipe) is skipped with what it got instead.
The frames are the same size on every driver: softpipe takes about 1.6× llvmpipe's time
(53 s against 34 s for tests/parity on a 2-core machine; with start-up, the two runs add
about two minutes to the suite). Deselect with -m "not drivers".
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ARTIFACTS

ROOT = Path(__file__).resolve().parent.parent

CONFIGURATIONS = {
    # name: (environment, the GL_RENDERER substring the run must get)
    "llvmpipe-osmesa": ({"SHADERLAB_BACKEND": "osmesa"}, "llvmpipe"),
    "softpipe-egl": ({"SHADERLAB_BACKEND": "egl", "GALLIUM_DRIVER": "softpipe"}, "softpipe"),
}

REPORTS: list = []
"""Each run's result and skips, printed at the end of the session (conftest.pytest_terminal_summary)."""

WHICH_DRIVER = ("from shaderlab import gl; from shaderlab.gl.context import create_context; "
                "import os; ctx, info = create_context(os.environ.get('SHADERLAB_BACKEND') or None); "
                "print(info.renderer); ctx.release()")


def _environment(changes: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("GALLIUM_DRIVER", "SHADERLAB_BACKEND")}
    env.update(changes)
    return env


@pytest.mark.drivers
@pytest.mark.parametrize("name", list(CONFIGURATIONS))
def test_parity_suite_on_driver(name):
    changes, expected = CONFIGURATIONS[name]
    env = _environment(changes)
    found = subprocess.run([sys.executable, "-c", WHICH_DRIVER], env=env, cwd=ROOT, capture_output=True, text=True)
    if found.returncode != 0 or expected not in found.stdout.lower():
        detail = found.stdout.strip() or found.stderr.strip().splitlines()[-1:]
        REPORTS.append(f"{name}: skipped, this machine gives {detail!r} for {changes}, not {expected}")
        pytest.skip(REPORTS[-1])
    env["SHADERLAB_ARTIFACTS"] = str(ARTIFACTS / name)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", "tests/parity"],
                         env=env, cwd=ROOT, capture_output=True, text=True)
    lines = run.stdout.strip().splitlines()
    skips = [line for line in lines if line.startswith("SKIPPED")]
    REPORTS.append(f"{name} ({found.stdout.strip()}): {lines[-1] if lines else run.stderr.strip()}")
    REPORTS.extend(f"  {line}" for line in skips)
    print("\n" + "\n".join(REPORTS[-1 - len(skips):]))
    assert run.returncode == 0, f"{name}: the parity suite failed:\n" + "\n".join(lines[-60:]) + run.stderr[-2000:]
