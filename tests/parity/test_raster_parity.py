"""Raster parity, stage by stage: triangle ids (coverage) first, then depth, on llvmpipe
expected to be exact at every pixel, ambiguous ones included."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.reference import shapes, transforms
from shaderlab.reference.data import BUNNY
from shaderlab.reference.scene import Camera, Material, Mesh, RenderOptions, Scene

from ..conftest import ARTIFACTS, assert_parity
from .random_triangles import SIZE, families


@pytest.fixture(scope="module")
def options(renderer):
    return RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)


def test_random_triangles_ids_equal_at_every_pixel(renderer, options):
    """Stage 1, ids at every pixel (ambiguous ones included); stage 2, depth where both
    drew: on llvmpipe with its profile both are exact, clipped triangles included."""
    stats, failures = {}, []
    exact_depth = renderer.profile.name == "llvmpipe"
    for k, (family, camera, p) in enumerate(families()):
        scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),), camera=camera)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        mismatch = int((gpu.triangle_id != ref.triangle_id).sum())
        both = (gpu.triangle_id >= 0) & (ref.triangle_id >= 0)
        depth_diff = np.abs(gpu.depth_units.astype(np.int64) - ref.depth_units.astype(np.int64))[both]
        s = stats.setdefault(family, [0, 0, 0, 0, 0])
        s[0] += 1
        s[1] += int((ref.triangle_id >= 0).sum())
        s[2] += int(ref.ambiguous.sum())
        s[3] += mismatch
        s[4] = max(s[4], int(depth_diff.max(initial=0)))
        bad_depth = depth_diff.max(initial=0) > (0 if exact_depth else 1)
        if (mismatch or bad_depth) and len(failures) < 5:
            failures.append((k, family, mismatch, int(depth_diff.max(initial=0))))
            reference.compare(gpu, ref).write_images(ARTIFACTS, f"random_triangle_{k}")
    for family, (n, covered, ambiguous, mismatches, depth) in stats.items():
        print(f"{family:>10}: {n} triangles, {covered} covered pixels, {ambiguous} ambiguous, "
              f"{mismatches} id mismatches, max depth diff {depth}")
    assert sum(s[0] for s in stats.values()) == 1000
    assert not failures, f"differs (index, family, id pixels, max depth diff): {failures}"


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
    assert set(np.unique(counts)) == {0, 2}          # front and back layer, each exactly once
    culled = _count_parity(renderer, scene, options.with_(cull_back_faces=True))
    assert set(np.unique(culled)) == {0, 1}
    assert np.array_equal(culled * 2, counts)


def test_bunny_ids_and_depth(renderer):
    bunny = Mesh.load(BUNNY)
    scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)))
    for size in (256, 333):
        options = RenderOptions(width=size, height=size, profile=renderer.profile)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = assert_parity(gpu, ref, f"bunny_{size}")
        print(f"bunny {size}x{size}: ambiguous fraction {report.ambiguous_fraction:.4%}, "
              f"ids equal at {int((gpu.triangle_id == ref.triangle_id).sum())}/{report.pixels} pixels, "
              f"max depth diff {report.depth_max_diff}")


def test_interpenetrating_triangles(renderer):
    rng = np.random.default_rng(11)
    meshes = []
    for k in range(24):  # large triangles crossing one another at random angles
        centre = rng.uniform(-0.6, 0.6, 3) * [1, 1, 0.5] + [0, 0, -3]
        p = centre + rng.normal(size=(3, 3)) * [1.0, 1.0, 0.8]
        meshes.append(Mesh(positions=p, faces=[[0, 1, 2]], material=Material(color=rng.uniform(0.2, 1, 3))))
    camera = Camera(view=np.eye(4), projection=transforms.perspective(60.0, 4 / 3, 0.5, 10.0))
    scene = Scene(meshes=tuple(meshes), camera=camera)
    options = RenderOptions(width=200, height=150, profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    report = assert_parity(gpu, ref, "interpenetrating")
    assert report.depth_compared > 0.5 * report.pixels
    print(f"interpenetrating: ambiguous fraction {report.ambiguous_fraction:.4%}, "
          f"id mismatches inside ambiguous {report.id_mismatch_ambiguous}, max depth diff {report.depth_max_diff}")
