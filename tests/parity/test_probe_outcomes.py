"""The probes' outcomes on the drivers we measured, pinned. A probe runs our own programs,
so a bug in one of them (an output written wrong, a shader that no longer compiles) would
otherwise read as "this driver cannot": the feature marked unavailable, its parity tests
skipped, the suite green. Here llvmpipe and softpipe must give exactly the outcomes
measured on them (`shaderlab doctor` prints them); on any other driver the test says what
it found and skips."""

from __future__ import annotations

import pytest

from shaderlab.gl.probes import PASSED, PROBES, UNAVAILABLE, WORKED_AROUND

MEASURED = {
    "llvmpipe": {},   # every probe passes
    "softpipe": {
        "ids, no geometry stage": WORKED_AROUND,   # no gl_PrimitiveID without a geometry stage
        "linear filters": WORKED_AROUND,           # its sampler's weights: filtered in the shader
        "shadow filter": WORKED_AROUND,            # its comparison sampler: PCF in the shader
        "msaa": UNAVAILABLE,                       # GL_MAX_SAMPLES is 1
        "optional stages": UNAVAILABLE,            # GL 3.3: no tessellation or compute
    },
}
"""Outcomes other than "passed", per driver (Mesa 22.3, over EGL, OSMesa and GLX alike)."""


def test_the_probes_give_what_was_measured_on_this_driver(renderer):
    found = {result.name: result.outcome for result in renderer.probes}
    assert set(found) == set(PROBES.names())
    driver = next((name for name in MEASURED if renderer.info.renderer.startswith(name)), None)
    if driver is None:
        pytest.skip(f"no measured outcomes for {renderer.info.renderer}; found: "
                    + ", ".join(f"{name} {outcome}" for name, outcome in found.items()))
    expected = {name: MEASURED[driver].get(name, PASSED) for name in PROBES.names()}
    assert found == expected, [result.line() for result in renderer.probes if result.outcome != expected[result.name]]
