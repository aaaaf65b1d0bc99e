"""Comparing an image with a stored baseline: explicit, tiered tolerances and a diff
image that shows where and by how much they differ.

The difference of a pixel is its largest per-channel absolute difference (unorm8 units;
RGB images count as opaque RGBA). A Tolerance allows, in tiers:

- max_diff: every pixel may differ by up to this much;
- fuzzy: budgets above that, as WebRender's reftest ranges: ((4, 100), (16, 5)) lets at
  most 100 pixels differ by more than max_diff and at most 4, and at most 5 by 5..16;
  no pixel may differ by more than the last bound;
- ssim: the mean structural similarity (scikit-image) must be at least this;
- flip: the mean NVIDIA FLIP error (flip-evaluator, LDR) must be at most this.

Every tier compares alpha: the pixel tiers take it as a fourth channel; SSIM and FLIP,
which see colour, judge both images composited over black and over white (what a viewer
sees on a dark or a light page) and keep the worse score, so that an image whose colour
is right but which is transparent fails. For opaque images both composites are the image.
Every tier that is set must hold. To judge by a perceptual metric alone, lift the pixel
tiers with max_diff=255. Images of different sizes never match; their diff is padded to
the larger size.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from shaderlab.comparison import DIFF_GAIN
from shaderlab.extras import require
from shaderlab.io.images import MAX_IMAGE_PIXELS

TOLERANCE_FIELDS = ("max_diff", "fuzzy", "ssim", "flip")

# Colours of the diff image, beside the amplified grey of differences within max_diff.
BUDGETED = (255, 176, 0)  # counted against a fuzzy budget
BEYOND = (255, 0, 0)  # beyond every bound: always a failure
ONE_SIDE = (255, 0, 255)  # size mismatch: only one of the images covers the pixel
NEITHER = (40, 40, 40)  # size mismatch: neither image covers it


@dataclass(frozen=True)
class Tolerance:
    """How far an image may stray from its baseline (see the module docstring)."""

    max_diff: int = 0
    fuzzy: tuple = ()
    ssim: float | None = None
    flip: float | None = None

    def __post_init__(self):
        if not _is_int(self.max_diff) or not 0 <= self.max_diff <= 255:
            raise ValueError(f"max_diff must be an integer in 0..255 (unorm8 units), got {self.max_diff!r}")
        try:
            budgets = tuple((d, n) for d, n in self.fuzzy)
        except (TypeError, ValueError):
            raise ValueError(f"fuzzy must be a list of (max difference, pixels) pairs, got {self.fuzzy!r}") from None
        previous = self.max_diff
        for d, n in budgets:
            if not _is_int(d) or not previous < d <= 255:
                raise ValueError(
                    f"fuzzy: each bound must be an integer above the one before it (max_diff "
                    f"{self.max_diff} first) and at most 255; got {d!r} after {previous}"
                )
            if not _is_int(n) or n < 0:
                raise ValueError(f"fuzzy: the pixel budget for {d} must be a non-negative integer, got {n!r}")
            previous = d
        object.__setattr__(self, "fuzzy", tuple((int(d), int(n)) for d, n in budgets))
        object.__setattr__(self, "max_diff", int(self.max_diff))
        if self.ssim is not None and (not _is_number(self.ssim) or not 0 < self.ssim <= 1):
            raise ValueError(f"ssim must be a number in (0, 1] (the least mean SSIM accepted), got {self.ssim!r}")
        if self.flip is not None and (not _is_number(self.flip) or not 0 <= self.flip <= 1):
            raise ValueError(
                f"flip must be a number in [0, 1] (the largest mean FLIP error accepted), got {self.flip!r}"
            )

    def updated(self, values: dict, where: str) -> Tolerance:
        """This tolerance with the fields in `values` replaced; `where` names their source
        in the error for an unknown or invalid one."""
        unknown = sorted(set(values) - set(TOLERANCE_FIELDS))
        if unknown:
            raise ValueError(
                f"{where}: unknown tolerance {', '.join(map(repr, unknown))}; "
                f"the tolerances are {', '.join(TOLERANCE_FIELDS)}"
            )
        try:
            return replace(self, **values)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None

    def describe(self) -> str:
        parts = ["exact" if self.max_diff == 0 else f"every pixel within {self.max_diff}"]
        previous = self.max_diff
        for d, n in self.fuzzy:
            parts.append(f"at most {n} pixels by {previous + 1}..{d}")
            previous = d
        if self.ssim is not None:
            parts.append(f"SSIM >= {self.ssim:g}")
        if self.flip is not None:
            parts.append(f"FLIP <= {self.flip:g}")
        return ", ".join(parts)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


# --- Images in and out ----------------------------------------------------------------------------


def as_image(image, what: str = "image") -> np.ndarray:
    """A copy of `image` as an (H, W, 3|4) uint8 array: an array of that shape, a Frame
    (its colour) or a PIL image. Anything else is refused with what to do instead."""
    if hasattr(image, "color") and not isinstance(image, np.ndarray):  # a Frame (or alike): its colour
        if image.color is None:
            outputs = ", ".join(getattr(image, "outputs", ())) or "none"
            raise ValueError(
                f"{what}: the Frame has no color (its outputs: {outputs}); render it "
                f"with 'color' in RenderOptions.outputs"
            )
        image = image.color
    elif hasattr(image, "mode") and hasattr(image, "convert") and not isinstance(image, np.ndarray):
        image = np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    if not isinstance(image, np.ndarray):
        raise TypeError(
            f"{what}: expected an (H, W, 3|4) uint8 array, a Frame or a PIL image, got {type(image).__name__}"
        )
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4) or 0 in image.shape:
        hint = ""
        if image.dtype.kind == "f":
            hint = "; for floats in [0, 1] pass np.round(np.clip(a, 0, 1) * 255).astype(np.uint8)"
        elif image.ndim == 2:
            hint = "; for a grey image pass np.repeat(a[..., None], 3, axis=2)"
        raise ValueError(
            f"{what}: expected an (H, W, 3|4) uint8 array, got shape {image.shape} dtype {image.dtype}{hint}"
        )
    return np.array(image, copy=True)


def rgba(image: np.ndarray) -> np.ndarray:
    """(H, W, 4): RGB images are opaque."""
    if image.shape[2] == 4:
        return image
    return np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], axis=2)


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_bit_depth(path) -> int | None:
    """The bits per sample in a PNG's header (IHDR), or None if `path` is not a PNG."""
    with open(path, "rb") as f:
        head = f.read(26)
    if len(head) < 26 or head[:8] != PNG_SIGNATURE or head[12:16] != b"IHDR":
        return None
    return head[24]


