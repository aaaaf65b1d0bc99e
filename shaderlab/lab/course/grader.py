"""Grading a course submission: draw the cases, run the student's functions in the child,
judge in the parent, and say it as a stage table, a score and hints.

    result = grade(COURSE["lines"], "lines.py", hidden=1234)
    print(result.text())
    write_results(result, "results.json")     # Gradescope's format

The public cases come from each exercise's fixed seed, so a student sees the same ones
every run; `hidden` adds more of the same kinds drawn from the staff's seed, which stays
in this process. Scoring: a function's points times the fraction of its cases it passes,
summed, out of 100; a submission that tries to import shaderlab scores 0.
"""

from __future__ import annotations

import ast
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from shaderlab.io.atomic import write_text
from shaderlab.lab.course import sandbox
from shaderlab.lab.course.model import Case, Exercise, Judged

if TYPE_CHECKING:
    from shaderlab.lab.course.pictures import PictureResult

PUBLIC_SEED = 2024
"""The seed of the public cases: fixed, so that every check of a file gives the same table."""


@dataclass
class FunctionResult:
    name: str
    points: float
    cases: list
    hints: list = field(default_factory=list)

    @property
    def passed(self) -> int:
        return sum(c.passed for c in self.cases)

    @property
    def score(self) -> float:
        return self.points * self.passed / len(self.cases) if self.cases else 0.0

    def by_kind(self) -> dict[str, tuple[int, int]]:
        """{case kind: (cases passed, cases)}."""
        out: dict[str, tuple[int, int]] = {}
        for c in self.cases:
            ok, total = out.get(c.kind, (0, 0))
            out[c.kind] = (ok + c.passed, total + 1)
        return out


@dataclass
class CourseResult:
    exercise: Exercise
    path: str
    functions: list
    seconds: float
    error: str | None = None
    log: str = ""
    picture: PictureResult | None = None  # when asked for and the exercise has one

    @property
    def score(self) -> float:
        if self.error:
            return 0.0
        return round(sum(f.score for f in self.functions), 1)

    def text(self) -> str:
        ex = self.exercise
        out = [f'Exercise "{ex.name}" (Python): {ex.title}', f"  {self.path}, in {self.seconds:.1f} s", ""]
        if self.error:
            return "\n".join(out + ["Score: 0 / 100: " + self.error])
        out += [f"Score: {self.score:g} / 100", "", self.table()]
        failing = [(f, c) for f in self.functions for c in f.cases if not c.passed]
        if failing:
            f, c = failing[0]
            out += ["", f"First failing: {f.name}, a {c.kind} case: {c.message}"]
            hints = [(f.name, h) for f in self.functions for h in f.hints]
            if hints:
                out += ["", "What to do:"] + [f"  * {name}: {hint}" for name, hint in hints]
        else:
            out += ["", "Every case of every function matches the reference."]
        if self.picture is not None:
            out += ["", self.picture.text()]
        return "\n".join(out)

    def table(self) -> str:
        """Functions down, case classes across: passed/total of each, and the points."""
        kinds = list(dict.fromkeys(c.kind for f in self.functions for c in f.cases))
        width = max(len(f.name) for f in self.functions)
        cols = [max(len(k), 5) for k in kinds]
        lines = [" " * (width + 2) + "  ".join(k.rjust(c) for k, c in zip(kinds, cols)) + "   points"]
        for f in self.functions:
            counts = f.by_kind()
            cells = [(f"{counts[k][0]}/{counts[k][1]}" if k in counts else "--").rjust(c) for k, c in zip(kinds, cols)]
            lines.append(f"  {f.name.ljust(width)}" + "  ".join(cells) + f"   {f.score:5.1f}/{f.points:g}")
        return "\n".join(lines)


