"""shaderlab's GPU side: headless OpenGL through moderngl, the same face as `reference`.

from shaderlab import gl
frame = gl.render(scene, options)          # a shared default Renderer
with gl.Renderer(backend="osmesa") as r:   # or keep your own
    frame = r.render(scene, options)
"""

from shaderlab.gl.context import ContextError, create_context
from shaderlab.gl.probes import ProbeError
from shaderlab.gl.programs import ShaderError
from shaderlab.gl.render import Renderer, coverage_count, default_renderer, render

__all__ = [
    "Renderer",
    "render",
    "coverage_count",
    "default_renderer",
    "create_context",
    "ContextError",
    "ProbeError",
    "ShaderError",
]
