"""shaderlab's GPU path against its floor and its peer, interleaved frame by frame in one
process: the bunny Loop-subdivided 2 and 3 times (58,784 and 235,136 triangles), at 512²
and 1024², lit by one directional light ("lit"), by one attenuated point light ("point"),
and shadowed under the directional light (2048² map, 3×3 PCF).

  shaderlab  gl.Renderer.render, Phong, asking for colour and depth (and with ids).
  bare       the floor: a minimal moderngl Phong script, the same buffers uploaded once,
             the same lighting formula for one light, reading the same outputs into numpy
             (rows top first as flipped views, depth as float; ids cleared to −1).
  pyrender   pyrender 0.1.45 when installed (PYOPENGL_PLATFORM=egl), its colour and depth
             read back, two ways. Its defaults: 4× MSAA and back faces culled (its
             materials are one-sided), against shaderlab's (no MSAA, nothing culled).
             Equal work: both cull back faces, at 1× (pyrender's MSAA patched off) and at
             4× MSAA (shaderlab's msaa=4: colour multisampled, depth from a 1× pass).

Each frame every contestant renders once, in a shuffled order; the medians of the times and
of the per-frame ratios (same frame, same machine load) are printed. Then the read-back
paths (straight into the arrays, or through a pixel-pack buffer) and the shadow path's
parts: the map pass, the PCF filter, the atlas blit, a point light's six faces; the
programs compiled for the frame against the same programs driven by uniforms; and the lit
rows' gap split, in shaderlab's own context, into the path around the draw and the program.

    python benchmarks/peers.py [--frames 15] [--rows 58k-512-lit,...]
"""

from __future__ import annotations

import argparse
import ctypes
import os
import random
import statistics
import sys
import time

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")  # pyrender's headless platform, before it is imported

import moderngl  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402

from shaderlab import gl  # noqa: E402
from shaderlab.data import BUNNY  # noqa: E402
from shaderlab.derived import eye_position, light_cameras, mvp_matrix
from shaderlab.geometry import loop_subdivide  # noqa: E402
from shaderlab.gl.context import gl_function  # noqa: E402
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene  # noqa: E402

SIZES = (512, 1024)
LEVELS = {"58k": 2, "235k": 3}
KINDS = ("lit", "point", "shadowed")
SHADOW_RESOLUTION = 2048
MATERIAL = Material(color=(0.8, 0.7, 0.6), ka=0.1, kd=0.8, ks=0.4, shininess=32.0)
LIGHT = DirectionalLight(direction=(-0.4, -1.0, -0.6), intensity=1.0)
POINT = PointLight(position=(6.0, 16.0, 12.0), intensity=1.6, attenuation=(1.0, 0.02, 0.002))
"""The "point" rows' light: above and in front of the bunny (which spans about 10 units),
attenuated by 1 / (1 + 0.02·d + 0.002·d²), about 0.5 at the bunny."""


def bunny(level: int) -> Mesh:
    b = Mesh.load(BUNNY)
    v, f = loop_subdivide(b.positions.astype(np.float64), b.faces.astype(np.int64), iterations=level)
    return Mesh(positions=v, faces=f, material=MATERIAL)


def scene_of(mesh: Mesh, kind: str = "lit") -> Scene:
    """The bunny framed, lit by LIGHT (directional), or by POINT for the "point" rows."""
    return Scene(
        meshes=(mesh,),
        lights=(POINT if kind == "point" else LIGHT,),
        camera=Camera.framing(mesh.bounds, direction=(0.2, 0.3, 1.0), fov_y=30.0),
    )


def options_for(renderer, size: int, kind: str, outputs) -> RenderOptions:
    return RenderOptions(
        width=size,
        height=size,
        shading="phong",
        profile=renderer.profile,
        outputs=outputs,
        shadows=kind == "shadowed",
        shadow_resolution=SHADOW_RESOLUTION,
        shadow_filter="pcf",
        shadow_pcf_size=3,
    )


# --- the floor ---------------------------------------------------------------------------------

