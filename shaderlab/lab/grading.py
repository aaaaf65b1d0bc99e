"""Grading a student's program against the reference, scene by scene and stage by stage.

    grader = Grader(EXERCISES["phong"])            # one GL context, reference results cached
    result = grader.grade("my_phong.glsl")          # a Result: score, per-scene stages, hints

For every scene the student's program renders each of the exercise's views through
gl.Renderer (so every driver check and program path of the renderer applies); the
reference rasterizes the scene once and computes each view's values from its
`render.Surface`. Each stage compares one view outside the reference's ambiguous pixels:
coverage (the triangle at every pixel), depth, then the values of a view (a lighting
term, the mip level, the shadow mask, the colour). When a stage fails, every typical
mistake of the exercise is rendered by the reference too, and a mistake whose image the
student's matches gets its hint.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import moderngl
import numpy as np

from shaderlab.conventions import to_unorm8
from shaderlab.gl.programs import ShaderError
from shaderlab.gl.render import Renderer
from shaderlab.lab.model import (
    COVERAGE,
    DEPTH,
    FAIL,
    PASS,
    SKIPPED,
    VALUES,
    Exercise,
    LabError,
    LabScene,
    Mistake,
    Stage,
    View,
)
from shaderlab.lab.submission import Staged, allowed_includes, read_submission
from shaderlab.reference import shading
from shaderlab.reference.pipeline import rasterize_scene, to_image
from shaderlab.reference.render import Surface
from shaderlab.reference.shadow import light_visibility, render_shadow_map

PIXEL_BUDGET = 0.002
"""A stage passes when at most this fraction of its compared pixels (and never more than
that, however few) is over the tolerance: the latitude another driver may need beyond the
reference's ambiguous pixels. On llvmpipe the solutions leave none."""

EXPLAINED = 0.8
"""A mistake explains a failing stage when the student's values match the mistake's on at
least this fraction of the pixels that fail."""

DRAWN_SCALE = 0.35
"""The heat map shows the reference's image at this brightness under the differences."""


class DriverProblem(LabError):
    """The GL driver cannot draw an exercise's scene even with shaderlab's own program, so
    a grade on it would blame the student for the driver."""


class LabRenderer(Renderer):
    """A gl.Renderer whose replaced programs are compiled with the lab's extra defines and
    given the lab's extra uniforms: how the lab asks a student's file for an intermediate
    quantity (`#if defined LAB_SHOW_LOD` writes the mip level as a colour) or hands it an
    input the project's programs do not have (the camera's parameters). The project's own
    programs are compiled as they always are."""

    def __init__(self, backend: str | None = None, device: int | None = None):
        super().__init__(backend, device)
        self.extra_defines: dict = {}
        self.extra_uniforms: dict = {}

    def use(self, programs: dict):
        """Replace these programs ({key: path}) from now on, compiling every file afresh."""
        with self._current():  # the renderer's lock, then its context
            self.programs.release()
        self.replacements = {key: str(path) for key, path in programs.items()}

    def program(self, key: str, defines: dict | None = None, primitive: str = "triangles"):
        if key not in self.replacements:
            return super().program(key, defines, primitive)
        program = super().program(key, {**(defines or {}), **self.extra_defines}, primitive)
        for name, value in self.extra_uniforms.items():
            if name in program:
                if isinstance(value, np.ndarray):
                    program[name].write(np.ascontiguousarray(value, np.float32))
                else:
                    program[name].value = value
        return program


# --- The reference side of one scene ---------------------------------------------------------------


class LabSurface(Surface):
    """A render.Surface whose shadow visibility is computed from shadow maps rendered once
    per scene (every view of a scene shares its geometry and lights)."""

    def __init__(self, scene, options, rasterized, ids, shadow_maps: dict):
        super().__init__(scene, options, rasterized, ids)
        self._shadow_maps = shadow_maps

    def shadow_map(self, k: int):
        key = (k, self.options.shadow_resolution)
        if key not in self._shadow_maps:
            self._shadow_maps[key] = render_shadow_map(self.scene, self.scene.lights[k], self.options)
        return self._shadow_maps[key]

    def visibility(self) -> np.ndarray | None:
        if not self.options.shadows:
            return None
        if "_visibility" not in self.__dict__:
            out = np.ones((len(self), len(self.scene.lights)))
            for k, light in enumerate(self.scene.lights):
                l, _ = shading.light_direction(self.lights, k, self.position)
                out[:, k] = light_visibility(
                    self.shadow_map(k), light, self.position, self.shading_normal, l, self.options
                )
            self.__dict__["_visibility"] = out
        return self.__dict__["_visibility"]


