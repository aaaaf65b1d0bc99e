"""Interrupts (issue 23, item 6): Ctrl-C ends every command with one line, "shaderlab:
interrupted", and status 130, leaving no partial file; batch workers print nothing, and
exit quietly when their parent is gone. Before: a KeyboardInterrupt traceback from the
command (and one from each worker), and an orphaned worker's ConnectionResetError.

Each command runs in its own session, and SIGINT goes to the whole process group, as a
terminal's Ctrl-C does."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from shaderlab.data import BUNNY

COMMAND = [sys.executable, "-m", "shaderlab.cli.main"]
WAIT = 120.0
"""Seconds a command is given to reach the point where the test interrupts it, and to end."""


def start(args, cwd):
    return subprocess.Popen(
        COMMAND + args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def wait_for(condition, process):
    deadline = time.monotonic() + WAIT
    while not condition():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the command did not get there"
        time.sleep(0.01)


def group_gone(pgid: int, seconds: float = 10.0) -> bool:
    """Whether every process of the group has ended within `seconds` (multiprocessing's
    resource tracker ends a moment after the process that started it)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def journal_lines(directory) -> int:
    path = directory / "manifest.journal"
    return path.read_text().count("\n") if path.exists() else 0


def batch_job(tmp_path, views: int = 400):
    (tmp_path / "bunny.obj").write_bytes(BUNNY.read_bytes())
    (tmp_path / "job.toml").write_text(
        f'outputs = ["color"]\n[render]\nwidth = 48\nheight = 48\n'
        f'[[turntable]]\nname = "spin"\nscene = "bunny.obj"\nviews = {views}\n'
    )
    return ["batch", "job.toml", "-o", "out", "--no-progress"]


def no_partials(directory):
    return not [n for n in os.listdir(directory) if n.endswith(".partial")]


def test_ctrl_c_stops_a_batch_job_with_one_line_and_status_130(tmp_path):
    process = start(batch_job(tmp_path) + ["--workers", "2"], tmp_path)
    wait_for(lambda: journal_lines(tmp_path / "out") >= 5, process)
    os.killpg(process.pid, signal.SIGINT)
    out, err = process.communicate(timeout=WAIT)
    assert process.returncode == 130 and err.splitlines() == ["shaderlab: interrupted"], err
    assert not out  # communicate() returned: the workers, which share its pipes, are gone too
    assert group_gone(process.pid), "a worker outlived the interrupted job"
    assert no_partials(tmp_path / "out")
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["done"] >= 5 and manifest["unrendered"] == 400 - manifest["done"] - manifest["failed"]
    again = subprocess.run(COMMAND + batch_job(tmp_path, views=400), cwd=tmp_path, capture_output=True, text=True)
    assert again.returncode == 0 and f"400 items: {manifest['done']} already done" in again.stdout


def test_ctrl_c_stops_a_render_with_one_line_and_no_file(tmp_path):
    """A reference render of 4096² takes over a minute here; it is interrupted once the
    command has started working (its first line is printed only at the end, so: after 3 s)."""
    process = start(["render", "demo", "--backend", "reference", "--size", "4096x4096", "-o", "x.png"], tmp_path)
    time.sleep(3)
    assert process.poll() is None, process.communicate()
    os.killpg(process.pid, signal.SIGINT)
    out, err = process.communicate(timeout=WAIT)
    assert process.returncode == 130 and err.splitlines() == ["shaderlab: interrupted"], err
    assert not out and os.listdir(tmp_path) == []


def test_an_orphaned_worker_exits_quietly(tmp_path):
    """The parent is SIGKILLed mid-job: its worker finds the pipe closed (when it sends its
    next result or waits for its next task) and exits without a word."""
    process = start(batch_job(tmp_path) + ["--workers", "1"], tmp_path)
    wait_for(lambda: journal_lines(tmp_path / "out") >= 3, process)
    os.kill(process.pid, signal.SIGKILL)
    out, err = process.communicate(timeout=WAIT)  # returns once the worker, which shares the pipes, exits
    assert group_gone(process.pid), "the orphaned worker is still running"
    assert err == "" and out == "", err
