"""The child process that runs one course submission: standard library and numpy only.

Never import shaderlab here: the grader starts this file as a script (`python -I child.py`),
so the child holds nothing of the grader's (no reference, no expected values, no seed).
The parent writes one request to stdin: a length-prefixed .npz with a JSON manifest (the
submission's source and file name, the calls to make, the limits) and the argument
arrays. The child sets its limits, drops to an unprivileged user when started as root,
compiles the source, and answers function by function on the file descriptor the request names: each
answer a length-prefixed .npz of the return values (numbers only, loaded without pickle)
with a JSON manifest saying for each call whether it returned, raised, or returned
something that is not numbers.
"""

import io
import json
import linecache
import os
import resource
import signal
import struct
import sys
import traceback
import types

import numpy as np

PRELOADED = (
    "math",
    "cmath",
    "itertools",
    "functools",
    "collections",
    "heapq",
    "bisect",
    "fractions",
    "decimal",
    "dataclasses",
    "typing",
    "numpy.linalg",
)
"""What a submission may import besides numpy: loaded before the child drops privileges,
since the unprivileged user may not read the interpreter's own library."""

REFUSED = ("shaderlab",)


class RefuseImports:
    """A meta-path finder that refuses the grader's package, so that the reference twin
    (which holds every answer) cannot be imported to copy them."""

    def __init__(self):
        self.refused = []

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in REFUSED:
            self.refused.append(name)
            raise ImportError(f"import {name} is refused by the course grader: write the algorithm yourself")
        return None


def read_message(stream):
    size = struct.unpack("<Q", stream.read(8))[0]
    data = np.load(io.BytesIO(stream.read(size)), allow_pickle=False)
    manifest = json.loads(bytes(data["manifest"]).decode())
    return manifest, data


def write_message(fd, manifest, arrays):
    buffer = io.BytesIO()
    np.savez(buffer, manifest=np.frombuffer(json.dumps(manifest).encode(), np.uint8), **arrays)
    payload = buffer.getvalue()
    os.write(fd, struct.pack("<Q", len(payload)))
    view = memoryview(payload)
    while view:
        view = view[os.write(fd, view) :]


def limit(memory_bytes, cpu_seconds):
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds))
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))  # no file gets a byte; answers go through the pipe
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write then fails with an error, it does not kill


def drop_privileges():
    """As root (autograder containers), become nobody, so that staff files are unreadable."""
    if os.geteuid() != 0:
        return
    import pwd

    nobody = pwd.getpwnam("nobody")
    os.setgroups([])
    os.setgid(nobody.pw_gid)
    os.setuid(nobody.pw_uid)


def to_numbers(value):
    """A returned value as (kind, [arrays]): "none"; "tuple" for a tuple (Python's several
    return values), each part an array; else "array", anything numpy makes a numeric array of."""
    if value is None:
        return "none", []
    if isinstance(value, tuple):
        parts = [np.asarray(v) for v in value]
        if all(p.dtype.kind in "biuf" for p in parts):
            return "tuple", [np.array(p) for p in parts]
    else:
        try:
            array = np.asarray(value)
        except (ValueError, TypeError):
            array = np.asarray(None)
        if array.dtype.kind in "biuf":
            return "array", [np.array(array)]
    raise TypeError(f"returned a {type(value).__name__}, not numbers (an array, a number, a tuple of them or None)")


def call(function, args):
    try:
        kind, parts = to_numbers(function(*args))
        return {"status": "ok", "kind": kind, "count": len(parts)}, parts
    except MemoryError:
        return {"status": "error", "message": "MemoryError: the submission ran out of its memory limit"}, []
    except RecursionError:
        return {"status": "error", "message": "RecursionError: maximum recursion depth exceeded"}, []
    except NotImplementedError:
        return {"status": "error", "message": "not written yet (the starter's TODO: NotImplementedError)"}, []
    except BaseException as exc:  # the submission's own exceptions, SystemExit and all
        frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == SUBMISSION]
        where = f" (line {frames[-1].lineno}: {frames[-1].line})" if frames else ""
        return {"status": "error", "message": f"{type(exc).__name__}: {exc}{where}"}, []


SUBMISSION = "<submission>"


def main():
    global SUBMISSION
    request, data = read_message(sys.stdin.buffer)
    results = request["results_fd"]
    limit(request["memory_bytes"], request["cpu_seconds"])
    for name in PRELOADED:
        __import__(name)
    drop_privileges()
    # No new process or thread from here on (fork and clone fail with EAGAIN): a child the
    # submission starts in a new session would outlive the grader's kill of the group.
    # Limit 0, not a count, since the count is per user and includes the user's others.
    resource.setrlimit(resource.RLIMIT_NPROC, (0, 0))
    guard = RefuseImports()
    sys.meta_path.insert(0, guard)
    sys.stdout = sys.stderr  # prints go to the captured log, not into the answers
    SUBMISSION = request["filename"]
    linecache.cache[SUBMISSION] = (len(request["source"]), None, request["source"].splitlines(True), SUBMISSION)
    module = types.ModuleType("submission")
    module.__file__ = SUBMISSION
    sys.modules["submission"] = module  # dataclasses and pickle look their module up here
    namespace = module.__dict__
    try:
        exec(compile(request["source"], SUBMISSION, "exec"), namespace)
    except BaseException as exc:
        line = f" (line {exc.lineno})" if isinstance(exc, SyntaxError) else ""
        frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == SUBMISSION]
        line = line or (f" (line {frames[-1].lineno})" if frames else "")
        write_message(results, {"load_error": f"{type(exc).__name__}: {exc}{line}", "refused": guard.refused}, {})
        return
    for group in request["groups"]:
        function = namespace.get(group["function"])
        answers, arrays = [], {}
        for k, args in enumerate(group["calls"]):
            if not callable(function):
                answers.append({"status": "error", "message": f"the file defines no function {group['function']}"})
                continue
            values = [data[a["array"]].copy() if "array" in a else a["value"] for a in args]
            answer, parts = call(function, values)
            answers.append(answer)
            arrays.update({f"r{k}_{m}": p for m, p in enumerate(parts)})
        write_message(results, {"function": group["function"], "answers": answers, "refused": guard.refused}, arrays)


if __name__ == "__main__":
    main()
