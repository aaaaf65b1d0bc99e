"""GPU resources: mesh buffers uploaded once per Mesh object (meshes are immutable, so
identity is a safe cache key) and render targets made once per size."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import moderngl
import numpy as np


@dataclass
class MeshBuffers:
    vbo: moderngl.Buffer
    normals: moderngl.Buffer
    ibo: moderngl.Buffer
    vaos: dict


class MeshCache:
    """Vertex and index buffers per Mesh, released when the Mesh is garbage-collected."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.entries: dict[int, MeshBuffers] = {}

    def vao(self, program: moderngl.Program, mesh) -> moderngl.VertexArray:
        key = id(mesh)
        entry = self.entries.get(key)
        if entry is None:
            entry = MeshBuffers(vbo=self.ctx.buffer(np.ascontiguousarray(mesh.positions, np.float32)),
                                normals=self.ctx.buffer(np.ascontiguousarray(mesh.normals, np.float32)),
                                ibo=self.ctx.buffer(np.ascontiguousarray(mesh.faces, np.uint32)), vaos={})
            self.entries[key] = entry
            weakref.finalize(mesh, self._drop, key)
        vao = entry.vaos.get(program.glo)
        if vao is None:
            content = [(entry.vbo, "3f", "position")]
            if "normal" in program:  # attributes a program does not use are optimised away
                content.append((entry.normals, "3f", "normal"))
            vao = self.ctx.vertex_array(program, content, index_buffer=entry.ibo, index_element_size=4)
            entry.vaos[program.glo] = vao
        return vao

    def _drop(self, key: int):
        entry = self.entries.pop(key, None)
        if entry is not None:
            for vao in entry.vaos.values():
                vao.release()
            for buffer in (entry.vbo, entry.normals, entry.ibo):
                buffer.release()

    def release(self):
        for key in list(self.entries):
            self._drop(key)


@dataclass
class Target:
    """An FBO with an RGBA8 colour, an R32I triangle-id and a 24-bit depth attachment,
    and a buffer of −1s that resets the ids (glClear is undefined on integer buffers)."""

    fbo: moderngl.Framebuffer
    color: moderngl.Renderbuffer
    ids: moderngl.Texture
    depth: moderngl.Renderbuffer
    no_ids: moderngl.Buffer

    def release(self):
        for r in (self.fbo, self.color, self.ids, self.depth, self.no_ids):
            r.release()


@dataclass
class CountTarget:
    """An FBO with one R32F attachment for counting fragments with additive blending."""

    fbo: moderngl.Framebuffer
    counts: moderngl.Texture

    def release(self):
        self.fbo.release()
        self.counts.release()


class TargetCache:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.targets: dict = {}

    def frame(self, width: int, height: int) -> Target:
        key = ("frame", width, height)
        if key not in self.targets:
            size = (width, height)
            color = self.ctx.renderbuffer(size, 4, dtype="f1")
            ids = self.ctx.texture(size, 1, dtype="i4")
            ids.filter = (moderngl.NEAREST, moderngl.NEAREST)
            depth = self.ctx.depth_renderbuffer(size)
            fbo = self.ctx.framebuffer(color_attachments=[color, ids], depth_attachment=depth)
            no_ids = self.ctx.buffer(np.full(width * height, -1, np.int32))
            self.targets[key] = Target(fbo, color, ids, depth, no_ids)
        return self.targets[key]

    def counts(self, width: int, height: int) -> CountTarget:
        key = ("counts", width, height)
        if key not in self.targets:
            counts = self.ctx.texture((width, height), 1, dtype="f4")
            self.targets[key] = CountTarget(self.ctx.framebuffer(color_attachments=[counts]), counts)
        return self.targets[key]

    def release(self):
        for t in self.targets.values():
            t.release()
        self.targets.clear()