class ViewContext:
    """What a view's expected() and a mistake's shade() read: the view, its scene and
    options, and Surfaces of its visible pixels: `surface` under the driver's conventions
    profile (the arithmetic the GPU's samplers and fixed stages follow) and `exact` under
    the exact profile (float arithmetic, which is what a student's own GLSL does)."""

    def __init__(self, case: Case, view: View):
        self.case, self.view = case, view
        self.scene = view.scene(case.scene) if view.scene else case.scene
        self.options = case.view_options(view)

    def surface_for(self, scene, profile: str | None = None) -> LabSurface:
        options = self.options if profile is None else self.options.with_(profile=profile)
        r = self.case.rasterized(self.options)
        return LabSurface(scene, options, r, r.visible_triangle(), self.case.shadow_maps)

    @cached_property
    def surface(self) -> LabSurface:
        return self.surface_for(self.scene)

    @cached_property
    def exact(self) -> LabSurface:
        return self.surface_for(self.scene, "exact")

    def image(self, values: np.ndarray) -> np.ndarray:
        """(N, C) values at the visible pixels -> an (H, W, C) image, NaN elsewhere."""
        values = np.asarray(values, np.float64).reshape(len(self.surface), -1)
        return self.surface.per_pixel(values)


class Case:
    """One scene of an exercise under grading: the reference's rasterization, views and
    mistake images, computed on first use and kept for every submission graded."""

    def __init__(self, exercise: Exercise, lab_scene: LabScene, profile: str):
        self.exercise, self.lab_scene = exercise, lab_scene
        self.scene = lab_scene.scene
        self.options = lab_scene.options.with_(profile=profile)
        self.shadow_maps: dict = {}
        self._rasterized: dict = {}
        self._contexts: dict = {}
        self._kept_arrays: dict = {}

    @property
    def name(self) -> str:
        return self.lab_scene.name

    def view_options(self, view: View):
        return self.options.with_(shading=view.shading) if view.shading else self.options

    def view_scene(self, view: View):
        return self.context(view).scene

    def rasterized(self, options):
        key = (options.shading, options.width, options.height)
        if key not in self._rasterized:
            self._rasterized[key] = rasterize_scene(self.scene, options)
        return self._rasterized[key]

    def context(self, view: View) -> ViewContext:
        if view.name not in self._contexts:
            self._contexts[view.name] = ViewContext(self, view)
        return self._contexts[view.name]

    def _kept(self, key, make) -> np.ndarray:
        """The reference's array under `key`, made once and read-only from then on: it
        does not depend on the submission, so every file graded reuses it, and no code
        that holds it (a stage's pictures, the inspector, a caller of Result) can write into
        it and so change the verdict of the files graded after."""
        if key not in self._kept_arrays:
            value = make()
            if value is not None:
                value = np.asarray(value)
                value.flags.writeable = False
            self._kept_arrays[key] = value
        return self._kept_arrays[key]

    def reference_ids(self, view: View) -> np.ndarray:
        options = self.view_options(view)
        return self._kept(
            ("ids", view.name), lambda: to_image(self.rasterized(options).visible_triangle().astype(np.int64), options)
        )

    def reference_depth(self, view: View) -> np.ndarray:
        options = self.view_options(view)
        return self._kept(
            ("depth", view.name), lambda: to_image(self.rasterized(options).zbuffer.depth.astype(np.int64), options)
        )

    def ambiguous(self, view: View) -> np.ndarray:
        options = self.view_options(view)
        return self._kept(("ambiguous", view.name), lambda: to_image(self.rasterized(options).ambiguous, options))

    def expected(self, view: View):
        """(values (H, W, C) in [0, 1], NaN where not drawn; excused (H, W) bool)."""
        ctx = self.context(view)
        values = self._kept(("expected", view.name), lambda: ctx.image(view.expected(ctx)))

        def excused():
            if view.excused is None:
                return np.zeros(values.shape[:2], bool)
            return np.nan_to_num(ctx.image(view.excused(ctx).astype(float))[..., 0]) > 0

        return values, self._kept(("excused", view.name), excused)

    def expected_unorm8(self, view: View) -> np.ndarray:
        """The expected values as the framebuffer stores them (unorm8, 0 where not drawn)."""
        return self._kept(
            ("expected unorm8", view.name), lambda: to_unorm8(np.nan_to_num(self.expected(view)[0])).astype(np.int64)
        )

    def judged(self, view: View) -> np.ndarray:
        """(H, W): the pixels a values stage of `view` compares, before the student's ids
        are known: drawn by the reference, not ambiguous, not excused, expected finite."""

        def make():
            expected, excused = self.expected(view)
            clear = ~self.ambiguous(view)
            return (self.reference_ids(view) >= 0) & clear & ~excused & np.all(np.isfinite(expected), axis=2)

        return self._kept(("judged", view.name), make)

    def mistake_values(self, mistake: Mistake, view: View):
        """The (H, W, C) values a program with `mistake` gives in `view`, or None."""

        def make():
            values = mistake.shade(self.context(view)) if mistake.shade else None
            return None if values is None else self.context(view).image(values)

        return self._kept(("mistake", mistake.name, view.name), make)

    def mistake_unorm8(self, mistake: Mistake, view: View):
        """mistake_values as the framebuffer stores them, or None."""

        def make():
            values = self.mistake_values(mistake, view)
            return None if values is None else to_unorm8(np.nan_to_num(values)).astype(np.int64)

        return self._kept(("mistake unorm8", mistake.name, view.name), make)

    def mistake_geometry(self, mistake: Mistake, kind: str, view: View):
        """The (H, W) ids (kind COVERAGE) or depth units (DEPTH) a program with `mistake`
        gives in `view`, or None."""

        def make():
            make_it = mistake.ids if kind == COVERAGE else mistake.depth
            value = None if make_it is None else make_it(self, view)
            return None if value is None else np.asarray(value, np.int64)

        return self._kept(("mistake", mistake.name, kind, view.name), make)

    def prepare(self, exercise: Exercise):
        """Compute, one piece per step (a generator), every reference array that grading
        and diagnosing a file of `exercise` reads: what a grading process does while it
        waits for the next file, so that a student's first failing save does not wait for
        the mistakes' images."""
        self.expected(exercise.views[0])  # the picture beside every stage's
        yield
        for stage in exercise.stages:
            view = exercise.stage_view(stage)
            for make in (self.reference_ids, self.ambiguous, self.reference_depth):
                make(view)
                yield
            if stage.check == VALUES:
                self.expected_unorm8(view)
                self.judged(view)
                yield
            for mistake in exercise.mistakes:
                if stage.check == VALUES:
                    self.mistake_unorm8(mistake, view)
                else:
                    self.mistake_geometry(mistake, stage.check, view)
                yield