BARE_VERTEX = """#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 mvp;
out vec3 v_position;
out vec3 v_normal;
void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_position = position;
    v_normal = normal;
}
"""

BARE_FRAGMENT = """#version 330 core
uniform vec3 light_direction, light_radiance, eye, color;
uniform float ka, kd, ks, shininess;
#if defined POINT_LIGHT
uniform vec3 light_position, attenuation;
#endif
#if defined SHADOWED
uniform sampler2D shadow_map;
uniform mat4 light_matrix;
uniform float bias, slope_bias;
#endif
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
#if defined IDS
layout(location = 1) out int frag_id;
#endif
void main() {
    vec3 n = normalize(v_normal);
#if defined POINT_LIGHT
    vec3 to_light = light_position - v_position;
    float d = length(to_light);
    vec3 l = to_light / d;
    vec3 radiance = light_radiance / (attenuation.x + attenuation.y * d + attenuation.z * d * d);
#else
    vec3 l = normalize(-light_direction);
    vec3 radiance = light_radiance;
#endif
    vec3 v = normalize(eye - v_position);
    float nl = dot(n, l);
    vec3 lit = kd * color * radiance * max(nl, 0.0);
    if (nl > 0.0) {
        lit += ks * pow(max(dot(2.0 * nl * n - l, v), 0.0), shininess) * radiance;
    }
#if defined SHADOWED
    vec4 clip = light_matrix * vec4(v_position, 1.0);
    vec3 ndc = clip.xyz / clip.w;
    vec2 xy = (ndc.xy + 1.0) / 2.0 * 2048.0;
    float c = clamp(nl, 1e-3, 1.0);
    float depth = ndc.z / 2.0 + 0.5 - (bias + slope_bias * min(sqrt(1.0 - c * c) / c, 10.0));
    float visible = 0.0;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            ivec2 texel = clamp(ivec2(floor(xy)) + ivec2(i, j), ivec2(0), ivec2(2047));
            visible += depth <= texelFetch(shadow_map, texel, 0).r ? 1.0 : 0.0;
        }
    }
    lit *= visible / 9.0;
#endif
    frag_color = vec4(clamp(ka * color * radiance + lit, 0.0, 1.0), 1.0);
#if defined IDS
    frag_id = gl_PrimitiveID;
#endif
}
"""

DEPTH_VERTEX = """#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 mvp;
void main() { gl_Position = mvp * vec4(position, 1.0); }
"""
DEPTH_FRAGMENT = "#version 330 core\nvoid main() {}\n"