def read_png(path, max_pixels: int | None = MAX_IMAGE_PIXELS) -> np.ndarray:
    """An 8-bit PNG as (H, W, 3|4) uint8. Grey and palette images become RGB(A); 16-bit
    images (which Pillow would silently cut to their high bytes), files that are not PNGs,
    special files and a header declaring more than `max_pixels` (a decompression bomb:
    refused before a pixel is decoded) are refused, naming the file and the fix
    (io.images.open_image)."""
    from shaderlab.io.images import open_image

    with open_image(path, "PNG", max_pixels) as img:
        if img.format != "PNG":
            raise ValueError(f"{path}: is a {img.format} file, not a PNG")
        if png_bit_depth(path) == 16:
            raise ValueError(
                f"{path}: is a 16-bit PNG; baselines are compared as 8-bit RGB or RGBA: save it with "
                f"8 bits per channel (e.g. np.round(a / 257).astype(np.uint8)), or rerun with "
                f"--shaderlab-update to replace it with the image the test makes"
            )
        if img.mode in ("I", "I;16", "I;16B", "F"):
            raise ValueError(f"{path}: is a {img.mode} (16-bit or float) PNG; baselines are 8-bit RGB or RGBA")
        try:
            if img.mode not in ("RGB", "RGBA"):
                img = img.convert("RGBA" if "A" in img.mode or "transparency" in img.info else "RGB")
            return np.array(img)
        except (OSError, SyntaxError, ValueError) as exc:  # truncated or corrupt pixel data
            raise ValueError(f"{path}: is not a readable PNG ({exc})") from None


# --- Comparison -----------------------------------------------------------------------------------


