"""Mutation testing of the graders: is every wrong program caught?

A mutant is the exercise's solution with one small change inside the lines a student
writes (the lines where the solution differs from the starter): an operator swapped, a
sign flipped, a term or factor dropped, operands or arguments swapped, a constant off by
one, a normalize removed, a function swapped for its opposite (max/min, floor/ceil), or a
variable replaced by another of the same type. Each is graded on the public and hidden
scenes and put in one of four classes:

- stillborn: it does not compile (GLSL's types reject it), so it is no program at all;
- killed: it scores below 100;
- equivalent: it scores 100 and at every judged pixel of every stage its image is the
  solution's to within the stage's tolerance (`identical` when equal at every pixel): no
  grader can tell it from a correct program, e.g. max(x, 0.0) for max(0.0, x);
- survived: it scores 100 although some judged pixel differs from the solution's by more
  than the tolerance. A survivor is a hole in the grader: a scene or a stage is missing.

`benchmarks/lab_mutants.py` prints the kill rate per exercise; tests/lab/test_lab_mutants.py
grades a fixed-seed sample of them in CI.
"""

from __future__ import annotations

import difflib
import random
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shaderlab.lab.grading import Grader
from shaderlab.lab.model import COVERAGE, DEPTH, Exercise

STILLBORN, KILLED, EQUIVALENT, SURVIVED = "stillborn", "killed", "equivalent", "survived"

_TOKEN = re.compile(r"\d+\.\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|\d+(?:[eE][-+]?\d+)?|\w+|<=|>=|==|!=|&&|\|\||\S")
_NUMBER = re.compile(r"^(\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?$")
_DECLARATION = re.compile(r"\b(float|int|vec2|vec3|vec4|ivec2|mat3|mat4)\s+(\w+)\s*(?=[;=,)\[])")
SWAPS = {"+": "-", "-": "+", "*": "/", "/": "*", "<": ">", ">": "<", "<=": ">=", ">=": "<=", "==": "!="}
FUNCTION_SWAPS = {"max": "min", "min": "max", "floor": "ceil", "ceil": "floor", "dFdx": "dFdy", "dFdy": "dFdx"}
KEYWORDS = {"return", "if", "else", "for", "while", "true", "false", "const", "in", "out", "uniform", "layout"}
TYPES = {"float", "int", "bool", "vec2", "vec3", "vec4", "ivec2", "ivec3", "ivec4", "mat3", "mat4", "void"}


@dataclass(frozen=True)
class Mutant:
    line: int  # 1-based line of the solution
    operator: str
    original: str
    mutated: str
    text: str = field(repr=False)
    token: str = ""  # the operator, function or variable it changed

    def describe(self) -> str:
        return f"line {self.line} ({self.operator}): {self.original.strip()}  ->  {self.mutated.strip()}"


def todo_lines(starter: str, solution: str) -> list:
    """0-based indices of the solution's lines that a student writes: those that differ
    from the starter's."""
    a, b = starter.splitlines(), solution.splitlines()
    out = []
    for tag, _, _, j1, j2 in difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes():
        if tag in ("replace", "insert"):
            out += [j for j in range(j1, j2) if b[j].split("//")[0].strip()]
    return out


def _tokens(code: str) -> list:
    return [(m.start(), m.end(), m.group()) for m in _TOKEN.finditer(code)]


def _operand(tokens, k: int, step: int, tight: bool) -> int | None:
    """The index of the last token of the operand beside operator k (step -1: left,
    +1: right), None where there is none; tight: the operand of * or / (stops at + and - too)."""
    stops = {",", ";", "=", "?", ":", "return", "+=", "-=", "*=", "/="}
    stops |= {"+", "-", "*", "/"} if tight else {"+", "-"}
    depth, j = 0, k + step
    last: int | None = None
    while 0 <= j < len(tokens):
        t = tokens[j][2]
        opening, closing = ("(", ")") if step > 0 else (")", "(")
        if t in (opening, "["):
            depth += 1
        elif t in (closing, "]"):
            if depth == 0:
                break
            depth -= 1
        elif depth == 0 and (t in stops or (t in ("<", ">", "<=", ">=", "==", "&&", "||"))):
            if not (step > 0 and j == k + 1 and t == "-"):  # a unary minus starts the operand
                break
        last = j
        j += step
    return last


