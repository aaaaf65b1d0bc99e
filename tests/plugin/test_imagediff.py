"""Tolerances, the image comparison and PNG input/output (shaderlab.testing.imagediff)."""

import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from shaderlab.io.atomic import write_png
from shaderlab.testing import imagediff
from shaderlab.testing.imagediff import Tolerance, as_image, compare_images, read_png


def gradient(h=32, w=48):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 5, y * 7, (x + y) * 2], axis=2).astype(np.uint8)


def with_differences(image, counts: dict):
    """`image` with counts[d] pixels raised by d in the red channel (clipped at 255 is avoided
    by the gradient's red channel, at most 235)."""
    out = image.copy()
    flat = out.reshape(-1, 3)
    k = 0
    for d, n in counts.items():
        flat[k : k + n, 0] += np.uint8(d)
        k += n
    return out


def test_webrender_example_of_fuzzy_ranges():
    """WebRender's reftest documentation: 3 pixels differ by 1, 2 by 2, 1 by 3, 6 by 4 and 2
    by 5; fuzzy (2, 6) and (4, 8) pass the first two ranges (5 <= 6, 7 <= 8) and fail on
    the 2 pixels beyond 4."""
    a = gradient()
    b = with_differences(a, {1: 3, 2: 2, 3: 1, 4: 6, 5: 2})
    diff = compare_images(b, a, Tolerance(fuzzy=[(2, 6), (4, 8)]))
    assert diff.histogram[:6].tolist() == [48 * 32 - 14, 3, 2, 1, 6, 2]
    assert diff.failures == ["2 pixels differ by more than 4 (up to 5)"]
    assert compare_images(b, a, Tolerance(fuzzy=[(2, 6), (5, 9)])).passed
    tight = compare_images(b, a, Tolerance(fuzzy=[(2, 4), (5, 9)]))
    assert tight.failures == ["5 pixels differ by 1..2, at most 4 allowed"]


def test_max_diff_is_free_and_budgets_count_above_it():
    a = gradient()
    b = with_differences(a, {1: 500, 3: 10})
    assert compare_images(b, a, Tolerance(max_diff=1, fuzzy=[(3, 10)])).passed
    assert compare_images(b, a, Tolerance(max_diff=1, fuzzy=[(3, 9)])).failures == [
        "10 pixels differ by 2..3, at most 9 allowed"
    ]
    exact = compare_images(b, a)
    assert exact.max_diff == 3 and exact.differing == 510
    assert exact.failures == ["510 pixels differ by more than 0 (up to 3)"]


def test_the_diff_image_colours_each_tier():
    a = gradient()
    b = with_differences(a, {1: 2, 3: 2, 9: 2})
    diff = compare_images(b, a, Tolerance(max_diff=1, fuzzy=[(4, 5)])).diff.reshape(-1, 3)
    assert diff[:2].tolist() == [[64, 64, 64]] * 2  # within max_diff: 1 · DIFF_GAIN
    assert diff[2:4].tolist() == [list(imagediff.BUDGETED)] * 2  # counted against the budget
    assert diff[4:6].tolist() == [list(imagediff.BEYOND)] * 2  # beyond every bound
    assert (diff[6:] == 0).all()


def test_sizes_that_differ_fail_with_both_sizes_and_a_padded_diff():
    a, b = gradient(30, 40), gradient(32, 36)
    diff = compare_images(a, b, Tolerance(max_diff=255))
    assert not diff.passed and diff.size_mismatch
    assert diff.failures == ["the sizes differ: obtained 40×30, baseline 36×32"]
    assert diff.diff.shape == (32, 40, 3)
    assert (diff.diff[:30, :36] == 0).all()  # the overlap is equal
    assert (diff.diff[:30, 36:] == imagediff.ONE_SIDE).all()  # only the obtained image
    assert (diff.diff[30:, :36] == imagediff.ONE_SIDE).all()  # only the baseline
    assert (diff.diff[30:, 36:] == imagediff.NEITHER).all()
    assert "size differs: obtained 40×30, baseline 36×32" in diff.summary()


