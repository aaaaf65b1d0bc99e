"""GPU resources: mesh buffers uploaded once per Mesh object (meshes are immutable, so
identity is a safe cache key), textures once per Texture, and render targets and shadow
atlases for the few sizes used last (a bounded cache: rendering at ever new sizes must
not keep every old size's buffers)."""

from __future__ import annotations

import ctypes
import os
import resource
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import moderngl
import numpy as np

from shaderlab.derived import cube_levels, mesh_tangents, texture_levels
from shaderlab.gl.context import gl_function
from shaderlab.registry import CUBE_FACES, OUTPUTS, TEXTURE_FILTERS, WRAP_MODES
from shaderlab.scene import DEFAULT_OUTPUTS

ATTRIBUTES = {"position": "3f", "normal": "3f", "uv": "2f", "tangent": "4f", "corner": "3f"}
"""The vertex attributes the programs may declare. `corner` is the unit weight of a
primitive's vertex, (1, 0, 0), (0, 1, 0) or (0, 0, 1): a program that declares it (for
the barycentrics output) draws the mesh de-indexed, each primitive with its own vertices,
so that interpolating `corner` gives the perspective-correct barycentrics of the visible
primitive, clipped as every other attribute is."""


def mesh_elements(mesh) -> np.ndarray:
    """The index buffer's contents: the vertices of each primitive the mesh draws
    (faces, segments or points: registry.PRIMITIVES)."""
    return np.ascontiguousarray(mesh.elements, np.uint32)


def mesh_attribute(mesh, name: str) -> np.ndarray:
    """The per-vertex data behind each vertex attribute the programs use."""
    if name == "position":
        return mesh.positions
    if name == "normal":
        return mesh.normals
    if name == "uv":
        return mesh.uvs if mesh.uvs is not None else np.zeros((len(mesh.positions), 2))
    if name == "tangent":
        return mesh_tangents(mesh)
    if name == "corner":  # per de-indexed vertex: k-th vertex of its primitive -> unit vector k
        k = mesh.elements.shape[1]
        return np.eye(3)[np.tile(np.arange(k), len(mesh.elements))]
    raise KeyError(name)


def expanded_attribute(mesh, name: str) -> np.ndarray:
    """An attribute per vertex of each primitive in turn (no index buffer): what a program
    that declares `corner` draws from."""
    if name == "corner":
        return mesh_attribute(mesh, name)
    return np.asarray(mesh_attribute(mesh, name))[np.asarray(mesh.elements).ravel()]


@dataclass
class MeshBuffers:
    attributes: dict  # name -> moderngl.Buffer, made when a program first needs it
    ibo: moderngl.Buffer
    vaos: dict
    expanded: dict | None = None  # name -> moderngl.Buffer de-indexed (ATTRIBUTES' corner), on first need

    def release(self):
        for vao in self.vaos.values():
            vao.release()
        for buffer in list(self.attributes.values()) + list((self.expanded or {}).values()) + [self.ibo]:
            buffer.release()


class ObjectCache:
    """GL objects per immutable Python object (a Mesh, a Texture), keyed by identity. When
    the object is garbage-collected its entry leaves the cache at once (its id may be
    reused by the next object) and its GL objects are released at the next collect(),
    inside the renderer's current context; forget() does the same for an object that is
    still alive (drawn again, it is uploaded again)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.entries: dict = {}
        self.dead: list = []
        self.finalizers: dict[int, weakref.finalize] = {}

    def _keep(self, obj, entry):
        key = id(obj)
        self.entries[key] = entry
        self.finalizers[key] = weakref.finalize(obj, self._retire, key)

    def _retire(self, key: int):
        self.finalizers.pop(key, None)
        entry = self.entries.pop(key, None)
        if entry is not None:
            self.dead.append(entry)

    def forget(self, obj):
        """Release `obj`'s GL objects at the next collect(), though `obj` lives on."""
        finalizer = self.finalizers.get(id(obj))
        if finalizer is not None:
            finalizer.detach()  # one finalizer per upload: none piles up on a long-lived object
            self._retire(id(obj))

    def collect(self):
        """Release the GL objects of collected or forgotten entries (the context must be current)."""
        while self.dead:
            self.dead.pop().release()

    def release(self):
        for key in list(self.entries):
            self._retire(key)
        self.collect()