# --- Results -----------------------------------------------------------------------------------------


@dataclass
class StageResult:
    """One stage of one scene. compared: pixels compared; failing: over the tolerance;
    max_error in the stage's units; images: student / reference / heat map (H, W, 3)."""

    stage: Stage
    status: str
    points: float
    possible: float
    compared: int = 0
    failing: int = 0
    max_error: float = 0.0
    images: dict = field(default_factory=dict, repr=False)
    frame: object = field(default=None, repr=False)  # the student's Frame of the stage's view
    bad: np.ndarray | None = field(default=None, repr=False)  # (H, W): the pixels over the tolerance
    considered: np.ndarray | None = field(default=None, repr=False)  # (H, W): the pixels compared

    @property
    def passed(self) -> bool:
        return self.status == PASS

    def describe(self) -> str:
        s = self.stage
        if self.status == SKIPPED:
            return f"{s.name}: not graded, coverage failed first"
        if self.status == PASS:
            extra = f" (largest difference {s.amount(self.max_error)})" if s.check != COVERAGE and self.compared else ""
            return f"{s.name}: ok, {self.compared:,} pixels compared{extra}"
        share = 100 * self.failing / max(self.compared, 1)
        if s.check == COVERAGE:
            return (
                f"{s.name}: {self.failing:,} of {self.compared:,} pixels ({share:.1f}%) show another triangle, "
                f"or nothing, where the reference draws something else"
            )
        return (
            f"{s.name}: {self.failing:,} of {self.compared:,} pixels ({share:.1f}%) differ by more than "
            f"{s.amount(s.tolerance)}; the largest difference is {s.amount(self.max_error)}"
        )


