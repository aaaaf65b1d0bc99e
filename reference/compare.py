"""Comparing a frame with its reference, stage by stage: coverage, triangle ids, depth,
colour. Exact where the rules are exact; pixels the reference marks ambiguous are counted
separately rather than hidden under a loose global threshold."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .registry import SHADING_MODES, TEXTURE_FILTERS
from .scene import Frame


def color_bound(scene, options) -> int:
    """The policy's per-channel colour bound (unorm8 units) for a scene and options: the
    looser of the shading mode's (ShadingMode.color_bound: exact where nothing is
    interpolated, then one or two units for float32 arithmetic on the GPU against float64
    here) and those of the texture filters its materials use (TextureFilter.color_bound;
    nearest filters are exact only away from texel and mip-level boundaries, which
    callers excuse themselves, see reference.render.texture_coordinates)."""
    filters = [t.filter for m in scene.meshes for t in (m.material.texture, m.material.normal_map) if t is not None]
    return max([SHADING_MODES[options.shading].color_bound] + [TEXTURE_FILTERS[f].color_bound for f in filters])


DIFF_GAIN = 64
"""The amplified difference image shows a colour difference of d units as d·64 grey."""

MISMATCH_COLORS = {
    "coverage": (255, 0, 0),       # one side drew the pixel, the other did not
    "triangle_id": (255, 0, 255),  # both drew it, with different triangles
    "depth": (255, 255, 0),        # same triangle, depth beyond the tolerance
}
AMBIGUOUS_TINT = (0, 70, 160)


@dataclass(frozen=True)
class Comparison:
    """The outcome of compare(); counts are pixels. "outside" means outside the
    reference's ambiguous mask, where the rules demand an exact match."""

    pixels: int
    ambiguous: int
    coverage_mismatch: int
    coverage_mismatch_ambiguous: int
    id_mismatch: int
    id_mismatch_ambiguous: int
    depth_compared: int
    depth_max_diff: int
    depth_over_tolerance: int
    color_max_diff: int
    color_over_tolerance: int
    color_exact_fraction: float
    depth_tolerance: int
    color_tolerance: int
    frame: Frame = field(repr=False)
    reference: Frame = field(repr=False)

    @property
    def ambiguous_fraction(self) -> float:
        return self.ambiguous / self.pixels

    @property
    def first_failure(self) -> str | None:
        """The earliest stage that differs outside ambiguous pixels, or None."""
        if self.coverage_mismatch:
            return "coverage"
        if self.id_mismatch:
            return "triangle_id"
        if self.depth_over_tolerance:
            return "depth"
        if self.color_over_tolerance:
            return "color"
        return None

    @property
    def passed(self) -> bool:
        return self.first_failure is None

    def summary(self) -> str:
        lines = [
            f"pixels {self.pixels}, ambiguous {self.ambiguous} ({100 * self.ambiguous_fraction:.2f}%)",
            f"coverage mismatches: {self.coverage_mismatch} outside ambiguous, {self.coverage_mismatch_ambiguous} inside",
            f"triangle_id mismatches: {self.id_mismatch} outside ambiguous, {self.id_mismatch_ambiguous} inside",
            f"depth (24-bit units) on {self.depth_compared} pixels: max |diff| {self.depth_max_diff}, "
            f"{self.depth_over_tolerance} over tolerance {self.depth_tolerance}",
            f"color (unorm8): max |diff| {self.color_max_diff}, {self.color_over_tolerance} pixels over bound "
            f"{self.color_tolerance}, {100 * self.color_exact_fraction:.3f}% exactly equal",
            "PASSED" if self.passed else f"FAILED: first differing stage is {self.first_failure}",
        ]
        return "\n".join(lines)

    def diff_image(self) -> np.ndarray:
        """(H, W, 3) uint8: the colour difference amplified DIFF_GAIN times in grey,
        ambiguous pixels tinted blue, and mismatches painted in MISMATCH_COLORS."""
        a, b = self.frame, self.reference
        diff = np.abs(a.color.astype(np.int16) - b.color.astype(np.int16)).max(axis=2)
        image = np.repeat(np.clip(diff * DIFF_GAIN, 0, 255).astype(np.uint8)[..., None], 3, axis=2)
        amb = _ambiguous(b)
        image[amb] = np.maximum(image[amb], np.array(AMBIGUOUS_TINT, np.uint8))
        masks = _mismatch_masks(a, b, self.depth_tolerance)
        for stage in ("depth", "triangle_id", "coverage"):
            image[masks[stage]] = MISMATCH_COLORS[stage]
        return image

    def write_images(self, directory, stem: str = "compare") -> list[str]:
        """Write <stem>_gpu.png, <stem>_reference.png, <stem>_diff.png and
        <stem>_side_by_side.png (the three next to each other) into `directory` (made if
        missing), each atomically (atomic.write_png). `stem` is a file-name prefix: one
        with a path separator or a leading dot-dot would write elsewhere and is refused."""
        from .atomic import check_stem, write_png

        check_stem(stem)
        os.makedirs(directory, exist_ok=True)
        rgb = [self.frame.color[..., :3], self.reference.color[..., :3], self.diff_image()]
        gap = np.full((rgb[0].shape[0], 4, 3), 255, np.uint8)
        images = {"gpu": rgb[0], "reference": rgb[1], "diff": rgb[2],
                  "side_by_side": np.concatenate([rgb[0], gap, rgb[1], gap, rgb[2]], axis=1)}
        paths = []
        for name, img in images.items():
            paths.append(write_png(os.path.join(os.fspath(directory), f"{stem}_{name}.png"), img))
        return paths