class Bare:
    """A minimal moderngl Phong script in its own context (or in `ctx`, which it then
    shares): buffers uploaded once, one program per variant, the targets made once, each
    frame clear, (shadow pass,) draw, read. The outputs: colour and depth, and with ids=True
    the triangle ids too."""

    def __init__(self, scene: Scene, size: int, shadowed: bool, ids: bool, ctx: moderngl.Context | None = None):
        self.owns_context = ctx is None
        self.ctx = moderngl.create_context(standalone=True, backend="egl") if ctx is None else ctx
        self.size, self.shadowed, self.ids = size, shadowed, ids
        with self.ctx:
            self._made = self._build(scene)

    def _build(self, scene: Scene) -> list:
        """Compile, upload and allocate; returns what was made, for release()."""
        ctx, size, shadowed, ids = self.ctx, self.size, self.shadowed, self.ids
        mesh, light = scene.meshes[0], scene.lights[0]
        point = isinstance(light, PointLight)
        defines = "".join(
            f"#define {d}\n" for d, on in (("SHADOWED", shadowed), ("IDS", ids), ("POINT_LIGHT", point)) if on
        )
        self.program = ctx.program(
            vertex_shader=BARE_VERTEX,
            fragment_shader=BARE_FRAGMENT.replace("#version 330 core\n", "#version 330 core\n" + defines),
        )
        positions = ctx.buffer(np.ascontiguousarray(mesh.positions, np.float32))
        normals = ctx.buffer(np.ascontiguousarray(mesh.normals, np.float32))
        faces = ctx.buffer(np.ascontiguousarray(mesh.faces, np.uint32))
        self.vao = ctx.vertex_array(
            self.program,
            [(positions, "3f", "position"), (normals, "3f", "normal")],
            index_buffer=faces,
            index_element_size=4,
        )
        p = self.program
        p["mvp"].write(np.ascontiguousarray(mvp_matrix(scene, mesh).T))
        if point:
            p["light_position"].value, p["attenuation"].value = tuple(light.position), tuple(light.attenuation)
        else:
            p["light_direction"].value = tuple(light.direction)
        p["light_radiance"].value = tuple(np.asarray(light.color[:3]) * light.intensity)
        p["eye"].value = tuple(eye_position(scene))
        p["color"].value = tuple(MATERIAL.color[:3])
        for name in ("ka", "kd", "ks", "shininess"):
            p[name].value = getattr(MATERIAL, name)
        color = ctx.renderbuffer((size, size), 4)
        attachments = [color] + ([ctx.renderbuffer((size, size), 1, dtype="i4")] if ids else [])
        self.fbo = ctx.framebuffer(attachments, ctx.depth_renderbuffer((size, size)))
        self.clear_int = gl_function(
            ctx, "glClearBufferiv", [ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_int)]
        )
        if shadowed:
            options = RenderOptions(shading="phong", shadows=True, shadow_resolution=SHADOW_RESOLUTION)
            camera = light_cameras(LIGHT, scene)[0]
            light_scene = Scene(meshes=scene.meshes, camera=camera)
            self.depth_program = ctx.program(vertex_shader=DEPTH_VERTEX, fragment_shader=DEPTH_FRAGMENT)
            self.depth_program["mvp"].write(np.ascontiguousarray(mvp_matrix(light_scene, mesh).T))
            self.depth_vao = ctx.vertex_array(
                self.depth_program, [(positions, "3f", "position")], index_buffer=faces, index_element_size=4
            )
            self.shadow_map = ctx.depth_texture((SHADOW_RESOLUTION, SHADOW_RESOLUTION))
            self.shadow_fbo = ctx.framebuffer(depth_attachment=self.shadow_map)
            p["light_matrix"].write(np.ascontiguousarray((camera.projection @ camera.view).astype(np.float32).T))
            p["bias"].value, p["slope_bias"].value = options.shadow_bias, options.shadow_slope_bias
            p["shadow_map"].value = 0
        made = [self.vao, self.program, positions, normals, faces, self.fbo, *attachments]
        if shadowed:
            made += [self.depth_vao, self.depth_program, self.shadow_fbo, self.shadow_map]
        return made

    def frame(self, vao: moderngl.VertexArray | None = None):
        """One frame; `vao`: another program's vertex array drawn in place of the bare program's."""
        ctx, N = self.ctx, self.size
        with ctx:
            if self.shadowed:
                self.shadow_fbo.use()
                ctx.enable_only(moderngl.DEPTH_TEST)
                self.shadow_fbo.clear(depth=1.0)
                self.depth_vao.render(moderngl.TRIANGLES)
                self.shadow_map.use(0)
            self.fbo.use()
            ctx.enable_only(moderngl.DEPTH_TEST)
            self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            if self.ids:
                self.clear_int(0x1800, 1, (ctypes.c_int * 4)(-1, -1, -1, -1))  # GL_COLOR, draw buffer 1
            (vao or self.vao).render(moderngl.TRIANGLES)
            out = {
                "color": np.frombuffer(self.fbo.read(components=4), np.uint8).reshape(N, N, 4)[::-1],
                "depth": np.frombuffer(self.fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(
                    N, N
                )[::-1],
            }
            if self.ids:
                out["triangle_id"] = np.frombuffer(
                    self.fbo.read(components=1, attachment=1, dtype="i4"), np.int32
                ).reshape(N, N)[::-1]
        return out

    def release(self):
        if self.owns_context:
            self.ctx.release()
            return
        with self.ctx:
            for resource in self._made:
                resource.release()


# --- pyrender ----------------------------------------------------------------------------------


def import_pyrender():
    """pyrender 0.1.45 with the two fixes it needs here: NumPy 2 removed np.infty, which
    its mesh bounds use (restored as np.inf before the import), and its EGL platform's
    delete_context() calls eglTerminate, which ends EGL for every context of the process
    on that display, this benchmark's moderngl ones included (replaced by one that
    destroys its own context only). None if pyrender is not installed."""
    if not hasattr(np, "infty"):
        np.infty = np.inf
    try:
        import pyrender
        from pyrender.platforms import egl
    except ImportError:
        return None

    def delete_context(self):
        from OpenGL.EGL import eglDestroyContext

        if self._egl_display is not None and self._egl_context is not None:
            eglDestroyContext(self._egl_display, self._egl_context)
        self._egl_context = self._egl_display = None

    egl.EGLPlatform.delete_context = delete_context
    return pyrender


class Pyrender:
    """The same mesh, camera and light in a pyrender OffscreenRenderer (its metallic-
    roughness shading, its own shadow map: 2048², 3×3 PCF of bilinear comparisons). msaa:
    its default 4× multisampled framebuffer, or single-sample storage for it (patched:
    pyrender has no option), the blit into the resolve buffer kept."""

    def __init__(self, pyrender, scene: Scene, size: int, shadowed: bool, msaa: bool):
        import trimesh

        mesh = scene.meshes[0]
        self.pyrender, self.msaa = pyrender, msaa
        tm = trimesh.Trimesh(vertices=mesh.positions, faces=mesh.faces, vertex_normals=mesh.normals, process=False)
        material = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=MATERIAL.color, metallicFactor=0.0, roughnessFactor=0.6
        )
        self.scene = pyrender.Scene(ambient_light=np.full(3, MATERIAL.ka), bg_color=(0, 0, 0, 1))
        self.scene.add(pyrender.Mesh.from_trimesh(tm, material=material, smooth=True))
        camera = scene.camera
        fov_y = 2 * np.arctan(1 / camera.projection[1, 1])
        near, far = (camera.projection[2, 3] / (camera.projection[2, 2] + s) for s in (-1, 1))
        self.scene.add(pyrender.PerspectiveCamera(yfov=fov_y, znear=near, zfar=far), pose=np.linalg.inv(camera.view))
        light = scene.lights[0]
        pose = np.eye(4)
        if isinstance(light, PointLight):  # pyrender's own falloff (inverse square), not ours
            pose[:3, 3] = light.position
            self.scene.add(pyrender.PointLight(color=light.color[:3], intensity=600.0), pose=pose)
        else:
            d = -np.asarray(light.direction, float) / np.linalg.norm(light.direction)  # the light looks along -z
            x = np.cross((0.0, 1.0, 0.0), d)
            x /= np.linalg.norm(x)
            pose[:3, :3] = np.column_stack([x, np.cross(d, x), d])
            self.scene.add(pyrender.DirectionalLight(color=light.color[:3], intensity=3.0), pose=pose)
        self.flags = pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadowed else pyrender.RenderFlags.NONE
        self.renderer = pyrender.OffscreenRenderer(size, size)
        self.first = True

    def frame(self):
        if self.first and not self.msaa:  # the framebuffer is made on the first render
            import pyrender.renderer as pr

            original = pr.glRenderbufferStorageMultisample
            pr.glRenderbufferStorageMultisample = lambda target, samples, fmt, w, h: original(target, 0, fmt, w, h)
            try:
                out = self.renderer.render(self.scene, flags=self.flags)
            finally:
                pr.glRenderbufferStorageMultisample = original
        else:
            out = self.renderer.render(self.scene, flags=self.flags)
        self.first = False
        return out

    def release(self):
        self.renderer.delete()  # safe with delete_context patched (import_pyrender)


