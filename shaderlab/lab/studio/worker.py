"""The studio's grading process: `lab check`'s Grader in a spawned child, so that a
student's program that loops, or crashes the driver, costs a restart and never the server.

    worker = Worker("phong", seconds=60)
    snapshot = worker.grade("phong.glsl", orbits={})          # a Snapshot, never raises for the file
    views = worker.orbit("phong.glsl", {1: (30.0, -10.0)})    # {scene index: SceneView}

The child keeps one Grader (the GL context and every reference result) for the next save,
and one more per orbited camera (the same renderer: one context). It sends back plain data
only: the score, the stage table and hints as `lab check` prints them, and per scene the
pictures as PNG bytes and the per-pixel values both sides hold, for the page's inspector.
"""

from __future__ import annotations

import multiprocessing
import re
import threading
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from shaderlab.lab.sandbox import MEMORY_MB, SECONDS, limit_memory  # lab check's limits, and the page says so

START_SECONDS = 120.0
"""How long the child may take to start: a fresh interpreter, a GL context and its probes
(about 3 s on llvmpipe on a loaded 2-core machine)."""

ORBIT_GRADERS = 8
"""Orbited cameras whose reference results the child keeps (least recently used go first)."""

GRADED, COMPILE, TIMEOUT, CRASHED, REFUSED = "graded", "compile error", "timed out", "crashed", "refused"


@dataclass
class SceneView:
    """One scene as the page shows it (at its own camera, or orbited by azimuth and
    elevation in degrees): the stage cells, each stage's pictures (PNG bytes: student,
    reference, heat), the stage to show first, and the per-pixel values of each view."""

    index: int
    name: str
    azimuth: float
    elevation: float
    cells: list
    pictures: dict = field(repr=False)
    focus: str = ""
    probes: dict = field(default_factory=dict, repr=False)
    size: tuple = (0, 0)  # (width, height)


@dataclass
class Snapshot:
    """What one grade of the student's file came to, as plain data."""

    status: str
    text: str  # `lab check`'s report, or why there is none
    score: float = 0.0
    error: str | None = None
    error_lines: list = field(default_factory=list)  # (line, message) in the student's file
    driver: str = ""
    seconds: float = 0.0
    stages: list = field(default_factory=list)  # [{"name", "what"}]
    hints: list = field(default_factory=list)  # [{"stage", "hint", "where": [scene index]}]
    first_failure: str = ""
    rows: list = field(default_factory=list)  # the stage table: [{"name", "cells"}], scenes (or functions) down
    scenes: list = field(default_factory=list)  # SceneView, at each scene's own camera
    orbited: dict = field(default_factory=dict)  # {index: SceneView} where the camera was turned


# --- In the child ----------------------------------------------------------------------------------


def error_lines(error: str, path: Path) -> list:
    """(line, message) of each compiler message that names the student's file, so that the
    editor can mark it: "phong.glsl:12(5): error: ..." -> (12, "column 5: error: ...")."""
    out = []
    for raw in error.splitlines():
        m = re.match(r"(?P<file>[^:\n]+):(?P<line>\d+)(?P<rest>.*)", raw.strip())
        if m and Path(m.group("file")).name == path.name:
            rest = re.sub(r"^\((\d+)\)", r"column \1", m.group("rest")).lstrip(": ")
            out.append((int(m.group("line")), rest))
    return out


def orbited_camera(camera, centre, azimuth: float, elevation: float):
    """The camera turned about `centre`: by `azimuth` degrees about its own up axis, then
    `elevation` degrees about its right axis (a trackball: no pole to get stuck at). The
    projection is kept; the view becomes view · (T(c) R T(-c))^-1."""
    from shaderlab import transforms
    from shaderlab.scene import Camera

    view = np.asarray(camera.view, np.float64)
    up, right = view[1, :3], view[0, :3]
    rotation = transforms.rotate(up, azimuth) @ transforms.rotate(right, -elevation)
    about = transforms.compose(transforms.translate(*centre), rotation, transforms.translate(*(-centre)))
    return Camera(view=view @ np.linalg.inv(about), projection=camera.projection)


def orbit_centre(scene) -> np.ndarray:
    """The point the camera turns about: on its line of sight, as far as the scene's centre."""
    view = np.asarray(scene.camera.view, np.float64)
    eye = np.linalg.inv(view)[:3, 3]
    forward = -view[2, :3]
    centre = np.asarray(scene.bounds, np.float64).mean(axis=0)
    return eye + forward * max(float(np.dot(centre - eye, forward)), 1e-3)


PNG_LEVEL = 1
"""zlib level of the pictures sent to the page: it is on this machine, and at PIL's default
(6) encoding them took half of a warm re-grade (phong: 54 pictures, 0.17 of 0.35 s)."""