def test_rgb_counts_as_opaque_rgba():
    rgb = gradient()
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)
    assert compare_images(rgb, rgba).passed
    rgba[0, 0, 3] = 254
    assert compare_images(rgb, rgba).failures == ["1 pixels differ by more than 0 (up to 1)"]


def test_ssim_and_flip_measure_and_bound():
    rng = np.random.default_rng(3)
    a = gradient(64, 64)
    noisy = np.clip(a.astype(int) + rng.integers(-2, 3, a.shape), 0, 255).astype(np.uint8)
    broken = a.copy()
    broken[16:48, 16:48] = (255, 255, 255)
    loose = Tolerance(max_diff=255, ssim=0.9, flip=0.05)
    good, bad = compare_images(noisy, a, loose), compare_images(broken, a, loose)
    print(f"noise ±2: SSIM {good.ssim:.4f} FLIP {good.flip:.4f}; white square: SSIM {bad.ssim:.4f} FLIP {bad.flip:.4f}")
    assert good.passed and 0.985 < good.ssim < 0.995 and 0.015 < good.flip < 0.025  # measured 0.9911, 0.0205
    assert bad.ssim < 0.7 and bad.flip > 0.3  # measured 0.6627, 0.3154
    assert bad.failures == [f"SSIM {bad.ssim:.5f} is below 0.9", f"FLIP mean error {bad.flip:.5f} is above 0.05"]
    assert bad.flip_map.shape == (64, 64, 3) and bad.flip_map.dtype == np.uint8
    assert compare_images(a, a, Tolerance(ssim=1.0, flip=0.0)).passed


def test_ssim_and_flip_see_alpha():
    """A transparent image with the baseline's colours is not the baseline: SSIM and FLIP
    judge both composited over black and over white, and keep the worse."""
    rng = np.random.default_rng(5)
    a = np.concatenate([gradient(64, 64), np.full((64, 64, 1), 255, np.uint8)], axis=2)
    transparent = a.copy()
    transparent[..., 3] = 0
    half = a.copy()
    half[:, 32:, 3] = 128
    noisy = a.copy()
    noisy[..., :3] = np.clip(a[..., :3].astype(int) + rng.integers(-2, 3, (64, 64, 3)), 0, 255)
    perceptual = Tolerance(max_diff=255, ssim=0.98, flip=0.05)
    for wrong in (transparent, half):
        d = compare_images(wrong, a, perceptual)
        assert not d.passed and d.ssim < 0.98 and d.flip > 0.05, (d.ssim, d.flip)
    assert compare_images(noisy, a, perceptual).passed  # the same tolerance passes what it should
    rgb = compare_images(a[..., :3], a, Tolerance(ssim=1.0, flip=0.0))  # RGB is opaque RGBA
    assert rgb.passed and rgb.ssim == 1.0 and rgb.flip == 0.0


@pytest.mark.parametrize(
    "values, message",
    [
        ({"max_diff": 256}, "max_diff must be an integer in 0..255"),
        ({"max_diff": 1.5}, "max_diff must be an integer in 0..255"),
        ({"fuzzy": [(4, 10), (3, 5)]}, "each bound must be an integer above the one before it"),
        ({"max_diff": 4, "fuzzy": [(4, 10)]}, "each bound must be an integer above the one before it"),
        ({"fuzzy": [(4, -1)]}, "the pixel budget for 4 must be a non-negative integer"),
        ({"fuzzy": 3}, "fuzzy must be a list of (max difference, pixels) pairs"),
        ({"ssim": 1.5}, "ssim must be a number in (0, 1]"),
        ({"flip": "low"}, "flip must be a number in [0, 1]"),
        ({"maxdiff": 1}, "unknown tolerance 'maxdiff'; the tolerances are max_diff, fuzzy, ssim, flip"),
    ],
)
def test_bad_tolerances_are_refused_naming_their_source(values, message):
    with pytest.raises(ValueError) as error:
        Tolerance().updated(values, "pyproject.toml [tool.shaderlab] tolerance")
    assert str(error.value).startswith("pyproject.toml [tool.shaderlab] tolerance: ")
    assert message in str(error.value)


