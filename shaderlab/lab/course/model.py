"""The records of the course's Python exercises and their registry.

An Exercise is a starter file with TODO functions (exercises/NAME/starter.py) and its
instructions (exercises/NAME/README.md). Each TODO function is a Function: the grader
draws its cases (a class name and the arguments, as numpy arrays or plain numbers) from
a seed, the child process runs the student's function on the arguments alone, and only
then does the parent compute what the reference twin gives on them (`expect`) and judge
the student's answer against it (`judge`: None when right, else what is wrong). A
Mistake is a typical wrong answer, modelled in the parent the way the reference would
make it: where a failing answer equals the mistake's, its hint is shown.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shaderlab.registry import Registry

FOLDER = Path(__file__).with_name("exercises")
HIDDEN_CASES = 2
"""Hidden cases drawn per public random case, with the staff's seed."""


@dataclass(frozen=True)
class Case:
    """One call: the case class it belongs to (shown in the stage table, e.g. "steep"), the
    arguments the child gets, and what only the parent keeps to compute the expectation
    (`secret`, passed to expect and to the mistakes as a last argument when not None)."""

    kind: str
    args: tuple
    secret: object = None

    @property
    def parent_args(self) -> tuple:
        return self.args if self.secret is None else self.args + (self.secret,)


@dataclass(frozen=True)
class Mistake:
    """A typical mistake: its name, the hint that names it, and `answer(*args)`, the value
    a function with that mistake returns (computed in the parent)."""

    name: str
    hint: str
    answer: Callable


@dataclass(frozen=True)
class Function:
    """A TODO function: its name, its points, `cases(rng, hidden)` (the public ones when
    hidden is False, more of the same kinds drawn from the staff's seed when True),
    `expect(*args)` the reference's value and `judge(answer, expected, args)` -> None or
    the message, and the typical mistakes."""

    name: str
    points: float
    cases: Callable
    expect: Callable
    judge: Callable
    mistakes: tuple = ()


@dataclass(frozen=True)
class Exercise:
    name: str
    title: str
    summary: str
    functions: tuple
    time_limit: float = 20.0

    @property
    def folder(self) -> Path:
        return FOLDER / self.name

    @property
    def starter(self) -> Path:
        return self.folder / "starter.py"

    @property
    def instructions(self) -> Path:
        return self.folder / "README.md"

    def __post_init__(self):
        total = sum(f.points for f in self.functions)
        if abs(total - 100) > 1e-9:
            raise ValueError(f"course exercise {self.name}: its functions' points add up to {total}, not 100")


COURSE: Registry[Exercise] = Registry("course exercise")


# --- Judges shared by the exercises ----------------------------------------------------------------


def describe(value) -> str:
    if value is None:
        return "None"
    if isinstance(value, tuple):
        return "(" + ", ".join(describe(v) for v in value) + ")"
    a = np.asarray(value)
    return f"{a.dtype.kind}{'' if a.ndim == 0 else ''} array of shape {a.shape}" if a.size > 6 else repr(a.tolist())


def shape_problem(answer, expected) -> str | None:
    """A message when `answer` is not an array of expected's shape (None when it is)."""
    if not isinstance(answer, np.ndarray):
        return f"expected an array of shape {np.shape(expected)}, got {describe(answer)}"
    if answer.shape != np.shape(expected):
        return f"expected shape {np.shape(expected)}, got {answer.shape}"
    return None


def exact(answer, expected, args) -> str | None:
    """Equal, value for value (integers, booleans, pixel lists in order)."""
    expected = np.asarray(expected)
    problem = shape_problem(answer, expected)
    if problem:
        return problem
    if answer.dtype.kind not in "biu" and expected.dtype.kind in "biu":
        if not np.array_equal(answer, np.round(answer)):
            return "expected integers"
    wrong = answer != expected
    if wrong.any():
        k = np.argwhere(wrong)[0]
        return f"{int(wrong.sum())} of {wrong.size} values differ; first at {tuple(int(i) for i in k)}: {answer[tuple(k)].item()!r}, expected {expected[tuple(k)].item()!r}"  # noqa: E501
    return None


def close(rtol: float, atol: float):
    """A judge: equal within |a − e| <= atol + rtol·|e| (floating-point results, where the
    order of operations may legally differ)."""

    def judge(answer, expected, args) -> str | None:
        expected = np.asarray(expected, np.float64)
        problem = shape_problem(answer, expected)
        if problem:
            return problem
        a = answer.astype(np.float64)
        with np.errstate(invalid="ignore"):  # equal infinities (log2 0) are equal; NaN never is
            bad = ~((a == expected) | (np.abs(a - expected) <= atol + rtol * np.abs(expected)))
        if bad.any():
            k = tuple(int(i) for i in np.argwhere(bad)[0])
            return f"{int(bad.sum())} of {bad.size} values differ by more than {atol:g} + {rtol:g}·|expected|; first at {k}: {a[k].item()!r}, expected {expected[k].item()!r}"  # noqa: E501
        return None

    return judge


def pixel_set(answer, expected, args, ignore=()) -> str | None:
    """The same set of (x, y) pixels in any order, an (N, 2) integer array; pixels in
    `ignore` (where the rule is a knife edge) are not judged."""
    if answer is None or not isinstance(answer, np.ndarray) or (answer.size and answer.ndim != 2):
        return f"expected an (N, 2) array of pixels, got {describe(answer)}"
    if answer.size and answer.shape[1] != 2:
        return f"expected an (N, 2) array of pixels, got shape {answer.shape}"
    got = {tuple(int(v) for v in p) for p in answer.reshape(-1, 2)}
    want = {tuple(int(v) for v in p) for p in np.asarray(expected).reshape(-1, 2)}
    skip = set(ignore)
    extra, missing = sorted(got - want - skip), sorted(want - got - skip)
    if len(got) != len(answer.reshape(-1, 2)):
        return "some pixels are listed twice"
    if extra or missing:
        return f"{len(missing)} pixels missing (first {missing[:3]}), {len(extra)} extra (first {extra[:3]})"
    return None


@dataclass
class Judged:
    """One case's verdict; `returned` is False where the function raised or ran out of time
    (its answer is then not a value, where None can be one)."""

    kind: str
    passed: bool
    message: str = ""
    answer: object = field(default=None, repr=False)
    returned: bool = True