def _png(image: np.ndarray) -> bytes:
    import io

    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image, np.uint8)).save(buffer, format="PNG", compress_level=PNG_LEVEL)
    return buffer.getvalue()


def _cell(r) -> dict:
    from shaderlab.lab.feedback import _cell as shown  # the table cell as `lab check` prints it

    return {"stage": r.stage.name, "status": r.status, "shown": shown(r), "text": r.describe()}


def _probes(exercise, scene_result) -> dict:
    """Per view the student's and the reference's values at every pixel: colour (the view's
    channels, unorm8), 24-bit depth, triangle id; and the pixels not compared."""
    from shaderlab.conventions import to_unorm8

    case = scene_result.case
    frames: dict = {}
    for r in scene_result.stages:
        if r.frame is not None:
            frames.setdefault(exercise.stage_view(r.stage).name, r.frame)
    out = {}
    for view in exercise.views:
        if view.name not in frames and not any(exercise.stage_view(s).name == view.name for s in exercise.stages):
            continue
        expected, excused = case.expected(view)
        frame = frames.get(view.name)
        out[view.name] = {
            "channels": view.channels,
            "reference": {
                "value": to_unorm8(np.nan_to_num(expected)).astype(np.uint8),
                "drawn": np.all(np.isfinite(expected), axis=2),
                "depth": case.reference_depth(view).astype(np.int32),  # 24-bit units
                "id": case.reference_ids(view).astype(np.int32),
            },
            "student": None
            if frame is None
            else {
                "value": frame.color[..., : view.channels].astype(np.uint8),
                "depth": frame.depth_units.astype(np.int32),
                "id": frame.triangle_id.astype(np.int32),
            },
            "ambiguous": case.ambiguous(view) | excused,
        }
    return out


def scene_view(exercise, index: int, scene_result, azimuth: float = 0.0, elevation: float = 0.0) -> SceneView:
    from shaderlab.lab.grading import FAIL

    stages = scene_result.stages
    failing = [r for r in stages if r.status == FAIL]
    options = scene_result.case.options
    return SceneView(
        index=index,
        name=scene_result.name,
        azimuth=azimuth,
        elevation=elevation,
        cells=[_cell(r) for r in stages],
        pictures={r.stage.name: {k: _png(v) for k, v in r.images.items()} for r in stages if r.images},
        focus=(failing or [s for s in stages if s.images] or stages)[-1 if not failing else 0].stage.name,
        probes=_probes(exercise, scene_result),
        size=(options.width, options.height),
    )


def snapshot(result) -> Snapshot:
    from shaderlab.lab.feedback import first_failure_text, text_report

    number = {s.name: k for k, s in enumerate(result.scenes)}
    ex = result.exercise
    return Snapshot(
        status=COMPILE if result.error else GRADED,
        text=text_report(result),
        score=result.score,
        error=result.error,
        error_lines=error_lines(result.error, Path(result.path)) if result.error else [],
        driver=result.driver,
        seconds=result.seconds,
        stages=[{"name": s.name, "what": s.what} for s in ex.stages],
        hints=[{"stage": d.stage, "hint": d.hint, "where": [number[w] for w in d.where]} for d in result.diagnoses],
        first_failure=first_failure_text(result),
        rows=[{"name": s.name, "cells": [_cell(r) for r in s.stages]} for s in result.scenes],
        scenes=[scene_view(ex, k, s) for k, s in enumerate(result.scenes)],
    )


def picture_view(picture) -> SceneView | None:
    """The course's picture stage (lab.course.pictures) as one scene of the page: the
    student's picture against the reference's, and against the GPU's where it draws the
    same scene. None where the student's functions drew nothing (the table says why). No
    probes: the pictures are id images of the student's answers, not a renderer's outputs."""
    from shaderlab.lab.course.pictures import difference, rgb

    if picture is None or picture.student is None:
        return None
    pixels = picture.reference.shape[0] * picture.reference.shape[1]
    pairs = [("picture", picture.reference, picture.differ, "the reference's", None)]
    if picture.gpu is not None:
        pairs.append(("vs the GPU", picture.gpu, picture.differ_gpu, "the GPU's (shaderlab.gl)", picture.ambiguous))
    cells, pictures = [], {}
    for stage, other, differ, whose, excused in pairs:
        text = f"{differ} of {pixels} pixels differ from {whose}"
        cells.append(
            {"stage": stage, "status": "pass" if not differ else "fail", "shown": f"{differ} px", "text": text}
        )
        heat = difference(picture.student, other)
        if excused is not None:  # where the driver's rules may legally differ: not red, as not counted
            heat[excused[::-1] & (heat == (255, 40, 40)).all(axis=2)] = (120, 120, 120)
        images = {"student": rgb(picture.student), "reference": rgb(other), "heat": heat}
        pictures[stage] = {k: _png(v) for k, v in images.items()}
    failing = [c["stage"] for c in cells if c["status"] == "fail"]
    return SceneView(
        index=0,
        name=picture.title,
        azimuth=0.0,
        elevation=0.0,
        cells=cells,
        pictures=pictures,
        focus=(failing or ["picture"])[0],
        size=(picture.reference.shape[1], picture.reference.shape[0]),
    )


