"""Mutation testing of the course's graders: is every wrong Python solution caught?

A mutant is an exercise's solution with one small change, made on its syntax tree: an
arithmetic operator swapped (+ −, * /, // /, ** *), a comparison loosened, tightened or
turned round (< <=, > >=, < >, == !=), and/or swapped, a unary minus or a `not` dropped,
a term dropped (a + b → a), an integer or float constant off by one, or a function
swapped for its opposite (min/max, floor/ceil, any/all). Each is graded on the public and
hidden cases, and its answers are set beside the solution's, case by case:

- killed: it scores below 100;
- equivalent: it scores 100 and on every case the function's own judge accepts its answer
  as the solution's (e.g. `a <= b` for `a < b` where no case has a == b): nothing on
  these cases tells it from a correct program;
- survived: it scores 100 although on some case the judge tells its answer from the
  solution's (or it failed where the solution answered). A survivor is a hole in the
  grader's cases or judge.

`benchmarks/course_mutants.py` prints the kill rate per exercise; tests/lab/course/
test_course_mutants.py grades a fixed-seed sample in CI.
"""

from __future__ import annotations

import ast
import copy
import random
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shaderlab.lab.course.grader import _as_answer, _as_expected, draw_cases, grade
from shaderlab.lab.course.model import Exercise

KILLED, EQUIVALENT, SURVIVED = "killed", "equivalent", "survived"
TIME_LIMIT = 5.0
"""Seconds per function for a mutant: a solution answers in well under one, and a mutant
that turns a loop endless then costs 5 s, not the exercise's 20."""

_BINARY: dict[type, list[type]] = {
    ast.Add: [ast.Sub],
    ast.Sub: [ast.Add],
    ast.Mult: [ast.Div],
    ast.Div: [ast.Mult],
    ast.FloorDiv: [ast.Div],
}
_BINARY |= {ast.Pow: [ast.Mult]}
_COMPARE: dict[type, list[type]] = {
    ast.Lt: [ast.LtE, ast.Gt],
    ast.LtE: [ast.Lt, ast.GtE],
    ast.Gt: [ast.GtE, ast.Lt],
    ast.GtE: [ast.Gt, ast.LtE],
    ast.Eq: [ast.NotEq],
    ast.NotEq: [ast.Eq],
}
_OPPOSITE = {"min": "max", "max": "min", "minimum": "maximum", "maximum": "minimum", "floor": "ceil"}
_OPPOSITE |= {"ceil": "floor", "any": "all", "all": "any", "argmin": "argmax", "argmax": "argmin"}


@dataclass(frozen=True)
class Mutant:
    index: int  # the node's place in ast.walk order
    variant: int  # which change of that node
    line: int
    before: str
    after: str
    source: str

    def describe(self) -> str:
        return f"line {self.line}: {self.before} -> {self.after}"


def _variants(node) -> list[ast.AST]:
    """The mutated copies of one node (each a new node that replaces it)."""
    out: list[ast.AST] = []
    if isinstance(node, ast.BinOp):
        for op in _BINARY.get(type(node.op), []):
            out.append(ast.BinOp(node.left, op(), node.right))
        if isinstance(node.op, (ast.Add, ast.Sub)):
            out.append(node.left)  # the term dropped
    elif isinstance(node, ast.AugAssign) and type(node.op) in _BINARY:
        out += [ast.AugAssign(node.target, op(), node.value) for op in _BINARY[type(node.op)]]
    elif isinstance(node, ast.Compare) and len(node.ops) == 1:
        out += [ast.Compare(node.left, [op()], node.comparators) for op in _COMPARE.get(type(node.ops[0]), [])]
    elif isinstance(node, ast.BoolOp):
        out.append(ast.BoolOp(ast.Or() if isinstance(node.op, ast.And) else ast.And(), node.values))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.Not)):
        out.append(node.operand)
    elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        out += [ast.Constant(node.value + 1), ast.Constant(node.value - 1)]
    elif isinstance(node, ast.Call):
        name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
        if name in _OPPOSITE:
            func = copy.copy(node.func)
            if isinstance(func, ast.Attribute):
                func.attr = _OPPOSITE[name]
            elif isinstance(func, ast.Name):
                func.id = _OPPOSITE[name]
            out.append(ast.Call(func, node.args, node.keywords))
    return out


