"""shaderlab's reference renderer: pure numpy, readable like a textbook.

    from shaderlab import reference
    frame = reference.render(scene, options)
    report = reference.compare(gpu_frame, frame)
"""

from . import curves, fractals  # noqa: F401  (fill the CURVES, FRACTALS and LSYSTEMS registries)
from .compare import Comparison, compare
from .render import coverage_count, render
from .scene import (Camera, DirectionalLight, Frame, Material, Mesh, PointLight, RenderOptions,
                    Scene)

__all__ = ["render", "coverage_count", "compare", "Comparison", "Scene", "Mesh", "Material",
           "Camera", "PointLight", "DirectionalLight", "RenderOptions", "Frame"]