# --- the matrix --------------------------------------------------------------------------------


def interleaved(contestants: dict, frames: int, warmup: int = 2, cpu: dict | None = None) -> dict:
    """Wall times per contestant (seconds), frame by frame: each frame runs every contestant
    once, in an order shuffled from frame to frame (seeded), so that none always follows the
    same other: what ran before changes a frame's time (caches, a context switch), and a
    fixed order would give each contestant its own bias. With `cpu` (a dict), the process's
    CPU time of each call goes there too: the work done, which other jobs on the machine
    disturb less than the wall time (llvmpipe's threads count, the idle contexts' do not)."""
    names = list(contestants)
    rng = random.Random(12)
    for _ in range(warmup):
        for name in names:
            contestants[name]()
    times = {name: [] for name in names}
    if cpu is not None:
        cpu.update({name: [] for name in names})
    for _ in range(frames):
        for name in rng.sample(names, len(names)):
            start, start_cpu = time.perf_counter(), time.process_time()
            contestants[name]()
            times[name].append(time.perf_counter() - start)
            if cpu is not None:
                cpu[name].append(time.process_time() - start_cpu)
    return times


def ratio(times: dict, a: str, b: str) -> float:
    """The median over frames of a's time / b's time in the same frame."""
    return statistics.median(x / y for x, y in zip(times[a], times[b]))


