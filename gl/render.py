"""The GPU renderer: the same face as reference.render."""

from __future__ import annotations

import dataclasses
import os
import threading
import weakref

import numpy as np

from shaderlab import conventions
from shaderlab.derived import mesh_shading, resolve_ssaa
from shaderlab.gl import passes, probe_cache, probes
from shaderlab.gl.context import check_process, create_context
from shaderlab.gl.programs import ProgramCache
from shaderlab.gl.resources import CubeMapCache, ShadowAtlasCache, TargetCache, TextureCache
from shaderlab.gl.tessellation import PatchMeshCache, TessellationSupport
from shaderlab.registry import ILLUMINATIONS, OUTPUTS, SHADING_MODES, TEXTURE_FILTERS
from shaderlab.scene import Frame, RenderOptions, Scene

AUXILIARY_PROGRAMS = ("shadow_depth", "coverage_count", "skybox")
"""Programs that are not a shading mode's: the shadow pass's, the fragment counter's and the
skybox's."""


class RendererReleased(RuntimeError):
    """A call on a Renderer after its release()."""


def _release_context(ctx, pid: int):
    """Destroy a GL context and, with it, every object made in it (a Renderer's finalizer:
    it may run in any thread, while another context is current there; destroying a
    context that is not current changes nothing else). Not in a forked child (process
    `pid` made it): the driver would hang there, and the parent still owns the context."""
    if os.getpid() == pid:
        ctx.release()