@dataclass
class SceneResult:
    case: Case
    stages: list

    @property
    def name(self) -> str:
        return self.case.name

    @property
    def hidden(self) -> bool:
        return self.case.lab_scene.hidden

    @property
    def points(self) -> float:
        return sum(s.points for s in self.stages)

    @property
    def possible(self) -> float:
        return sum(s.possible for s in self.stages)


@dataclass
class Diagnosis:
    """A hint for the student: a known mistake (mistake set) that explains the failures
    listed, or a stage's own hint where no known mistake does."""

    hint: str
    stage: str
    mistake: str | None
    where: list  # scene names


@dataclass
class Result:
    exercise: Exercise
    path: Path
    scenes: list
    driver: str
    seconds: float = 0.0
    error: str | None = None  # the compile (or interface) error, with file and line
    diagnoses: list = field(default_factory=list)

    @property
    def possible(self) -> float:
        return sum(s.possible for s in self.scenes)

    @property
    def score(self) -> float:
        """Out of 100, rounded to 0.1."""
        if self.error or not self.possible:
            return 0.0
        return round(100.0 * sum(s.points for s in self.scenes) / self.possible, 1)

    @property
    def first_failure(self) -> tuple | None:
        """(stage name, SceneResult, StageResult) of the earliest failing stage, in the
        exercise's stage order, of the first scene where it fails; "compile" for an error."""
        return self.first_failure_in(self.scenes)

    def first_failure_in(self, scenes) -> tuple | None:
        """first_failure among these scenes only."""
        if self.error:
            return ("compile", None, None)
        for k, stage in enumerate(self.exercise.stages):
            for scene in scenes:
                if scene.stages[k].status == FAIL:
                    return (stage.name, scene, scene.stages[k])
        return None

    @property
    def mistakes(self) -> list:
        """Names of the diagnosed mistakes."""
        return [d.mistake for d in self.diagnoses if d.mistake]

    def _repr_html_(self) -> str:
        """In a notebook, the feedback `lab check --html` writes, its pictures inline."""
        from shaderlab.lab.feedback import notebook_html  # feedback imports this module

        return notebook_html(self)


# --- Grading -----------------------------------------------------------------------------------------


GRADER_OWNED = "lab_"
"""Uniforms named lab_* hold the grader's own answers (its matrices, its lambda)."""


def view_uniforms(exercise: Exercise, ctx) -> dict:
    """The exercise's uniforms for a view, the grader-owned ones it does not need zeroed."""
    out = exercise.uniforms(ctx) if exercise.uniforms else {}
    return {
        name: value if not name.startswith(GRADER_OWNED) or name in ctx.view.answers else np.zeros_like(value)
        for name, value in out.items()
    }


def _budget(compared: int) -> int:
    return int(PIXEL_BUDGET * compared)


def _student_values(frame, channels: int) -> np.ndarray:
    return frame.color[..., :channels].astype(np.int64)


