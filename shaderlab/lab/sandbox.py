"""Grading in a child process: a submission may loop forever, allocate without end or
crash the driver, and the one who asked still gets a results.json that says so.

    with Worker(EXERCISES["phong"], Limits(seconds=60)) as worker:
        outcome = worker.check("phong.glsl", json="results.json")   # an Outcome, never raises for the file

The child is started with the spawn method (a fresh interpreter: no GL state of the
parent's is shared, see issue 23) and sets its own address-space limit
(resource.RLIMIT_AS) before it imports anything that allocates. It keeps one Grader (the GL
context and every reference result) warm for the next submission, so `lab grade` pays the
start once per folder; after a timeout or a crash it is replaced. The parent makes no GL
context, and writes results.json itself from what the child sends, or from why the child
did not answer.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any

from shaderlab.io.atomic import write_text
from shaderlab.lab.feedback import failure_results as failure
from shaderlab.lab.model import Exercise, LabError

SECONDS = 60.0
"""Default wall-clock limit of one check, start of the grader included: the slowest
exercise with hidden scenes takes about 3 s on a loaded 2-core machine."""

MEMORY_MB = 4096
"""Default address-space limit of the child, in MiB: four times the 0.96 GiB VmPeak
measured grading shadow and normalmap with hidden scenes on llvmpipe. 0: no limit
(a vendor driver may reserve far more address space than it uses)."""

GRADED, REFUSED, COMPILE, TIMEOUT, CRASHED, DRIVER = (
    "graded",
    "refused",
    "compile error",
    "timed out",
    "crashed",
    "driver",
)


@dataclass(frozen=True)
class Limits:
    seconds: float = SECONDS
    memory_mb: int = MEMORY_MB

    def __post_init__(self):
        if not self.seconds > 0:
            raise LabError(f"the time limit must be a positive number of seconds, got {self.seconds!r}")
        if self.memory_mb < 0:
            raise LabError(f"the memory limit must be a number of MiB >= 0 (0: none), got {self.memory_mb!r}")


@dataclass
class Outcome:
    """What one check came to: status (GRADED, REFUSED, COMPILE, TIMEOUT, CRASHED, DRIVER),
    the score, the text report (or the reason) and the results.json written."""

    status: str
    score: float
    text: str
    results: dict = field(repr=False, default_factory=dict)

    @property
    def graded(self) -> bool:
        return self.status in (GRADED, COMPILE)


def limit_memory(memory_mb: int):
    """Limit this process's address space to `memory_mb` MiB (0: no limit): the first thing
    a grading child does, before it imports anything that allocates. `lab check`'s child
    and the studio's both call it, so a huge array costs the same everywhere."""
    if memory_mb:
        import resource

        limit = memory_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def _serve(conn, exercise_name: str, seed, scene_files, backend, memory_mb: int):
    """The child: make the Grader, then grade what the parent sends until it sends None."""
    limit_memory(memory_mb)
    from shaderlab.lab import feedback
    from shaderlab.lab.grading import DriverProblem, Grader
    from shaderlab.lab.model import EXERCISES
    from shaderlab.lab.scenes import hidden_scenes
    from shaderlab.lab.submission import SubmissionError

    exercise = EXERCISES[exercise_name]
    try:
        grader = Grader(exercise, exercise.scenes() + hidden_scenes(exercise, seed, scene_files), backend=backend)
    except LabError as exc:
        conn.send(("setup", str(exc)))
        return
    except MemoryError:
        conn.send(("setup", f"the grader ran out of memory starting (limit {memory_mb} MiB): raise --memory"))
        return
    conn.send(("ready", grader.driver))
    while (job := conn.recv()) is not None:
        path, html, visibility = job
        try:
            result = grader.grade(path)
        except SubmissionError as exc:
            conn.send((REFUSED, str(exc)))
            continue
        except DriverProblem as exc:
            conn.send((DRIVER, str(exc)))
            continue
        except MemoryError:
            conn.send(
                (
                    CRASHED,
                    f"grading ran out of memory (the limit is {memory_mb} MiB): does the shader declare a huge array?",
                )
            )
            return
        if html:
            feedback.write_html(result, html)
        conn.send(
            (
                COMPILE if result.error else GRADED,
                (result.score, feedback.text_report(result), feedback.gradescope_results(result, visibility)),
            )
        )