@dataclass
class ImageDiff:
    """The outcome of compare_images(). Sizes are (width, height); `histogram[d]` counts
    the pixels whose difference is exactly d (None when the sizes differ)."""

    obtained_size: tuple
    expected_size: tuple
    tolerance: Tolerance
    histogram: np.ndarray | None
    failures: list = field(default_factory=list)
    ssim: float | None = None
    flip: float | None = None
    diff: np.ndarray | None = field(default=None, repr=False)
    flip_map: np.ndarray | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        return not self.failures

    @property
    def size_mismatch(self) -> bool:
        return self.obtained_size != self.expected_size

    @property
    def pixels(self) -> int:
        return int(self.obtained_size[0] * self.obtained_size[1])

    @property
    def max_diff(self) -> int | None:
        if self.histogram is None:
            return None
        return int(np.flatnonzero(self.histogram).max(initial=0))

    @property
    def differing(self) -> int | None:
        return None if self.histogram is None else int(self.histogram[1:].sum())

    @property
    def badness(self) -> tuple:
        """Orders the comparisons with several baselines: the closest first."""
        if self.histogram is None:
            return (1, 0, 0)
        over = int(self.histogram[self.tolerance.max_diff + 1 :].sum())
        return (0, over, self.max_diff)

    def summary(self) -> str:
        lines = []
        if self.size_mismatch:
            (ow, oh), (ew, eh) = self.obtained_size, self.expected_size
            lines.append(
                f"size differs: obtained {ow}×{oh}, baseline {ew}×{eh} (width×height); "
                f"the diff is padded to {max(ow, ew)}×{max(oh, eh)}"
            )
        elif (differing := self.differing) is None:
            raise ValueError("an ImageDiff of same-sized images needs its histogram (compare_images makes one)")
        else:
            lines.append(
                f"max channel difference {self.max_diff}; {differing} of {self.pixels} pixels "
                f"differ ({100 * differing / self.pixels:.2f}%)"
            )
        if self.ssim is not None:
            lines.append(f"SSIM {self.ssim:.5f} (at least {self.tolerance.ssim:g} required)")
        if self.flip is not None:
            lines.append(f"FLIP mean error {self.flip:.5f} (at most {self.tolerance.flip:g} allowed)")
        lines.append(f"tolerance: {self.tolerance.describe()}")
        lines += [f"FAILED: {f}" for f in self.failures] or ["PASSED"]
        return "\n".join(lines)

    def metrics(self) -> dict:
        return {
            "obtained_size": list(self.obtained_size),
            "expected_size": list(self.expected_size),
            "max_diff": self.max_diff,
            "differing_pixels": self.differing,
            "pixels": self.pixels,
            "ssim": self.ssim,
            "flip": self.flip,
            "tolerance": self.tolerance.as_dict(),
            "failures": list(self.failures),
        }


def compare_images(obtained: np.ndarray, expected: np.ndarray, tolerance: Tolerance = Tolerance()) -> ImageDiff:
    """Compare two (H, W, 3|4) uint8 images (`expected` is the baseline) under `tolerance`."""
    a, b = rgba(obtained), rgba(expected)
    out = ImageDiff(
        obtained_size=(a.shape[1], a.shape[0]),
        expected_size=(b.shape[1], b.shape[0]),
        tolerance=tolerance,
        histogram=None,
    )
    if out.size_mismatch:
        out.diff = _padded_diff(a, b)
        out.failures.append(f"the sizes differ: obtained {a.shape[1]}×{a.shape[0]}, baseline {b.shape[1]}×{b.shape[0]}")
        return out
    d = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
    out.histogram = np.bincount(d.ravel(), minlength=256)
    out.failures += _budget_failures(out.histogram, tolerance)
    out.diff = _diff_image(d, tolerance)
    if tolerance.ssim is not None:
        out.ssim = min(ssim(over(a, bg), over(b, bg)) for bg in BACKGROUNDS)
        if out.ssim < tolerance.ssim:
            out.failures.append(f"SSIM {out.ssim:.5f} is below {tolerance.ssim:g}")
    if tolerance.flip is not None:
        out.flip, out.flip_map = max((flip(over(a, bg), over(b, bg)) for bg in BACKGROUNDS), key=lambda t: t[0])
        if out.flip > tolerance.flip:
            out.failures.append(f"FLIP mean error {out.flip:.5f} is above {tolerance.flip:g}")
    return out


