"""The depth conventions on both sides (conventions.DEPTH_CONVENTIONS): the standard one
(near at window depth 0, GL_LESS, clear to 1) and reversed depth, the course's z-buffer
(larger z is nearer: near at 1, far at 0, GL_GREATER, clear to 0, z_ndc in [0, 1] by
glClipControl). Ids and depth pair up stage by stage under either, the two depths are
mirror images, and both sides agree on which pixels fight on a wide near/far range."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.conventions import DEPTH_CONVENTIONS, DEPTH_MAX
from shaderlab.data import BUNNY
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

from ..conftest import assert_parity
from .claims import claim_for, table

BUNNY_CLAIMS = table(
    {
        "llvmpipe": (0, 100.0, 0.5),
        "softpipe": (0, 100.0, 0.5),
        "exact/llvmpipe": (0, 100.0, 0.5),
        "exact": (0, 100.0, 4.0),
    }
)
"""Unlit bunny at 160²: ids and depth bit-equal with the driver's profile under either
convention; measured 0.44% ambiguous (3.5% under exact on softpipe), depth within the
derived bound under exact (at most 11 units apart)."""
MIRROR_UNITS = 12
"""|standard depth + reversed depth − 1|, in 24-bit units, on each side: measured at most 7
on llvmpipe and 11 on softpipe (and on the reference under their profiles): the reversed
matrix's z row, (w − z)/2, is rounded to float32 on its own and its depth plane set up
from other float32 values; a wrong remap would be off by thousands."""


def _bunny():
    bunny = Mesh.load(BUNNY)
    return Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)))


@pytest.mark.parametrize("convention", DEPTH_CONVENTIONS.names())
def test_ids_and_depth_pair_up_under_each_convention(renderer, profile, convention):
    scene = _bunny()
    options = RenderOptions(width=160, height=160, profile=profile, depth_convention=convention)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    assert_parity(gpu, ref, f"depth_{convention}_{profile.name}", claim_for(BUNNY_CLAIMS, renderer, profile))
    cleared = DEPTH_CONVENTIONS[convention].clear
    assert (gpu.depth[gpu.triangle_id < 0] == cleared).all() and (ref.depth[ref.triangle_id < 0] == cleared).all()


def test_reversed_depth_mirrors_the_standard_one(renderer):
    scene = _bunny()
    options = RenderOptions(width=160, height=160, profile=renderer.profile)
    for side in (renderer.render, reference.render):
        standard, reversed_ = side(scene, options), side(scene, options.with_(depth_convention="reversed"))
        hit = standard.triangle_id >= 0
        assert np.array_equal(standard.triangle_id, reversed_.triangle_id)
        mirror = np.abs(standard.depth_units.astype(np.int64) + reversed_.depth_units - DEPTH_MAX)[hit]
        assert mirror.max() <= MIRROR_UNITS, f"{side.__module__}: depths are no mirror images ({mirror.max()} units)"
        nearest = np.argmin(np.where(hit, standard.depth, 2))  # larger z is nearer under reversed depth
        assert reversed_.depth.flat[nearest] >= reversed_.depth[hit].max() - MIRROR_UNITS / DEPTH_MAX


def test_both_sides_agree_on_depth_fighting(renderer):
    """benchmarks/depth_conventions.py's scene (near 0.01, far 10,000, quad pairs 0.1% of
    their distance apart): the same pixels show the back quad on the GPU and the reference."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "depth_conventions.py"
    spec = importlib.util.spec_from_file_location("depth_conventions", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    scene, _ = bench.fighting_scene(1e-3)
    for convention in DEPTH_CONVENTIONS:
        options = RenderOptions(width=96, height=96, profile=renderer.profile, depth_convention=convention)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        outside = ~ref.ambiguous
        assert np.array_equal(gpu.triangle_id[outside], ref.triangle_id[outside])
        assert bench.fighting(gpu)[0] > 0  # the scene does fight, under either convention


@pytest.mark.parametrize("convention", DEPTH_CONVENTIONS.names())
def test_equal_depths_keep_the_earlier_triangle(renderer, convention):
    """Two coplanar squares overlapping by half, the red one drawn first: where their depths
    are equal the first stays, under GL_LESS and GL_GREATER alike, on both sides."""

    def square(x0, color):
        p = [[x0, -0.5, 0.2], [x0 + 1, -0.5, 0.2], [x0 + 1, 0.5, 0.2], [x0, 0.5, 0.2]]
        return Mesh(positions=p, faces=[[0, 1, 2], [0, 2, 3]], material=Material(color=color))

    scene = Scene(
        meshes=(square(-0.8, (1, 0, 0)), square(-0.3, (0, 0, 1))), camera=Camera(view=np.eye(4), projection=np.eye(4))
    )
    options = RenderOptions(width=32, height=32, profile=renderer.profile, depth_convention=convention)
    for frame in (renderer.render(scene, options), reference.render(scene, options)):
        overlap = frame.triangle_id[16, 12:16]  # x in [-0.3, 0.2]: both squares
        assert (overlap < 2).all(), f"the later square won a depth tie: ids {overlap.tolist()}"
        assert (frame.triangle_id[16, 22:24] >= 2).all()  # beyond the red one: the blue one
