"""shaderlab's GPU side: headless OpenGL through moderngl, the same face as `reference`.

    from shaderlab import gl
    frame = gl.render(scene, options)          # a shared default Renderer
    with gl.Renderer(backend="osmesa") as r:   # or keep your own
        frame = r.render(scene, options)
"""

from .context import ContextError, create_context
from .probes import ProbeError
from .programs import ShaderError
from .render import Renderer, coverage_count, default_renderer, render

__all__ = ["Renderer", "render", "coverage_count", "default_renderer", "create_context", "ContextError",
           "ProbeError", "ShaderError"]