class Worker:
    """One spawned child grading submissions of an exercise, under `limits`."""

    def __init__(self, exercise: Exercise, limits: Limits = Limits(), hidden_seed=None, scene_files=(), backend=None):
        self.exercise, self.limits = exercise, limits
        self._args = (exercise.name, hidden_seed, [str(p) for p in scene_files], backend, limits.memory_mb)
        self._process: BaseProcess | None = None
        # our end of the child's pipe: (path, html, visibility) or None (exit) out, (kind, detail) back
        self._conn: Connection[tuple[str, str | None, str] | None, tuple[str, Any]] | None = None
        self.driver = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self._process is not None:
            process, conn = self._running()
            try:
                conn.send(None)
            except OSError:
                pass
            process.join(2)
            self._stop()

    def _running(self) -> tuple[BaseProcess, Connection]:
        """The child and our end of its pipe, which the sandbox has from _start to _stop."""
        if self._process is None or self._conn is None:
            raise RuntimeError("the lab sandbox has no grader process running (a sandbox bug)")
        return self._process, self._conn

    def _stop(self):
        if self._process is not None:
            process, conn = self._running()
            if process.is_alive():
                process.kill()
            process.join()
            conn.close()
            self._process = self._conn = None

    def _start(self, deadline: float):
        context = multiprocessing.get_context("spawn")
        conn, child = context.Pipe()
        process = context.Process(target=_serve, args=(child, *self._args), daemon=True)
        try:
            process.start()
        except BaseException:  # not started: nothing for close() to join
            conn.close()
            raise
        finally:
            child.close()
        self._process, self._conn = process, conn
        kind, detail = self._receive(deadline)
        if kind == "setup":
            self._stop()
            raise LabError(detail)
        if kind != "ready":
            return kind, detail
        self.driver = detail
        return None

    def _receive(self, deadline: float):
        """The child's answer, or (TIMEOUT, None) past the deadline, or (CRASHED, exit
        status) when it ended without one."""
        process, conn = self._running()
        left = deadline - time.monotonic()
        try:
            answered = left > 0 and conn.poll(left)  # poll is true at end of file too
            if answered:
                return conn.recv()
        except (EOFError, OSError):
            answered = True
        if not answered:
            self._stop()
            return TIMEOUT, None
        process.join(1)
        code = process.exitcode
        self._stop()
        return CRASHED, code

    def check(self, path, json_path=None, html=None, hidden_visibility: str = "after_published") -> Outcome:
        """Grade the file at `path` within the limits; write results.json to `json_path`
        whatever happens. Raises LabError only where no submission could be graded at all
        (a staff scene file that is not fit), after writing the results.json."""
        deadline = time.monotonic() + self.limits.seconds
        try:
            if self._process is not None and not self._process.is_alive():
                # it ended while idle (killed from outside, or it stopped after the last
                # submission ran it out of memory): not this submission's doing, so start afresh
                self._stop()
            early = self._start(deadline) if self._process is None else None
        except LabError as exc:
            self._write(json_path, failure(self.exercise, f"the grader cannot grade this exercise: {exc}"))
            raise
        if early is None:
            try:
                self._running()[1].send((str(path), str(html) if html else None, hidden_visibility))
            except OSError:
                pass  # it died this instant: _receive reads the end of the pipe and reports it
            kind, detail = self._receive(deadline)
        else:
            kind, detail = early
        if kind in (GRADED, COMPILE):
            score, text, results = detail
            outcome = Outcome(kind, score, text, results)
        else:
            outcome = self._failed(kind, detail, path)
        self._write(json_path, outcome.results)
        return outcome

    def _failed(self, kind: str, detail, path) -> Outcome:
        if kind == TIMEOUT:
            reason = (
                f"{path}: grading stopped after {self.limits.seconds:g} s (the time limit): does the shader loop "
                f"forever, or run a very long loop per pixel? A solution takes well under a second."
            )
        elif kind == CRASHED:
            why = f" (exit status {detail})" if isinstance(detail, int) and detail >= 0 else ""
            if isinstance(detail, int) and detail < 0:
                why = f" (signal {-detail})"
            if isinstance(detail, str):
                reason = f"{path}: {detail}"
            else:
                reason = (
                    f"{path}: the grader's process ended while rendering this program{why}: the GL driver crashed "
                    f"or it ran past the memory limit ({self.limits.memory_mb} MiB). Look for a huge array or a "
                    f"loop writing out of bounds."
                )
        else:  # REFUSED, DRIVER: the child's own message
            reason = detail
        return Outcome(kind, 0.0, reason, failure(self.exercise, reason))

    @staticmethod
    def _write(json_path, results: dict):
        if json_path:
            write_text(json_path, json.dumps(results, indent=2) + "\n", parents=True)
