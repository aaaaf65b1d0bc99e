"""The project's structure, checked: no import circles, the three floors (the model below,
the twins gl and reference beside each other, the applications above), CPU-only paths free
of moderngl, and every GLSL function declaring its reference twin under the same name."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {
    "shaderlab": ROOT / "shaderlab",
    "shaderlab.gl": ROOT / "gl",
    "shaderlab.reference": ROOT / "reference",
    "shaderlab.shaders": ROOT / "shaders",
}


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
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            targets = [(module, alias.name) for alias in node.names]
        else:
            continue
        for module, attribute in targets:
            if attribute and f"{module}.{attribute}" in known:
                found.add(f"{module}.{attribute}")  # from package import submodule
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
    graph["shaderlab.scene"] = graph["shaderlab.scene"] | {"shaderlab.reference.render"}
    assert any("shaderlab.scene" in c and "shaderlab.reference.render" in c for c in cycles(graph))


# --- The floors --------------------------------------------------------------------------------
# Below: the model both twins read (plain data, policy and geometry). Middle: the two twins,
# which never import each other. Above: the applications, which nothing below imports.

FLOORS = {
    "model": (
        "shaderlab.scene",
        "shaderlab.conventions",
        "shaderlab.registry",
        "shaderlab.comparison",
        "shaderlab.transforms",
        "shaderlab.shapes",
        "shaderlab.gbuffer",
        "shaderlab.derived",
        "shaderlab.environment",
        "shaderlab.bvh",
        "shaderlab.capabilities",
        "shaderlab.fractals",
        "shaderlab.extras",
        "shaderlab.io",
        "shaderlab.geometry",
        "shaderlab.curves",
        "shaderlab.data",
        "shaderlab.shaders",
    ),
    "gl": ("shaderlab.gl",),
    "reference": ("shaderlab.reference",),
    "application": (
        "shaderlab",
        "shaderlab.cli",
        "shaderlab.lab",
        "shaderlab.batch",
        "shaderlab.testing",
        "shaderlab.probes",
    ),
}
MAY_IMPORT = {
    "model": {"model"},
    "gl": {"model", "gl"},
    "reference": {"model", "reference"},
    "application": {"model", "gl", "reference", "application"},
}


def floor_of(module: str) -> str | None:
    """The floor a module lives on: the floor of the longest prefix listed in FLOORS."""
    best = None
    for floor, prefixes in FLOORS.items():
        for prefix in prefixes:
            if module == prefix or module.startswith(prefix + "."):
                if best is None or len(prefix) > len(best[1]):
                    best = (floor, prefix)
    return best and best[0]


def floor_violations(graph: dict) -> list:
    problems = []
    for name, targets in graph.items():
        floor = floor_of(name)
        if floor is None:
            problems.append(f"{name} is on no floor: add it to FLOORS")
            continue
        for target in sorted(t for t in targets if not t.startswith("!")):
            if floor_of(target) not in MAY_IMPORT[floor]:
                problems.append(f"{name} ({floor}) imports {target} ({floor_of(target)})")
    return problems


def test_every_module_keeps_to_its_floor():
    graph = import_graph()
    assert {floor_of(name) for name in graph} == set(FLOORS)
    assert floor_violations(graph) == []


def test_the_floor_check_catches_a_twin_importing_the_other_or_an_application():
    graph = import_graph()
    graph["shaderlab.gl.render"] = graph["shaderlab.gl.render"] | {"shaderlab.reference.render"}
    graph["shaderlab.reference.render"] = graph["shaderlab.reference.render"] | {"shaderlab.gl.render"}
    graph["shaderlab.scene"] = graph["shaderlab.scene"] | {"shaderlab.reference.shading", "shaderlab.cli.main"}
    graph["shaderlab.comparison"] = graph["shaderlab.comparison"] | {"shaderlab.testing.imagediff"}
    assert sorted(floor_violations(graph)) == [
        "shaderlab.comparison (model) imports shaderlab.testing.imagediff (application)",
        "shaderlab.gl.render (gl) imports shaderlab.reference.render (reference)",
        "shaderlab.reference.render (reference) imports shaderlab.gl.render (gl)",
        "shaderlab.scene (model) imports shaderlab.cli.main (application)",
        "shaderlab.scene (model) imports shaderlab.reference.shading (reference)",
    ]


def test_only_the_gpu_twin_and_the_applications_import_moderngl():
    for name, targets in import_graph().items():
        if floor_of(name) in ("model", "reference"):
            bad = {t for t in targets if t in ("!moderngl", "!glcontext")}
            assert not bad, f"{name} imports {sorted(bad)}: only shaderlab.gl talks to the driver"


# --- Behaviour dispatches on typed records ----------------------------------------------------

GENERIC_RULE_NAMES = ("rule", "method", "weights", "rounding")
"""The parameter names the standalone rule functions take a rule's name under."""