def _ambiguous(reference: Frame) -> np.ndarray:
    if reference.ambiguous is None:
        return np.zeros(reference.triangle_id.shape, bool)
    return reference.ambiguous


def _mismatch_masks(a: Frame, b: Frame, depth_tolerance: int) -> dict:
    cov_a, cov_b = a.triangle_id >= 0, b.triangle_id >= 0
    both = cov_a & cov_b
    same = both & (a.triangle_id == b.triangle_id)
    depth_diff = np.abs(a.depth_units.astype(np.int64) - b.depth_units.astype(np.int64))
    return {
        "coverage": cov_a != cov_b,
        "triangle_id": both & ~same,
        "depth": same & (depth_diff > depth_tolerance),
        "depth_diff": np.where(same, depth_diff, 0),
        "same": same,
    }


def compare(frame: Frame, reference: Frame, depth_tolerance: int = 1, color_tolerance: int = 0) -> Comparison:
    """Compare `frame` (usually the GPU's) with `reference` (whose `ambiguous` mask says
    where an exact match is not demanded). Depth is compared as 24-bit integers on pixels
    where both drew the same triangle; colour per channel in unorm8 units."""
    if frame.color.shape != reference.color.shape:
        raise ValueError(f"frames differ in size: {frame.color.shape[:2]} vs {reference.color.shape[:2]}")
    amb = _ambiguous(reference)
    clear = ~amb
    m = _mismatch_masks(frame, reference, depth_tolerance)
    color_diff = np.abs(frame.color.astype(np.int16) - reference.color.astype(np.int16)).max(axis=2)
    return Comparison(
        pixels=int(amb.size),
        ambiguous=int(amb.sum()),
        coverage_mismatch=int((m["coverage"] & clear).sum()),
        coverage_mismatch_ambiguous=int((m["coverage"] & amb).sum()),
        id_mismatch=int((m["triangle_id"] & clear).sum()),
        id_mismatch_ambiguous=int((m["triangle_id"] & amb).sum()),
        depth_compared=int(m["same"].sum()),
        depth_max_diff=int(m["depth_diff"].max(initial=0)),
        depth_over_tolerance=int((m["depth"] & clear).sum()),
        color_max_diff=int(color_diff[clear].max(initial=0)),
        color_over_tolerance=int((color_diff[clear] > color_tolerance).sum()),
        color_exact_fraction=float((color_diff[clear] == 0).mean()) if clear.any() else 1.0,
        depth_tolerance=depth_tolerance,
        color_tolerance=color_tolerance,
        frame=frame,
        reference=reference,
    )