def test_as_image_takes_arrays_frames_and_pil_images_and_never_aliases_them():
    a = gradient()
    copy = as_image(a)
    copy[1, 1] = 255
    assert a[1, 1].tolist() == [5, 7, 4] and not np.shares_memory(copy, a)

    class Frame:
        color = np.zeros((4, 5, 4), np.uint8)

    assert as_image(Frame()).shape == (4, 5, 4)
    assert as_image(Image.fromarray(a)).shape == (32, 48, 3)
    assert as_image(Image.fromarray(a[..., 0])).shape == (32, 48, 3)  # grey: as RGB


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((4, 4, 3), np.float32), "np.round(np.clip(a, 0, 1) * 255).astype(np.uint8)"),
        (np.zeros((4, 4), np.uint8), "np.repeat(a[..., None], 3, axis=2)"),
        (np.zeros((4, 4, 2), np.uint8), "got shape (4, 4, 2)"),
        (np.zeros((0, 4, 3), np.uint8), "got shape (0, 4, 3)"),
        ([[1, 2, 3]], "got list"),
    ],
)
def test_as_image_refuses_other_inputs_saying_what_to_pass(bad, message):
    with pytest.raises((TypeError, ValueError)) as error:
        as_image(bad, "image_baseline")
    assert message in str(error.value) and str(error.value).startswith("image_baseline: ")


def test_png_round_trip_and_refusals(tmp_path):
    a = gradient()
    assert (read_png(write_png(tmp_path / "deep" / "a.png", a, parents=True)) == a).all()
    Image.fromarray(a).save(tmp_path / "a.jpg")
    (tmp_path / "a.jpg").rename(tmp_path / "jpeg.png")
    with pytest.raises(ValueError, match=r"jpeg.png: is a JPEG file, not a PNG"):
        read_png(tmp_path / "jpeg.png")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(ValueError, match=r"junk.png: is not a readable PNG"):
        read_png(tmp_path / "junk.png")
    Image.fromarray(np.zeros((4, 4), np.uint16)).save(tmp_path / "deep16.png")
    with pytest.raises(ValueError, match=r"deep16.png: is a 16-bit PNG; .* 8 bits per channel .*--shaderlab-update"):
        read_png(tmp_path / "deep16.png")


def png16(path, rgb: np.ndarray):
    """A 16-bit RGB PNG (which Pillow reads as 8-bit RGB, keeping only the high bytes)."""
    h, w, _ = rgb.shape
    rows = b"".join(b"\x00" + row.astype(">u2").tobytes() for row in rgb)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 16, 2, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
    )
    return path


def test_a_16_bit_rgb_baseline_is_refused_not_cut_to_its_high_bytes(tmp_path):
    deep = gradient().astype(np.uint16) * 257 + 100  # the low bytes carry information Pillow drops
    path = png16(tmp_path / "rgb16.png", deep)
    with Image.open(path) as img:
        assert img.mode == "RGB"  # what made it pass for 8-bit before: Pillow says nothing
    with pytest.raises(ValueError, match=r"rgb16.png: is a 16-bit PNG; .* 8 bits per channel"):
        read_png(path)
    eight = write_png(tmp_path / "rgb8.png", gradient())
    assert (read_png(eight) == gradient()).all()  # the same picture at 8 bits is read as ever


def test_a_failed_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    good = tmp_path / "b.png"
    write_png(good, gradient())
    before = good.read_bytes()

    def full_disk(self, fp, *args, **kwargs):  # fp: the temporary file reference.atomic opened
        if hasattr(fp, "write"):
            fp.write(b"\x89PNG partial")
        else:
            with open(fp, "wb") as f:
                f.write(b"\x89PNG partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", full_disk)
    with pytest.raises(OSError, match="No space left"):
        write_png(good, np.zeros((8, 8, 3), np.uint8))
    assert good.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["b.png"]  # no temporary left behind


def test_ssim_refuses_images_smaller_than_its_window():
    tiny = np.zeros((6, 9, 3), np.uint8)
    with pytest.raises(ValueError, match=r"ssim= needs images of at least 7×7 pixels \(its window\); got 9×6"):
        compare_images(tiny, tiny, Tolerance(ssim=0.9))