class MeshCache(ObjectCache):
    """Vertex and index buffers per Mesh (meshes are immutable, so identity is a safe key)."""

    def vao(self, program: moderngl.Program, mesh) -> moderngl.VertexArray:
        entry = self.entries.get(id(mesh))
        if entry is None:
            entry = MeshBuffers(attributes={}, ibo=self.ctx.buffer(mesh_elements(mesh)), vaos={})
            self._keep(mesh, entry)
        vao = entry.vaos.get(program.glo)
        if vao is None:
            expanded = "corner" in program  # the barycentrics output: every primitive its own vertices
            buffers = entry.expanded if expanded else entry.attributes
            if buffers is None:
                buffers = entry.expanded = {}
            content = []
            for name, fmt in ATTRIBUTES.items():
                if name in program:  # attributes a program does not use are optimised away
                    if name not in buffers:
                        data = (expanded_attribute if expanded else mesh_attribute)(mesh, name)
                        buffers[name] = self.ctx.buffer(np.ascontiguousarray(data, np.float32))
                    content.append((buffers[name], fmt, name))
            vao = (
                self.ctx.vertex_array(program, content)
                if expanded
                else self.ctx.vertex_array(program, content, index_buffer=entry.ibo, index_element_size=4)
            )
            entry.vaos[program.glo] = vao
        return vao


GL_NONE, GL_COLOR, GL_DEPTH, GL_COLOR_ATTACHMENT0 = 0, 0x1800, 0x1801, 0x8CE0
GL_PACK_INVERT_MESA = 0x8758


class FramebufferCalls:
    """The GL entry points moderngl does not wrap that frames need (looked up once per
    context): draw buffers with gaps, per-buffer clears (glClear is undefined on integer
    buffers) and GL_MESA_pack_invert, under which glReadPixels writes rows top first, so
    a Frame's arrays are read into directly, with no flipped copy."""

    def __init__(self, ctx: moderngl.Context):
        self.draw_buffers = gl_function(ctx, "glDrawBuffers", [ctypes.c_int, ctypes.POINTER(ctypes.c_uint)])
        self.clear_iv = gl_function(ctx, "glClearBufferiv", [ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_int)])
        self.clear_fv = gl_function(
            ctx, "glClearBufferfv", [ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_float)]
        )
        self.pixel_store = gl_function(ctx, "glPixelStorei", [ctypes.c_uint, ctypes.c_int])
        self.pack_invert = "GL_MESA_pack_invert" in ctx.extensions


@dataclass
class Target:
    """An FBO with one attachment per output asked for that a fragment shader writes
    (registry.Output.location: the RGBA8 colour, the R32I triangle ids), the 24-bit
    depth buffer every frame has for its depth test, and the draw buffers that send each
    fragment output location to its attachment, GL_NONE where that output was not asked
    for (so a program may write it: the write goes nowhere)."""

    fbo: moderngl.Framebuffer
    attachments: dict  # output name -> (renderbuffer, index among the FBO's colour attachments)
    depth: moderngl.Renderbuffer | None
    draw_buffers: tuple  # per fragment output location: GL_COLOR_ATTACHMENTi or GL_NONE
    gl: FramebufferCalls

    @property
    def color(self):
        return self.attachments["color"][0] if "color" in self.attachments else None

    def use(self):
        """Bind it for drawing, each fragment output location to its attachment."""
        self.fbo.use()  # which sets moderngl's own draw buffers, one per attachment in order
        self.gl.draw_buffers(len(self.draw_buffers), (ctypes.c_uint * len(self.draw_buffers))(*self.draw_buffers))

    def clear(self, background, depth: float = 1.0):
        """Each attachment to its output's `empty` value (the colour to `background`) and
        the depth to `depth` (the depth convention's clear value); the target must be bound (use())."""
        for name in self.attachments:
            output = OUTPUTS[name]
            if output.read[1][0] in "iu":  # an integer attachment (moderngl's "f1" is normalised)
                self.gl.clear_iv(GL_COLOR, output.location, (ctypes.c_int * 4)(*[int(output.empty)] * 4))
            else:
                value = background if output.empty == "background" else [float(output.empty)] * 4
                self.gl.clear_fv(GL_COLOR, output.location, (ctypes.c_float * 4)(*value))
        if self.depth is not None:
            self.gl.clear_fv(GL_DEPTH, 0, (ctypes.c_float * 1)(depth))

    def read(self, outputs, width: int, height: int) -> dict:
        """Each output named in `outputs` read into a new (H, W) + shape array, row 0 at
        the top: straight from glReadPixels (rows top first under GL_MESA_pack_invert;
        flipped after where a driver lacks it). Depth is read as GL_FLOAT, which Mesa
        converts exactly as d / (2²⁴ − 1) rounded to float32 (checked for all 2²⁴ values by
        tests/test_outputs.py)."""
        frames = {}
        if self.gl.pack_invert:
            self.gl.pixel_store(GL_PACK_INVERT_MESA, 1)
        try:
            for name in outputs:
                output = OUTPUTS[name]
                out = np.empty((height, width) + tuple(output.shape), output.dtype)
                components, dtype = output.read
                attachment = -1 if output.location is None else self.attachments[name][1]
                self.fbo.read_into(out, components=components, attachment=attachment, dtype=dtype)
                frames[name] = out if self.gl.pack_invert else np.flipud(out).copy()
        finally:
            if self.gl.pack_invert:
                self.gl.pixel_store(GL_PACK_INVERT_MESA, 0)
        return frames

    def release(self):
        for r in [self.fbo, self.depth] + [a for a, _ in self.attachments.values()]:
            if r is not None:
                r.release()


