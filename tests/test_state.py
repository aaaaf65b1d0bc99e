"""A reference render reads its conventions profile once per pass: RasterState.of looks the
options' profile up and picks each rule's implementation from the rule's table
(conventions.RuleTable), and the stages read that state, as Mesa's read its rasterizer
state. The walk below records every profile lookup by name and every rule-table lookup
while a render runs: each must come from RasterState.of (or from validating a
RenderOptions as it is made), and RasterState.of runs once per pass: the frame's, and one
per shadow-casting light. A stage that looks the profile or a table up itself is caught."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from shaderlab import conventions, reference, shapes
from shaderlab.conventions import PROFILES, RULE_TABLES, RULES, RuleTable
from shaderlab.io import scenefile
from shaderlab.reference import pipeline, raster
from shaderlab.reference.state import RasterState
from shaderlab.scene import RenderOptions, Scene

OUTPUTS = ("color", "depth", "triangle_id", "uv")
"""With uv, the texture lookups' derivatives and level of detail run too."""

ALLOWED = {RasterState.of.__func__.__code__, RenderOptions.__post_init__.__code__}
"""Where a profile or a rule's table may be looked up during a render: resolving a pass's
state, and a RenderOptions checking its own fields when it is made."""


class CountingEntries(dict):
    """conventions.PROFILES' entries, recording who looks a profile up by name."""

    def __init__(self, entries, record):
        super().__init__(entries)
        self.record = record

    def __getitem__(self, name):
        self.record(f"profile {name!r}")
        return super().__getitem__(name)


def lookups(monkeypatch):
    """Record the profile and rule-table lookups from now on: returns (stray, passes),
    stray the lookups made outside ALLOWED (with the functions on the stack), passes how
    many times RasterState.of resolved a state."""
    stray, passes = [], []

    def record(what):
        frame, stack = sys._getframe(2), []
        while frame is not None:
            if frame.f_code in ALLOWED:
                return
            stack.append(frame.f_code.co_name)
            frame = frame.f_back
        stray.append(f"{what} from {' <- '.join(stack[:4])}")

    table_lookup = RuleTable.__getitem__

    def looked_up(table, name):
        record(f"{table.rule} {name!r}")
        return table_lookup(table, name)

    resolve = RasterState.of.__func__

    def of(cls, options):
        state = resolve(cls, options)
        if not isinstance(options, RasterState):
            passes.append(state)
        return state

    monkeypatch.setattr(RuleTable, "__getitem__", looked_up)
    monkeypatch.setattr(conventions.PROFILES, "_entries", CountingEntries(conventions.PROFILES._entries, record))
    monkeypatch.setattr(RasterState, "of", classmethod(of))
    return stray, passes


@pytest.fixture(scope="module")
def scene():
    """The demo scene (a textured, mipmapped ground; a point and a directional light), its
    bunny pushed back by a polygon offset under its wireframe (lines), and a point cloud:
    every stage runs."""
    demo, _ = scenefile.demo_scene()
    bunny, *others = demo.meshes
    points = shapes.point_cloud(np.asarray(bunny.positions)[::40], size=2.0)
    meshes = (*shapes.wireframe_overlay(bunny), *others, points)
    return Scene(meshes=meshes, lights=demo.lights, camera=demo.camera)


@pytest.mark.parametrize("profile", list(PROFILES))
def test_a_render_resolves_its_profile_once_per_pass(monkeypatch, scene, profile):
    options = RenderOptions(
        width=96, height=60, shading="phong", shadows=True, shadow_resolution=64, profile=profile, outputs=OUTPUTS
    )
    stray, passes = lookups(monkeypatch)
    frame = reference.render(scene, options)
    assert stray == []
    assert len(passes) == 1 + len(scene.lights) == 3  # the frame's, and each light's shadow map
    assert {state.profile.name for state in passes} == {profile}
    drawn = frame.triangle_id[frame.triangle_id >= 0]
    kinds = np.searchsorted(scene.primitive_offsets, drawn, side="right") - 1
    wire, ground, cloud = 1, 2, len(scene.meshes) - 1
    assert scene.meshes[ground].material.texture.mipmapped
    assert {wire, ground, cloud} <= set(kinds.tolist())  # lines, a mipmapped texture and points are visible


def test_a_stage_that_looks_the_profile_up_itself_is_caught(monkeypatch, scene):
    """The judge's own check: a vertex stage that resolves the profile again and dispatches
    on a table itself, as before RasterState, shows up as stray lookups naming it."""
    vertex_stage = pipeline.vertex_stage

    def looking_up(scene, state):
        profile = conventions.get_profile(state.options.profile)
        raster.COVERAGES[profile.coverage]
        return vertex_stage(scene, state)

    monkeypatch.setattr(pipeline, "vertex_stage", looking_up)
    stray, passes = lookups(monkeypatch)
    reference.render(scene, RenderOptions(width=32, height=20, profile="llvmpipe"))
    assert len(passes) == 1
    assert [what.split(" from ")[0] for what in stray] == ["profile 'llvmpipe'", "coverage 'edge_functions'"]
    assert all("looking_up <- rasterize_scene" in what for what in stray), stray


@pytest.mark.parametrize("profile", list(PROFILES))
def test_the_state_holds_each_rule_of_the_profile_as_its_tables_implementation(profile):
    """Every rule the state resolves is the entry its table holds under the profile's
    choice; shader_arithmetic is the fractals' alone (fractals._multiply_add resolves it
    once per image), not a rasterizer's."""
    p = PROFILES[profile]
    state = RasterState.of(RenderOptions(profile=profile))
    values = [getattr(state, field) for field in state.__dataclass_fields__]
    for rule in RULES:
        if rule == "shader_arithmetic":
            continue
        held = [table[getattr(p, rule)] for table in RULE_TABLES[rule]]
        assert any(any(h is v for v in values) for h in held), rule
        others = [table[name] for table in RULE_TABLES[rule] for name in table if name != getattr(p, rule)]
        assert not any(o is v for o in others for v in values), rule


def test_a_state_passes_through_and_a_surface_keeps_its_pass_state():
    state = RasterState.of(RenderOptions(profile="softpipe"))
    assert RasterState.of(state) is state
    assert state.for_options(state.options.with_(shading="flat")) is state  # the same profile
    other = state.for_options(state.options.with_(profile="exact"))
    assert other.profile.name == "exact" and other.coverage is raster.COVERAGES["edge_functions"]