class Grader:
    """Grades submissions of one exercise. The GL context (a LabRenderer) and every
    reference result are made once and reused for each file graded."""

    def __init__(
        self,
        exercise: Exercise,
        scenes: list | None = None,
        backend: str | None = None,
        renderer: LabRenderer | None = None,
    ):
        self.exercise = exercise
        self.renderer = renderer or LabRenderer(backend)
        self._own_renderer = renderer is None
        self.profile = self.renderer.profile
        self.cases = [Case(exercise, s, self.profile) for s in (scenes if scenes is not None else exercise.scenes())]
        self._builtin_ok: dict = {}
        self._starter: Result | None = None
        self._includes = allowed_includes(exercise.starter)

    @property
    def driver(self) -> str:
        info = self.renderer.info
        return f"{info.renderer} ({info.backend})"

    def release(self):
        if self._own_renderer:
            self.renderer.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def prepare(self):
        """Compute the reference's arrays for every scene ahead of need, one piece per step
        (a generator: a grading process steps it while no file waits). They do not depend
        on the submission; a file graded later reads them instead of computing them."""
        for case in self.cases:
            yield from case.prepare(self.exercise)

    # the student's side
    def render_views(self, case: Case) -> dict:
        frames = {}
        for view in self.exercise.views:
            ctx = case.context(view)
            self.renderer.extra_defines = dict(view.defines)
            self.renderer.extra_uniforms = view_uniforms(self.exercise, ctx)
            frames[view.name] = self.renderer.render(ctx.scene, ctx.options)
        return frames

    def grade(self, path) -> Result:
        """Grade the GLSL file at `path` on every scene: the score, each stage of each
        scene, and the hints."""
        start = time.perf_counter()
        if self._starter is None:  # what the untouched starter gives: nothing to diagnose there
            self._starter = self.evaluate(self.exercise.starter)
        starter = Path(path).resolve() == self.exercise.starter.resolve()
        result = Result(**{**self._starter.__dict__, "diagnoses": []}) if starter else self.evaluate(path)
        if result.error:
            result.diagnoses = [Diagnosis(result.error, "compile", None, [])]
        else:
            self.check_driver(result)
            result.diagnoses = self.diagnose(result)
        result.seconds = time.perf_counter() - start
        return result

    def evaluate(self, path) -> Result:
        """Render the file's views and compare every stage (no hints yet). A file that
        cannot be graded at all (missing, a link, not text, an include outside the
        exercise's) raises SubmissionError; one that does not compile or link gets
        result.error."""
        path = Path(path)
        text = read_submission(path, self._includes)
        result = Result(self.exercise, path, [], self.driver)
        staged = Staged(path, text)
        self.renderer.use({key: staged.path for key in self.exercise.programs})
        try:
            frames = [self.render_views(case) for case in self.cases]
        except ShaderError as exc:
            result.error = staged.shown(str(exc))
            return result
        except (moderngl.Error, KeyError, ValueError, TypeError) as exc:
            result.error = staged.shown(
                f"{path}: the program compiled but could not be used: {exc}. Keep the interface "
                f"written at the top of the starter file (attribute locations, uniform types, "
                f"the outputs frag_color and frag_triangle_id)."
            )
            return result
        finally:
            staged.remove()
        for case, views in zip(self.cases, frames):
            result.scenes.append(SceneResult(case, self.compare_scene(case, views)))
        return result

    def compare_scene(self, case: Case, frames: dict) -> list:
        """Every stage of a scene, in order. A failed coverage stage leaves the later stages of
        its view ungraded, and of every view without a coverage stage of its own if it is
        the first view's: their pixels would be compared where the wrong thing was drawn."""
        ex = self.exercise
        own_coverage = {ex.stage_view(s).name for s in ex.stages if s.check == COVERAGE}
        out, uncovered = [], set()
        for stage in ex.stages:
            view = ex.stage_view(stage).name
            if view in uncovered:
                out.append(StageResult(stage, SKIPPED, 0.0, stage.weight))
                continue
            r = self.compare_stage(stage, case, frames[view])
            out.append(r)
            if stage.check == COVERAGE and not r.passed:
                uncovered.add(view)
                if view == ex.views[0].name:
                    uncovered |= {v.name for v in ex.views if v.name not in own_coverage}
        return out

    def compare_stage(self, stage: Stage, case: Case, frame) -> StageResult:
        view = self.exercise.stage_view(stage)
        ref_ids = case.reference_ids(view)
        clear = ~case.ambiguous(view)
        ids = frame.triangle_id.astype(np.int64)
        if stage.check == COVERAGE:
            considered = ((ref_ids >= 0) | (ids >= 0)) & clear
            error = (ids != ref_ids).astype(np.int64)
        else:
            considered = (ref_ids >= 0) & (ids == ref_ids) & clear
            if stage.check == DEPTH:
                error = np.abs(frame.depth_units.astype(np.int64) - case.reference_depth(view))
            else:
                considered &= case.judged(view)
                error = np.abs(_student_values(frame, view.channels) - case.expected_unorm8(view)).max(axis=2)
        tolerance = 0 if stage.check == COVERAGE else stage.tolerance
        bad = considered & (error > tolerance)
        compared, failing = int(considered.sum()), int(bad.sum())
        passed = compared > 0 and failing <= _budget(compared)
        result = StageResult(
            stage,
            PASS if passed else FAIL,
            stage.weight if passed else 0.0,
            stage.weight,
            compared,
            failing,
            float(error[considered].max(initial=0)),
        )
        result.images = self.stage_images(stage, case, view, frame, bad, considered, error)
        result.frame, result.bad, result.considered = frame, bad, considered
        return result

    def stage_images(self, stage, case, view, frame, bad, considered, error) -> dict:
        """student | reference | heat map, each (H, W, 3) uint8."""
        if stage.check == VALUES:
            expected, _ = case.expected(view)
            reference = to_unorm8(np.nan_to_num(expected))[..., :3]
            student = frame.color[..., : min(view.channels, 3)]
            if view.channels == 1:
                reference, student = (np.repeat(a, 3, axis=2) for a in (reference, student))
            background = ~np.all(np.isfinite(expected), axis=2)
            reference[background] = to_unorm8(case.options.background[:3])
        elif stage.check == DEPTH:
            ref = case.reference_depth(view)
            drawn = case.reference_ids(view) >= 0
            lo, hi = (ref[drawn].min(), ref[drawn].max()) if drawn.any() else (0, 1)

            def grey(d, mask):
                g = np.where(mask, 230 - 200 * (d - lo) / max(hi - lo, 1), 0)
                return np.repeat(np.clip(g, 0, 255).astype(np.uint8)[..., None], 3, axis=2)

            reference = grey(ref, drawn)
            student = grey(frame.depth_units.astype(np.int64), frame.triangle_id >= 0)
        else:
            base = self.exercise.views[0]
            expected, _ = case.expected(base)
            reference = to_unorm8(np.nan_to_num(expected))[..., :3]
            if expected.shape[2] == 1:
                reference = np.repeat(reference, 3, axis=2)
            student = frame.color[..., :3]
        not_compared = case.ambiguous(view) | (case.expected(view)[1] if stage.check == VALUES else False)
        heat = heat_map(
            reference, bad, considered, error, stage, not_compared, frame.triangle_id, case.reference_ids(view)
        )
        return {"student": np.ascontiguousarray(student), "reference": np.ascontiguousarray(reference), "heat": heat}

    def check_driver(self, result: Result):
        """Where coverage fails, draw the scene with the project's own programs: if they fail
        too, the driver is at fault and no grade is given."""
        for scene in result.scenes:
            coverage = next((s for s in scene.stages if s.stage.check == COVERAGE), None)
            if coverage is None or coverage.passed:
                continue
            case = scene.case
            if case.name not in self._builtin_ok:
                replacements = dict(self.renderer.replacements)
                self.renderer.use({})
                try:
                    view = self.exercise.views[0]
                    frame = self.renderer.render(case.view_scene(view), case.view_options(view))
                finally:
                    self.renderer.use(replacements)
                self._builtin_ok[case.name] = self.compare_stage(coverage.stage, case, frame).passed
            if not self._builtin_ok[case.name]:
                raise DriverProblem(
                    f"this GL driver ({self.driver}) does not draw scene {case.name!r} of exercise "
                    f"{self.exercise.name!r} as the reference does even with shaderlab's own "
                    f"{'/'.join(self.exercise.programs)} program, so grading on it would blame the student for the "
                    f"driver. Run `shaderlab doctor`, and grade on another driver (llvmpipe: unset GALLIUM_DRIVER)."
                )

    # --- Diagnosis ---------------------------------------------------------------------------------
    def mistake_match(self, mistake: Mistake, scene: SceneResult, k: int) -> MistakeMatch | None:
        """How a program with `mistake` would do in stage k of a scene, against the student's
        image; None where the mistake does not apply to the stage (or it was not graded)."""
        stage = self.exercise.stages[k]
        case, view = scene.case, self.exercise.stage_view(stage)
        result = scene.stages[k]
        if result.status == SKIPPED:
            return None
        frame = result.frame
        clear = ~case.ambiguous(view)
        ref_ids = case.reference_ids(view)
        if stage.check == VALUES:
            mistaken = case.mistake_unorm8(mistake, view)
            if mistaken is None:
                return None
            considered = case.judged(view)
            reference = case.expected_unorm8(view)
            student = _student_values(frame, view.channels)
            shows = considered & (np.abs(mistaken - reference).max(axis=2) > stage.tolerance)
            match = np.abs(student - mistaken).max(axis=2) <= stage.tolerance
            informative = considered
        else:
            mistaken = case.mistake_geometry(mistake, stage.check, view)
            if mistaken is None:
                return None
            ids = frame.triangle_id.astype(np.int64)
            if stage.check == COVERAGE:
                considered = ((ref_ids >= 0) | (mistaken >= 0)) & clear
                shows = considered & (mistaken != ref_ids)
                match = ids == mistaken
                informative = (ids >= 0) | (mistaken >= 0)  # where both draw nothing, nothing is told...
                if not informative.any():  # ...unless neither draws anything at all
                    informative = considered
            else:
                considered = (ref_ids >= 0) & clear
                shows = considered & (np.abs(mistaken - case.reference_depth(view)) > stage.tolerance)
                match = np.abs(frame.depth_units.astype(np.int64) - mistaken) <= stage.tolerance
                informative = considered
        return MistakeMatch(
            int(shows.sum()) > _budget(int(considered.sum())),
            shows & informative,
            match,
            (result.bad if result.bad is not None else np.zeros_like(match)) & informative,
        )

    def diagnose(self, result: Result) -> list:
        """Hints, most specific first. A known mistake explains a failing stage when the
        student's image matches the mistake's both where the student is wrong and where the
        mistake shows, in a scene the student has changed from the starter; it is ruled out
        if it would fail a stage the student passes, or if it shows in a failing stage where
        the student's image does not show it; and it gives way to a mistake that explains
        all its failures and more. A scene's first failing stage that no mistake explains
        gets the stage's own hint, which says what to do."""
        failures = [(i, k) for i, s in enumerate(result.scenes) for k, r in enumerate(s.stages) if r.status == FAIL]
        if not failures:
            return []
        started = {i for i in range(len(result.scenes)) if self._started(i, result)}
        explained = {}
        for mistake in self.exercise.mistakes:
            covers, unexplained = set(), False
            for i, k in failures:
                m = self.mistake_match(mistake, result.scenes[i], k)
                if m is not None and m.explains:
                    covers.add((i, k))
                elif m is not None and not m.present:
                    unexplained = True  # it would show here, and the student's image does not
            # a scene the student has not yet changed from the starter's cannot name a mistake
            if any(i in started for i, _ in covers) and not unexplained and not self._contradicted(mistake, result):
                explained[mistake.name] = covers
        kept = [
            name
            for name, covers in explained.items()
            if not any(covers < other for o, other in explained.items() if o != name)
        ]
        order = [m.name for m in self.exercise.mistakes]
        kept.sort(key=lambda name: (-len(explained[name]), order.index(name)))
        out = []
        for name in kept:
            covers = explained[name]
            first = min(k for _, k in covers)
            out.append(
                Diagnosis(
                    self.exercise.mistake(name).hint,
                    self.exercise.stages[first].name,
                    name,
                    [result.scenes[i].name for i in sorted({i for i, _ in covers})],
                )
            )
        covered = {f for name in kept for f in explained[name]}
        first_failing = {i: min(k for ii, k in failures if ii == i) for i, _ in failures}
        for k, stage in enumerate(self.exercise.stages):  # a stage's own hint where it fails first
            hints: dict = {}  # unless the image says more plainly what is wrong (symptom_hint)
            for i, kk in failures:
                if kk == k and (i, kk) not in covered and first_failing[i] == k:
                    hint = symptom_hint(result.scenes[i], k) or stage.hint
                    hints.setdefault(hint, []).append(result.scenes[i].name)
            out += [Diagnosis(hint, stage.name, None, where) for hint, where in hints.items()]
        return out

    def _contradicted(self, mistake: Mistake, result: Result) -> bool:
        """Whether the mistake would fail a stage the student passes."""
        for scene in result.scenes:
            for k, r in enumerate(scene.stages):
                if r.status == PASS:
                    m = self.mistake_match(mistake, scene, k)
                    if m is not None and m.would_fail:
                        return True
        return False

    def _started(self, i: int, result: Result) -> bool:
        """Whether the student's program shows anything else than the starter in scene i: a
        submission still giving the starter's images tells nothing about which mistake it
        will have."""
        starter = self._starter
        if starter is None or starter.error:
            return True
        for k, r in enumerate(result.scenes[i].stages):
            s = starter.scenes[i].stages[k]
            if r.frame is None or s.frame is None or r.status != s.status:
                return True
            if r.stage.check == VALUES:
                channels = self.exercise.stage_view(r.stage).channels
                error = np.abs(_student_values(r.frame, channels) - _student_values(s.frame, channels)).max(axis=2)
                if (error[r.considered] > r.stage.tolerance).any():
                    return True
            elif not np.array_equal(r.frame.triangle_id, s.frame.triangle_id):
                return True
        return False