def course_snapshot(result) -> Snapshot:
    """A Python exercise's result (lab.course): functions down, case classes across, and
    where the exercise has one, the picture its functions draw (picture_view). An error's
    lines are the traceback's in the student's file."""
    path = Path(result.path)
    kinds = list(dict.fromkeys(c.kind for f in result.functions for c in f.cases))
    rows = []
    for f in result.functions:
        counts = f.by_kind()
        cells = []
        for k in kinds:
            ok, total = counts.get(k, (0, 0))
            status = "skipped" if not total else ("pass" if ok == total else "fail")
            cells.append({"stage": k, "status": status, "shown": f"{ok}/{total}" if total else "--", "text": ""})
        rows.append({"name": f"{f.name} ({f.score:.1f}/{f.points:g})", "cells": cells})
    failing = [(f, c) for f in result.functions for c in f.cases if not c.passed]
    name = re.escape(path.name)  # a traceback's 'File ".../lines.py", line 12' or a SyntaxError's '(lines.py, line 12)'
    pattern = rf'File "[^"]*{name}", line (\d+)|\({name}, line (\d+)\)'
    lines = [(int(m.group(1) or m.group(2)), "") for m in re.finditer(pattern, result.error or "")]
    return Snapshot(
        status=COMPILE if result.error else GRADED,
        text=result.text(),
        score=result.score,
        error=result.error,
        error_lines=lines or error_lines(result.error or "", path),
        driver="Python",
        seconds=result.seconds,
        stages=[{"name": k, "what": f"the {k} cases"} for k in kinds],
        hints=[{"stage": f.name, "hint": h, "where": []} for f in result.functions for h in f.hints],
        first_failure=(
            f"First failing: {failing[0][0].name}, a {failing[0][1].kind} case: {failing[0][1].message}"
            if failing
            else ("" if result.error else "Every case of every function matches the reference.")
        ),
        rows=rows,
        scenes=[v for v in [picture_view(result.picture)] if v is not None],
    )


class CourseWorker:
    """A Python exercise's grader (lab.course.grade, which runs the file in a contained child
    process with its own time limit, and draws the exercise's picture), behind the Worker's
    interface."""

    def __init__(self, name: str, seconds: float | None = None):
        from shaderlab.lab.course import COURSE

        self.exercise, self.seconds, self.driver = COURSE[name], seconds, "Python"  # None: the exercise's own limit

    def grade(self, path, orbits: dict) -> Snapshot:
        from shaderlab.lab.course import grade

        try:
            return course_snapshot(grade(self.exercise, path, time_limit=self.seconds, picture=True))
        except OSError as exc:
            return Snapshot(status=REFUSED, text=f"{path}: {exc.strerror or exc}")

    def orbit(self, path, orbits: dict) -> tuple:
        return REFUSED, "a Python exercise has no camera to turn"

    def stop(self):
        pass


class _Child:
    """The child's state: the exercise's Grader on its public scenes, and graders of orbited
    cameras sharing its renderer."""

    def __init__(self, name: str, backend: str | None):
        from shaderlab.lab import EXERCISES, Grader

        self.exercise = EXERCISES[name]
        self.lab_scenes = self.exercise.scenes()
        self.grader = Grader(self.exercise, self.lab_scenes, backend=backend)
        self.orbits: OrderedDict = OrderedDict()

    def grade(self, path: str, orbits: dict) -> Snapshot:
        result = self.grader.grade(path)
        out = snapshot(result)
        if not result.error:
            out.orbited = self.orbit(path, orbits)
        return out

    def orbit(self, path: str, orbits: dict) -> dict:
        """{index: SceneView} of each scene at its orbited camera (evaluated: the stages and
        pictures; the hints are the whole grade's)."""
        from shaderlab.lab import Grader

        out = {}
        for index, (azimuth, elevation) in orbits.items():
            if not (azimuth or elevation):
                continue
            key = (index, round(azimuth, 3), round(elevation, 3))
            if key not in self.orbits:
                lab_scene = self.lab_scenes[index]
                scene = lab_scene.scene
                camera = orbited_camera(scene.camera, orbit_centre(scene), azimuth, elevation)
                turned = replace(lab_scene, scene=replace(scene, camera=camera))
                self.orbits[key] = Grader(self.exercise, [turned], renderer=self.grader.renderer)
                while len(self.orbits) > ORBIT_GRADERS:
                    self.orbits.popitem(last=False)
            self.orbits.move_to_end(key)
            result = self.orbits[key].evaluate(path)
            if result.error:
                raise _Refused(result.error)
            out[index] = scene_view(self.exercise, index, result.scenes[0], azimuth, elevation)
        return out


