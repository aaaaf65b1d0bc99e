"""Running a course submission: in a child process, with limits, answers as data only.

A submission is hostile input. It is never imported into the grader: `run` starts
child.py (standard library and numpy only) with `python -I`, an empty environment apart
from the thread counts, and an empty working folder, and sends it on stdin the source and
the calls' arguments, nothing else (not the seed, not the expected values, which the
parent computes only after the child has answered). The child limits its address space
(RLIMIT_AS), its CPU time and file sizes (0: it can write no file's contents), and drops
to `nobody` when started as root; the parent kills it when a function's answers do not
come within the wall-clock limit, and starts a fresh child for the functions left, so one
endless loop costs only its own function. The answers are .npz files loaded without
pickle: numbers, nothing executable.

Why not multiprocessing's spawn: a spawned child unpickles its target by importing the
grader's modules (and, with shaderlab.lab, the reference twin), so the answers would be
in the child's memory.
"""

from __future__ import annotations

import io
import json
import os
import selectors
import signal
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CHILD = Path(__file__).with_name("child.py")
TIME_LIMIT = 20.0
"""Seconds of wall clock a function's calls may take, all its cases together."""
MEMORY_LIMIT = 2 << 30
"""Bytes of address space the child may map (numpy itself needs about 100 MB)."""
LOG_LIMIT = 20_000
"""Characters of the submission's printed output kept for the report."""


@dataclass
class Answer:
    """One call's outcome: status "ok" with value (None, an array, or a tuple of arrays),
    or "error" / "timeout" / "crash" / "refused" with the message."""

    status: str
    value: object = None
    message: str = ""


@dataclass
class Run:
    """Every function's answers, in the order asked; what the submission printed; the
    error that kept the file from loading, if any; the imports it tried that were refused."""

    answers: dict = field(default_factory=dict)
    log: str = ""
    load_error: str | None = None
    refused: list = field(default_factory=list)


def _request(source: str, filename: str, groups: list, memory: int, cpu: int, results_fd: int) -> bytes:
    arrays: dict[str, np.ndarray] = {}  # travel beside the JSON manifest, which names them
    manifest_groups = []
    for function, calls in groups:
        encoded = []
        for args in calls:
            row = []
            for a in args:
                if isinstance(a, np.ndarray):
                    key = f"a{len(arrays)}"
                    arrays[key] = a
                    row.append({"array": key})
                else:
                    row.append({"value": a})
            encoded.append(row)
        manifest_groups.append({"function": function, "calls": encoded})
    manifest = {
        "source": source,
        "filename": filename,
        "groups": manifest_groups,
        "memory_bytes": int(memory),
        "cpu_seconds": int(cpu),
        "results_fd": results_fd,
    }
    buffer = io.BytesIO()
    # numpy's stub lets **kwds fill allow_pickle (a bool); these keys are manifest, a0, a1, ...
    np.savez(buffer, manifest=np.frombuffer(json.dumps(manifest).encode(), np.uint8), **arrays)  # type: ignore[arg-type]
    payload = buffer.getvalue()
    return struct.pack("<Q", len(payload)) + payload


def _decode(payload: bytes):
    data = np.load(io.BytesIO(payload), allow_pickle=False)
    manifest = json.loads(bytes(data["manifest"]).decode())
    return manifest, data


def _value(answer: dict, data, k: int):
    parts = [data[f"r{k}_{m}"] for m in range(answer["count"])]
    return {"none": None, "array": parts[0] if parts else None, "tuple": tuple(parts)}[answer["kind"]]