NOTHING_DRAWN = (
    "Your program draws nothing at all in this scene: every fragment is discarded, or every vertex lands "
    "outside the view. Look for a `discard` (or a return before the outputs are written) that every fragment "
    "reaches, and keep the given code that writes gl_Position, frag_color and frag_triangle_id."
)
BLACK_WHERE_LIT = (
    "Your program writes black where the reference is lit: most often a NaN, which the framebuffer stores as 0. "
    "pow(x, p) with x < 0 is undefined in GLSL (write pow(max(x, 0.0), p)); so are normalize of a zero vector, "
    "0.0 / 0.0, sqrt and log2 of a negative number. Write the suspect value as the colour to find it."
)


LIT_ELSEWHERE = 0.05
"""Black on the failing pixels reads as a NaN only where at least this fraction of the
compared pixels is not black: an image black all over is a term not yet written."""


def symptom_hint(scene: SceneResult, k: int) -> str | None:
    """A hint read off the student's image where it says what is wrong more plainly than
    the stage's own hint would (which points at the stage's TODO): nothing drawn at all,
    or black (a NaN, as the framebuffer stores it) on most of the failing pixels of an image
    lit elsewhere."""
    r = scene.stages[k]
    if r.frame is None or r.bad is None or not r.bad.any():
        return None
    if r.stage.check == COVERAGE:
        return NOTHING_DRAWN if (r.frame.triangle_id < 0).all() else None
    if r.stage.check == VALUES:
        black = (r.frame.color[..., :3] == 0).all(axis=2)
        lit_elsewhere = (~black & r.considered).sum() >= LIT_ELSEWHERE * r.considered.sum()  # not an unwritten term
        return BLACK_WHERE_LIT if lit_elsewhere and (black & r.bad).sum() >= EXPLAINED * r.bad.sum() else None
    return None