def rule_comparisons(source: str) -> list:
    """(line, code) of every comparison of a conventions profile rule with the names of its
    alternatives: a variable or attribute named for a rule of conventions.RULES (or one of
    GENERIC_RULE_NAMES, against any rule's alternatives) compared (==, !=, in, not in) with
    a string, or a tuple of strings, among them. Code dispatches through the rule's table
    (conventions.RuleTable) instead."""
    from shaderlab.conventions import RULES

    every = {v for values in RULES.values() for v in values}

    def rule_of(node):
        name = node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else None
        return set(RULES[name]) if name in RULES else every if name in GENERIC_RULE_NAMES else None

    def names_in(node) -> set:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return {node.value}
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return set().union(*map(names_in, node.elts)) if node.elts else set()
        return set()

    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Compare):
            continue
        operands = [node.left, *node.comparators]
        for a, op, b in zip(operands, node.ops, operands[1:]):
            if not isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)):
                continue
            for rule_side, other in ((a, b), (b, a)):
                alternatives = rule_of(rule_side)
                if alternatives and names_in(other) & alternatives:
                    found.append((node.lineno, ast.get_source_segment(source, node)))
                    break
    return sorted(set(found))


def test_no_code_compares_a_profile_rule_with_its_alternatives_names():
    found = {
        f"{path.relative_to(ROOT)}:{line}: {code}"
        for path in modules().values()
        for line, code in rule_comparisons(path.read_text())
    }
    assert not found, "dispatch through the rule's conventions.RuleTable instead:\n" + "\n".join(sorted(found))


def test_the_rule_comparison_finder_finds_each_form():
    source = (
        'if profile.coverage == "softpipe_scanline":\n    pass\n'
        'row = 1 if p.texture_lod != "softpipe" else 0\n'
        'scanline = rule in ("llvmpipe", "bresenham")\n'
        'fast = "fused" == profile.shader_arithmetic\n'
        'if method == "exact":\n    pass\n'
        'kept = 0 < depth_bound == "derived"\n'
    )
    assert [line for line, _ in rule_comparisons(source)] == [1, 3, 4, 5, 6, 8]
    # not rules: another vocabulary's names, a rule compared with a name it does not have, a table lookup
    others = (
        'if OUTPUTS[name].kind == "float":\n    pass\n'
        'if texture.filter == "nearest":\n    pass\n'
        'odd = profile.coverage == "nearest"\n'
        "band = EDGE_BANDS[profile.coverage](bits)\n"
    )
    assert rule_comparisons(others) == []


CPU_ONLY = {
    "a reference render": "from shaderlab import Scene, RenderOptions, reference\n"
    "from shaderlab.shapes import icosphere\n"
    "from shaderlab.scene import Mesh\n"
    "v, f = icosphere(1)\n"
    "reference.render(Scene(meshes=(Mesh(positions=v, faces=f),)), RenderOptions(width=16, height=16))",
    "the plugin's image_baseline on a numpy image": None,  # tests/plugin/test_cpu_only.py runs it under pytester
    "import shaderlab and the model": "import shaderlab, shaderlab.scene, shaderlab.comparison, shaderlab.io.scenefile\n"
    "shaderlab.Scene, shaderlab.Mesh, shaderlab.compare",
}


def test_a_gpu_only_process_knows_every_vocabulary_without_the_reference():
    """The registries the model validates against are full with only the GPU twin loaded:
    their built-in records live in the model, naming each twin."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import shaderlab.gl\n"
        "from shaderlab import registry\n"
        "from shaderlab.scene import RenderOptions\n"
        "for name in ('SHADING_MODES', 'OUTPUTS', 'TEXTURE_FILTERS', 'WRAP_MODES', 'SHADOW_FILTERS', 'TRAVERSALS',\n"
        "             'PRIMITIVES'):\n"
        "    assert len(getattr(registry, name)) >= 2, name\n"
        "RenderOptions(shading='phong', traversal='quadtree', shadows=True)\n"
        "assert not any(m.startswith('shaderlab.reference') for m in sys.modules), 'the reference was loaded'\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr


def test_every_built_in_record_names_a_reference_twin_that_exists():
    from shaderlab import registry

    raster, render, shading, shadow, texture = (
        importlib.import_module(f"shaderlab.reference.{m}")
        for m in ("raster", "render", "shading", "shadow", "texture")
    )
    fields = {
        "SHADING_MODES": (shading, ("shade", "normal")),
        "TEXTURE_FILTERS": (texture, ("sample",)),
        "WRAP_MODES": (texture, ("index",)),
        "SHADOW_FILTERS": (shadow, ("footprint", "visibility")),
        "TRAVERSALS": (raster, ("traverse",)),
        "OUTPUTS": (render, ("reference",)),
    }
    for name, (module, names) in fields.items():
        for record in getattr(registry, name).values():
            for field in names:
                value = getattr(record, field)
                assert value is None or callable(value) or callable(getattr(module, value, None)), (
                    f"{name}[{record.name!r}].{field} = {value!r}: {module.__name__} has no such function"
                )


@pytest.mark.parametrize("what", [k for k, v in CPU_ONLY.items() if v])
def test_cpu_only_paths_load_no_moderngl(what):
    import subprocess
    import sys

    code = (
        CPU_ONLY[what] + "\nimport sys\nassert 'moderngl' not in sys.modules, 'moderngl was loaded'\n"
        "assert not any(m.startswith('shaderlab.gl') for m in sys.modules), 'shaderlab.gl was loaded'"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr


# --- Twins ---------------------------------------------------------------------------------------

GLSL_FUNCTION = re.compile(
    r"^(?:void|bool|u?int|float|double|[biud]?vec[234]|mat[234](?:x[234])?)\s+(\w+)\s*\(([^;]*)$"
)
TWIN = re.compile(r"//\s*twin of\s+([\w.]+)\.(\w+)\s*$")
NO_TWIN = re.compile(r"//\s*no twin:\s*\S")


def glsl_files() -> dict:
    return {path: path.read_text() for path in sorted((ROOT / "shaders").rglob("*.glsl"))}


def twin_problems(files: dict) -> list:
    """Every GLSL function except main must be preceded (in the comment lines right above
    it) by `// twin of MODULE.NAME`, where shaderlab.reference.MODULE (or the model's
    shaderlab.MODULE) defines NAME and NAME is the GLSL function's own name, or by
    `// no twin: why`."""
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
            if not any(hasattr(found, name) for found in _twin_modules(module)):
                problems.append(f"{where}: neither shaderlab.reference.{module} nor shaderlab.{module} defines {name}")
    return problems


def _twin_modules(module: str) -> list:
    """Where a GLSL function's twin may live: the reference twin's module, or the shared
    model's (where both twins use one function, e.g. the CPU tessellation of curves.patches)."""
    found = []
    for prefix in ("shaderlab.reference.", "shaderlab."):
        try:
            found.append(importlib.import_module(prefix + module))
        except ImportError:
            pass
    return found


