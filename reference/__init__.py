"""shaderlab's reference renderer: pure numpy, readable like a textbook.

from shaderlab import reference
frame = reference.render(scene, options)
report = reference.compare(gpu_frame, frame)
"""

from shaderlab.comparison import Comparison, compare
from shaderlab.reference.render import coverage_count, render
from shaderlab.scene import Camera, DirectionalLight, Frame, Material, Mesh, PointLight, RenderOptions, Scene

__all__ = [
    "render",
    "coverage_count",
    "compare",
    "Comparison",
    "Scene",
    "Mesh",
    "Material",
    "Camera",
    "PointLight",
    "DirectionalLight",
    "RenderOptions",
    "Frame",
]
