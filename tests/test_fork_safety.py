"""Fork safety (issue 23, item 5): in a child made by os.fork() after its parent made a GL
context, every GL entry point raises ForkedContextError at once, naming the spawn start
method, instead of hanging inside the driver (before: even a fresh gl.Renderer() in the
child hung; multiprocessing's default start method on Linux up to Python 3.13 forks). A
process that forks before any context is made renders in the child as usual."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import warnings

import pytest

from shaderlab import gl
from shaderlab.scene import Mesh, RenderOptions, Scene

HANG = 30.0
"""Seconds after which a child that has not answered is taken to hang in the driver."""

TRIANGLE = Scene(meshes=(Mesh(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]]),))
SMALL = RenderOptions(width=8, height=8)


def in_a_forked_child(work):
    """Run work() in a child made by os.fork(): ("ok", repr of its value) or ("error",
    exception type, message). A child silent for HANG seconds is killed and the test fails."""
    read, write = os.pipe()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # forking a threaded process is the point
        pid = os.fork()
    if pid == 0:  # the child: answer, then leave without running the parent's exit handlers
        try:
            try:
                answer = ["ok", repr(work())]
            except BaseException as exc:
                answer = ["error", type(exc).__name__, str(exc)]
            os.write(write, json.dumps(answer).encode())
        finally:
            os._exit(0)
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], HANG)
        if not ready:
            os.kill(pid, signal.SIGKILL)
            pytest.fail(f"the forked child did not answer in {HANG} s: it hangs in the GL driver")
        data = b""
        while chunk := os.read(read, 65536):
            data += chunk
    finally:
        os.close(read)
        os.waitpid(pid, 0)
    return json.loads(data)


def test_every_gl_entry_point_in_a_forked_child_refuses_at_once_naming_spawn(renderer):
    assert renderer.render(TRIANGLE, SMALL).color is not None  # this process has made a context
    calls = {
        "a fresh Renderer": lambda: gl.Renderer(),
        "the parent's Renderer": lambda: renderer.render(TRIANGLE, SMALL),
        "gl.render": lambda: gl.render(TRIANGLE, SMALL),
    }
    for what, call in calls.items():
        answer = in_a_forked_child(call)
        assert answer[:2] == ["error", "ForkedContextError"], (what, answer)
        assert f"was forked from pid {os.getpid()} after that process had made a GL context" in answer[2]
        assert "multiprocessing.get_context('spawn')" in answer[2], what
    # releasing the parent's Renderer in the child leaves the parent's context alone
    assert in_a_forked_child(lambda: renderer.release()) == ["ok", "None"]
    assert renderer.render(TRIANGLE, SMALL).color is not None


def test_a_process_that_forks_before_any_context_renders_in_the_child(tmp_path):
    """In a fresh interpreter (this one has made contexts): fork first, then the child makes
    its own context and renders, and so does the parent."""
    script = tmp_path / "fork_first.py"
    script.write_text(
        "import os, sys\n"
        "from shaderlab import gl\n"
        "from shaderlab.scene import Mesh, RenderOptions, Scene\n"
        "scene = Scene(meshes=(Mesh(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]]),))\n"
        "pid = os.fork()\n"
        "covered = int((gl.render(scene, RenderOptions(width=8, height=8)).triangle_id >= 0).sum())\n"
        # one write of one line (under PIPE_BUF, so atomic): print's separate writes of the
        # text and its newline interleaved the two processes' lines ('parentchild')
        "os.write(1, f\"{'child' if pid == 0 else 'parent'} {covered}\\n\".encode())\n"
        "os._exit(0) if pid == 0 else os.waitpid(pid, 0)\n"
    )
    done = subprocess.run(
        [sys.executable, "-W", "ignore::DeprecationWarning", str(script)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    lines = sorted(done.stdout.split("\n")[:-1])
    assert [line.split()[0] for line in lines] == ["child", "parent"] and lines[0].split()[1] == lines[1].split()[1]
    assert int(lines[0].split()[1]) > 0


def test_every_path_that_starts_processes_uses_spawn():
    """The source of the package, read: no os.fork, every multiprocessing context and pool
    named "spawn", and Dask's LocalCluster started under the spawn start method (its
    default, unless a user's Dask config says otherwise)."""
    import re
    from pathlib import Path

    import shaderlab

    root = Path(shaderlab.__file__).parent
    starts = re.compile(r"os\.fork\(|get_context\(|\bPool\(|ProcessPoolExecutor\(|LocalCluster\(|set_start_method\(")
    found = []
    for path in sorted(root.rglob("*.py")):
        text = path.read_text()
        for match in starts.finditer(text):
            line = text[text.rfind("\n", 0, match.start()) + 1 : text.find("\n", match.start())]
            if line.lstrip().startswith(("#", '"', "'")) or "`" in line:
                continue  # prose
            found.append((path.relative_to(root).as_posix(), line.strip()))
            spawn = "LocalCluster(" not in line or "multiprocessing-method" in text
            assert "os.fork(" not in line and spawn and ('"spawn"' in line or "LocalCluster(" in line), (path, line)
    assert ("batch/run.py", 'context = multiprocessing.get_context("spawn")') in found  # the scan sees them