def test_every_glsl_function_has_its_twin():
    files = glsl_files()
    assert twin_problems(files) == []
    lab = {p for p in files if p.relative_to(ROOT / "shaders").parts[0] == "lab"}  # the shader lab's starters
    assert sum(text.count("// twin of ") for p, text in files.items() if p not in lab) == 45  # the twins declared today
    assert sum(files[p].count("// twin of ") for p in lab) == 18


def test_renaming_a_twin_on_either_side_is_caught(monkeypatch):
    files = glsl_files()
    lighting = next(p for p in files if p.name == "lighting.glsl")
    renamed = dict(files)
    renamed[lighting] = files[lighting].replace("vec3 ambient_term(", "vec3 ambient(")
    assert twin_problems(renamed) == [
        f"lighting.glsl:{_line_of(files[lighting], 'vec3 ambient_term(')}: ambient: "
        f"its twin shading.ambient_term has another name"
    ]
    from shaderlab.reference import shading

    monkeypatch.delattr(shading, "specular_term")
    assert any("defines specular_term" in p for p in twin_problems(files))


def test_an_undeclared_function_is_caught():
    files = glsl_files()
    texture = next(p for p in files if p.name == "texture.glsl")
    added = dict(files)
    added[texture] = files[texture] + "\nfloat helper(float x) {\n    return x;\n}\n"
    assert any("helper declares no twin" in p for p in twin_problems(added))


def _line_of(text: str, needle: str) -> int:
    return next(k for k, line in enumerate(text.splitlines(), start=1) if needle in line)


@pytest.mark.parametrize(
    "registry_name, filled_by",
    [
        ("SHADING_MODES", "shaderlab.registry"),
        ("TEXTURE_FILTERS", "shaderlab.registry"),
        ("WRAP_MODES", "shaderlab.registry"),
        ("SHADOW_FILTERS", "shaderlab.registry"),
        ("TRAVERSALS", "shaderlab.registry"),
        ("CURVES", "shaderlab.curves"),
        ("FRACTALS", "shaderlab.fractals"),
        ("FRACTAL_PRECISIONS", "shaderlab.fractals"),
        ("LSYSTEMS", "shaderlab.fractals"),
    ],
)
def test_registries_are_filled_on_import(registry_name, filled_by):
    # in a fresh interpreter: in this one, whichever test ran first may have filled it
    code = f"import {filled_by}; from shaderlab import registry; print(len(registry.{registry_name}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert int(out) >= 2


@pytest.mark.parametrize("registry_name", ["CURVES", "FRACTALS", "FRACTAL_PRECISIONS", "LSYSTEMS"])
def test_reading_a_registry_imports_the_module_that_fills_it(registry_name):
    """A reader that never imported the filler sees the built-in entries all the same (the
    command line's fractal choices read FRACTALS before anything had imported
    shaderlab.fractals, and offered none); in a fresh interpreter, as above."""
    code = (
        f"import sys; from shaderlab import registry; r = registry.{registry_name}; "
        "assert r.filled_by not in sys.modules; print(len(r.names()), r.filled_by in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert int(out[0]) >= 2 and out[1] == "True"
