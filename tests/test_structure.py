"""The project's structure, checked: no import circles, one arrow (gl imports reference,
never the reverse), and every GLSL function declares its reference twin, which exists
under the same name."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"shaderlab": ROOT / "shaderlab", "shaderlab.gl": ROOT / "gl",
            "shaderlab.reference": ROOT / "reference", "shaderlab.shaders": ROOT / "shaders"}


# --- The import graph ----------------------------------------------------------------------------

def modules() -> dict:
    """{module name: path} for every Python file installed as part of shaderlab."""
    out = {}
    for package, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package] + parts)] = path
    return out


def imports_of(name: str, path: Path, known: dict) -> set:
    """The shaderlab modules `name` imports anywhere in its file (function bodies included),
    and the outside top-level modules, prefixed with '!'."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [(alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            targets = [(module, alias.name) for alias in node.names]
        else:
            continue
        for module, attribute in targets:
            if attribute and f"{module}.{attribute}" in known:
                found.add(f"{module}.{attribute}")      # from package import submodule
            elif module in known:
                found.add(module)
            elif not module.startswith("shaderlab"):
                found.add("!" + module.split(".")[0])
            else:
                raise AssertionError(f"{path}: imports {module}, which is not a shaderlab module")
    return found


def import_graph() -> dict:
    known = modules()
    return {name: imports_of(name, path, known) for name, path in known.items()}


def cycles(graph: dict) -> list:
    """Strongly connected components with more than one module (or a module importing itself)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    graph = import_graph()
    assert len(graph) > 30
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    graph = import_graph()
    graph["shaderlab.reference.scene"] = graph["shaderlab.reference.scene"] | {"shaderlab.reference.render"}
    assert any("shaderlab.reference.scene" in c and "shaderlab.reference.render" in c for c in cycles(graph))


def test_reference_never_imports_the_gpu_side():
    for name, targets in import_graph().items():
        if name.startswith("shaderlab.reference"):
            bad = {t for t in targets if t.startswith("shaderlab.gl") or t in ("!moderngl", "!glcontext")}
            assert not bad, f"{name} imports {sorted(bad)}: reference must stay numpy-only"


# --- Twins ---------------------------------------------------------------------------------------

GLSL_FUNCTION = re.compile(r"^(?:void|bool|u?int|float|double|[biud]?vec[234]|mat[234](?:x[234])?)\s+(\w+)\s*\(([^;]*)$")
TWIN = re.compile(r"//\s*twin of\s+([\w.]+)\.(\w+)\s*$")
NO_TWIN = re.compile(r"//\s*no twin:\s*\S")


def glsl_files() -> dict:
    return {path: path.read_text() for path in sorted((ROOT / "shaders").rglob("*.glsl"))}


def twin_problems(files: dict) -> list:
    """Every GLSL function except main must be preceded (in the comment lines right above
    it) by `// twin of MODULE.NAME`, where shaderlab.reference.MODULE defines NAME and NAME
    is the GLSL function's own name, or by `// no twin: why`."""
    problems = []
    for path, text in files.items():
        lines = text.splitlines()
        for number, line in enumerate(lines, start=1):
            m = GLSL_FUNCTION.match(line)
            if not m or m.group(1) == "main":
                continue
            function, comments, k = m.group(1), [], number - 2
            while k >= 0 and lines[k].lstrip().startswith("//"):
                comments.append(lines[k].strip())
                k -= 1
            where = f"{Path(path).name}:{number}: {function}"
            twins = [TWIN.match(c) for c in comments if TWIN.match(c)]
            if not twins:
                if not any(NO_TWIN.match(c) for c in comments):
                    problems.append(f"{where} declares no twin ('// twin of module.name' or '// no twin: why')")
                continue
            module, name = twins[0].groups()
            if name != function:
                problems.append(f"{where}: its twin {module}.{name} has another name")
            try:
                defined = hasattr(importlib.import_module(f"shaderlab.reference.{module}"), name)
            except ImportError:
                defined = False
            if not defined:
                problems.append(f"{where}: shaderlab.reference.{module} defines no {name}")
    return problems


def test_every_glsl_function_has_its_twin():
    files = glsl_files()
    assert twin_problems(files) == []
    lab = {p for p in files if p.relative_to(ROOT / "shaders").parts[0] == "lab"}   # the shader lab's starters
    assert sum(text.count("// twin of ") for p, text in files.items() if p not in lab) == 31   # the twins declared today
    assert sum(files[p].count("// twin of ") for p in lab) == 18


def test_renaming_a_twin_on_either_side_is_caught(monkeypatch):
    files = glsl_files()
    lighting = next(p for p in files if p.name == "lighting.glsl")
    renamed = dict(files)
    renamed[lighting] = files[lighting].replace("vec3 ambient_term(", "vec3 ambient(")
    assert twin_problems(renamed) == [f"lighting.glsl:{_line_of(files[lighting], 'vec3 ambient_term(')}: ambient: "
                                      f"its twin shading.ambient_term has another name"]
    from shaderlab.reference import shading

    monkeypatch.delattr(shading, "specular_term")
    assert any("defines no specular_term" in p for p in twin_problems(files))


def test_an_undeclared_function_is_caught():
    files = glsl_files()
    texture = next(p for p in files if p.name == "texture.glsl")
    added = dict(files)
    added[texture] = files[texture] + "\nfloat helper(float x) {\n    return x;\n}\n"
    assert any("helper declares no twin" in p for p in twin_problems(added))


def _line_of(text: str, needle: str) -> int:
    return next(k for k, line in enumerate(text.splitlines(), start=1) if needle in line)


@pytest.mark.parametrize("registry_name", ["SHADING_MODES", "TEXTURE_FILTERS", "WRAP_MODES", "SHADOW_FILTERS",
                                           "TRAVERSALS", "CURVES", "FRACTALS", "FRACTAL_PRECISIONS", "LSYSTEMS"])
def test_registries_are_filled_on_import(registry_name):
    from shaderlab.reference import registry

    assert len(getattr(registry, registry_name)) >= 2
