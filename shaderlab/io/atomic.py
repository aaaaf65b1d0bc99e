"""Writing files so that a failure never leaves a partial file where a good one was.

Every file shaderlab produces (rendered PNGs, the comparison images, point clouds, the
image-diff baselines and reports, the lab's feedback) goes through `atomic_write`: the bytes go to a temporary file in the same directory, which is
flushed to disk and then renamed over the target in one step (os.replace is atomic on
POSIX and Windows within one file system). A write that fails halfway — a full disk, a
killed process, an encoder error — removes the temporary file and leaves the previous
file, if there was one, exactly as it was.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable

from shaderlab.io.files import check_name_length, kind_of

NAME_MAX = 255
"""The longest file name most file systems take (bytes); temporary names are kept within it."""
PARTIAL = ".partial"
RANDOM = 8
"""The length of the random part tempfile.mkstemp puts in a name."""


def partial_prefix(name: str) -> str:
    """The prefix of the temporary files atomic_write makes for the file `name` (the random
    part and ".partial" follow): ".NAME." while that fits in NAME_MAX bytes, else the name
    cut short and a digest of the whole (".NAM~0123456789abcdef."), so that a file with a
    long, legal name can still be written atomically and its leftovers still be found."""
    prefix = f".{name}."
    if len(os.fsencode(prefix)) + RANDOM + len(PARTIAL) <= NAME_MAX:
        return prefix
    digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
    room = NAME_MAX - RANDOM - len(PARTIAL) - len(digest) - 3  # ".", "~" and "."
    cut = name
    while len(os.fsencode(cut)) > room:
        cut = cut[: max(len(cut) - max(len(os.fsencode(cut)) - room, 1), 0)]
    return f".{cut}~{digest}."


def partial_target_prefix(entry: str) -> str | None:
    """The partial_prefix of a temporary file's name `entry`, or None if it is not one (the
    random part mkstemp inserts has no dot)."""
    if not (entry.startswith(".") and entry.endswith(PARTIAL)):
        return None
    head, dot, _ = entry[: -len(PARTIAL)].rpartition(".")
    return head + dot if head else None


def check_writable(path) -> str:
    """`path` as a string, after checking that a file can be created there: it is not a
    directory and its directory exists. Call it before expensive work, so that a bad
    output name fails at once rather than after a render."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a directory; give a file name, e.g. {os.path.join(path, 'render.png')}")
    directory = os.path.dirname(path) or "."
    if not os.path.isdir(directory):
        raise FileNotFoundError(f"cannot write {path}: no directory {directory}")
    if os.path.exists(path) and not os.path.isfile(path):
        raise OSError(f"cannot write {path}: it is {kind_of(os.stat(path).st_mode)}, not a file; move it away")
    check_name_length(path)
    return path


def check_png_path(path) -> str:
    """check_writable, and the name ends in .png (the only format shaderlab writes)."""
    path = check_writable(path)
    if not path.lower().endswith(".png"):
        raise ValueError(f"{path}: shaderlab writes PNG images; give a file name ending in .png")
    return path


def atomic_write(path, write: Callable, durable: bool = True, parents: bool = False) -> str:
    """Create or replace the file `path` with what `write(f)` writes to the binary file
    object f, all or nothing. Returns the path. parents: create its missing folders first.

    durable=False leaves out the fsync before the rename: the write is still all or nothing
    for a process that crashes or is killed (the rename comes only after the last byte),
    but after a power loss the file may be found empty or torn. Only for callers that
    check what they find before trusting it (batch jobs compare each file's SHA-256 with
    their manifest's), for whom an fsync per file would cost more than the render."""
    if parents:
        _make_parents(path)
    path = check_writable(path)
    directory = os.path.dirname(path) or "."
    fd, temporary = tempfile.mkstemp(prefix=partial_prefix(os.path.basename(path)), suffix=PARTIAL, dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            if durable:
                os.fsync(f.fileno())
        if os.path.exists(path):  # keep the permissions of the file being replaced
            os.chmod(temporary, os.stat(path).st_mode & 0o7777)
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
    return path


def _make_parents(path) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(os.fspath(path))), exist_ok=True)


def write_bytes(path, data: bytes, parents: bool = False) -> str:
    """Write `data`, atomically."""
    return atomic_write(path, lambda f: f.write(data), parents=parents)


def write_text(path, text: str, parents: bool = False) -> str:
    """Write `text` as UTF-8, atomically."""
    return write_bytes(path, text.encode("utf-8"), parents=parents)


PNG_COMPRESS_LEVEL = 4
"""zlib level of every PNG shaderlab writes (write_png, io.outputs.encode_png). Pillow's
default, 6, took 14.6 ms of a 0.19 s `shaderlab render bunny.obj` (512² RGBA); 4 takes 8.2 ms
for a file 7% larger (benchmarks/startup.py, docs/performance.md). The pixels are the same."""


def write_png(path, image, parents: bool = False) -> str:
    """Write an (H, W), (H, W, 3) or (H, W, 4) uint8 array as a PNG (grey, RGB, RGBA), atomically."""
    import numpy as np
    from PIL import Image

    if parents:
        _make_parents(path)
    path = check_png_path(path)
    picture = Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8))
    return atomic_write(
        path, lambda f: picture.save(f, format="PNG", compress_level=PNG_COMPRESS_LEVEL), parents=parents
    )


def check_stem(stem: str) -> str:
    """A file-name prefix that keeps files in the directory they are written to: not
    empty, no path separator, not starting with a dot (no '..', no hidden files)."""
    separators = [s for s in (os.sep, os.altsep, "/") if s]
    if (
        not isinstance(stem, str)
        or not stem
        or stem.startswith(".")
        or any(s in stem for s in separators)
        or "\0" in stem
    ):
        raise ValueError(
            f"stem {stem!r} must be a plain file-name prefix (no path separators, not starting "
            f"with '.'), so that the images stay in the output directory"
        )
    return stem
