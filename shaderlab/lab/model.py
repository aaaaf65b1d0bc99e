"""The shader lab's records: what an exercise is made of.

An `Exercise` is one GLSL file a student completes. It replaces one or more of the
project's programs (`gl.Renderer(programs={key: path})`) and is graded on `LabScene`s:
several cameras and lights, public ones that the student sees and hidden ones that staff
add. Each scene is rendered in a few `View`s (the full image; only the ambient light; the
mip level the program chose, written as a colour; ...), on the GPU with the student's
program and by the reference, which computes the same quantity from a `render.Surface`.
`Stage`s compare one view each (coverage, depth, each lighting term, texture level,
shadow mask, colour), and `Mistake`s are the typical errors the reference can reproduce:
when a stage fails and the student's image matches a mistake's image, its hint is given.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from shaderlab.gl.programs import SHADER_DIR
from shaderlab.registry import Registry
from shaderlab.scene import RenderOptions, Scene


class LabError(RuntimeError):
    """An exercise, scene file or submission that cannot be graded (not the student's score)."""


LAB_DIR = SHADER_DIR / "lab"
"""shaderlab/shaders/lab: one folder per exercise, the starter and its instructions."""


@dataclass(frozen=True)
class LabScene:
    """One scene an exercise is graded on. `name` says what it shows (students see it);
    parameters: what else the exercise's checks need for this scene (the level of detail
    at which the mipmap exercise checks the filter alone)."""

    name: str
    scene: Scene
    options: RenderOptions
    hidden: bool = False
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class View:
    """One render of the student's program, and the reference's values for it.

    expected(ctx) -> (N, channels) values in [0, 1] at the reference's visible pixels, in
    the order of ctx.surface (a `grading.ViewContext`); scene(scene) -> the scene this view
    renders (on both sides), e.g. with only the ambient term; shading: the mode (the key
    of the replaced program) drawn, default the exercise's first; defines: added to the
    student's program, e.g. {"LAB_SHOW_LOD": 1}, where the file writes an intermediate
    quantity into frag_color; channels: 3 (RGB) or 1 (a scalar in frag_color.r);
    excused(ctx) -> (N,) bool: pixels where a legal rounding difference may flip the answer;
    answers: the grader-owned uniforms (the exercise's uniforms() named lab_*) this view's
    given code needs. In every other view the grader binds them as zeros, so a program
    cannot read the grader's answer where it is the student's to compute."""

    name: str
    expected: Callable
    scene: Callable | None = None
    shading: str | None = None
    defines: dict = field(default_factory=dict)
    channels: int = 3
    excused: Callable | None = None
    answers: tuple = ()


COVERAGE, DEPTH, VALUES = "coverage", "depth", "values"
PASS, FAIL, SKIPPED = "pass", "fail", "skipped"  # what a stage of a graded file came to


@dataclass(frozen=True)
class Stage:
    """One comparison, with its share of a scene's points.

    check: COVERAGE (the triangle id at every pixel: what was drawn where), DEPTH (24-bit
    window depth, in units of 2^-24, where both drew the same triangle) or VALUES (a
    view's values, in unorm8 units, where both drew the same triangle). tolerance: in
    those units; unit: the value of one unit in words' terms (1/255 for a colour, 16/255
    of a mip level for the level view), with unit_name for messages. what: one line on
    what the stage checks; hint: what to look at when it fails and no known mistake
    explains the difference."""

    name: str
    weight: float
    check: str
    view: str | None = None  # the view it reads; None: the exercise's first
    tolerance: float = 0
    unit: float = 1 / 255
    unit_name: str = ""
    what: str = ""
    hint: str = ""

    def amount(self, units: float) -> str:
        """A difference in this stage's units, in words: "0.13 levels", "12/255"."""
        if self.unit_name:
            return f"{units * self.unit:.3g} {self.unit_name}"
        if self.check == DEPTH:
            return f"{units:.0f}/2^24"
        return f"{units:.0f}/255"


@dataclass(frozen=True)
class Mistake:
    """A typical error the reference can reproduce, and what to do about it.

    shade(ctx) -> the (N, channels) values a program with this mistake gives in the view
    of ctx (ctx.view), or None where the mistake changes nothing in that view;
    ids(case, view) / depth(case, view) -> the (H, W) triangle ids / depth units such a
    program gives in a view (vertex-stage mistakes), or None where it changes nothing. The mistake is diagnosed where the student's image matches
    this one on most of the pixels that fail."""

    name: str
    hint: str
    shade: Callable | None = None
    ids: Callable | None = None
    depth: Callable | None = None


@dataclass(frozen=True)
class Exercise:
    """One shader-lab exercise.

    programs: the keys of gl.Renderer(programs=...) the student's file replaces (shading
    modes); scenes() -> the public LabScenes; hidden(rng) -> hidden variations drawn with
    a staff seed; prepare(scene, options) -> a staff scene file made fit for the exercise
    (its shading mode, its textures); uniforms(ctx) -> uniforms the lab gives the
    student's program in a view (a grading.ViewContext) beyond the project's interface
    (the camera's parameters for the transform exercise)."""

    name: str
    title: str
    summary: str
    programs: tuple
    views: tuple
    stages: tuple
    mistakes: tuple
    scenes: Callable
    hidden: Callable
    prepare: Callable
    uniforms: Callable | None = None

    @property
    def folder(self) -> Path:
        return LAB_DIR / self.name

    @property
    def starter(self) -> Path:
        return self.folder / f"{self.name}.glsl"

    @property
    def instructions(self) -> Path:
        return self.folder / "README.md"

    def view(self, name: str | None) -> View:
        """The view of that name; None: the first (the exercise's main image)."""
        return self.views[0] if name is None else next(v for v in self.views if v.name == name)

    def stage_view(self, stage: Stage) -> View:
        return self.view(stage.view)

    def mistake(self, name: str) -> Mistake:
        for m in self.mistakes:
            if m.name == name:
                return m
        raise ValueError(
            f"exercise {self.name!r} has no mistake {name!r}; known: {', '.join(m.name for m in self.mistakes)}"
        )


EXERCISES: Registry[Exercise] = Registry("lab exercise")