class Renderer:
    """One GL context with its compiled programs, uploaded meshes and render targets,
    kept for repeated renders.

    backend: a name in context.BACKENDS ("egl", "native", "osmesa") or None (the first that
    works, in that order);
    device: the EGL device index. programs: replace programs by a .glsl path (or the name
    of another program in shaders/), keyed by shading mode (registry.SHADING_MODES) or by
    one of AUXILIARY_PROGRAMS, e.g. {"unlit": "my_unlit.glsl"}. refresh_probes: run the
    capability probes even where the probe cache holds this driver's record, and rewrite it
    (gl/probe_cache.find; `shaderlab doctor --refresh`).

    Threads: a Renderer may be shared by threads. A GL context can be current in only one
    thread at a time, so every call holds the renderer's lock for its whole length: calls
    from several threads run one after another and each gets its own, correct frame. For
    renders that run at the same time, give each thread its own Renderer.

    Lifetime: release() (or leaving a `with` block) frees the context and everything in
    it at once; a Renderer dropped without it frees them when it is garbage-collected.
    Any call after release() raises RendererReleased.
    """

    def __init__(
        self,
        backend: str | None = None,
        device: int | None = None,
        programs: dict | None = None,
        refresh_probes: bool = False,
    ):
        programs = dict(programs or {})
        unknown = sorted(set(programs) - set(SHADING_MODES) - set(AUXILIARY_PROGRAMS))
        if unknown:
            raise ValueError(
                f"programs={{...}}: {', '.join(map(repr, unknown))} is not a program to replace; "
                f"the keys are shading modes ({', '.join(SHADING_MODES)}) or "
                f"{', '.join(AUXILIARY_PROGRAMS)}"
            )
        self.replacements = {}
        self._drawn_with: set = set()  # program keys requested since the last render began
        self.last_programs: frozenset = frozenset()
        self.ctx, self.info = create_context(backend, device)
        self._pid = os.getpid()  # a forked child refuses to use it (context.check_process)
        self._lock = threading.Lock()
        self._finalizer = weakref.finalize(self, _release_context, self.ctx, self._pid)
        self._capabilities = probes.Capabilities()  # what is assumed until the probes say otherwise
        self._settling: set = set()  # features whose deferred probe is running (unavailable())
        self.programs = ProgramCache(self.ctx, self._capabilities)
        self.meshes = PatchMeshCache(self.ctx, self.programs)  # PatchMeshes tessellated on the GPU
        self.textures = TextureCache(self.ctx)
        self.cube_maps = CubeMapCache(self.ctx)
        self.targets = TargetCache(self.ctx)
        self.shadow_atlases = ShadowAtlasCache(self.ctx)
        self._max_side = int(self.ctx.info.get("GL_MAX_RENDERBUFFER_SIZE", 0)) or None
        self.profile = self.profile_named(conventions.profile_for_renderer(self.info.renderer).name)
        try:  # our own programs, before any replacement: they test the driver, not the user's files
            self.capabilities = probe_cache.find(self, refresh=refresh_probes)
        except Exception:
            self.release()
            raise
        self.profile = self.profile_named(self.profile.name)  # with the probed fill rule
        self.replacements = programs

    @property
    def capabilities(self) -> probes.Capabilities:
        """What the probes found on this driver and the workarounds they switched on
        (gl/probes.py): what frames are drawn by. Set by probes.run, as it goes (or at once from
        the probe cache); the program cache is handed each new record."""
        return self._capabilities

    @capabilities.setter
    def capabilities(self, capabilities: probes.Capabilities):
        self._capabilities = self.programs.capabilities = capabilities

    @property
    def probes(self) -> tuple:
        """capabilities.results, read-only: the ProbeResult of each probe, in probes.PROBES
        order (what `shaderlab doctor` prints and the tests' session renderer reports)."""
        return self._capabilities.results

    def profile_named(self, name: str) -> conventions.Profile:
        """The conventions profile `name` with what this context reports in place of the
        registered values (conventions.Profile.for_context): `self.profile` is the one the
        driver matches."""
        return conventions.PROFILES[name].for_context(
            driver=self.info.renderer,
            subpixel_bits=self.info.subpixel_bits,
            fill_rule=self._capabilities.fill_rule,
            gl_version=self.info.gl_version,
            stages=probes.stages(self.info.gl_version),
            max_samples=self.info.max_samples,
        )

    def unavailable(self, feature: str) -> str | None:
        """Why `feature` (a probe's feature, e.g. "msaa") does not work here, or None
        (also while probing: nothing is unavailable before its probe has said so). A
        deferred probe of the feature (the ray tracer's) runs now, once per driver."""
        if feature not in self._settling and probes.pending(self._capabilities, feature):
            self._settling.add(feature)  # its own check may render, and so ask again
            try:
                probe_cache.settle(self, feature)
            finally:
                self._settling.discard(feature)
        return self._capabilities.unavailable.get(feature)

    def require(self, feature: str):
        """Raise probes.ProbeError, naming the driver and what failed, unless `feature` works."""
        reason = self.unavailable(feature)
        if reason:
            raise probes.ProbeError(f"{self.info.renderer} ({self.info.backend}) cannot do this: {reason}")

    def _current(self):
        """Hold the lock and make the context current for one call (see the class
        docstring). Never nest these: leaving the inner one would leave no context current."""
        return _Current(self)

    @property
    def tessellation(self) -> TessellationSupport:
        """Whether PatchMeshes are tessellated on the GPU here (probed on first use)."""
        with self._current():
            return self.meshes.support

    def program(self, key: str, defines: dict | None = None, primitive: str = "triangles"):
        """The compiled program for a shading mode or an auxiliary program, with `defines`,
        for drawing `primitive`s (a PRIMITIVES name: the input of a pass-through geometry
        stage, where the driver needs one): the user's replacement if one was given (its
        uniforms checked when it is compiled, programs.check_interface), else the mode's own."""
        name = self.replacements.get(key) or (SHADING_MODES[key].program if key in SHADING_MODES else key)
        self._drawn_with.add(key)
        return self.programs.get(name, defines, primitive)

    def render(self, scene: Scene, options: RenderOptions | None = None) -> Frame:
        """The frame of `scene`; `last_programs` then holds the program keys it drew with
        (so a caller can tell a replacement that was never compiled: the scene has no use for it)."""
        options = options or RenderOptions()
        illumination = ILLUMINATIONS[options.illumination]
        if illumination.max_depth:  # the global model: traced (gl/raytrace.py)
            from shaderlab.gl import raytrace  # with its BVH: imported only for frames that trace

            with self._current():
                self._check_frame(options)
                self._drawn_with = set()
                frame = raytrace.render_traced(self, _drawable(scene), options)
                self.last_programs = frozenset(self._drawn_with)
                return frame
        if not illumination.gpu:
            raise ValueError(
                f"RenderOptions.illumination={options.illumination!r} is not rendered on the GPU: "
                f"{illumination.description}; render it with shaderlab.reference.render, or use "
                f"{', '.join(repr(m.name) for m in ILLUMINATIONS.values() if m.gpu)} here"
            )
        with self._current():
            self._check_frame(options)
            self._drawn_with = set()
            frame = self._render(_drawable(scene), options, _mesh_ids(scene))
            self.last_programs = frozenset(self._drawn_with)
            return frame

    def _check_frame(self, options: RenderOptions):
        """Refuse, before anything is allocated, a frame this driver cannot hold: sides
        over GL_MAX_RENDERBUFFER_SIZE. (Its memory is checked when its target is made,
        resources.TargetCache.)"""
        grid = options.sample_grid if options.ssaa > 1 else options
        if self._max_side and max(grid.width, grid.height) > self._max_side:
            samples = f" ({options.ssaa}×{options.ssaa} samples per pixel)" if options.ssaa > 1 else ""
            raise ValueError(
                f"a {grid.width}×{grid.height} render target{samples} is larger than this driver "
                f"({self.info.renderer}) allows: at most {self._max_side} pixels per side "
                f"(GL_MAX_RENDERBUFFER_SIZE)"
            )

    def _render(self, scene: Scene, options: RenderOptions, mesh_ids) -> Frame:
        if options.ssaa > 1:
            return resolve_ssaa(self._render(scene, options.sample_grid, mesh_ids), options.ssaa)
        if options.msaa:
            return self._render_msaa(scene, options, mesh_ids)
        if any(OUTPUTS[name].kind == "float" for name in options.outputs):
            self.require("float outputs")
        target = self.targets.frame(options.width, options.height, options.outputs)
        self._draw(scene, options, target, mesh_ids)
        return Frame(
            **target.read(options.outputs, options.width, options.height),
            depth_clear=conventions.DEPTH_CONVENTIONS[options.depth_convention].clear,
        )

    def _draw(self, scene: Scene, options: RenderOptions, target, mesh_ids):
        """Release what was collected, render the shadow maps if asked, then the frame
        with the program variants for the outputs asked for and the frame's lighting."""
        for mesh in scene.meshes:  # the sampler's linear filtering, where its probe failed with no alternative
            for texture in (mesh.material.texture, mesh.material.normal_map):
                if texture is not None and any("LINEAR" in f for f in TEXTURE_FILTERS[texture.filter].gl_filter):
                    self.require("linear filters")
        self.meshes.collect()
        self.textures.collect()
        self.cube_maps.collect()
        defines, shadows = passes.output_defines(options.outputs), None
        ours, lighting = {}, {}  # for our own programs only: the frame's shadow layout; each mode's lighting
        if options.shadows and scene.lights:
            self.require(options.shadow_filter)
            code = passes.shadow_filter_code(options, self._capabilities)
            shadows = passes.shadow_pass(
                self.ctx, self.program("shadow_depth"), self.meshes, self.shadow_atlases, scene, options
            ) + (code,)
            defines.update(SHADOWS=1, SHADOW_FILTER=code)
            ours.update(passes.shadow_defines(shadows[1], options))

        def program_for(mesh):
            mode = mesh_shading(mesh, options)
            own = mode not in self.replacements
            if own and mode not in lighting:
                lighting[mode] = passes.lighting_defines(scene, options, mode)
            return self.program(
                mode,
                {
                    **defines,
                    **(ours if own else {}),
                    **(lighting[mode] if own else {}),
                    **passes.texture_defines(mesh.material, self._capabilities),
                    **passes.environment_defines(scene, mesh.material),
                },
                mesh.primitive,
            )

        environment = None
        if scene.environment is not None or any(m.material.global_terms for m in scene.meshes):
            sky = self.program("skybox", passes.environment_defines(scene)) if scene.environment is not None else None
            environment = (self.cube_maps, sky)
        passes.forward_pass(
            self.ctx, program_for, self.meshes, self.textures, target, scene, options, shadows, mesh_ids, environment
        )

    def _render_msaa(self, scene: Scene, options: RenderOptions, mesh_ids) -> Frame:
        """Colour multisampled with n samples and resolved by the driver; depth and ids (if
        asked for) are those of the ordinary single-sample render (MSAA changes colour only)."""
        self.require("msaa")
        if options.msaa > self.info.max_samples:
            raise ValueError(
                f"msaa={options.msaa}: this driver ({self.info.renderer}) offers at most "
                f"{self.info.max_samples} samples"
            )
        W, H = options.width, options.height
        others = tuple(name for name in options.outputs if name != "color")
        single = self._render(scene, options.with_(msaa=0, outputs=others), mesh_ids) if others else Frame()
        if "color" not in options.outputs:
            return single
        target = self.targets.multisampled(W, H, options.msaa)
        self._draw(scene, options.with_(outputs=("color",)), target, mesh_ids)
        resolved = self.targets.resolved(W, H)
        self.ctx.copy_framebuffer(resolved.fbo, target.fbo)
        return dataclasses.replace(single, **resolved.read(("color",), W, H))

    def shadow_maps(self, scene: Scene, options: RenderOptions) -> list:
        """Each light's shadow-map faces as rendered here: a list of (F, R, R) int64 arrays
        of stored 24-bit depths, row 0 at the bottom (texel order): the twin of
        reference.shadow.render_shadow_map(...).depth. (A frame never reads its maps back;
        this does, on request.)"""
        with self._current():
            self.meshes.collect()
            atlas, faces, _ = passes.shadow_pass(
                self.ctx, self.program("shadow_depth"), self.meshes, self.shadow_atlases, _drawable(scene), options
            )
            R = options.shadow_resolution
            out = []
            for first, count in faces:
                maps = np.empty((count, R, R), np.uint32)
                for k in range(count):
                    x, y = atlas.tile(first + k)
                    atlas.atlas_fbo.read_into(maps[k], viewport=(x, y, R, R), attachment=-1, dtype="u4")
                np.right_shift(maps, 32 - conventions.DEPTH_BITS, out=maps)  # the 32-bit unorm to the stored bits
                out.append(maps.astype(np.int64))
            return out

    def coverage_count(self, scene: Scene, options: RenderOptions | None = None) -> np.ndarray:
        """How many fragments each pixel receives, no depth test: (H, W) int32, row 0 at the top."""
        options = options or RenderOptions()
        W, H = options.width, options.height
        with self._current():
            self._check_frame(options.with_(ssaa=1, msaa=0))
            self.meshes.collect()
            target = self.targets.counts(W, H)
            passes.coverage_pass(
                self.ctx, self.program("coverage_count"), self.meshes, target, _drawable(scene), options
            )
            counts = np.frombuffer(target.fbo.read(components=1, dtype="f4"), np.float32).reshape(H, W)
        return np.rint(counts[::-1]).astype(np.int32)

    def forget(self, meshes):
        """Free the GPU copies of these meshes and their textures now, though the caller
        keeps them alive (a job holding many scenes, done with some): drawn again, they are
        uploaded again. Meshes are otherwise kept uploaded for as long as they live."""
        with self._lock:
            for mesh in meshes:
                self.meshes.forget(mesh)
                for texture in (mesh.material.texture, mesh.material.normal_map):
                    if texture is not None:
                        self.textures.forget(texture)

    @property
    def released(self) -> bool:
        return not self._finalizer.alive

    def release(self):
        """Free the context and everything made in it; calling it again does nothing. In
        a forked child it only forgets the context (its parent's, which the driver there
        cannot touch without hanging)."""
        if os.getpid() != self._pid:
            self._finalizer.detach()
            return
        with self._lock:
            if self.released:
                return
            with self.ctx:
                self.meshes.release()
                self.textures.release()
                self.cube_maps.release()
                self.targets.release()
                self.shadow_atlases.release()
                self.programs.release()
            self._finalizer()  # releases the context, once

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def _drawable(scene: Scene) -> Scene:
    """The scene without its meshes that draw nothing (no faces, segments or points: GL
    has no empty buffers); the scene's primitive ids are unchanged, since those meshes
    have no primitives."""
    if all(m.primitive_count for m in scene.meshes):
        return scene
    return Scene(
        meshes=tuple(m for m in scene.meshes if m.primitive_count),
        lights=scene.lights,
        camera=scene.camera,
        environment=scene.environment,
    )