@dataclass
class CountTarget:
    """An FBO with one R32F attachment for counting fragments with additive blending."""

    fbo: moderngl.Framebuffer
    counts: moderngl.Texture

    def release(self):
        self.fbo.release()
        self.counts.release()


class LRUCache(OrderedDict):
    """At most `capacity` entries; adding one more releases (entry.release()) the one used
    least recently. Use it while the context is current."""

    def __init__(self, capacity: int):
        super().__init__()
        self.capacity = capacity

    def __getitem__(self, key):
        value = super().__getitem__(key)
        self.move_to_end(key)
        return value

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > self.capacity:
            _, evicted = self.popitem(last=False)
            evicted.release()

    def release(self):
        for value in self.values():
            value.release()
        self.clear()


TARGET_CACHE_SIZE = 6
"""Render targets kept: an MSAA frame uses three (single-sample, multisampled, resolved),
so this keeps the targets of two recent sizes of every kind."""

BYTES_PER_SAMPLE = 64
"""Host memory one frame costs per pixel (per sample under SSAA) on a software driver,
counted from the buffers involved: RGBA8 colour, R32I ids and 24/8 depth-stencil (12
bytes), the Frame's arrays read into (12), and SSAA's float resolve (32); rounded up."""

BYTES_PER_MSAA_SAMPLE = 8
"""Per pixel and sample of a multisampled colour and depth target."""


def available_memory() -> tuple:
    """(bytes this process can still allocate, what limits it): the least of the free
    memory (MemAvailable), the cgroup's memory.max less its usage, and the address-space
    and data-size limits (ulimit -v, -d) less what is in use; (None, None) if none is known."""
    limits = []
    try:
        with open("/proc/meminfo") as f:
            info = {line.split(":")[0]: int(line.split()[1]) * 1024 for line in f if line.split()}
        if "MemAvailable" in info:
            limits.append((info["MemAvailable"], "the machine's available memory (MemAvailable)"))
    except OSError:
        pass
    try:
        with open("/proc/self/cgroup") as f:
            group = next((line.strip().split(":", 2)[2] for line in f if line.startswith("0::")), None)
        if group is not None:
            base = os.path.join("/sys/fs/cgroup", group.lstrip("/"))
            with open(os.path.join(base, "memory.max")) as f:
                maximum = f.read().strip()
            if maximum != "max":
                with open(os.path.join(base, "memory.current")) as f:
                    used = int(f.read())
                limits.append((int(maximum) - used, "the cgroup's memory.max"))
    except (OSError, ValueError):
        pass
    try:
        with open("/proc/self/statm") as f:
            pages = [int(v) for v in f.read().split()]
        page = os.sysconf("SC_PAGE_SIZE")
        in_use = {"RLIMIT_AS": pages[0] * page, "RLIMIT_DATA": pages[5] * page}
        for name, hint in (("RLIMIT_AS", "ulimit -v"), ("RLIMIT_DATA", "ulimit -d")):
            soft, _ = resource.getrlimit(getattr(resource, name))
            if soft != resource.RLIM_INFINITY:
                limits.append((soft - in_use[name], f"the process's {name} limit ({hint})"))
    except (OSError, ValueError, AttributeError):
        pass
    return min(limits) if limits else (None, None)


