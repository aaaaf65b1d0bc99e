"""Files shaderlab writes: all or nothing (a failed write leaves the previous file as it
was), and only where the user said."""

from __future__ import annotations

import errno
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shaderlab import reference
from shaderlab.io import atomic
from shaderlab.scene import Frame


def frame(seed: int, size: int = 32) -> Frame:
    rng = np.random.default_rng(seed)
    return Frame(
        color=rng.integers(0, 256, (size, size, 4), dtype=np.uint8),
        depth=np.ones((size, size), np.float32),
        triangle_id=np.full((size, size), -1, np.int32),
    )


def listing(directory) -> list:
    return sorted(os.listdir(directory))


class FullDisk:
    """A stand-in for PIL's PNG encoder that writes half its bytes, then fails as a full
    disk does."""

    def __init__(self, monkeypatch):
        real = Image.Image.save

        def save(image, fp, format=None, **kw):
            import io

            buffer = io.BytesIO()
            real(image, buffer, format=format or "PNG", **kw)
            data = buffer.getvalue()
            fp.write(data[: len(data) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")

        monkeypatch.setattr(Image.Image, "save", save)


def test_a_failed_save_leaves_the_previous_png_intact(tmp_path, monkeypatch):
    path = tmp_path / "render.png"
    good = frame(1)
    good.save(path)
    before = path.read_bytes()
    FullDisk(monkeypatch)
    with pytest.raises(OSError, match="No space left"):
        frame(2).save(path)
    assert path.read_bytes() == before
    assert np.array_equal(np.asarray(Image.open(path)), good.color)
    assert listing(tmp_path) == ["render.png"]  # no temporary left behind


def test_a_failed_comparison_write_leaves_the_previous_images_intact(tmp_path, monkeypatch):
    report = reference.compare(frame(1), frame(1))
    paths = report.write_images(tmp_path, "run")
    before = {p: Path(p).read_bytes() for p in paths}
    FullDisk(monkeypatch)
    with pytest.raises(OSError):
        reference.compare(frame(3), frame(4)).write_images(tmp_path, "run")
    assert {p: Path(p).read_bytes() for p in paths} == before
    assert listing(tmp_path) == sorted(os.path.basename(p) for p in paths)


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs (needs root, as CI has; skipped where mounting is not allowed)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    if (
        subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True).returncode
        != 0
    ):
        pytest.skip("cannot mount a tmpfs here (not root)")
    yield mount
    subprocess.run(["umount", str(mount)], check=True)


def test_a_really_full_disk_keeps_the_previous_png(tiny_disk):
    path = tiny_disk / "render.png"
    small = frame(1, size=16)
    small.save(path)
    before = path.read_bytes()
    with pytest.raises(OSError) as e:
        frame(2, size=256).save(path)  # ~260 KB of noise: does not fit
    assert e.value.errno == errno.ENOSPC
    assert path.read_bytes() == before and listing(tiny_disk) == ["render.png"]


def test_the_comparison_stem_cannot_leave_the_directory(tmp_path):
    out = tmp_path / "out"
    report = reference.compare(frame(1), frame(1))
    for stem in ("../x", "a/b", "/tmp/x", "", ".hidden", "..", "x\0y"):
        with pytest.raises(ValueError, match="must be a plain file-name prefix"):
            report.write_images(out, stem)
    assert listing(tmp_path) == []  # nothing written, not even the directory
    assert [os.path.basename(p) for p in report.write_images(out, "ok")] == [
        "ok_gpu.png",
        "ok_reference.png",
        "ok_diff.png",
        "ok_side_by_side.png",
    ]


def test_saving_to_a_directory_or_a_missing_one_or_not_png(tmp_path):
    f = frame(1)
    with pytest.raises(IsADirectoryError, match=f"{tmp_path} is a directory; give a file name"):
        f.save(tmp_path)
    with pytest.raises(FileNotFoundError, match="no directory"):
        f.save(tmp_path / "missing" / "x.png")
    with pytest.raises(ValueError, match="give a file name ending in .png"):
        f.save(tmp_path / "x.jpg")
    assert listing(tmp_path) == []


def test_a_replaced_file_keeps_its_permissions(tmp_path):
    path = tmp_path / "x.png"
    frame(1).save(path)
    os.chmod(path, 0o640)
    frame(2).save(path)
    assert os.stat(path).st_mode & 0o777 == 0o640
    fresh = tmp_path / "y.png"
    frame(1).save(fresh)
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(fresh).st_mode & 0o777 == 0o666 & ~umask


def test_atomic_write_of_other_files(tmp_path):
    path = tmp_path / "cloud.ply"
    atomic.atomic_write(path, lambda f: f.write(b"first"))

    def fails(f):
        f.write(b"half")
        raise RuntimeError("encoder failed")

    with pytest.raises(RuntimeError):
        atomic.atomic_write(path, fails)
    assert path.read_bytes() == b"first" and listing(tmp_path) == ["cloud.ply"]


def _zlib_level_class(png: bytes) -> int:
    """FLEVEL of the PNG's first IDAT chunk's zlib header: 0 for levels 0-1, 1 for 2-5, 2 for
    6 (Pillow's default), 3 for 7-9."""
    start = png.index(b"IDAT") + 4
    return png[start + 1] >> 6


def test_every_png_writer_uses_the_one_compress_level_and_keeps_the_pixels(tmp_path):
    from shaderlab.io.outputs import encode_png

    level_class = {0: 0, 1: 0, 2: 1, 3: 1, 4: 1, 5: 1, 6: 2, 7: 3, 8: 3, 9: 3}[atomic.PNG_COMPRESS_LEVEL]
    f = frame(3, size=64)
    f.color[:32] = 0  # something for the encoder to compress
    path = f.save(tmp_path / "x.png")
    with Image.open(path) as saved:
        assert np.array_equal(np.asarray(saved), f.color)
    with open(path, "rb") as file:
        assert _zlib_level_class(file.read()) == level_class
    assert _zlib_level_class(encode_png("color", f.color)) == level_class