def line_mutants(code: str, types: dict) -> list:
    """(operator, mutated code, the token changed) for one line's code (its comment removed)."""
    tokens = _tokens(code)
    out = []

    def replace(a: int, b: int, new: str, op: str):
        out.append((op, code[:a] + new + code[b:], t))

    for k, (a, b, t) in enumerate(tokens):
        prev = tokens[k - 1][2] if k else ""
        binary = prev not in ("", "(", ",", "=", "return", "?", ":") and prev not in SWAPS
        if t in SWAPS and (t not in "+-" or binary):
            replace(a, b, SWAPS[t], "operator swap")
            if t in "+-*/":
                tight = t in "*/"
                r = _operand(tokens, k, +1, tight)
                left = _operand(tokens, k, -1, tight)
                if r is not None:
                    replace(tokens[k - 1][1], tokens[r][1], "", "dropped term" if not tight else "dropped factor")
                if left is not None and r is not None:
                    la, rb = tokens[left][0], tokens[r][1]
                    lhs, rhs = code[la : tokens[k - 1][1]], code[b:rb].strip()
                    replace(la, rb, f"{rhs} {t} {lhs}", "swapped operands")
        elif _NUMBER.match(t) and not (k + 1 < len(tokens) and tokens[k + 1][2] == "["):
            value = float(t)
            fmt = (lambda x: repr(float(x))) if ("." in t or "e" in t.lower()) else (lambda x: str(int(x)))
            for new in (value + 1, value - 1):
                replace(a, b, fmt(new) if new >= 0 else f"({fmt(new)})", "constant off by one")
        elif re.match(r"^[A-Za-z_]\w*$", t) and t not in KEYWORDS and t not in TYPES:
            nxt = tokens[k + 1][2] if k + 1 < len(tokens) else ""
            if nxt == "(":
                if t == "normalize":
                    replace(a, b, "", "normalize removed")
                if t in FUNCTION_SWAPS:
                    replace(a, b, FUNCTION_SWAPS[t], "function swap")
                args = _arguments(tokens, k + 1)
                if len(args) >= 2:
                    (a0, b0), (a1, b1) = args[0], args[1]
                    first, second = code[a0:b0].strip(), code[a1:b1].strip()
                    out.append(("swapped arguments", code[:a0] + second + ", " + first + code[b1:], t))
            elif prev != "." and prev not in TYPES and nxt != "=" and t in types:
                replace(a, b, f"(-{t})", "sign flip")
                for other in types.get(types[t], ()):
                    if other != t:
                        replace(a, b, other, "wrong variable")
    return out


def _arguments(tokens, open_index: int) -> list:
    """(start, end) character spans of the arguments of the call opening at open_index."""
    depth, spans, start = 0, [], None
    for j in range(open_index, len(tokens)):
        a, b, t = tokens[j]
        if t in ("(", "["):
            depth += 1
            if depth == 1:
                start = b
                continue
        elif t in (")", "]"):
            depth -= 1
            if depth == 0:
                spans.append((start, a))
                break
        elif t == "," and depth == 1:
            spans.append((start, a))
            start = b
    return spans


def scope_types(lines: list, j: int) -> dict:
    """{variable: type} and {type: [variables]} of the variables in scope at line j: the
    globals of its shader stage's section and the parameters and locals of its function
    declared before it (a rough scope; a name out of scope makes a stillborn mutant)."""
    globals_: dict[str, str] = {}  # variable: its GLSL type
    locals_: dict[str, str] = {}
    depth = 0
    for line in lines[:j]:
        code = line.split("//")[0]
        if re.match(r"^\s*#\s*(if|elif)\b", code):
            globals_, locals_ = {}, {}
        found = {name: t for t, name in _DECLARATION.findall(code) if name not in TYPES}
        if depth == 0 and "(" in code and "{" in code:  # a function's signature: its parameters
            locals_ = dict(found)
        elif depth == 0:
            globals_.update(found)
        else:
            locals_.update(found)
        depth += code.count("{") - code.count("}")
        if depth == 0:
            locals_ = {}
    names = {**globals_, **locals_}
    by_type: dict[str, list[str]] = {}
    for name, t in names.items():
        by_type.setdefault(t, []).append(name)
    return {**names, **by_type}


def mutants(exercise: Exercise, solution: str) -> list:
    """Every mutant of the solution inside the lines a student writes, without repeats."""
    starter = exercise.starter.read_text()
    lines = solution.splitlines(keepends=True)
    seen, out = {solution}, []
    for j in todo_lines(starter, solution):
        line, types = lines[j], scope_types(lines, j)
        code, sep, comment = line.partition("//")
        for op, new, token in line_mutants(code, types):
            mutated = new + sep + comment
            text = "".join(lines[:j] + [mutated] + lines[j + 1 :])
            if text not in seen:
                seen.add(text)
                out.append(Mutant(j + 1, op, line, mutated, text, token))
    return out


SYMMETRIC = {"max", "min", "dot"}