def check_frame_memory(width: int, height: int, msaa_samples: int = 1):
    """Refuse a frame whose buffers would not fit in the memory this process may use,
    before any is allocated: a software driver that runs out mid-frame crashes the process
    rather than reporting GL_OUT_OF_MEMORY."""
    pixels = width * height
    need = pixels * BYTES_PER_SAMPLE + (pixels * msaa_samples * BYTES_PER_MSAA_SAMPLE if msaa_samples > 1 else 0)
    free, limit = available_memory()
    if free is not None and need > free:
        raise MemoryError(
            f"a {width}×{height} frame needs about {need / 2**30:.2f} GiB, but only "
            f"{max(free, 0) / 2**30:.2f} GiB can be allocated, limited by {limit}: render a "
            f"smaller frame, or free memory or raise that limit"
        )


class TargetCache:
    """Render targets per (kind, size, outputs), the TARGET_CACHE_SIZE used last. A target
    is made only after check_frame_memory says it fits: a software driver that runs out
    while allocating one crashes the process. (Once made, a frame allocates only its
    numpy arrays, which raise MemoryError like any other.)"""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.targets = LRUCache(TARGET_CACHE_SIZE)
        self.gl = FramebufferCalls(ctx)

    def frame(self, width: int, height: int, outputs=DEFAULT_OUTPUTS) -> Target:
        """The target for `outputs` (names in registry.OUTPUTS): an attachment for each
        that a shader writes, in location order, and the depth buffer."""
        at = {o.location: o for o in (OUTPUTS[name] for name in outputs) if o.location is not None}
        located = tuple(at[location] for location in sorted(at))
        key = ("frame", width, height, tuple(output.name for output in located))
        if key not in self.targets:
            check_frame_memory(width, height)
            size = (width, height)
            attachments = {
                output.name: (self.ctx.renderbuffer(size, output.attached or output.read[0], dtype=output.read[1]), k)
                for k, output in enumerate(located)
            }
            depth = self.ctx.depth_renderbuffer(size)
            fbo = self.ctx.framebuffer(color_attachments=[a for a, _ in attachments.values()], depth_attachment=depth)
            draw_buffers = [GL_NONE] * (max(at, default=-1) + 1)
            for location, output in at.items():
                draw_buffers[location] = GL_COLOR_ATTACHMENT0 + attachments[output.name][1]
            self.targets[key] = Target(fbo, attachments, depth, tuple(draw_buffers), self.gl)
        return self.targets[key]

    def multisampled(self, width: int, height: int, samples: int) -> Target:
        """n-sample colour and depth renderbuffers (no ids: MSAA changes colour only)."""
        key = ("msaa", width, height, samples)
        if key not in self.targets:
            size = (width, height)
            check_frame_memory(width, height, samples)
            color = self.ctx.renderbuffer(size, 4, samples=samples, dtype="f1")
            depth = self.ctx.depth_renderbuffer(size, samples=samples)
            fbo = self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
            self.targets[key] = Target(fbo, {"color": (color, 0)}, depth, (GL_COLOR_ATTACHMENT0,), self.gl)
        return self.targets[key]

    def resolved(self, width: int, height: int) -> Target:
        """A single-sample colour-only FBO that a multisampled one resolves into."""
        key = ("resolved", width, height)
        if key not in self.targets:
            color = self.ctx.renderbuffer((width, height), 4, dtype="f1")
            self.targets[key] = Target(
                self.ctx.framebuffer(color_attachments=[color]),
                {"color": (color, 0)},
                None,
                (GL_COLOR_ATTACHMENT0,),
                self.gl,
            )
        return self.targets[key]

    def counts(self, width: int, height: int) -> CountTarget:
        key = ("counts", width, height)
        if key not in self.targets:
            check_frame_memory(width, height)
            counts = self.ctx.texture((width, height), 1, dtype="f4")
            self.targets[key] = CountTarget(self.ctx.framebuffer(color_attachments=[counts]), counts)
        return self.targets[key]

    def release(self):
        self.targets.release()


GL_TEXTURE_2D = 0x0DE1
GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T = 0x2802, 0x2803
GL_TEXTURE_MIN_LOD, GL_TEXTURE_MAX_LOD, GL_TEXTURE_LOD_BIAS = 0x813A, 0x813B, 0x8501
GL_TEXTURE_BASE_LEVEL, GL_TEXTURE_MAX_LEVEL = 0x813C, 0x813D
SCRATCH_UNIT = 15


