"""Escape-time fractals on the GPU: the twin of reference.fractals.render_fractal.

    image = render_fractal(renderer, FractalView(kind="julia", zoom=4.0))

One full-viewport triangle drawn with shaders/fractal.glsl into the renderer's frame
target: colour into the RGBA8 attachment, the iteration count into the R32I one (where a
scene's triangle ids go). float64 needs dvec2 in shaders (GL 4.0 or
ARB_gpu_shader_fp64); where the driver cannot compile that variant the call says so.
"""

from __future__ import annotations

import moderngl
import numpy as np

from shaderlab.fractals import PALETTE_PERIOD, FractalImage, FractalView
from shaderlab.gl.programs import ShaderError
from shaderlab.registry import FRACTAL_PRECISIONS, FRACTALS

PROGRAM = "fractal"
COVER = np.array([-1.0, -1.0, 3.0, -1.0, -1.0, 3.0], np.float32)
"""One triangle that covers the viewport (no diagonal seam, every pixel shaded once)."""


class PrecisionUnavailable(RuntimeError):
    """The driver cannot iterate in the requested precision (float64 without dvec2)."""


def fractal_program(renderer, view: FractalView) -> moderngl.Program:
    defines = {"FRACTAL_KIND": FRACTALS[view.kind].code}
    precision = FRACTAL_PRECISIONS[view.precision]
    if precision.define:
        defines[precision.define] = 1
    try:
        return renderer.programs.get(PROGRAM, defines)
    except ShaderError as exc:
        if precision.define is None:
            raise
        first = next((line for line in str(exc).splitlines()[1:] if line.strip()), str(exc))
        raise PrecisionUnavailable(
            f"precision {view.precision!r} is not available on this driver "
            f"({renderer.info.renderer}, GL {renderer.info.version}): {first.strip()}; "
            f"it needs GL 4.0 or ARB_gpu_shader_fp64. Use precision 'float32'."
        ) from None


def supports_precision(renderer, precision: str) -> bool:
    """Whether the driver compiles the fractal program in `precision` (a probe, cached by
    the renderer's program cache)."""
    with renderer._current():  # the renderer's lock, then its context
        try:
            fractal_program(renderer, FractalView(precision=precision))
        except PrecisionUnavailable:
            return False
    return True


def render_fractal(renderer, view: FractalView) -> FractalImage:
    """Draw `view` on the GPU: a FractalImage with colour and iteration counts (row 0 at
    the top), no smooth values or ambiguity mask (those are the reference's)."""
    W, H = view.width, view.height
    with renderer._current():
        ctx = renderer.ctx
        program = fractal_program(renderer, view)
        target = renderer.targets.frame(W, H)
        target.fbo.use()
        ctx.viewport = (0, 0, W, H)
        ctx.enable_only(moderngl.NOTHING)
        target.fbo.clear(0.0, 0.0, 0.0, 1.0)
        dtype = view.dtype
        assert view.center is not None and view.parameter is not None  # FractalView.__post_init__ fills both
        uniforms = {
            "center": tuple(float(dtype(v)) for v in view.center),
            "pixel_step": float(dtype(view.step)),
            "half_size": (W / 2, H / 2),
            "parameter": tuple(float(dtype(v)) for v in view.parameter),
            "escape_radius2": float(dtype(view.escape_radius) * dtype(view.escape_radius)),
            "max_iterations": int(view.iterations),
            "smooth_coloring": int(view.smooth),
            "palette_period": float(PALETTE_PERIOD),
        }
        for name, value in uniforms.items():
            if name in program:
                program[name].value = value
        buffer = ctx.buffer(COVER)
        vao = ctx.vertex_array(program, [(buffer, "2f", "position")])
        try:
            vao.render(moderngl.TRIANGLES)
        finally:
            vao.release()
            buffer.release()
        color = np.frombuffer(target.fbo.read(components=4, attachment=0, dtype="f1"), np.uint8).reshape(H, W, 4)
        counts = np.frombuffer(target.fbo.read(components=1, attachment=1, dtype="i4"), np.int32).reshape(H, W)
    return FractalImage(color=color[::-1].copy(), iterations=counts[::-1].copy())