def _mesh_ids(scene: Scene) -> tuple:
    """The index in scene.meshes of each mesh _drawable(scene) keeps (the mesh_id output)."""
    return tuple(k for k, m in enumerate(scene.meshes) if m.primitive_count)


class _Current:
    """The context manager of Renderer._current: the lock, then the context."""

    def __init__(self, renderer: Renderer):
        self.renderer = renderer

    def __enter__(self):
        r = self.renderer
        check_process(r._pid)  # before the lock, which a parent's thread may have held at the fork
        r._lock.acquire()
        if r.released:
            r._lock.release()
            raise RendererReleased(
                "this Renderer has been released (release() or the end of its `with` block); make a new one"
            )
        try:
            r.ctx.__enter__()
        except BaseException:
            r._lock.release()
            raise

    def __exit__(self, *exc):
        try:
            self.renderer.ctx.__exit__(*exc)
        finally:
            self.renderer._lock.release()


_default: Renderer | None = None
_default_lock = threading.Lock()


def default_renderer() -> Renderer:
    """The Renderer that gl.render and gl.coverage_count share (made on first use, once,
    whichever thread asks first; a released one is replaced)."""
    global _default
    check_process()  # a forked child: the error, not a wait on a lock held at the fork
    with _default_lock:
        if _default is None or _default.released:
            _default = Renderer()
        return _default


def render(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """Render `scene` on the GPU with a shared default Renderer."""
    return default_renderer().render(scene, options)


def coverage_count(scene: Scene, options: RenderOptions | None = None) -> np.ndarray:
    return default_renderer().coverage_count(scene, options)