def matrix(renderer, pyrender, rows, frames: int):
    """Each contestant in a context of its own, as each bare script and pyrender renderer
    has: colour + depth and colour + depth + ids from two Renderers (one renderer
    alternating between two targets would pay for switching them every frame)."""
    renderer_ids = gl.Renderer(backend=renderer.info.backend)
    print(
        f"[1] median ms per frame over {frames} interleaved frames; ratio: the median of the per-frame ratios "
        f"of wall time, then (in brackets) of CPU time"
    )
    header = f"{'row':>22} | {'shaderlab':>9} {'bare':>6} {'ratio':>12} | {'+ids':>6} {'bare+ids':>8} {'ratio':>12}" + (
        f" | {'pyr':>7} {'defaults x':>12} | {'culled':>6} {'pyr 1x':>6} {'equal 1x x':>12} | {'c. 4x':>6} "
        f"{'equal 4x x':>12}"
        if pyrender
        else ""
    )
    print(header)
    print("-" * len(header))
    meshes = {}
    results = []
    for label in rows:
        tris, size, kind = label.split("-")
        size = int(size)
        if tris not in meshes:
            meshes[tris] = bunny(LEVELS[tris])
        scene = scene_of(meshes[tris], kind)
        color_depth = options_for(renderer, size, kind, ("color", "depth"))
        with_ids = color_depth.with_(outputs=("color", "depth", "triangle_id"))
        bare, bare_ids = Bare(scene, size, kind == "shadowed", False), Bare(scene, size, kind == "shadowed", True)
        contestants = {
            "shaderlab": lambda: renderer.render(scene, color_depth),
            "bare": bare.frame,
            "shaderlab+ids": lambda: renderer_ids.render(scene, with_ids),
            "bare+ids": bare_ids.frame,
        }
        peers = []
        if pyrender:
            peers = [Pyrender(pyrender, scene, size, kind == "shadowed", msaa) for msaa in (True, False)]
            culled = color_depth.with_(cull_back_faces=True)
            contestants.update(
                {
                    "pyrender": peers[0].frame,
                    "pyrender-1x": peers[1].frame,
                    "shaderlab-culled": lambda: renderer.render(scene, culled),
                    "shaderlab-culled-4x": lambda: renderer.render(scene, culled.with_(msaa=4)),
                }
            )
        same = np.abs(renderer.render(scene, color_depth).color.astype(int) - bare.frame()["color"]).max()
        cpu = {}
        times = interleaved(contestants, frames, cpu=cpu)
        ms = {name: statistics.median(t) * 1000 for name, t in times.items()}

        def both(a, b):
            return f"{ratio(times, a, b):5.2f} ({ratio(cpu, a, b):4.2f})"

        line = (
            f"{scene.triangle_count:>7,} {size}² {kind:>8} | {ms['shaderlab']:9.1f} {ms['bare']:6.1f} "
            f"{both('shaderlab', 'bare')} | {ms['shaderlab+ids']:6.1f} {ms['bare+ids']:8.1f} "
            f"{both('shaderlab+ids', 'bare+ids')}"
        )
        if pyrender:
            line += (
                f" | {ms['pyrender']:7.1f} {both('pyrender', 'shaderlab')} | {ms['shaderlab-culled']:6.1f} "
                f"{ms['pyrender-1x']:6.1f} {both('pyrender-1x', 'shaderlab-culled')} | "
                f"{ms['shaderlab-culled-4x']:6.1f} {both('pyrender', 'shaderlab-culled-4x')}"
            )
        floor = (
            f"; pyrender / bare {ratio(times, 'pyrender', 'bare'):4.2f}, {ratio(times, 'pyrender-1x', 'bare'):4.2f}"
            if pyrender
            else ""
        )
        print(line + f"   images within {same}{floor}", flush=True)
        results.append((label, times, cpu))
        for contestant in [bare, bare_ids] + peers:
            contestant.release()
    print(
        "  ratio: shaderlab / bare for the same outputs (colour + depth; + triangle ids)"
        + (
            "; defaults x: pyrender as it comes (4× MSAA, back faces culled) / shaderlab as it comes (1×, "
            "nothing culled); equal 1x x: pyrender with MSAA off / shaderlab, both culling back faces; "
            "equal 4x x: pyrender 4× MSAA / shaderlab msaa=4, both culling (colour + depth throughout)"
            if pyrender
            else "; pyrender not installed"
        )
        + "; images within: the largest colour difference between shaderlab's frame and bare's"
        + (
            "; pyrender / bare: the most any renderer could gain on pyrender (4× MSAA, 1×) while doing the "
            "bare script's work"
            if pyrender
            else ""
        )
    )
    renderer_ids.release()
    return results