class TextureCache(ObjectCache):
    """GL textures per Texture object, with every mip level uploaded from the reference's
    own pyramid (never glGenerateMipmap's, whose filter is up to the driver), and the
    sampling state (filter, wrap, LOD bias and range) set explicitly."""

    def __init__(self, ctx: moderngl.Context):
        super().__init__(ctx)
        self._parameteri = gl_function(ctx, "glTexParameteri", [ctypes.c_uint, ctypes.c_uint, ctypes.c_int])
        self._parameterf = gl_function(ctx, "glTexParameterf", [ctypes.c_uint, ctypes.c_uint, ctypes.c_float])

    def get(self, texture) -> moderngl.Texture:
        key = id(texture)
        if key in self.entries:
            return self.entries[key]
        limit = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 0))
        if limit and max(texture.size) > limit:
            raise ValueError(
                f"texture {texture.name!r} is {texture.size[0]}×{texture.size[1]} texels; this driver "
                f"({self.ctx.info.get('GL_RENDERER', '?')}) takes at most {limit} per side "
                f"(GL_MAX_TEXTURE_SIZE): scale it down"
            )
        levels = texture_levels(texture)
        base = levels[0]
        tex = self.ctx.texture((base.shape[1], base.shape[0]), 4, np.ascontiguousarray(base))
        if len(levels) > 1:
            tex.build_mipmaps(0, len(levels) - 1)  # allocates the levels; each is overwritten below
            for k, level in enumerate(levels[1:], start=1):
                tex.write(np.ascontiguousarray(level), level=k)
        tex.filter = tuple(getattr(moderngl, name) for name in TEXTURE_FILTERS[texture.filter].gl_filter)
        tex.anisotropy = 1.0
        tex.use(SCRATCH_UNIT)  # glTexParameter acts on the active unit; keep the drawing units' bindings
        self._parameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, WRAP_MODES[texture.wrap].gl_enum)
        self._parameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, WRAP_MODES[texture.wrap].gl_enum)
        self._parameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0)
        self._parameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
        self._parameterf(GL_TEXTURE_2D, GL_TEXTURE_MIN_LOD, texture.min_lod)
        self._parameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_LOD, texture.max_lod)
        self._parameterf(GL_TEXTURE_2D, GL_TEXTURE_LOD_BIAS, texture.lod_bias)
        self._keep(texture, tex)
        return tex


GL_READ_FRAMEBUFFER, GL_DRAW_FRAMEBUFFER = 0x8CA8, 0x8CA9
GL_DEPTH_BUFFER_BIT, GL_NEAREST = 0x100, 0x2600
MAX_ATLAS = 16384


