"""Opening the files a user names: regular files only, of a bounded size, checked before a
byte is read.

A path can name something that is not a file: a FIFO (reading it waits for a writer that
may never come), a device (/dev/zero never ends, /dev/tty waits for a key), a directory or a
socket. And a regular file can be far larger than its contents are worth (a 2 GB sparse
file costs nothing on disk and gigabytes in memory). Every reader of the model (meshes,
textures, scene files and manifests, patch files) opens through `open_regular`, which
looks at the path with stat first (no side effect on any kind of file), opens it without
blocking, checks that what it opened is the same regular file, and refuses a size over
the reader's limit, each time with an error that names the path, what it is and the fix.
"""

from __future__ import annotations

import errno
import fcntl
import io
import os
import stat

MAX_FILE_BYTES = 1 << 30
"""The default limit on the size of a file read into memory (1 GiB): a mesh that large
already takes several GiB once parsed. Pass max_bytes= to the reader (or raise this) to
read larger files on purpose."""


def kind_of(mode: int) -> str:
    """What a stat mode is, in words: 'a directory', 'a FIFO (named pipe)', ..."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def check_regular(path, what: str, error: type[Exception] = ValueError, max_bytes: int | None = MAX_FILE_BYTES):
    """os.stat of `path` (following symbolic links) after checking that it is a regular file
    of at most `max_bytes` bytes: FileNotFoundError naming `what` when nothing is there,
    `error` naming the path otherwise."""
    path = os.fspath(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} not found: {path}") from None
    except NotADirectoryError:
        raise FileNotFoundError(f"{what} not found: {path} (a part of the path is not a directory)") from None
    except OSError as exc:
        raise error(f"{path}: cannot read this {what}: {exc.strerror or exc}") from None
    _check_stat(info, path, what, error, max_bytes)
    return info


def _check_stat(info, path: str, what: str, error, max_bytes):
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{path}: is {kind_of(info.st_mode)}, not a {what}; give the path of a regular file")
    if max_bytes is not None and info.st_size > max_bytes:
        raise error(
            f"{path}: {info.st_size:,} bytes is over the size limit of {max_bytes:,} bytes for a {what}, "
            f"refused before reading it; pass max_bytes={info.st_size} (or raise "
            f"shaderlab.io.files.MAX_FILE_BYTES) to read it as it is"
        )


def open_regular(path, what: str, error: type[Exception] = ValueError, max_bytes: int | None = MAX_FILE_BYTES):
    """The regular file `path` open for reading in binary (see the module docstring).
    A FIFO, device, directory or socket is refused without being opened; the file opened
    is checked again (the same file, still regular, still within the limit), so that a
    path swapped between the two looks is refused too."""
    path = os.fspath(path)
    before = check_regular(path, what, error, max_bytes)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} not found: {path}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read this {what}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if (info.st_dev, info.st_ino) != (before.st_dev, before.st_ino):
            raise error(f"{path}: the file changed while it was opened; try again")
        _check_stat(info, path, what, error, max_bytes)
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path, what: str, error: type[Exception] = ValueError, max_bytes: int | None = MAX_FILE_BYTES) -> bytes:
    """The bytes of the regular file `path`, at most `max_bytes` of them: a file that holds
    more than its size said (a file in /proc, one still growing) is refused as well."""
    with open_regular(path, what, error, max_bytes) as f:
        data = f.read() if max_bytes is None else f.read(max_bytes + 1)
    if max_bytes is not None and len(data) > max_bytes:
        raise error(
            f"{os.fspath(path)}: holds more than the size limit of {max_bytes:,} bytes for a {what}; "
            f"pass max_bytes= a larger limit to read it"
        )
    return data


class BoundedReader(io.RawIOBase):
    """A file object that reads at most `limit` bytes of `f` and raises `error` past them
    (for readers that stream a file, e.g. line by line)."""

    def __init__(self, f, limit: int | None, fail):
        self.f, self.left, self.fail = f, limit, fail

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = self.f.readinto(buffer)
        if self.left is not None and n:
            self.left -= n
            if self.left < 0:
                raise self.fail()
        return n

    def close(self):
        self.f.close()
        super().close()


def name_max(directory) -> int:
    """The longest file name (in bytes) `directory`'s file system accepts (255 when it
    cannot say)."""
    try:
        return int(os.pathconf(os.fspath(directory) or ".", "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def check_name_length(path) -> None:
    """OSError ENAMETOOLONG naming `path` when its last component is longer than its file
    system allows, so that a long name fails before the work that would write it."""
    path = os.fspath(path)
    directory, name = os.path.split(path)
    limit = name_max(directory if directory and os.path.isdir(directory) else ".")
    if len(os.fsencode(name)) > limit:
        raise OSError(
            errno.ENAMETOOLONG,
            f"the file name is {len(os.fsencode(name))} bytes long, over this file system's "
            f"limit of {limit}; choose a shorter name",
            path,
        )
