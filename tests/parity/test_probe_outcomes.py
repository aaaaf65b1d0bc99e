"""The probes' outcomes on the drivers we measured, pinned. A probe runs our own programs,
so a bug in one of them (an output written wrong, a shader that no longer compiles) would
otherwise read as "this driver cannot": the feature marked unavailable, its parity tests
skipped, the suite green. Here llvmpipe and softpipe must give exactly the outcomes
measured on them (`shaderlab doctor` prints them); on any other driver the test says what
it found and skips. The renderer's Capabilities record must say the same: the workarounds
switched on, the features unavailable and why, the fill rule found."""

from __future__ import annotations

import pytest

from shaderlab.gl.probes import PASSED, PROBES, UNAVAILABLE, WORKED_AROUND, Capabilities, ProbeError

MEASURED = {
    "llvmpipe": {},  # every probe passes
    "softpipe": {
        "ids, no geometry stage": WORKED_AROUND,  # no gl_PrimitiveID without a geometry stage
        "linear filters": WORKED_AROUND,  # its sampler's weights: filtered in the shader
        "shadow filter": WORKED_AROUND,  # its comparison sampler: PCF in the shader
        "msaa": UNAVAILABLE,  # GL_MAX_SAMPLES is 1
        "ray tracing": UNAVAILABLE,  # the tracer does not finish the probe's 4×4 frame in its budget
        "optional stages": UNAVAILABLE,  # GL 3.3: no tessellation or compute
    },
}
"""Outcomes other than "passed", per driver (Mesa 22.3, over EGL, OSMesa and GLX alike)."""

FILL_RULES = {"llvmpipe": "top-left", "softpipe": "top-right"}
"""The fill rule each measured driver follows (conventions.FILL_RULE's notes)."""

WORKAROUNDS = {
    "ids, no geometry stage": "geometry_passthrough",
    "linear filters": "shader_linear",
    "shadow filter": "shader_pcf2x2",
}
"""The Capabilities field each probe's workaround switches on."""


def _driver(renderer) -> str | None:
    return next((name for name in MEASURED if renderer.info.renderer.startswith(name)), None)


def _settled(renderer):
    """The renderer with its deferred probes run (each on the first question about its feature)."""
    for probe in PROBES.values():
        if probe.deferred:
            renderer.unavailable(probe.feature)
    return renderer


def test_the_probes_give_what_was_measured_on_this_driver(renderer):
    found = {result.name: result.outcome for result in _settled(renderer).capabilities.results}
    assert set(found) == set(PROBES.names())
    driver = _driver(renderer)
    if driver is None:
        pytest.skip(
            f"no measured outcomes for {renderer.info.renderer}; found: "
            + ", ".join(f"{name} {outcome}" for name, outcome in found.items())
        )
    expected = {name: MEASURED[driver].get(name, PASSED) for name in PROBES.names()}
    assert found == expected, [
        result.line() for result in renderer.capabilities.results if result.outcome != expected[result.name]
    ]
    assert renderer.capabilities.fill_rule == FILL_RULES[driver]


def test_the_capabilities_record_says_what_the_probes_found(renderer):
    found = _settled(renderer).capabilities
    assert isinstance(found, Capabilities) and renderer.probes == found.results
    assert [result.name for result in found.results] == list(PROBES.names())
    outcomes = {result.name: result.outcome for result in found.results}
    for probe, field in WORKAROUNDS.items():
        assert PROBES[probe].workaround.apply(Capabilities()) == Capabilities(**{field: True})
        assert getattr(found, field) == (outcomes[probe] == WORKED_AROUND), field
    assert dict(found.unavailable) == {
        PROBES[r.name].feature: f"{r.path}: {r.detail}" for r in found.results if r.outcome == UNAVAILABLE
    }
    for feature, reason in found.unavailable.items():
        assert renderer.unavailable(feature) == reason
        with pytest.raises(ProbeError, match="cannot do this"):
            renderer.require(feature)
    assert renderer.profile.fill_rule == found.fill_rule
    assert renderer.programs.capabilities is found  # what the program cache compiles by


def test_a_second_renderer_on_the_driver_takes_the_record_as_found(renderer):
    from shaderlab import gl

    with gl.Renderer(backend=renderer.info.backend) as second:
        assert second.capabilities == renderer.capabilities
        assert second.programs.capabilities is second.capabilities