EQUIVALENT_WHY = {
    "bilinear": ((r"\bv_uv\b", "the function is only ever called with v_uv: its parameter uv is v_uv"),),
    "flat": (
        (
            r"v_world\[2\] - v_world\[1\]",
            "c - b = (c - a) - (b - a) and (b - a) x (b - a) = 0: the same cross product",
        ),
    ),
    "mipmap": (
        (r"\bv_uv\b", "the function is only ever called with v_uv: its parameter uv is v_uv"),
        (r"dFd[xy]\(\(-uv\)|\(-size\)", "the footprint's side with its sign flipped: only dot(d, d) is used"),
        (r"clamp\(0\.0, lod, last\)", "clamp(0, lod, last) = min(max(0, lod), last) = clamp(lod, 0, last)"),
        (
            r"clamp\(lod, \(-1\.0\), last\)|clamp\(lod, 0\.0, lod\)|floor\(lod\)",
            "changes the level only outside [0, last], where textureLod clamps the level it reads into "
            "[0, last]: both levels read are the same one, and mix() of a texel with itself is that texel",
        ),
    ),
    "normalmap": ((r"v_tangent\.w", "tangent_frame is only ever called with v_tangent: tangent.w is v_tangent.w"),),
    "phong": (
        (
            r"\bmaterial_(ka|kd|ks|shininess)\b",
            "the term's function is only ever called with the material's uniform: the parameter is that uniform",
        ),
        (r"eye_position - v_world", "phong_lighting is only ever called with v_world: p is v_world"),
        (r"reflect\(-l, \(-n\)\)", "reflect(I, N) = I - 2 dot(N, I) N is the same for -N: N appears twice"),
    ),
    "transform": (
        (
            r"\bcamera_(eye|target|up|fov_y|aspect|near|far)\b",
            "look_at and perspective are only ever called with the camera_ uniforms: the parameter is that uniform",
        ),
        (
            r"-dot\([uv], (camera_)?target\)",
            "u and v are perpendicular to eye - target, so dot(u, target) = dot(u, eye) (and so for v)",
        ),
    ),
    "shadow": (
        (r"vec4\(v_world, 1\.0\)", "shadow_lookup is only ever called with v_world: p is v_world"),
        (r"ndc\.z / 2\.0 \+ 0\.5, 2\.0\)", "the lookup's alpha: the 8-bit framebuffer stores 2.0 as 1.0"),
        (
            r"\)\) - d[ij]|\(-d[ij]\)",
            "the N x N window is symmetric about 0: summing over -di (or -dj) visits the same texels",
        ),
    ),
}
"""Why each equivalent mutant that no generic rule explains cannot be told from the
solution: (regular expression found in the mutated line, why), per exercise. An equivalent
mutant with no why is printed as unexplained: it is a hole in the scenes until someone
shows that no scene could tell it apart."""


def why_equivalent(exercise: str, mutant: Mutant) -> str | None:
    """Why an equivalent mutant is one, or None where nobody has said."""
    if mutant.operator == "swapped operands" and mutant.token in ("+", "*"):
        return f"a {mutant.token} b = b {mutant.token} a"
    if mutant.operator == "swapped arguments" and mutant.token in SYMMETRIC:
        return f"{mutant.token}() is symmetric in its two arguments"
    code = mutant.mutated.split("//")[0]
    return next((why for pattern, why in EQUIVALENT_WHY.get(exercise, ()) if re.search(pattern, code)), None)


@dataclass
class Verdict:
    mutant: Mutant
    kind: str
    score: float = 0.0
    detail: str = ""


def reference_frames(grader: Grader, solution_path) -> list:
    """The solution's result: its frames and judged pixels, stage by stage."""
    result = grader.evaluate(solution_path)
    if result.error or result.score != 100.0:
        raise RuntimeError(f"the solution does not score 100 here: {result.error or result.score}")
    return result.scenes


def judge(grader: Grader, mutant: Mutant, solution_scenes, folder: Path) -> Verdict:
    path = folder / f"{grader.exercise.name}.glsl"
    path.write_text(mutant.text)
    result = grader.evaluate(path)
    if result.error:
        return Verdict(mutant, STILLBORN, 0.0, result.error.splitlines()[-1][:160])
    if result.score < 100.0:
        return Verdict(mutant, KILLED, result.score)
    worst, identical = None, True
    for mine, theirs in zip(result.scenes, solution_scenes):
        for r, s in zip(mine.stages, theirs.stages):
            judged = s.considered
            if r.stage.check == COVERAGE:
                diff = (r.frame.triangle_id != s.frame.triangle_id).astype(np.int64)
            elif r.stage.check == DEPTH:
                diff = np.abs(r.frame.depth_units.astype(np.int64) - s.frame.depth_units.astype(np.int64))
            else:
                diff = np.abs(r.frame.color.astype(np.int64) - s.frame.color.astype(np.int64)).max(axis=2)
            over = judged & (diff > (0 if r.stage.check == COVERAGE else r.stage.tolerance))
            identical &= not (judged & (diff > 0)).any()
            if over.any() and worst is None:
                worst = f"{mine.name}: {r.stage.name}, {int(over.sum())} judged pixels beyond the tolerance"
    if worst:
        return Verdict(mutant, SURVIVED, 100.0, worst)
    return Verdict(mutant, EQUIVALENT, 100.0, "identical image" if identical else "within the tolerance everywhere")


def run(exercise: Exercise, solution_path, scenes, renderer=None, sample: int | None = None, seed: int = 0):
    """Verdicts on the mutants of the solution (all, or `sample` of them drawn with `seed`)."""
    solution_path = Path(solution_path)
    found = mutants(exercise, solution_path.read_text())
    if sample is not None and sample < len(found):
        found = random.Random(seed).sample(found, sample)
    grader = Grader(exercise, scenes, renderer=renderer)
    try:
        solution = reference_frames(grader, solution_path)
        with tempfile.TemporaryDirectory(prefix="shaderlab-mutants-") as folder:
            return [judge(grader, m, solution, Path(folder)) for m in found]
    finally:
        grader.release()
