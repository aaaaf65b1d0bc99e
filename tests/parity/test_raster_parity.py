"""Raster parity, stage by stage: triangle ids (coverage) first, then depth, on llvmpipe
expected to be exact at every pixel, ambiguous ones included."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference, shapes, transforms
from shaderlab.data import BUNNY
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

from ..conftest import ARTIFACTS, assert_parity
from .claims import Claim, claim_for
from .random_triangles import SIZE, families


@pytest.fixture(scope="module")
def options(renderer, profile):
    return RenderOptions(width=SIZE, height=SIZE, profile=profile)


RANDOM = {
    # ids_inside: id or coverage mismatches allowed inside ambiguous pixels; ambiguous: % of
    # covered pixels; depth: the largest difference (None: within the derived bound only)
    "llvmpipe": {"ids_inside": 0, "ambiguous": 0.8, "depth": 0},
    "softpipe": {"ids_inside": 0, "ambiguous": 0.8, "depth": 0},
    "exact/llvmpipe": {"ids_inside": 0, "ambiguous": 2.0, "depth": None},
    "exact/softpipe": {"ids_inside": 800, "ambiguous": 4.5, "depth": None},  # snapped at 4 bits; softpipe snaps not
    "exact": {"ids_inside": 800, "ambiguous": 4.5, "depth": None},
}
"""Measured: with their own profiles llvmpipe and softpipe draw every one of the 1,000
triangles with the reference's ids and depth at every pixel, ambiguous ones included
(0.68% of the covered pixels ambiguous); under exact, ids differ only inside ambiguous
pixels (777 of them on softpipe, where the reference snaps to the 4 subpixel bits softpipe
reports and softpipe does not snap at all; 3.97% ambiguous) and depth stays within the
derived bound (differences up to 484 units on llvmpipe, 500 on softpipe)."""


def test_random_triangles_ids_equal_at_every_pixel(renderer, profile, options):
    """Stage 1, ids (outside ambiguous pixels; with the driver's own profile at every
    pixel); stage 2, depth where both drew, within one unit or the derived bound."""
    claim = next(RANDOM[k] for k in (f"{profile.name}/{renderer.profile.name}", profile.name) if k in RANDOM)
    stats, failures = {}, []
    for k, (family, camera, p) in enumerate(families()):
        scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),), camera=camera)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = reference.compare(gpu, ref)
        inside = report.id_mismatch_ambiguous + report.coverage_mismatch_ambiguous
        s = stats.setdefault(family, [0, 0, 0, 0, 0, 0])
        s[0] += 1
        s[1] += int((ref.triangle_id >= 0).sum())
        s[2] += report.ambiguous
        s[3] += inside
        s[4] = max(s[4], report.depth_max_diff)
        s[5] = max(s[5], report.depth_tolerance)
        wrong_depth = claim["depth"] is not None and report.depth_max_diff > claim["depth"]
        if (not report.passed or wrong_depth) and len(failures) < 5:
            failures.append((k, family, report.first_failure or "depth", report.depth_max_diff))
            report.write_images(ARTIFACTS, f"random_triangle_{k}")
    for family, (n, covered, ambiguous, inside, depth, bound) in stats.items():
        print(
            f"{family:>10}: {n} triangles, {covered} covered pixels, {ambiguous} ambiguous, "
            f"{inside} id mismatches inside ambiguous, max depth diff {depth} (bound up to {bound})"
        )
    covered = sum(s[1] for s in stats.values())
    ambiguous = sum(s[2] for s in stats.values())
    inside = sum(s[3] for s in stats.values())
    print(
        f"measured random triangles [{profile.name}]: ambiguous {100 * ambiguous / covered:.3f}% of {covered} "
        f"covered, {inside} id mismatches inside ambiguous"
    )
    assert sum(s[0] for s in stats.values()) == 1000
    assert not failures, f"differs (index, family, stage, max depth diff): {failures}"
    assert inside <= claim["ids_inside"]
    assert 100 * ambiguous / covered <= claim["ambiguous"]


def _count_parity(renderer, scene, options):
    gpu = renderer.coverage_count(scene, options)
    ref = reference.coverage_count(scene, options)
    assert np.array_equal(gpu, ref), f"fragment counts differ at {int((gpu != ref).sum())} pixels"
    return ref


@pytest.mark.parametrize("shape", ["fan", "grid"])
def test_shared_edges_drawn_exactly_once(renderer, shape):
    p, f = shapes.fan(24, radius=0.93) if shape == "fan" else shapes.grid(16, 16, size=1.9)
    rng = np.random.default_rng(7)
    if shape == "grid":  # jitter interior vertices so that edges are not axis-aligned
        interior = (np.abs(p[:, :2]) < 0.94).all(axis=1)
        p = p.copy()
        p[interior, :2] += rng.uniform(-0.04, 0.04, (interior.sum(), 2))
    scene = Scene(meshes=(Mesh(positions=p, faces=f, model=transforms.rotate_z(7.0)),))
    options = RenderOptions(width=97, height=89, profile=renderer.profile)
    counts = _count_parity(renderer, scene, options)
    assert counts.max() == 1
    assert counts.sum() > 0.5 * counts.size


def test_closed_icosphere_covered_twice_or_once_culled(renderer):
    p, f = shapes.icosphere(3)
    camera = Camera.look_at(eye=(0.3, 0.4, 3.0), fov_y=50.0)
    scene = Scene(meshes=(Mesh(positions=p, faces=f),), camera=camera)
    options = RenderOptions(width=120, height=120, profile=renderer.profile)
    counts = _count_parity(renderer, scene, options)
    assert set(np.unique(counts)) == {0, 2}  # front and back layer, each exactly once
    culled = _count_parity(renderer, scene, options.with_(cull_back_faces=True))
    assert set(np.unique(culled)) == {0, 1}
    assert np.array_equal(culled * 2, counts)


BUNNY_CLAIMS = {
    "llvmpipe": Claim(ambiguous=0.3, depth=0),
    "softpipe": Claim(ambiguous=0.3, depth=0),
    "exact/llvmpipe": Claim(ambiguous=0.5, depth=None),
    "exact": Claim(ambiguous=2.5, depth=None),
}
"""Measured (256² and 333²): ids and depth bit-equal with the driver's profile, 0.24–0.26%
ambiguous; under exact 0.3% ambiguous on llvmpipe, 2.1% on softpipe (4-bit band)."""


def test_bunny_ids_and_depth(renderer, profile):
    bunny = Mesh.load(BUNNY)
    scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)))
    claim = claim_for(BUNNY_CLAIMS, renderer, profile)
    for size in (256, 333):
        options = RenderOptions(width=size, height=size, profile=profile)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = assert_parity(gpu, ref, f"bunny_{size}_{profile.name}", claim)
        if profile.depth_bound == "one_unit":  # the driver's own arithmetic: ids equal everywhere
            assert report.id_mismatch_ambiguous == report.coverage_mismatch_ambiguous == 0


INTERPENETRATING = {
    "llvmpipe": Claim(ambiguous=0.2, depth=0),
    "softpipe": Claim(ambiguous=0.2, depth=0),
    "exact/llvmpipe": Claim(ambiguous=0.5, depth=None),
    "exact": Claim(ambiguous=1.5, depth=None),
}
"""Measured: 0.17% ambiguous with the driver's profile, ids and depth bit-equal."""


def test_interpenetrating_triangles(renderer, profile):
    rng = np.random.default_rng(11)
    meshes = []
    for _k in range(24):  # large triangles crossing one another at random angles
        centre = rng.uniform(-0.6, 0.6, 3) * [1, 1, 0.5] + [0, 0, -3]
        p = centre + rng.normal(size=(3, 3)) * [1.0, 1.0, 0.8]
        meshes.append(Mesh(positions=p, faces=[[0, 1, 2]], material=Material(color=rng.uniform(0.2, 1, 3))))
    camera = Camera(view=np.eye(4), projection=transforms.perspective(60.0, 4 / 3, 0.5, 10.0))
    scene = Scene(meshes=tuple(meshes), camera=camera)
    options = RenderOptions(width=200, height=150, profile=profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    report = assert_parity(gpu, ref, f"interpenetrating_{profile.name}", claim_for(INTERPENETRATING, renderer, profile))
    assert report.depth_compared > 0.5 * report.pixels
