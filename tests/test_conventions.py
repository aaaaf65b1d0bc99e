"""The conventions are read, not just written down: profiles are validated when made and
take the live context's facts, and the rasterizer and clipper follow the fill rule, the
subpixel bits, the depth rounding, the depth convention and its clip planes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import conventions
from shaderlab.conventions import PROFILES, Profile
from shaderlab.reference import clip, raster
from shaderlab.scene import RenderOptions

EXACT = PROFILES["exact"]


@pytest.mark.parametrize("rule", list(conventions.RULES))
def test_an_unknown_rule_is_refused_when_the_profile_is_made(rule):
    with pytest.raises(ValueError, match=f"{rule} must be one of"):
        dataclasses.replace(EXACT, **{rule: "nvidia"})


@pytest.mark.parametrize("bits", [0, 9, 8.0, "8"])
def test_subpixel_bits_outside_the_reference_grid_are_refused(bits):
    with pytest.raises(ValueError, match="subpixel_bits"):
        dataclasses.replace(EXACT, subpixel_bits=bits)


def test_unknown_fill_rule_and_profile_names_are_refused():
    with pytest.raises(ValueError, match="fill_rule"):
        dataclasses.replace(EXACT, fill_rule="bottom-up")
    with pytest.raises(ValueError, match="conventions profile 'nvidia'"):
        RenderOptions(profile="nvidia")
    with pytest.raises(ValueError, match="depth_convention"):
        RenderOptions(depth_convention="inverted")


def test_profiles_match_their_drivers_and_take_the_context():
    assert conventions.profile_for_renderer("llvmpipe (LLVM 15.0.6, 256 bits)").name == "llvmpipe"
    assert conventions.profile_for_renderer("softpipe").name == "softpipe"
    assert conventions.profile_for_renderer("NVIDIA GeForce RTX 4090/PCIe/SSE2").name == "exact"
    live = EXACT.for_context(
        driver="X",
        subpixel_bits=12,
        fill_rule="top-right",
        gl_version=460,
        stages=("vertex", "fragment"),
        max_samples=8,
    )
    assert (live.subpixel_bits, live.fill_rule, live.gl_version, live.max_samples) == (8, "top-right", 460, 8)
    assert (
        EXACT.for_context(
            driver="X", subpixel_bits=0, fill_rule="top-left", gl_version=330, stages=(), max_samples=0
        ).subpixel_bits
        == EXACT.subpixel_bits
    )  # none reported: keep


def test_edge_band_is_one_step_of_the_grid_plus_a_unit():
    assert EXACT.edge_band == 2.0
    assert dataclasses.replace(EXACT, subpixel_bits=4).edge_band == 17.0
    assert PROFILES["softpipe"].edge_band == 2.0  # its coverage is modelled, not snapped


def test_snapping_follows_the_subpixel_bits():
    x = np.array([10.5 + 3 / 256, 10.5 + 9 / 256, 10.5 + 8 / 256])
    assert raster.snap(x, 8).tolist() == [2563, 2569, 2568]
    assert raster.snap(x, 4).tolist() == [2560, 2576, 2560]  # ties to even: 8/256 = ½ of 1/16 -> 0


def test_the_rasterizer_reads_the_fill_rule():
    """Two triangles sharing a vertical edge through a column of pixel centres: it is the
    left edge of the right one, which owns it under top-left; the left one owns it under
    top-right, where right edges own."""
    c = 3.5
    window = np.array(
        [[[0.5, 0.5, 0.5], [c, 0.5, 0.5], [c, 6.5, 0.5]], [[c, 0.5, 0.5], [6.5, 0.5, 0.5], [c, 6.5, 0.5]]], np.float32
    )
    owners = {}
    for rule in conventions.FILL_RULES:
        profile = dataclasses.replace(EXACT, fill_rule=rule)
        tris = raster.setup_triangles(window, profile=profile)
        frags = raster.rasterize(tris, 8, 8, band=0)
        on_edge = frags.i == 3
        owners[rule] = set(tris.order[frags.t[on_edge]].tolist())
    assert owners["top-left"] == {1} and owners["top-right"] == {0}
    assert owners["bottom-left"] == {1} and owners["bottom-right"] == {0}


def test_depth_rounding_and_the_depth_function():
    z = np.float32([0.3, 0.123456, 0.75])  # z·D in float32: 5033164.5, 2071247.9, 12582911 (integer)
    assert raster.depth_units(z, "nearest").tolist() == [5033164, 2071248, 12582911]  # ties to even
    assert raster.depth_units(z, "truncate").tolist() == [5033164, 2071247, 12582911]
    frags = raster.Fragments(
        np.array([0, 1]), np.array([0, 0]), np.array([0, 0]), np.array([True, True]), np.array([False, False])
    )
    depth = np.array([100, 200])
    assert raster.depth_test(frags, depth, np.array([0, 1]), 1, 1, "standard").order.tolist() == [0]
    assert raster.depth_test(frags, depth, np.array([0, 1]), 1, 1, "reversed").order.tolist() == [1]
    assert raster.depth_test(frags, depth, np.array([0, 1]), 1, 1, "reversed").depth.tolist() == [200]


def test_the_clipper_reads_the_depth_conventions_planes():
    """A triangle at z_ndc = −0.5 is inside GL's [−1, 1] and outside reversed depth's [0, 1]."""
    tri = np.array([[[-0.5, -0.5, -0.5, 1], [0.5, -0.5, -0.5, 1], [0, 0.5, -0.5, 1]]], np.float32)
    standard = conventions.DEPTH_CONVENTIONS["standard"].clip_planes
    reversed_ = conventions.DEPTH_CONVENTIONS["reversed"].clip_planes
    assert len(clip.clip_triangles(tri, standard).triangles) == 1
    assert len(clip.clip_triangles(tri, reversed_).triangles) == 0
    straddling = tri.copy()
    straddling[0, 0, 2] = 0.5  # one corner inside [0, 1]
    assert (clip.clip_triangles(straddling, reversed_).triangles[..., 2] >= 0).all()


def test_every_registered_profile_is_valid_and_documented():
    for profile in PROFILES.values():
        assert isinstance(profile, Profile)
        for rule, choices in conventions.RULES.items():
            assert getattr(profile, rule) in choices
            assert f"{rule}:" in Profile.__doc__


def test_exact_corners_need_agreement_the_grid_and_no_clipping():
    window = np.array([[[10.5, 2.5, 0.5], [10.3, 2.5, 0.5], [3.5 + 1 / 256, 7.5, 0.5]]], np.float32)
    made = np.array([[False, False, False]])
    same = [window.copy(), window.copy()]
    assert raster.exact_corners(window, same, made, 8).tolist() == [[True, False, True]]  # 10.3 is off the grid
    assert raster.exact_corners(window, same, made, 4).tolist() == [[True, False, False]]  # 1/256 is off 1/16's
    moved = window.copy()
    moved[0, 0, 0] = np.nextafter(np.float32(10.5), np.float32(11))
    assert raster.exact_corners(window, [window, moved], made, 8).tolist() == [[False, False, True]]
    assert not raster.exact_corners(window, same, np.array([[True, False, True]]), 8)[0, 0]


@pytest.mark.parametrize("profile", ["exact", "llvmpipe", "softpipe"])
def test_axis_aligned_edges_between_exact_vertices_are_not_ambiguous(profile):
    """A square with its corners on pixel centres (exact under every arithmetic): the centres
    on its sides belong to it or not by the fill rule alone, so no pixel of it is ambiguous;
    tilted by a hair, the same square's sides carry the band again."""
    from shaderlab import reference
    from shaderlab.scene import Camera, Mesh, Scene

    c = lambda i: (i + 0.5) * 2.0 / 16 - 1.0  # noqa: E731  pixel centre -> NDC, exact in float32
    square = [[c(3), c(3), 0], [c(11), c(3), 0], [c(11), c(11), 0], [c(3), c(11), 0]]
    options = RenderOptions(width=16, height=16, profile=profile)

    def ambiguous(points):
        scene = Scene(
            meshes=(Mesh(positions=points, faces=[[0, 1, 2], [0, 2, 3]]),),
            camera=Camera(view=np.eye(4), projection=np.eye(4)),
        )
        frame = reference.render(scene, options)
        return frame.ambiguous, frame.triangle_id >= 0

    amb, covered = ambiguous(square)
    diagonal = np.eye(16, dtype=bool)[::-1]  # the shared diagonal is not axis-aligned
    assert covered.sum() == 64 and not (amb & ~diagonal).any()
    tilted = [list(p) for p in square]
    tilted[1][1] += 1e-3  # one corner off the grid: its sides are banded
    amb, _ = ambiguous(tilted)
    assert (amb & ~diagonal).sum() > 8