@dataclass
class ShadowAtlas:
    """All shadow-map faces of a frame as tiles of one depth texture, and the R×R depth
    FBO each face is rendered into first (its viewport at the origin, exactly as the
    reference rasterizes it) before its depth is blitted, unchanged, into its tile. An
    atlas of one face is its own face FBO: rendered into directly, nothing blitted."""

    resolution: int
    faces: int
    columns: int
    texture: moderngl.Texture
    atlas_fbo: moderngl.Framebuffer
    face_depth: moderngl.Texture
    face_fbo: moderngl.Framebuffer

    def tile(self, face: int) -> tuple:
        return (face % self.columns) * self.resolution, (face // self.columns) * self.resolution

    @property
    def direct(self) -> bool:
        """One face: the atlas is the face buffer, no blit."""
        return self.face_fbo is self.atlas_fbo

    def release(self):
        for r in (self.atlas_fbo, self.texture) + (() if self.direct else (self.face_fbo, self.face_depth)):
            r.release()


SHADOW_ATLAS_CACHE_SIZE = 2


class ShadowAtlasCache:
    """Shadow atlases per (resolution, face count), the SHADOW_ATLAS_CACHE_SIZE used last."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.atlases = LRUCache(SHADOW_ATLAS_CACHE_SIZE)
        self._bind = gl_function(ctx, "glBindFramebuffer", [ctypes.c_uint, ctypes.c_uint])
        self._blit = gl_function(ctx, "glBlitFramebuffer", [ctypes.c_int] * 8 + [ctypes.c_uint, ctypes.c_uint])

    def get(self, resolution: int, faces: int) -> ShadowAtlas:
        key = (resolution, faces)
        if key not in self.atlases:
            columns = max(1, min(faces, MAX_ATLAS // resolution))
            rows = -(-faces // columns)
            if rows * resolution > MAX_ATLAS:
                raise ValueError(
                    f"{faces} shadow-map faces of {resolution}² do not fit a {MAX_ATLAS}² atlas; "
                    f"lower shadow_resolution"
                )
            texture = self.ctx.depth_texture((columns * resolution, rows * resolution))
            atlas_fbo = self.ctx.framebuffer(depth_attachment=texture)
            if faces == 1:
                face_depth, face_fbo = texture, atlas_fbo
            else:
                face_depth = self.ctx.depth_texture((resolution, resolution))
                face_fbo = self.ctx.framebuffer(depth_attachment=face_depth)
            self.atlases[key] = ShadowAtlas(resolution, faces, columns, texture, atlas_fbo, face_depth, face_fbo)
        return self.atlases[key]

    def blit_face(self, atlas: ShadowAtlas, face: int):
        """Copy the face FBO's depth into the face's tile (NEAREST: the 24-bit values as they are)."""
        R = atlas.resolution
        x, y = atlas.tile(face)
        self._bind(GL_READ_FRAMEBUFFER, atlas.face_fbo.glo)
        self._bind(GL_DRAW_FRAMEBUFFER, atlas.atlas_fbo.glo)
        self._blit(0, 0, R, R, x, y, x + R, y + R, GL_DEPTH_BUFFER_BIT, GL_NEAREST)

    def release(self):
        self.atlases.release()


GL_TEXTURE_CUBE_MAP = 0x8513
GL_TEXTURE_WRAP_R = 0x8072
GL_CLAMP_TO_EDGE = 0x812F
GL_RGBA, GL_UNSIGNED_BYTE = 0x1908, 0x1401


class CubeMapCache(ObjectCache):
    """GL cube-map textures per CubeMap object: every face's mip levels uploaded from the
    model's own chain (derived.cube_levels), faces in registry.CUBE_FACES order, the
    filter of the CubeMap, clamped to the edge (seamless filtering, which the renderer
    switches on, reads across the edges instead)."""

    def __init__(self, ctx: moderngl.Context):
        super().__init__(ctx)
        self._parameteri = gl_function(ctx, "glTexParameteri", [ctypes.c_uint, ctypes.c_uint, ctypes.c_int])
        self._sub_image = gl_function(
            ctx,
            "glTexSubImage2D",
            [ctypes.c_uint, ctypes.c_int] + [ctypes.c_int] * 4 + [ctypes.c_uint] * 2 + [ctypes.c_void_p],
        )

    def get(self, cube) -> moderngl.TextureCube:
        key = id(cube)
        if key in self.entries:
            return self.entries[key]
        limit = int(self.ctx.info.get("GL_MAX_CUBE_MAP_TEXTURE_SIZE", 0))
        if limit and cube.size > limit:
            raise ValueError(
                f"cube map {cube.name!r} has {cube.size}² faces; this driver ({self.ctx.info.get('GL_RENDERER', '?')}) "
                f"takes at most {limit} (GL_MAX_CUBE_MAP_TEXTURE_SIZE): make it smaller"
            )
        levels = cube_levels(cube)
        tex = self.ctx.texture_cube((cube.size, cube.size), 4, np.ascontiguousarray(levels[0]))
        tex.use(SCRATCH_UNIT)  # glTexParameter and glTexSubImage2D act on the active unit's binding
        if len(levels) > 1:
            tex.build_mipmaps(0, len(levels) - 1)  # allocates the levels; each is overwritten below
            for k, level in enumerate(levels[1:], start=1):
                for face, record in enumerate(CUBE_FACES.values()):
                    data = np.ascontiguousarray(level[face])
                    n = data.shape[0]
                    self._sub_image(record.target, k, 0, 0, n, n, GL_RGBA, GL_UNSIGNED_BYTE, data.ctypes.data)
        tex.filter = tuple(getattr(moderngl, name) for name in TEXTURE_FILTERS[cube.filter].gl_filter)
        tex.anisotropy = 1.0
        for wrap in (GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R):
            self._parameteri(GL_TEXTURE_CUBE_MAP, wrap, GL_CLAMP_TO_EDGE)
        self._parameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_BASE_LEVEL, 0)
        self._parameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
        self._keep(cube, tex)
        return tex
