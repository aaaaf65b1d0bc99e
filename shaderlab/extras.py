"""Optional dependencies: the core needs numpy, moderngl, pillow and platformdirs only; every other
package belongs to an extra (pyproject.toml), and a feature that needs one says which."""

from __future__ import annotations

import importlib
from types import ModuleType

EXTRAS = {
    "formats": "mesh files other than OBJ and STL (PLY, OFF, glTF/GLB) and Mesh.to_trimesh: trimesh",
    "geometry": "subdivision, simplification, distance fields and point clouds: scipy, trimesh",
    "batch": "progress bars for batch jobs: tqdm",
    "cluster": "batch jobs on Dask: distributed",
    "perceptual": "SSIM and FLIP in the pytest plugin: scikit-image, flip-evaluator",
    "studio": "the lab in the browser (shaderlab lab serve): starlette, uvicorn",
    "notebook": "the orbit and flip widget in Jupyter: anywidget",
    "docs": "the documentation site: mkdocs, mkdocs-material, mkdocstrings",
}
"""Each extra and what it brings (pyproject.toml's [project.optional-dependencies])."""


class MissingExtra(ImportError):
    """An optional package is not installed; the message names the extra that brings it."""


def require(module: str, extra: str) -> ModuleType:
    """Import `module`, or raise MissingExtra naming `extra` and the pip command."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if exc.name not in (module, module.split(".")[0]):
            raise
        raise MissingExtra(
            f"{module} is not installed; it comes with shaderlab's {extra!r} extra "
            f"({EXTRAS[extra].split(': ')[0]}): pip install 'shaderlab[{extra}]'"
        ) from None
