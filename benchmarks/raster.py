"""Raster core figures: the reference and the GPU on a 50k-triangle mesh at 512×512, the
reference's time and peak memory from 512² to 4096² (linear in pixels), and repeated GPU renders of a 100k-triangle scene
at 1024×1024 against a bare moderngl script drawing the same buffers.

    python benchmarks/raster.py
"""

from __future__ import annotations

import statistics
import tracemalloc

import moderngl
import numpy as np
from common import machine_line, median_seconds

from shaderlab import gl, reference, shapes
from shaderlab.data import BUNNY
from shaderlab.derived import mvp_matrix
from shaderlab.geometry import loop_subdivide
from shaderlab.scene import Camera, Mesh, RenderOptions, Scene


def timed(fn, repeat: int) -> float:
    """Median wall time of `repeat` calls, after one warm-up call."""
    return median_seconds(fn, repeat, warm_up=True)


def reference_vs_gpu(renderer, scene: Scene, options: RenderOptions, ref_repeat: int = 3, gpu_repeat: int = 10) -> str:
    """Both renderers timed on the same frame and compared under the policy's colour bound,
    as one line of figures."""
    from shaderlab.comparison import color_bound

    ref_time = timed(lambda: reference.render(scene, options), ref_repeat)
    gpu_time = timed(lambda: renderer.render(scene, options), gpu_repeat)
    report = reference.compare(
        renderer.render(scene, options), reference.render(scene, options), color_tolerance=color_bound(scene, options)
    )
    return (
        f"reference {ref_time * 1000:7.1f} ms   GPU {gpu_time * 1000:6.1f} ms   ratio {ref_time / gpu_time:5.1f}x"
        f"   max colour diff {report.color_max_diff}, {100 * report.color_exact_fraction:.3f}% exactly equal"
    )


def bunny_scene(iterations: int) -> Scene:
    bunny = Mesh.load(BUNNY)
    v, f = loop_subdivide(bunny.positions.astype(np.float64), bunny.faces.astype(np.int64), iterations=iterations)
    mesh = Mesh(positions=v, faces=f)
    camera = Camera.framing(mesh.bounds, direction=(0.2, 0.3, 1.0), fov_y=30.0)
    return Scene(meshes=(mesh,), camera=camera)