@dataclass
class MistakeMatch:
    """A mistake against one stage: would_fail, whether a program with it fails the stage;
    shows, where its image differs from the reference's; match, where the student's image
    equals its; bad, where the student's differs from the reference's (the last three
    restricted to pixels that tell something: not where both drew nothing)."""

    would_fail: bool
    shows: np.ndarray
    match: np.ndarray
    bad: np.ndarray

    @property
    def present(self) -> bool:
        """Where the mistake shows, the student's image shows it too (whatever else is wrong)."""
        shows = int(self.shows.sum())
        return shows == 0 or (self.match & self.shows).sum() >= EXPLAINED * shows

    @property
    def explains(self) -> bool:
        bad, shows = int(self.bad.sum()), int(self.shows.sum())
        return (
            bad > 0
            and shows > 0
            and (self.match & self.bad).sum() >= EXPLAINED * bad
            and (self.match & self.shows).sum() >= EXPLAINED * shows
        )


def heat_map(reference, bad, considered, error, stage: Stage, ambiguous, student_ids, reference_ids) -> np.ndarray:
    """The reference image dimmed, with each pixel over the tolerance coloured by how far
    over it is (yellow just over, red at 255 units or ten times the tolerance), pixels
    where the student drew another triangle (or nothing) magenta, and the pixels that are
    not compared (`ambiguous`: an edge or a comparison within rounding) tinted blue."""
    heat = (reference.astype(np.float64) * DRAWN_SCALE).astype(np.uint8)
    heat[ambiguous] = np.maximum(heat[ambiguous], np.array((0, 50, 120), np.uint8))
    if stage.check == COVERAGE:
        heat[bad] = (255, 0, 255)
        return heat
    tol = max(stage.tolerance, 1)
    top = max(10 * tol, 255 if stage.check == VALUES else 1 << 16)
    t = np.clip(np.log(np.maximum(error, tol) / tol) / np.log(top / tol), 0, 1)
    ramp = np.stack([np.full_like(t, 255), 255 * (1 - t), np.zeros_like(t)], axis=-1).astype(np.uint8)
    heat[bad] = ramp[bad]
    wrong = (reference_ids >= 0) & (student_ids != reference_ids) & ~ambiguous
    heat[wrong] = (255, 0, 255)
    return heat