# --- read-back and shadow figures --------------------------------------------------------------


def read_back(renderer, frames: int):
    """glReadPixels straight into the Frame's arrays (what gl.Renderer does) against the
    same through a pixel-pack buffer, and against the previous path (unsigned depth shifted
    and divided in numpy, rows flipped by a copy)."""
    ctx = renderer.ctx
    print("\n[2] reading colour, depth and ids back (median ms; gl.Renderer reads straight into the Frame's arrays):")
    for size in SIZES:
        with ctx:
            target = renderer.targets.frame(size, size)
            pbo = ctx.buffer(reserve=size * size * 4)

            def direct():
                target.read(("color", "depth", "triangle_id"), size, size)

            def through_pbo():
                out = {}
                for name, (components, attachment, dtype) in (
                    ("color", (4, 0, "f1")),
                    ("depth", (1, -1, "f4")),
                    ("ids", (1, 1, "i4")),
                ):
                    target.fbo.read_into(pbo, components=components, attachment=attachment, dtype=dtype)
                    out[name] = np.frombuffer(pbo.read(), np.uint8)
                return out

            def previous():
                fbo = target.fbo
                color = np.frombuffer(fbo.read(components=4, attachment=0), np.uint8).reshape(size, size, 4)
                ids = np.frombuffer(fbo.read(components=1, attachment=1, dtype="i4"), np.int32).reshape(size, size)
                depth = (
                    np.frombuffer(fbo.read(components=1, attachment=-1, dtype="u4"), np.uint32).reshape(size, size) >> 8
                )
                return color[::-1].copy(), ids[::-1].copy(), (depth[::-1] / np.float32(2**24 - 1)).astype(np.float32)

            times = interleaved({"direct": direct, "pbo": through_pbo, "previous": previous}, frames * 2)
            pbo.release()
        ms = {k: statistics.median(v) * 1000 for k, v in times.items()}
        print(
            f"  {size}²: straight into the arrays {ms['direct']:6.2f}   through a PBO {ms['pbo']:6.2f}   "
            f"previous (numpy conversion and flipped copies) {ms['previous']:6.2f}"
        )