class _Refused(Exception):
    pass


def _child_main(conn, name: str, backend: str | None, memory_mb: int = MEMORY_MB):
    limit_memory(memory_mb)
    from shaderlab.lab.grading import LabError

    try:
        child = _Child(name, backend)
    except MemoryError:
        conn.send(("failed", f"the grader ran out of memory starting (limit {memory_mb} MiB): raise --memory"))
        return
    except Exception as exc:  # no GL driver, an unknown exercise: the parent says so
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ready", child.grader.driver))
    steps, prepared = None, False  # after the first answer: the reference's arrays, while the student edits
    while True:
        while steps is not None and not conn.poll(0):
            try:
                if next(steps, "done") == "done":
                    steps = None
            except Exception:  # grading computes it again on demand, and reports what fails there
                steps = None
        try:
            request = conn.recv()
        except EOFError:
            return
        kind, *args = request
        try:
            conn.send(("ok", getattr(child, kind)(*args)))
        except (LabError, _Refused, OSError) as exc:
            conn.send(("refused", str(exc)))
        except MemoryError:  # what is left of the heap is not to be trusted: the next save starts afresh
            conn.send(
                (
                    "refused",
                    f"grading ran out of memory (the limit is {memory_mb} MiB): does the shader declare a huge array?",
                )
            )
            return
        except Exception as exc:  # the student's file must not end the process: say what happened
            conn.send(("refused", f"{type(exc).__name__}: {exc}"))
        if not prepared:
            steps, prepared = child.grader.prepare(), True


# --- In the server ---------------------------------------------------------------------------------


class Worker:
    """The parent's handle on the grading child: one request at a time, each with a time
    limit; a child that overruns it or dies is replaced at the next request."""

    def __init__(self, name: str, backend: str | None = None, seconds: float = SECONDS, memory_mb: int = MEMORY_MB):
        self.name, self.backend, self.seconds, self.memory_mb = name, backend, seconds, memory_mb
        self.driver = ""
        self._process = None
        self._conn = None
        self._lock = threading.Lock()

    def _start(self):
        ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no GL state shared
        parent, child = ctx.Pipe()
        self._process = ctx.Process(
            target=_child_main, args=(child, self.name, self.backend, self.memory_mb), daemon=True
        )
        self._process.start()
        child.close()
        self._conn = parent
        if not parent.poll(START_SECONDS):
            self.stop()
            raise RuntimeError(f"the grading process did not start within {START_SECONDS:g} s")
        kind, value = parent.recv()
        if kind != "ready":
            self.stop()
            raise RuntimeError(f"the grading process could not start: {value}")
        self.driver = value

    def stop(self):
        if self._process is not None:
            self._process.kill()
            self._process.join(5)
        if self._conn is not None:
            self._conn.close()
        self._process = self._conn = None

    def _ask(self, request) -> tuple:
        """(status, value): ("ok", the child's answer), or (TIMEOUT | CRASHED | REFUSED, why)."""
        with self._lock:
            if self._process is None or not self._process.is_alive():
                self.stop()
                self._start()
            conn = self._conn
            assert conn is not None  # _start() made it, or raised
            conn.send(request)
            if not conn.poll(self.seconds):
                self.stop()
                return TIMEOUT, (
                    f"the check took more than {self.seconds:g} s and was stopped (the limit of `lab check`): "
                    f"a loop that never ends? Save again when it is fixed."
                )
            try:
                kind, value = conn.recv()
            except (EOFError, OSError):
                code = self._process.exitcode if self._process else None
                self.stop()
                return CRASHED, (
                    f"the grading process ended (exit code {code}) while drawing your program: the GL driver "
                    f"crashed or it ran past the memory limit ({self.memory_mb} MiB). Look for a huge array or a "
                    f"loop writing out of bounds."
                )
            return ("ok", value) if kind == "ok" else (REFUSED, value)

    def grade(self, path, orbits: dict) -> Snapshot:
        status, value = self._ask(("grade", str(path), dict(orbits)))
        return value if status == "ok" else Snapshot(status=status, text=value)

    def orbit(self, path, orbits: dict) -> tuple:
        """(status, {index: SceneView} or why not)."""
        return self._ask(("orbit", str(path), dict(orbits)))
