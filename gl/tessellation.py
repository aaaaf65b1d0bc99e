"""Bézier patches tessellated on the GPU: the GPU twin of shaderlab.curves.patches.tessellate.

A PatchMesh (shaderlab/curves/patches.py) is drawn like any mesh, with its own faces, so
triangle ids, draw order, every shading mode, the shadow pass and the fragment counter
treat it as they treat the others. What changes is where its vertices come from: where the
driver has a tessellation stage, the patches' control points are uploaded and
shaders/bezier_patch.glsl (a tessellation control and evaluation shader pair) computes the
position, normal and (u, v) of every grid point into buffers that serve as the mesh's
vertex attributes; the CPU's tessellation is never uploaded. Where it has none (softpipe:
GL 3.3), the CPU's vertices are drawn instead, and `TessellationSupport` says why.

The tessellator's own triangulation is not used (its choice of diagonals is the driver's),
only its points: point_mode, with the rasterizer off.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import moderngl
import numpy as np

from shaderlab.curves.patches import PatchMesh, bicubic_patch, check_level, check_patches, tessellate
from shaderlab.gl.context import gl_function
from shaderlab.gl.programs import ShaderError
from shaderlab.gl.resources import ATTRIBUTES, MeshBuffers, MeshCache, mesh_attribute, mesh_elements

PROGRAM = "bezier_patch"
TESSELLATED = ("position", "normal", "uv")
"""The vertex attributes the tessellation pass writes; the others (tangent) come from the CPU."""
COMPONENTS = {"position": 3, "normal": 3, "uv": 2}
GL_DRAW_FRAMEBUFFER, GL_DRAW_FRAMEBUFFER_BINDING = 0x8CA9, 0x8CA6


@dataclass(frozen=True)
class TessellationSupport:
    """Whether patches are tessellated on the GPU here, and why not if they are not."""

    available: bool
    reason: str

    def describe(self) -> str:
        return "GPU (tessellation shaders)" if self.available else f"CPU ({self.reason})"


class Tessellator:
    """The tessellation pass of one context: its program, the probe's verdict, and a 1×1
    framebuffer to draw with when none is bound (Mesa skips draws into an incomplete
    framebuffer even with the rasterizer off)."""

    def __init__(self, ctx: moderngl.Context, programs):
        self.ctx = ctx
        self.programs = programs
        self._support: TessellationSupport | None = None
        self._scratch: moderngl.Framebuffer | None = None
        self._get_integer = gl_function(ctx, "glGetIntegerv", [ctypes.c_uint, ctypes.POINTER(ctypes.c_int)])
        self._bind_framebuffer = gl_function(ctx, "glBindFramebuffer", [ctypes.c_uint, ctypes.c_uint])

    @property
    def support(self) -> TessellationSupport:
        """Probed on first use (the context must be current)."""
        if self._support is None:
            self._support = self.probe()
        return self._support

    def probe(self) -> TessellationSupport:
        """Decide by running the stage, not by the driver's name: compile the tessellation
        program, tessellate one patch at level 2 and check that every grid point came back
        close to the reference's (a broken stage leaves the buffers unwritten or wrong; bit
        equality is for the parity tests to measure, not for the probe to require)."""
        try:
            self.programs.get(PROGRAM)
        except ShaderError as exc:
            lines = [line.strip() for line in str(exc).splitlines()[1:] if line.strip()]
            # the first error line (Mesa heads a link log with a bare "Program")
            first = next((line for line in lines if "error" in line.lower()), lines[0] if lines else str(exc))
            return TessellationSupport(
                False, f"the driver cannot compile tessellation shaders: {first.split('. ')[0].rstrip('.')}"
            )
        patch = bicubic_patch()
        positions, _, _ = self.read(patch, 2)
        if not np.allclose(positions, tessellate(patch, 2).positions, rtol=1e-5, atol=1e-6):
            return TessellationSupport(False, "the tessellation stage ran but did not write the expected points")
        return TessellationSupport(True, "")

    def run(self, patches: np.ndarray, level: int) -> dict:
        """Tessellate `patches` (P, 4, 4, 3) at `level`: {attribute: buffer} with the
        positions, normals and uvs of the P·(level + 1)² grid points, in the order of
        reference.curves.patches.tessellate. The context must be current; the bound
        framebuffer and viewport are left as they are (the pass may run inside another)."""
        ctx, control, level = self.ctx, check_patches(patches), check_level(level)
        program = self.programs.get(PROGRAM)
        vertices = len(control) * (level + 1) ** 2
        buffers = {name: ctx.buffer(reserve=vertices * COMPONENTS[name] * 4) for name in TESSELLATED}
        control_buffer = ctx.buffer(np.ascontiguousarray(control.reshape(-1, 3)))
        vao = ctx.vertex_array(program, [(control_buffer, "3f", "control")])
        bound = ctypes.c_int(0)
        self._get_integer(GL_DRAW_FRAMEBUFFER_BINDING, ctypes.byref(bound))
        if bound.value == 0:
            if self._scratch is None:
                self._scratch = ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))])
            self._bind_framebuffer(GL_DRAW_FRAMEBUFFER, self._scratch.glo)
        try:
            for binding, name in enumerate(TESSELLATED):
                buffers[name].bind_to_storage_buffer(binding)
            program["level"].value = level
            program["inverse_level"].value = float(np.float32(1) / np.float32(level))
            ctx.patch_vertices = 16
            ctx.enable(moderngl.RASTERIZER_DISCARD)  # only this flag: the other state is the caller's
            try:
                vao.render(moderngl.PATCHES, vertices=16 * len(control))
            finally:
                ctx.disable(moderngl.RASTERIZER_DISCARD)
            ctx.memory_barrier()  # the buffers are read as vertex attributes next
        finally:
            if bound.value == 0:
                self._bind_framebuffer(GL_DRAW_FRAMEBUFFER, 0)
            vao.release()
            control_buffer.release()
        return buffers

    def read(self, patches: np.ndarray, level: int):
        """run(), read back: (positions, normals, uvs) float32 arrays."""
        buffers = self.run(patches, level)
        try:
            return tuple(
                np.frombuffer(buffers[name].read(), np.float32).reshape(-1, COMPONENTS[name]).copy()
                for name in TESSELLATED
            )
        finally:
            for b in buffers.values():
                b.release()

    def release(self):
        if self._scratch is not None:
            for attachment in self._scratch.color_attachments:
                attachment.release()
            self._scratch.release()
            self._scratch = None


class PatchMeshCache(MeshCache):
    """MeshCache whose PatchMesh entries get their position, normal and uv buffers from
    the tessellation pass (where the probe says the stage works), and the rest of their
    attributes and the index buffer as any mesh does."""

    def __init__(self, ctx: moderngl.Context, programs):
        super().__init__(ctx)
        self.tessellator = Tessellator(ctx, programs)

    @property
    def support(self) -> TessellationSupport:
        return self.tessellator.support

    def vao(self, program: moderngl.Program, mesh) -> moderngl.VertexArray:
        if not isinstance(mesh, PatchMesh) or not self.support.available:
            return super().vao(program, mesh)
        entry = self.entries.get(id(mesh))
        if entry is None:
            entry = MeshBuffers(
                attributes=self.tessellator.run(mesh.patches, mesh.level),
                ibo=self.ctx.buffer(mesh_elements(mesh)),
                vaos={},
            )
            self._keep(mesh, entry)
        vao = entry.vaos.get(program.glo)
        if vao is None:
            content = []
            for name, fmt in ATTRIBUTES.items():
                if name in program:
                    if name not in entry.attributes:  # not tessellated (the tangent): from the CPU's vertices
                        data = np.ascontiguousarray(mesh_attribute(mesh, name), np.float32)
                        entry.attributes[name] = self.ctx.buffer(data)
                    content.append((entry.attributes[name], fmt, name))
            vao = self.ctx.vertex_array(program, content, index_buffer=entry.ibo, index_element_size=4)
            entry.vaos[program.glo] = vao
        return vao

    def release(self):
        super().release()
        self.tessellator.release()


def gpu_tessellation(renderer, mesh: PatchMesh):
    """The vertices the GPU computes for a PatchMesh: (positions, normals, uvs) float32
    arrays, the twin of (mesh.positions, mesh.normals, mesh.uvs). Raises RuntimeError
    where the driver has no tessellation stage."""
    if not isinstance(mesh, PatchMesh):
        raise TypeError(f"gpu_tessellation takes a PatchMesh, got {type(mesh).__name__}")
    with renderer._current():  # the renderer's lock, then its context
        tessellator = renderer.meshes.tessellator
        if not tessellator.support.available:
            raise RuntimeError(f"this driver tessellates on the CPU: {tessellator.support.reason}")
        return tessellator.read(mesh.patches, mesh.level)
