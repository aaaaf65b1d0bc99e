"""A Griffe extension for the API page (docs/api.md): shaderlab's subpackages live in the
repository's top-level folders (`package-dir` in pyproject.toml: gl/ is shaderlab.gl,
reference/ is shaderlab.reference), which Griffe's static finder does not follow, so
`::: shaderlab.reference.scene` would not be found. When Griffe visits shaderlab/__init__.py
this attaches each mapped folder as the subpackage pyproject.toml names. It does nothing
for a subpackage that is already a folder under shaderlab/ (a conventional layout needs
no extension: delete this file and its line in mkdocs.yml then)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import griffe

ROOT = Path(__file__).resolve().parents[2]


def _mapped_subpackages(top: str) -> dict[str, Path]:
    """{'gl': ROOT/'gl', ...}: pyproject's package-dir entries directly under `top`."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"].get("setuptools", {})
    mapped = {}
    for name, folder in setuptools.get("package-dir", {}).items():
        parts = name.split(".")
        if len(parts) == 2 and parts[0] == top:
            mapped[parts[1]] = ROOT / folder
    return mapped


def _attach(parent: griffe.Module, name: str, path: Path, agent) -> None:
    """Visit `path` (a package folder or a module file) as `parent.name`, recursively."""
    filepath = path / "__init__.py" if path.is_dir() else path
    code = filepath.read_text(encoding="utf-8")
    agent.lines_collection[filepath] = code.splitlines()
    module = griffe.visit(
        name,
        filepath,
        code,
        parent=parent,
        extensions=agent.extensions,
        docstring_parser=agent.docstring_parser,
        docstring_options=agent.docstring_options,
        lines_collection=agent.lines_collection,
        modules_collection=agent.modules_collection,
    )
    parent.set_member(name, module)
    if path.is_dir():
        for child in sorted(path.iterdir()):
            if child.suffix == ".py" and child.name != "__init__.py":
                _attach(module, child.stem, child, agent)
            elif child.is_dir() and (child / "__init__.py").is_file():
                _attach(module, child.name, child, agent)


class PackageDir(griffe.Extension):
    def on_module_members(self, *, node, mod: griffe.Module, agent=None, **kwargs) -> None:
        if mod.parent is not None or agent is None:
            return
        for name, folder in _mapped_subpackages(mod.name).items():
            if name not in mod.members and folder.is_dir() and folder != Path(mod.filepath).parent / name:
                _attach(mod, name, folder, agent)
