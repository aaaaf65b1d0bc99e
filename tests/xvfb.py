"""A virtual X server (Debian's xvfb) for the tests of the native backend (GLX on Linux).

    with virtual_display() as display:      # e.g. ":3"; the server is stopped on leaving
        ...

Xvfb picks a free display number itself (-displayfd writes it to a pipe), so sessions
running side by side never collide. Extra arguments go to Xvfb (e.g. "-extension", "GLX"
for a server without GLX).
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
from contextlib import contextmanager

START_TIMEOUT_S = 20.0

NOT_INSTALLED = "Xvfb is not installed (Debian/Ubuntu: apt-get install xvfb; .ci/run installs it)"


def installed() -> bool:
    return shutil.which("Xvfb") is not None


@contextmanager
def virtual_display(*extra: str):
    if not installed():
        raise FileNotFoundError(NOT_INSTALLED)
    read, write = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "640x480x24", "-nolisten", "tcp", *extra],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    os.close(write)
    try:
        number = b""
        while not number.endswith(b"\n"):
            ready, _, _ = select.select([read], [], [], START_TIMEOUT_S)
            chunk = os.read(read, 16) if ready else b""
            if not chunk:  # timed out, or Xvfb exited before naming its display
                server.kill()
                raise RuntimeError(f"Xvfb did not start: {server.communicate()[1].decode(errors='replace')[-500:]}")
            number += chunk
        yield f":{int(number)}"
    finally:
        os.close(read)
        if server.poll() is None:
            server.terminate()
            try:
                server.wait(timeout=5)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        server.stderr.close()