class _Replace(ast.NodeTransformer):
    def __init__(self, target, replacement):
        self.target, self.replacement = target, replacement

    def visit(self, node):
        if node is self.target:
            return self.replacement
        return self.generic_visit(node)


def _docstrings(tree) -> set:
    """The ids of docstring constants (not code: mutating them changes nothing)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                out.add(id(first.value))
    return out


def mutants(source: str) -> list:
    """Every mutant of `source`, in a fixed order."""
    out = []
    for index in range(sum(1 for _ in ast.walk(ast.parse(source)))):
        variants = _variants(list(ast.walk(ast.parse(source)))[index])
        for variant in range(len(variants)):
            tree = ast.parse(source)  # a fresh tree per mutant: the transformer changes it
            node = list(ast.walk(tree))[index]
            if id(node) in _docstrings(tree):
                break
            replacement = _variants(node)[variant]
            before, after = ast.unparse(node), ast.unparse(replacement)
            text = ast.unparse(ast.fix_missing_locations(_Replace(node, replacement).visit(tree)))
            out.append(Mutant(index, variant, getattr(node, "lineno", 0), before, after, text))
    return out


@dataclass
class Verdict:
    mutant: Mutant
    kind: str
    score: float
    detail: str = ""


def run(exercise: Exercise, solution, hidden: int = 2024, sample: int | None = None, seed: int = 0) -> list:
    """Grade every mutant of the solution at `solution` (or `sample` of them drawn at
    `seed`) and class each against the solution's own answers."""
    solution = Path(solution)
    all_mutants = mutants(solution.read_text())
    if sample is not None and sample < len(all_mutants):
        all_mutants = random.Random(seed).sample(all_mutants, sample)
    baseline = grade(exercise, solution, hidden=hidden)
    if baseline.score != 100:
        raise ValueError(f"{solution}: the solution scores {baseline.score}, not 100: fix it before mutating it")
    cases = draw_cases(exercise, hidden)
    functions = {f.name: f for f in exercise.functions}
    verdicts = []
    with tempfile.TemporaryDirectory(prefix="shaderlab-course-mutants-") as folder:
        path = Path(folder) / solution.name
        for mutant in all_mutants:
            path.write_text(mutant.source)
            result = grade(exercise, path, hidden=hidden, time_limit=TIME_LIMIT)
            if result.score < 100:
                verdicts.append(Verdict(mutant, KILLED, result.score, result.error or ""))
                continue
            detail = _observable(functions, cases, baseline, result)
            verdicts.append(Verdict(mutant, SURVIVED if detail else EQUIVALENT, result.score, detail or ""))
    return verdicts


def _observable(functions, cases, baseline, result) -> str | None:
    """Where the mutant's answer is told from the solution's by the function's judge (None
    where nowhere)."""
    for good, bad in zip(baseline.functions, result.functions):
        function = functions[good.name]
        for case, g, b in zip(cases[good.name], good.cases, bad.cases):
            if g.passed and not b.passed:
                return f"{good.name}, a {case.kind} case: {b.message}"
            expected = _as_expected(_as_answer(g.answer), function.expect(*case.parent_args))
            try:
                message = function.judge(b.answer, expected, case.args)
            except Exception:  # an answer in a form other than the expectation's, e.g. (position, cost)
                message = None if _same(g.answer, b.answer) else "its values are not the solution's"
            if message is not None:
                return f"{good.name}, a {case.kind} case: it differs from the solution: {message}"
    return None


def _same(a, b) -> bool:
    if isinstance(a, tuple) or isinstance(b, tuple):
        return isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b) and all(map(_same, a, b))
    return np.array_equal(a, b) if a is not None and b is not None else a is b