def shadow_parts(renderer, pyrender, frames: int):
    """Where a shadowed frame's time goes, 58k triangles at 1024²."""
    print("\n[3] the shadow path, 58,784 triangles at 1024² (median ms of interleaved frames):")
    scene = scene_of(bunny(2))
    lit = options_for(renderer, 1024, "lit", ("color", "depth"))
    pcf = lit.with_(shadows=True)
    contestants = {
        "lit": lambda: renderer.render(scene, lit),
        "hard": lambda: renderer.render(scene, pcf.with_(shadow_filter="hard")),
        "pcf": lambda: renderer.render(scene, pcf),
        "pcf2x2": lambda: renderer.render(scene, pcf.with_(shadow_filter="pcf2x2")),
    }
    if pyrender:
        peers = {
            name: Pyrender(pyrender, scene, 1024, shadowed, True)
            for name, shadowed in (("pyrender lit", False), ("pyrender shadowed", True))
        }
        contestants.update({name: p.frame for name, p in peers.items()})
    times = interleaved(contestants, frames)
    ms = {k: statistics.median(v) * 1000 for k, v in times.items()}
    print(
        f"  shaderlab: lit {ms['lit']:.1f}; shadowed, hard {ms['hard']:.1f}, 3×3 PCF {ms['pcf']:.1f}, "
        f"sampler's 2×2 {ms['pcf2x2']:.1f}: the map pass and one comparison {ms['hard'] - ms['lit']:.1f}, "
        f"3×3 PCF {ms['pcf'] - ms['hard']:.1f} more"
    )
    if pyrender:
        print(
            f"  pyrender (4× MSAA): lit {ms['pyrender lit']:.1f}, shadowed {ms['pyrender shadowed']:.1f}: its "
            f"shadow path {ms['pyrender shadowed'] - ms['pyrender lit']:.1f} (3×3 PCF of bilinear 2×2 "
            f"comparisons: 36 texel reads a pixel, against 9)"
        )
        for p in peers.values():
            p.release()
    ctx = renderer.ctx
    with ctx:
        atlas = renderer.shadow_atlases.get(SHADOW_RESOLUTION, 6)

        def blit():
            renderer.shadow_atlases.blit_face(atlas, 5)
            ctx.finish()

        blit_ms = statistics.median(interleaved({"blit": blit}, frames)["blit"]) * 1000
    point = scene_of(bunny(2))
    point = Scene(
        meshes=point.meshes,
        camera=point.camera,
        lights=(PointLight(position=tuple(point.meshes[0].bounds.mean(axis=0) + (0.1, 0.15, 0.1))),),
    )
    times = interleaved(
        {"frame": lambda: renderer.render(point, pcf), "maps": lambda: renderer.shadow_maps(point, pcf)},
        max(3, frames // 3),
    )
    print(
        f"  atlas: a one-face map is rendered into the atlas itself; with more faces each is rendered into "
        f"an R×R buffer and blitted into its tile: {blit_ms:.2f} ms per 2048² face"
    )
    print(
        f"  a point light (six 2048² faces): frame {statistics.median(times['frame']) * 1000:.1f}; "
        f"Renderer.shadow_maps(), the passes and reading the six faces back, "
        f"{statistics.median(times['maps']) * 1000:.1f} (a frame never reads its maps)"
    )


def specialisation(renderer, frames: int):
    """Our programs as compiled for the frame (its lights, specular model, colour space,
    shadow layout and PCF size as defines) against the same files as a replacement program
    gets them (no such defines: the uniforms decide at run time)."""
    print(
        "\n[4] programs compiled for the frame against the same programs reading it from uniforms, "
        "58,784 triangles at 1024² (median ms; CPU time in brackets):"
    )
    generic = gl.Renderer(backend=renderer.info.backend, programs={"phong": "phong"})
    scene = scene_of(bunny(2))
    for kind in KINDS:
        options = options_for(renderer, 1024, kind, ("color", "depth"))
        equal = np.array_equal(renderer.render(scene, options).color, generic.render(scene, options).color)
        cpu = {}
        times = interleaved(
            {"compiled": lambda: renderer.render(scene, options), "uniforms": lambda: generic.render(scene, options)},
            frames,
            cpu=cpu,
        )
        ms = {k: statistics.median(v) * 1000 for k, v in times.items()}
        cpu_ms = {k: statistics.median(v) * 1000 for k, v in cpu.items()}
        print(
            f"  {kind:>8}: compiled {ms['compiled']:6.1f} ({cpu_ms['compiled']:6.1f})   uniforms "
            f"{ms['uniforms']:6.1f} ({cpu_ms['uniforms']:6.1f})   per-frame ratio {ratio(times, 'compiled', 'uniforms'):4.2f} "
            f"({ratio(cpu, 'compiled', 'uniforms'):4.2f}); images {'bit-equal' if equal else 'DIFFER'}"
        )
    generic.release()


def split_in_one_context(renderer, frames: int):
    """Where the lit rows' gap to the floor lies, in shaderlab's own context (so no second
    context's threads share the cores): the render as users call it; the program and vertex
    array that render drew with (recorded during one render), drawn by the bare script's
    loop (Bare.frame: clear, draw, read colour and depth) into its plain framebuffer; and the
    bare script's own program in that loop. The first over the second is the path around the draw (state, uniforms,
    attachments, read-back into the Frame), the second over the third the program's own
    work (its lighting functions are the reference's twins)."""
    print(
        "\n[5] the lit rows split, in shaderlab's context (median ms of interleaved frames; ratios: medians "
        "of per-frame ratios):"
    )
    mesh_cache = renderer.meshes
    for tris, size in (("58k", 512), ("58k", 1024)):
        scene = scene_of(bunny(LEVELS[tris]), "lit")
        options = options_for(renderer, size, "lit", ("color", "depth"))
        drawn = []
        vao_of = mesh_cache.vao
        mesh_cache.vao = lambda program, m: drawn.append(vao_of(program, m)) or drawn[-1]  # type: ignore[method-assign]
        try:
            renderer.render(scene, options)
        finally:
            del mesh_cache.vao  # the class's method again
        bare = Bare(scene, size, shadowed=False, ids=False, ctx=renderer.ctx)
        contestants = {
            "render": lambda: renderer.render(scene, options),
            "its program": lambda: bare.frame(drawn[0]),
            "bare program": bare.frame,
        }
        times = interleaved(contestants, 4 * frames)
        ms = {name: statistics.median(t) * 1000 for name, t in times.items()}
        print(
            f"  {scene.triangle_count:,} {size}²: render {ms['render']:.2f}, its program in a bare loop "
            f"{ms['its program']:.2f}, the bare program {ms['bare program']:.2f}; render / bare program "
            f"{ratio(times, 'render', 'bare program'):.3f} = path {ratio(times, 'render', 'its program'):.3f} "
            f"x program {ratio(times, 'its program', 'bare program'):.3f}"
        )
        bare.release()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=15, help="interleaved frames per row (default 15)")
    parser.add_argument("--rows", help="comma-separated rows, e.g. 58k-512-lit,235k-1024-shadowed (default all)")
    parser.add_argument("--no-pyrender", action="store_true", help="leave pyrender out even if installed")
    parser.add_argument("--matrix-only", action="store_true", help="skip the read-back and shadow sections")
    args = parser.parse_args()
    rows = args.rows.split(",") if args.rows else [f"{t}-{s}-{k}" for k in KINDS for t in LEVELS for s in SIZES]
    pyrender = None if args.no_pyrender else import_pyrender()
    print(machine_line())
    renderer = gl.Renderer(backend="egl")
    print(
        f"GPU: {renderer.info.renderer} ({renderer.info.backend}); load average "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}; pyrender "
        f"{getattr(pyrender, '__version__', 'not installed') if pyrender else 'not installed'}\n"
    )
    matrix(renderer, pyrender, rows, args.frames)
    if not args.matrix_only:
        read_back(renderer, args.frames)
        shadow_parts(renderer, pyrender, args.frames)
        specialisation(renderer, args.frames)
        split_in_one_context(renderer, args.frames)
    print(f"\nload average at the end {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    renderer.release()


if __name__ == "__main__":
    main()