def test_every_rule_has_a_table_that_implements_exactly_its_alternatives():
    from shaderlab.reference import fractals, render  # noqa: F401  (the modules that hold the reference's tables)

    assert set(conventions.RULE_TABLES) == set(conventions.RULES)
    for rule, tables in conventions.RULE_TABLES.items():
        for table in tables:
            assert tuple(table) == conventions.RULES[rule] and all(table[name] is not None for name in table)


def test_a_rule_table_refuses_a_missing_or_unknown_alternative_and_names_the_known_ones():
    from shaderlab.reference import raster

    made = {rule: len(tables) for rule, tables in conventions.RULE_TABLES.items()}
    with pytest.raises(ValueError, match="a coverage table implements exactly edge_functions, softpipe_scanline; "):
        conventions.RuleTable("coverage", {"edge_functions": abs})
    with pytest.raises(ValueError, match="missing softpipe_scanline; 'nvidia' is not one of them"):
        conventions.RuleTable("coverage", {"edge_functions": abs, "nvidia": abs})
    with pytest.raises(ValueError, match="'shading' is not a profile rule; the rules are vertex_transform, "):
        conventions.RuleTable("shading", {})
    assert {rule: len(tables) for rule, tables in conventions.RULE_TABLES.items()} == made  # none was listed
    with pytest.raises(ValueError, match="unknown coverage 'nvidia'; choose one of edge_functions, softpipe_scanline"):
        raster.COVERAGES["nvidia"]
    assert "nvidia" not in raster.COVERAGES and None not in raster.COVERAGES
