"""A submission is data: reading a student's GLSL file without trusting it.

The threat model is written in docs/ARCHITECTURE.md ("The shader lab's trust boundary").
What this module enforces: the file is opened without following a symbolic link and must
be a regular file of at most MAX_BYTES (so a FIFO, a device or a folder is refused before
any byte is read, and nothing blocks); it is UTF-8 text without NUL bytes; and every
`#include` names one of the files its exercise's starter includes (from shaders/include,
the project's public code), so no other file's bytes reach the compiler, whose messages
quote the source they are given. The checked text is then copied into a private folder
of its own (`Staged`) and compiled from there, so that nothing beside the student's file
can be included either; messages name the student's own path.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

from shaderlab.lab.model import LabError

MAX_BYTES = 1 << 20
"""A GLSL file of more than 1 MiB is not an exercise (the largest solution is 5 KiB)."""

_ANY_INCLUDE = re.compile(r"^\s*#\s*include\b(.*)$")
_QUOTED = re.compile(r'^\s*"([^"/\\]+)"\s*$')


class SubmissionError(LabError):
    """A submission that cannot be graded: the message says what is wrong and the fix.
    It scores 0 with that message as the reason."""


def allowed_includes(starter: Path) -> frozenset:
    """The files a submission may #include: those its exercise's starter includes."""
    names = set()
    for line in starter.read_text().splitlines():
        m = _ANY_INCLUDE.match(line)
        if m and (q := _QUOTED.match(m.group(1))):
            names.add(q.group(1))
    return frozenset(names)


def read_submission(path, allowed: frozenset = frozenset()) -> str:
    """The text of the GLSL file at `path`, or SubmissionError saying why it is refused."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        raise SubmissionError(f"{path}: no such file (the GLSL file to grade)") from None
    except OSError as exc:
        if os.path.islink(path):
            raise SubmissionError(
                f"{path}: is a symbolic link; submit the GLSL file itself, not a link to one"
            ) from None
        raise SubmissionError(f"{path}: cannot be read: {exc.strerror}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a FIFO, socket or device)"
            raise SubmissionError(f"{path}: is {kind}; submit one GLSL text file")
        if info.st_size > MAX_BYTES:
            raise SubmissionError(
                f"{path}: is {info.st_size:,} bytes; a GLSL submission may be at most {MAX_BYTES:,} bytes"
            )
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(MAX_BYTES + 1)
    finally:
        os.close(fd)
    if b"\0" in data:
        at = data.index(b"\0")
        line = data.count(b"\n", 0, at) + 1
        raise SubmissionError(
            f"{path}:{line}: a NUL byte (byte {at}): GLSL source is text; save the file as plain UTF-8 text"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise SubmissionError(
            f"{path}:{line}: not a text file (GLSL source must be UTF-8 or ASCII): {exc.reason} at byte {exc.start}"
        ) from None
    for number, source_line in enumerate(text.splitlines(), start=1):
        m = _ANY_INCLUDE.match(source_line)
        if m is None:
            continue
        q = _QUOTED.match(m.group(1))
        if q is None or q.group(1) not in allowed:
            may = ", ".join(f'"{n}"' for n in sorted(allowed)) or "nothing"
            raise SubmissionError(
                f"{path}:{number}: this #include is not allowed: a submission of this exercise may include "
                f"{may} (the files its starter includes), by name only"
            )
    return text


class Staged:
    """The checked text in a private folder of its own, compiled from there: an include
    resolves beside it (where there is nothing else) or in shaders/include. `shown(message)`
    puts the student's path back in a compiler message."""

    def __init__(self, path, text: str):
        self.original = str(path)
        self.folder = Path(tempfile.mkdtemp(prefix="shaderlab-lab-"))
        self.path = self.folder / "submission.glsl"
        self.path.write_text(text)

    def shown(self, message: str) -> str:
        return message.replace(str(self.path), self.original)

    def remove(self):
        shutil.rmtree(self.folder, ignore_errors=True)


def student_folder(student: str) -> str:
    """The folder name of a student's results: injective (every byte outside [A-Za-z0-9_-]
    is written %XX, '%' itself included), so "a b" and "a_b" never share one, and never
    '.', '..' or a path, so it stays inside -o."""
    return "".join(c if c.isascii() and (c.isalnum() or c in "-_") else _escape(c) for c in student)


def _escape(c: str) -> str:
    return "".join(f"%{b:02X}" for b in c.encode("utf-8", "surrogateescape"))