def bare_moderngl(ctx: moderngl.Context, scene: Scene, width: int, height: int):
    """The same work with no shaderlab around it: one program, the same buffers, the same
    three outputs read back into numpy as a bare script would (flipped views, depth as
    float, the ids cleared to −1 with glClearBufferiv)."""
    import ctypes

    from shaderlab.gl.context import gl_function

    mesh = scene.meshes[0]
    prog = ctx.program(
        vertex_shader="""#version 330 core
        layout(location = 0) in vec3 position; uniform mat4 mvp;
        void main() { gl_Position = mvp * vec4(position, 1.0); }""",
        fragment_shader="""#version 330 core
        uniform vec4 color; layout(location = 0) out vec4 c; layout(location = 1) out int id;
        void main() { c = color; id = gl_PrimitiveID; }""",
    )
    vbo = ctx.buffer(mesh.positions.astype(np.float32))
    ibo = ctx.buffer(mesh.faces.astype(np.uint32))
    vao = ctx.vertex_array(prog, [(vbo, "3f", "position")], index_buffer=ibo, index_element_size=4)
    color = ctx.renderbuffer((width, height), 4)
    ids = ctx.renderbuffer((width, height), 1, dtype="i4")
    depth = ctx.depth_renderbuffer((width, height))
    fbo = ctx.framebuffer([color, ids], depth)
    clear_ids = gl_function(ctx, "glClearBufferiv", [ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_int)])
    prog["mvp"].write(np.ascontiguousarray(mvp_matrix(scene, mesh).T))
    prog["color"].value = mesh.material.color

    def draw():
        with ctx:
            fbo.use()
            ctx.enable_only(moderngl.DEPTH_TEST)
            fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            clear_ids(0x1800, 1, (ctypes.c_int * 4)(-1, -1, -1, -1))
            vao.render(moderngl.TRIANGLES)
            c = np.frombuffer(fbo.read(components=4, attachment=0), np.uint8).reshape(height, width, 4)[::-1]
            i = np.frombuffer(fbo.read(components=1, attachment=1, dtype="i4"), np.int32).reshape(height, width)[::-1]
            d = np.frombuffer(fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(height, width)[
                ::-1
            ]
        return c, i, d

    return draw


def main():
    print(machine_line())
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend})\n")

    scene = bunny_scene(2)
    options = RenderOptions(width=512, height=512, profile=renderer.profile)
    ref_time = timed(lambda: reference.render(scene, options), 5)
    gpu_time = timed(lambda: renderer.render(scene, options), 10)
    covered = int((reference.render(scene, options).triangle_id >= 0).sum())
    print(f"[1] {scene.triangle_count} triangles at 512x512 ({covered} pixels covered):")
    print(
        f"    reference {ref_time * 1000:8.1f} ms   GPU {gpu_time * 1000:8.1f} ms   "
        f"reference/GPU {ref_time / gpu_time:6.1f}x"
    )
    for traversal in ("scanline", "quadtree"):
        t = timed(lambda: reference.render(scene, options.with_(traversal=traversal)), 3)
        print(f"    reference with {traversal} traversal {t * 1000:8.1f} ms")

    print(f"\n[2] the reference against the frame size, same mesh and camera ({options.profile.name} profile):")
    previous = None
    for n in (512, 1024, 2048, 4096):
        sized = options.with_(width=n, height=n)
        t = timed(lambda: reference.render(scene, sized), 3 if n < 4096 else 1)
        tracemalloc.start()
        reference.render(scene, sized)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        ratio = f"   {t / previous:4.2f}x the time of {n // 2}x{n // 2}" if previous else ""
        print(
            f"    {n}x{n}: {t * 1000:8.1f} ms   {t * 1e9 / (n * n):5.0f} ns/pixel   "
            f"peak traced memory {peak / 2**20:6.0f} MiB{ratio}"
        )
        previous = t

    p, f = shapes.icosphere(5)  # 20,480 triangles ...
    rng = np.random.default_rng(0)
    meshes = [Mesh(positions=p * 0.35, faces=f, model=np.eye(4)) for _ in range(5)]  # ... × 5 = 102,400
    offsets = rng.uniform(-0.6, 0.6, (5, 3))
    merged = Mesh(
        positions=np.concatenate([m.positions + o for m, o in zip(meshes, offsets)]),
        faces=np.concatenate([f + k * len(p) for k in range(5)]),
    )
    scene = Scene(meshes=(merged,), camera=Camera.look_at(eye=(0, 0, 3.2), fov_y=45.0))
    options = RenderOptions(width=1024, height=1024, profile=renderer.profile)
    bare_ctx = moderngl.create_context(standalone=True, backend="egl")
    with bare_ctx:
        draw = bare_moderngl(bare_ctx, scene, 1024, 1024)
    from peers import interleaved, ratio

    cpu = {}
    times = interleaved({"ours": lambda: renderer.render(scene, options), "bare": draw}, 20, cpu=cpu)
    print(
        f"\n[3] {scene.triangle_count} triangles at 1024x1024, unlit, colour + depth + ids, 20 renders "
        f"interleaved with a bare moderngl script's (medians; benchmarks/peers.py has the lit and shadowed matrix):"
    )
    print(
        f"    gl.Renderer.render {statistics.median(times['ours']) * 1000:8.1f} ms   bare moderngl "
        f"{statistics.median(times['bare']) * 1000:8.1f} ms   per-frame ratio {ratio(times, 'ours', 'bare'):5.2f} "
        f"(CPU time {ratio(cpu, 'ours', 'bare'):4.2f})"
    )
    bare_ctx.release()
    renderer.release()


if __name__ == "__main__":
    main()