def refused_imports(source: str, filename: str) -> list:
    """The shaderlab modules the source imports (read without running it)."""
    try:
        tree = ast.parse(source, filename)
    except SyntaxError:
        return []  # the child reports it with its line
    found = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names = [node.module]
        found += [n for n in names if n.split(".")[0] == "shaderlab"]
        if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in (
            "__import__",
            "import_module",
        ):
            found += [
                a.value
                for a in node.args
                if isinstance(a, ast.Constant) and isinstance(a.value, str) and a.value.startswith("shaderlab")
            ]
    return found


def draw_cases(exercise: Exercise, hidden: int | None) -> dict:
    """{function name: [Case, ...]}: the public cases, then the hidden ones if a seed is given."""
    out = {}
    for k, function in enumerate(exercise.functions):
        cases = list(function.cases(np.random.default_rng([PUBLIC_SEED, k]), False))
        if hidden is not None:
            drawn = function.cases(np.random.default_rng([int(hidden), k]), True)
            cases += [Case("hidden", c.args, c.secret) for c in drawn]
        out[function.name] = cases
    return out


def grade(
    exercise: Exercise,
    path,
    hidden: int | None = None,
    time_limit: float | None = None,
    memory_limit: int = sandbox.MEMORY_LIMIT,
    picture: bool = False,
    gl_backend: str | None = None,
) -> CourseResult:
    """Grade the submission at `path`; with `picture`, also let its functions draw the
    exercise's scene (pictures.py) in a child of its own. Never raises for what the
    submission does; a missing or unreadable file is an OSError for the caller to report."""
    start = time.monotonic()
    path = Path(path)
    source = path.read_text(encoding="utf-8", errors="replace")
    refused = refused_imports(source, str(path))
    if refused:
        return CourseResult(exercise, str(path), [], time.monotonic() - start, _refusal(refused))
    cases = draw_cases(exercise, hidden)
    groups = [(name, [c.args for c in cs]) for name, cs in cases.items()]
    run = sandbox.run(path, groups, time_limit or exercise.time_limit, memory_limit)
    if run.refused:
        return CourseResult(exercise, str(path), [], time.monotonic() - start, _refusal(run.refused), run.log)
    if run.load_error:
        error = f"the file does not load: {run.load_error}"
        return CourseResult(exercise, str(path), [], time.monotonic() - start, error, run.log)
    results = [_judge(f, cases[f.name], run.answers[f.name]) for f in exercise.functions]
    limit = time_limit or exercise.time_limit
    drawn = _picture(exercise, path, limit, memory_limit, gl_backend) if picture else None
    return CourseResult(exercise, str(path), results, time.monotonic() - start, None, run.log, drawn)


def _picture(exercise, path, time_limit, memory_limit, gl_backend):
    from shaderlab.lab.course.pictures import PICTURES, draw

    if exercise.name not in PICTURES:
        return None
    p = PICTURES[exercise.name]
    run = sandbox.run(path, [(p.function, p.calls())], time_limit, memory_limit)
    return draw(p, run.answers[p.function], backend=gl_backend)


def _refusal(modules) -> str:
    return (
        f"it imports {', '.join(sorted(set(modules)))}, which the course grader refuses: "
        "the reference implementation is what you are graded against, so write the algorithm yourself"
    )


def _judge(function, cases, answers) -> FunctionResult:
    judged = []
    for case, answer in zip(cases, answers):
        if answer.status != "ok":
            judged.append(Judged(case.kind, False, answer.message, returned=False))
            continue
        expected = function.expect(*case.parent_args)
        try:
            message = function.judge(answer.value, expected, case.args)
        except Exception as exc:  # a shape the judge did not foresee is the answer's fault
            message = f"the answer could not be compared: {type(exc).__name__}: {exc}"
        judged.append(Judged(case.kind, message is None, message or "", answer.value))
    return FunctionResult(function.name, function.points, judged, _hints(function, cases, judged))