def _budget_failures(histogram: np.ndarray, tolerance: Tolerance) -> list:
    """The pixel tiers: free up to max_diff, then each fuzzy budget counts the pixels
    above the previous bound and up to its own; none may exceed the last bound."""
    failures, previous = [], tolerance.max_diff
    for bound, allowed in tolerance.fuzzy:
        count = int(histogram[previous + 1 : bound + 1].sum())
        if count > allowed:
            failures.append(f"{count} pixels differ by {previous + 1}..{bound}, at most {allowed} allowed")
        previous = bound
    beyond = int(histogram[previous + 1 :].sum())
    if beyond:
        worst = int(np.flatnonzero(histogram).max())
        failures.append(f"{beyond} pixels differ by more than {previous} (up to {worst})")
    return failures


def _diff_image(d: np.ndarray, tolerance: Tolerance) -> np.ndarray:
    """(H, W, 3): differences within max_diff amplified DIFF_GAIN times in grey, those
    counted against a fuzzy budget in amber, those beyond every bound in red."""
    grey = np.clip(d.astype(np.int32) * DIFF_GAIN, 0, 255).astype(np.uint8)
    image = np.repeat(grey[..., None], 3, axis=2)
    last = tolerance.fuzzy[-1][0] if tolerance.fuzzy else tolerance.max_diff
    image[(d > tolerance.max_diff) & (d <= last)] = BUDGETED
    image[d > last] = BEYOND
    return image


def _padded_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The diff of two images of different sizes, both placed at the top left of a canvas
    of the larger size: amplified grey where both have pixels, ONE_SIDE where only one
    has, NEITHER where neither has."""
    H, W = max(a.shape[0], b.shape[0]), max(a.shape[1], b.shape[1])
    image = np.empty((H, W, 3), np.uint8)
    image[:] = NEITHER
    cover_a = np.zeros((H, W), bool)
    cover_a[: a.shape[0], : a.shape[1]] = True
    cover_b = np.zeros((H, W), bool)
    cover_b[: b.shape[0], : b.shape[1]] = True
    image[cover_a != cover_b] = ONE_SIDE
    h, w = min(a.shape[0], b.shape[0]), min(a.shape[1], b.shape[1])
    d = np.abs(a[:h, :w].astype(np.int16) - b[:h, :w].astype(np.int16)).max(axis=2)
    image[:h, :w] = np.repeat(np.clip(d * DIFF_GAIN, 0, 255).astype(np.uint8)[..., None], 3, axis=2)
    return image


# --- Perceptual metrics (optional packages) ------------------------------------------------------

BACKGROUNDS = (0.0, 1.0)
"""What SSIM and FLIP see an RGBA image on: black, then white (the worse score counts)."""


def over(image: np.ndarray, background: float) -> np.ndarray:
    """(H, W, 3) float64 in [0, 1]: an (H, W, 4) uint8 image composited over a grey."""
    rgb, alpha = image[..., :3] / 255.0, image[..., 3:] / 255.0
    return rgb * alpha + background * (1.0 - alpha)


def ssim(obtained_rgb: np.ndarray, expected_rgb: np.ndarray) -> float:
    """Mean structural similarity of two (H, W, 3) images in [0, 1] (scikit-image, 7×7 window)."""
    structural_similarity = require("skimage.metrics", "perceptual").structural_similarity
    if min(obtained_rgb.shape[:2]) < 7:
        raise ValueError(
            f"ssim= needs images of at least 7×7 pixels (its window); got "
            f"{obtained_rgb.shape[1]}×{obtained_rgb.shape[0]}"
        )
    return float(structural_similarity(expected_rgb, obtained_rgb, channel_axis=2, data_range=1.0))


def flip(obtained_rgb: np.ndarray, expected_rgb: np.ndarray) -> tuple:
    """(mean FLIP error, (H, W, 3) uint8 error map in the magma colour map) of two
    (H, W, 3) sRGB images in [0, 1]: NVIDIA's LDR-FLIP at its default 67 pixels per degree."""
    flip_evaluator = require("flip_evaluator", "perceptual")
    error_map, mean, _ = flip_evaluator.evaluate(
        expected_rgb.astype(np.float32), obtained_rgb.astype(np.float32), "LDR"
    )
    return float(mean), np.round(np.clip(error_map, 0, 1) * 255).astype(np.uint8)
