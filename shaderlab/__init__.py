"""shaderlab: render 3D scenes offscreen twice, with GLSL on a headless OpenGL context and
with a pure-numpy reference rasterizer that follows the same rules, and diff the two.

    from shaderlab import Camera, Material, Mesh, PointLight, RenderOptions, Scene, compare, reference, render
    from shaderlab.data import BUNNY

    mesh = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6)))
    scene = Scene(meshes=(mesh,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(mesh))
    options = RenderOptions(width=256, height=256, shading="phong")
    gpu = render(scene, options)                  # the GPU twin (moderngl over EGL, GLX or OSMesa)
    ref = reference.render(scene, options)        # the reference twin (numpy only)
    report = compare(gpu, ref, color_tolerance=2) # stage by stage: coverage, ids, depth, colour
                                                  # (2 units: Phong's bound, float32 lighting)

The house has three floors (docs/ARCHITECTURE.md): the model both twins read (scene,
conventions, registry, compare, ...: modules of this package), the twins `shaderlab.gl` and
`shaderlab.reference` (the repository's gl/ and reference/ folders), and the applications
(cli, lab, batch, testing). Every name here is imported on first use, so `import shaderlab`
stays fast and loads no GL driver until a GPU render asks for one.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_FACE = {
    "Scene": "shaderlab.scene",
    "Mesh": "shaderlab.scene",
    "Material": "shaderlab.scene",
    "Camera": "shaderlab.scene",
    "Texture": "shaderlab.scene",
    "PointLight": "shaderlab.scene",
    "DirectionalLight": "shaderlab.scene",
    "SpotLight": "shaderlab.scene",
    "RenderOptions": "shaderlab.scene",
    "Frame": "shaderlab.scene",
    "compare": "shaderlab.comparison",
    "Comparison": "shaderlab.comparison",
    "render": "shaderlab.gl.render",
    "Renderer": "shaderlab.gl.render",
}
"""Each public name and the module that defines it."""

_SUBPACKAGES = (
    "gl",
    "reference",
    "geometry",
    "curves",
    "data",
    "io",
    "lab",
    "batch",
    "testing",
    "shapes",
    "fractals",
    "gbuffer",
    "transforms",
    "conventions",
    "registry",
    "derived",
    "comparison",
)

__all__ = sorted(_FACE) + list(_SUBPACKAGES)

if TYPE_CHECKING:
    from shaderlab.comparison import Comparison, compare
    from shaderlab.gl.render import Renderer, render
    from shaderlab.scene import (
        Camera,
        DirectionalLight,
        Frame,
        Material,
        Mesh,
        PointLight,
        RenderOptions,
        Scene,
        SpotLight,
        Texture,
    )


def __getattr__(name: str) -> Any:
    if name in _FACE:
        value = getattr(importlib.import_module(_FACE[name]), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"shaderlab.{name}")
    else:
        raise AttributeError(f"module 'shaderlab' has no attribute {name!r}")
    globals()[name] = value  # looked up once
    return value


def __dir__() -> list:
    return sorted(set(globals()) | set(__all__))