def _child_environment(folder: str) -> dict:
    # no PYTHON* variables (-I ignores them anyway), nothing of the grader's environment
    env = {"PATH": "/usr/bin:/bin", "HOME": folder, "LANG": "C.UTF-8"}
    env.update({k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")})
    return env


def run(path, groups: list, time_limit: float = TIME_LIMIT, memory_limit: int = MEMORY_LIMIT) -> Run:
    """Run the submission at `path` on `groups`, [(function name, [args tuple, ...]), ...]
    (arguments: numpy arrays or plain numbers), and return its answers."""
    source = Path(path).read_text(encoding="utf-8", errors="replace")
    result = Run()
    pending = list(groups)
    while pending:
        names = [g[0] for g in pending]
        finished, reason, log = _run_once(source, str(Path(path).resolve()), pending, time_limit, memory_limit, result)
        result.log = (result.log + log)[-LOG_LIMIT:]
        if result.load_error is not None:
            for name in names:
                result.answers.setdefault(
                    name, [Answer("error", message=result.load_error)] * len(_calls(groups, name))
                )
            break
        stuck = names[len(finished)] if len(finished) < len(names) else None
        if stuck is not None:  # the child hung or died in this function: it scores nothing
            result.answers[stuck] = [Answer(reason[0], message=reason[1])] * len(_calls(groups, stuck))
        pending = [g for g in pending if g[0] not in result.answers]
    return result


def _calls(groups, name):
    return next(c for n, c in groups if n == name)


def _run_once(source, filename, groups, time_limit, memory_limit, result):
    """One child for `groups` until it finishes or fails: returns (names answered,
    (status, message) of the failure, the log)."""
    cpu = int(time_limit * len(groups)) + 2
    read_fd, write_fd = os.pipe()
    request = _request(source, filename, groups, memory_limit, cpu, write_fd)
    with tempfile.TemporaryDirectory(prefix="shaderlab-course-") as folder:
        os.chmod(folder, 0o755)  # nobody may enter but not write; the owner's files stay out of reach
        child = subprocess.Popen(
            [sys.executable, "-I", str(CHILD)],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            pass_fds=(write_fd,),
            cwd=folder,
            env=_child_environment(folder),
            start_new_session=True,  # its own process group: killing it kills what it started
        )
        os.close(write_fd)
        finished, reason, log = [], ("crash", ""), []
        try:
            child.stdin.write(request)
            child.stdin.close()
        except BrokenPipeError:
            pass
        buffer, deadline = b"", time.monotonic() + time_limit
        selector = selectors.DefaultSelector()
        selector.register(read_fd, selectors.EVENT_READ)
        selector.register(child.stderr, selectors.EVENT_READ)
        open_streams = 2
        try:
            while open_streams and len(finished) < len(groups) and result.load_error is None:
                left = deadline - time.monotonic()
                if left <= 0:
                    reason = ("timeout", f"no answer within the {time_limit:g} s wall-clock limit (an endless loop?)")
                    break
                for key, _ in selector.select(left):
                    if key.fileobj is child.stderr:
                        chunk = os.read(child.stderr.fileno(), 65536)
                        if not chunk:
                            selector.unregister(child.stderr)
                            open_streams -= 1
                        log.append(chunk.decode("utf-8", "replace"))
                        continue
                    chunk = os.read(read_fd, 1 << 20)
                    if not chunk:
                        selector.unregister(read_fd)
                        open_streams -= 1
                        continue
                    buffer += chunk
                    while len(buffer) >= 8 and len(buffer) >= 8 + struct.unpack("<Q", buffer[:8])[0]:
                        size = struct.unpack("<Q", buffer[:8])[0]
                        manifest, data = _decode(buffer[8 : 8 + size])
                        buffer = buffer[8 + size :]
                        result.refused = sorted(set(result.refused) | set(manifest.get("refused", [])))
                        if "load_error" in manifest:
                            result.load_error = manifest["load_error"]
                            break
                        name = manifest["function"]
                        result.answers[name] = [
                            Answer("ok", _value(a, data, k))
                            if a["status"] == "ok"
                            else Answer("error", message=a["message"])
                            for k, a in enumerate(manifest["answers"])
                        ]
                        finished.append(name)
                        deadline = time.monotonic() + time_limit
            else:
                if len(finished) < len(groups) and result.load_error is None:
                    reason = ("crash", _death(child))
        finally:
            selector.close()
            os.close(read_fd)
            _kill(child)
    return finished, reason, "".join(log)


def _death(child) -> str:
    code = child.wait(timeout=5)
    if code < 0:
        name = signal.Signals(-code).name
        why = {"SIGXCPU": "it ran past its CPU-time limit", "SIGKILL": "it was killed (out of memory?)"}.get(name, "")
        return f"the submission's process died of {name}{': ' + why if why else ''}"
    return f"the submission's process exited with status {code} before answering (sys.exit or os._exit?)"


def _kill(child):
    if child.poll() is None:
        try:
            os.killpg(child.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    child.wait()
    if child.stderr:
        child.stderr.close()