def _hints(function, cases, judged) -> list:
    """The hints of the mistakes that explain the failing answers: a mistake matches a case
    where its answer differs from the reference's and the submission's equals it (or where
    its code raises and the submission raised the same exception); it is contradicted where
    it would show and the submission did otherwise (passed, or answered something else).
    The mistakes that match and are never contradicted are shown, else those that match:
    a submission with one mistake is not also told about another that happens to coincide
    with it on one case."""
    if all(j.passed for j in judged):
        return []
    expected: dict[int, object] = {}
    matched, consistent = [], []
    for mistake in function.mistakes:
        hits = misses = 0
        for k, (case, j) in enumerate(zip(cases, judged)):
            try:
                wrong = _as_answer(mistake.answer(*case.parent_args))
            except Exception as exc:
                if not j.returned and j.message.startswith(f"{type(exc).__name__}:"):
                    hits += 1
                elif j.passed:
                    misses += 1
                continue
            if not j.returned:
                continue
            try:
                if k not in expected:
                    expected[k] = function.expect(*case.parent_args)
                if function.judge(wrong, expected[k], case.args) is None:
                    continue  # the mistake does not show on this case
                same = function.judge(j.answer, _as_expected(wrong, expected[k]), case.args) is None
            except Exception:
                continue
            hits += same and not j.passed
            misses += not same or j.passed
        if hits:
            matched.append(mistake.hint)
            if not misses:
                consistent.append(mistake.hint)
    hints = consistent or matched
    if not hints:
        messages = {j.message for j in judged if not j.passed}
        if any("Error" in m or "limit" in m or "defines no" in m for m in messages):
            hints.append(next(m for m in messages if "Error" in m or "limit" in m or "defines no" in m))
    return hints


def _as_expected(wrong, expected):
    """A mistake's answer in the form of an expectation: where the expectation carries what
    the judge needs beside the values (pixels not judged, an ambiguity mask), keep that."""
    if isinstance(expected, tuple) and wrong is not None and not isinstance(wrong, tuple):
        return (wrong,) + expected[1:]
    return wrong


def _as_answer(value):
    """A mistake's value as the child would hand it back (arrays, tuples of arrays)."""
    if value is None:
        return None
    if isinstance(value, tuple):
        return tuple(np.asarray(v) for v in value)
    return np.asarray(value)


# --- results.json --------------------------------------------------------------------------------------


def gradescope(result: CourseResult, hidden_visibility: str = "after_published") -> dict:
    """Gradescope's results.json: the score, one test per function and case class."""
    data = {
        "score": result.score,
        "execution_time": round(result.seconds, 3),
        "output": result.text(),
        "output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "extra_data": {"exercise": result.exercise.name, "language": "python"},
    }
    if result.error:
        data["tests"] = [_failed_test(result.error)]
        return data
    tests = []
    for i, f in enumerate(result.functions, start=1):
        for j, (kind, (ok, total)) in enumerate(f.by_kind().items(), start=1):
            first = next((c.message for c in f.cases if c.kind == kind and not c.passed), "")
            tests.append(
                {
                    "name": f"{f.name}: {kind} cases",
                    "number": f"{i}.{j}",
                    "score": round(f.points * ok / len(f.cases), 4),
                    "max_score": round(f.points * total / len(f.cases), 4),
                    "status": "passed" if ok == total else "failed",
                    "output": f"{ok} of {total} pass" + (f"; {first}" if first else ""),
                    "visibility": hidden_visibility if kind.startswith("hidden") else "visible",
                }
            )
    data["tests"] = tests
    return data


def _failed_test(message: str) -> dict:
    return {"name": "graded", "score": 0.0, "max_score": 100.0, "status": "failed", "output": message}


def failure_results(exercise_name: str, message: str) -> dict:
    """results.json for a submission that could not be graded at all (no file, a grader fault)."""
    return {
        "score": 0.0,
        "output": message,
        "visibility": "visible",
        "tests": [_failed_test(message)],
        "extra_data": {"exercise": exercise_name, "language": "python"},
    }


def write_results(data_or_result, path, hidden_visibility: str = "after_published"):
    data = gradescope(data_or_result, hidden_visibility) if isinstance(data_or_result, CourseResult) else data_or_result
    write_text(path, json.dumps(data, indent=2) + "\n", parents=True)
