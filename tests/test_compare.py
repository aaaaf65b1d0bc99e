"""compare() on synthetic frames: every count, every bound at its edge (a bound one looser
must show), the order of the stages, the ambiguous mask, the derived depth bound's formula
against hand-worked values, and the difference image."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shaderlab import reference
from shaderlab.comparison import AMBIGUOUS_TINT, EVALUATION_ULPS, FLOAT32_UNIT, MISMATCH_COLORS, derived_depth_bound
from shaderlab.conventions import DEPTH_MAX
from shaderlab.scene import Frame

H, W = 6, 8


def frame(color=100, depth_units=1000, ids=3, ambiguous=None, bound=None) -> Frame:
    color = np.full((H, W, 4), color, np.uint8)
    color[..., 3] = 255
    return Frame(
        color=color,
        depth=np.full((H, W), depth_units / DEPTH_MAX, np.float32),
        triangle_id=np.full((H, W), ids, np.int32),
        ambiguous=ambiguous,
        depth_bound=bound,
    )


def edited(f: Frame, **arrays) -> Frame:
    return dataclasses.replace(f, **{k: v.copy() for k, v in arrays.items()})


def test_identical_frames_pass_with_every_count_zero():
    report = reference.compare(frame(), frame(ambiguous=np.zeros((H, W), bool)))
    assert report.passed and report.first_failure is None
    assert (report.pixels, report.ambiguous, report.coverage_mismatch, report.id_mismatch) == (H * W, 0, 0, 0)
    assert (report.depth_compared, report.depth_max_diff, report.color_max_diff) == (H * W, 0, 0)
    assert report.color_exact_fraction == 1.0 and report.depth_tolerance == 1 and not report.depth_tolerance_derived
    assert "PASSED" in report.summary()


def test_coverage_outside_ambiguous_fails_and_inside_is_counted_apart():
    gpu = frame()
    ids = gpu.triangle_id.copy()
    ids[0, 0] = ids[5, 7] = -1
    gpu = edited(gpu, triangle_id=ids)
    amb = np.zeros((H, W), bool)
    amb[5, 7] = True
    report = reference.compare(gpu, frame(ambiguous=amb))
    assert (report.coverage_mismatch, report.coverage_mismatch_ambiguous) == (1, 1)
    assert report.first_failure == "coverage" and not report.passed
    amb[0, 0] = True
    inside = reference.compare(gpu, frame(ambiguous=amb))
    assert inside.passed and (inside.coverage_mismatch, inside.coverage_mismatch_ambiguous) == (0, 2)


def test_ids_fail_after_coverage_and_before_depth():
    gpu = frame()
    ids, depth = gpu.triangle_id.copy(), gpu.depth.copy()
    ids[2, 2] = 7
    depth[3, 3] += 50 / DEPTH_MAX
    report = reference.compare(edited(gpu, triangle_id=ids, depth=depth), frame())
    assert report.id_mismatch == 1 and report.depth_over_tolerance == 1 and report.first_failure == "triangle_id"
    assert report.depth_compared == H * W - 1  # depth only where both drew the same triangle


@pytest.mark.parametrize(
    "diff, tolerance, passes",
    [(1, 1, True), (2, 1, False), (0, 0, True), (1, 0, False), (40, 39, False), (40, 40, True)],
)
def test_depth_bound_is_inclusive_and_exact(diff, tolerance, passes):
    gpu = frame()
    depth = gpu.depth.copy()
    depth[1, 4] = np.float32((1000 + diff) / DEPTH_MAX)
    report = reference.compare(edited(gpu, depth=depth), frame(), depth_tolerance=tolerance)
    assert report.depth_max_diff == diff and report.passed == passes
    assert report.first_failure == (None if passes else "depth")


def test_derived_bound_per_pixel_from_the_reference_frame():
    bound = np.full((H, W), 5, np.int64)
    bound[0, 0] = 9
    gpu = frame()
    depth = gpu.depth.copy()
    depth[0, 0] = np.float32(1009 / DEPTH_MAX)  # 9 units: inside its pixel's bound
    depth[0, 1] = np.float32(1005 / DEPTH_MAX)  # 5: on the edge of its own
    ref = frame(bound=bound)
    report = reference.compare(edited(gpu, depth=depth), ref)
    assert report.passed and report.depth_tolerance_derived and report.depth_tolerance == 9
    depth[0, 1] = np.float32(1006 / DEPTH_MAX)  # one unit over
    report = reference.compare(edited(gpu, depth=depth), ref)
    assert report.depth_over_tolerance == 1 and report.first_failure == "depth"
    assert "derived per pixel" in report.summary()
    explicit = reference.compare(edited(gpu, depth=depth), ref, depth_tolerance=9)  # an explicit bound wins
    assert explicit.passed and not explicit.depth_tolerance_derived


@pytest.mark.parametrize("diff, tolerance", [(1, 0), (2, 1), (3, 2), (5, 4)])
def test_a_colour_bound_one_looser_is_caught(diff, tolerance):
    gpu = frame()
    color = gpu.color.copy()
    color[4, 1, 2] = 100 + diff
    color[2, 6, 0] = 100 - diff  # either sign
    report = reference.compare(edited(gpu, color=color), frame(), color_tolerance=tolerance)
    assert report.first_failure == "color" and report.color_over_tolerance == 2 and report.color_max_diff == diff
    assert reference.compare(edited(gpu, color=color), frame(), color_tolerance=tolerance + 1).passed
    assert report.color_exact_fraction == pytest.approx((H * W - 2) / (H * W))


def test_a_per_pixel_colour_bound_is_applied_where_it_stands():
    """An (H, W, 4) bound, as color_bound returns for sRGB output: each pixel against its own."""
    gpu = frame()
    color = gpu.color.copy()
    color[1, 1, 0] = 103
    color[5, 7, 1] = 103
    bounds = np.zeros((H, W, 4), np.int64)
    bounds[1, 1] = 3  # enough here, not at (5, 7)
    report = reference.compare(edited(gpu, color=color), frame(), color_tolerance=bounds)
    assert report.first_failure == "color" and report.color_over_tolerance == 1
    assert "0..3 (per pixel)" in report.summary()
    bounds[5, 7, 1] = 3
    assert reference.compare(edited(gpu, color=color), frame(), color_tolerance=bounds).passed
    bounds[1, 1, 0] = 2  # one tighter at the first pixel
    assert reference.compare(edited(gpu, color=color), frame(), color_tolerance=bounds).color_over_tolerance == 1


def test_colour_is_judged_outside_ambiguous_pixels_only():
    gpu = frame()
    color = gpu.color.copy()
    color[0, 0, :3] = 0
    amb = np.zeros((H, W), bool)
    amb[0, 0] = True
    report = reference.compare(edited(gpu, color=color), frame(ambiguous=amb))
    assert report.passed and report.color_max_diff == 0 and report.ambiguous_fraction == 1 / (H * W)


def test_alpha_counts_as_a_channel():
    gpu = frame()
    color = gpu.color.copy()
    color[3, 3, 3] = 250
    assert reference.compare(edited(gpu, color=color), frame(), color_tolerance=4).first_failure == "color"


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="differ in size"):
        reference.compare(
            frame(),
            Frame(
                color=np.zeros((2, 2, 4), np.uint8),
                depth=np.zeros((2, 2), np.float32),
                triangle_id=np.zeros((2, 2), np.int32),
            ),
        )
    with pytest.raises(ValueError, match="depth_tolerance"):
        reference.compare(frame(), frame(), depth_tolerance=-1)
    with pytest.raises(ValueError, match="color_tolerance"):
        reference.compare(frame(), frame(), color_tolerance=1.5)
    with pytest.raises(ValueError, match="color_tolerance"):
        reference.compare(frame(), frame(), color_tolerance=np.full((H, W, 4), 1.5))
    with pytest.raises(ValueError, match="color_tolerance"):
        reference.compare(frame(), frame(), color_tolerance=np.full((H, W, 4), -1))
    with pytest.raises(ValueError, match="does not fit"):
        reference.compare(frame(), frame(), color_tolerance=np.ones((H + 1, W, 4), np.int64))


def test_difference_image_paints_each_stage():
    gpu = frame()
    ids, depth, color = gpu.triangle_id.copy(), gpu.depth.copy(), gpu.color.copy()
    ids[0, 0] = -1  # coverage
    ids[1, 1] = 9  # triangle id
    depth[2, 2] = np.float32(1100 / DEPTH_MAX)
    color[3, 3, 0] = 102  # 2 units: 2·64 grey
    amb = np.zeros((H, W), bool)
    amb[4, 4] = True
    image = reference.compare(edited(gpu, triangle_id=ids, depth=depth, color=color), frame(ambiguous=amb)).diff_image()
    assert tuple(image[0, 0]) == MISMATCH_COLORS["coverage"] and tuple(image[1, 1]) == MISMATCH_COLORS["triangle_id"]
    assert tuple(image[2, 2]) == MISMATCH_COLORS["depth"] and tuple(image[3, 3]) == (128, 128, 128)
    assert tuple(image[4, 4]) == AMBIGUOUS_TINT and tuple(image[5, 5]) == (0, 0, 0)


# --- The derived depth bound, worked by hand ----------------------------------------------------


def test_derived_bound_of_a_flat_triangle_is_float_error_plus_one():
    """z = 0.5 everywhere: no gradient, so no snapping term; 4 ulps of the terms |z| + max|z_k|
    = 1, i.e. 4·2⁻²⁴·(2²⁴ − 1) -> 4 units, plus the rounding unit."""
    window = np.array([[[0, 0, 0.5], [10, 0, 0.5], [0, 10, 0.5]]], np.float32)
    b = derived_depth_bound(window, np.array([[1 / 3, 1 / 3, 1 / 3]]), np.array([3.5]), np.array([3.5]), 8)
    assert b.tolist() == [int(np.ceil(EVALUATION_ULPS * FLOAT32_UNIT * DEPTH_MAX)) + 1] == [5]


def test_derived_bound_of_a_sloped_triangle():
    """z = 0.25 + 0.001·x on a right triangle with legs of 100 pixels: z_x = 10⁻³, z_y = 0;
    the gradient's setup error g_x = (|dz1·dy2| + |z_x|·|dx1·dy2|)/|area| = (10 + 10)/10⁴
    = 2·10⁻³, g_y = 0. At (10.5, 20.5), inside (weights sum to 1), with 4 subpixel bits
    (h = 1/32): snapping 10⁻³/32 = 3.125·10⁻⁵; evaluation 4u·(0.2605 + 0.35 + 3·10⁻³·(10.5
    + 100)) = 4u·0.942; bound = ⌈D·(sum)⌉ + 1 = ⌈524.29 + 3.77⌉ + 1 = 530."""
    window = np.array([[[0, 0, 0.25], [100, 0, 0.35], [0, 100, 0.25]]], np.float64)
    px, py = np.array([10.5]), np.array([20.5])
    lam = np.array([[1 - 0.105 - 0.205, 0.105, 0.205]])
    b = derived_depth_bound(window, lam, px, py, 4)
    snapping = (1 / 32) * 1e-3
    evaluation = 4 * 2.0**-24 * (0.2605 + 0.35 + 3e-3 * (10.5 + 100) + 0 * (20.5 + 100))
    assert b.tolist() == [int(np.ceil((snapping + evaluation) * DEPTH_MAX)) + 1] == [530]
    finer = derived_depth_bound(window, lam, px, py, 8)  # 16× finer snapping
    assert finer[0] == int(np.ceil((snapping / 16 + evaluation) * DEPTH_MAX)) + 1 == 38


def test_derived_bound_grows_outside_the_triangle_and_saturates_when_degenerate():
    window = np.array([[[0, 0, 0.25], [100, 0, 0.35], [0, 100, 0.25]]] * 2, np.float64)
    window[1, 2] = window[1, 1]  # no area
    inside = derived_depth_bound(window[:1], np.array([[0.5, 0.25, 0.25]]), np.array([25.0]), np.array([25.0]), 4)
    outside = derived_depth_bound(window[:1], np.array([[1.5, -0.25, -0.25]]), np.array([-25.0]), np.array([-25.0]), 4)
    assert outside[0] > inside[0]  # Σ|λ| > 1 beyond the edges
    flat = derived_depth_bound(window[1:], np.array([[1 / 3] * 3]), np.array([5.0]), np.array([5.0]), 8)
    assert flat[0] == DEPTH_MAX + 1
