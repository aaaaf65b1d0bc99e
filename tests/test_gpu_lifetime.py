"""The GPU renderer off the happy path: threads, release, dropped renderers, bounded
caches, frames too large for the driver or the machine."""

from __future__ import annotations

import gc
import random
from concurrent.futures import ThreadPoolExecutor

import moderngl
import numpy as np
import pytest

from shaderlab import gl
from shaderlab.data import BUNNY
from shaderlab.gl import resources
from shaderlab.gl.render import RendererReleased
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene, Texture


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


@pytest.fixture(scope="module")
def views():
    """Six views of the bunny, each a different frame."""
    bunny = Mesh.load(BUNNY)
    return [
        Scene(
            meshes=(bunny,),
            lights=(PointLight(position=(2, 3, 4)),),
            camera=Camera.framing(bunny.bounds, direction=(np.cos(a), 0.4, np.sin(a))),
        )
        for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)
    ]


OPTIONS = RenderOptions(width=48, height=40, shading="phong")


def assert_same_frames(frames, expected):
    for k, (frame, want) in enumerate(zip(frames, expected)):
        assert (frame.triangle_id >= 0).any(), f"render {k}: blank frame"
        assert np.array_equal(frame.triangle_id, want.triangle_id), f"render {k}: ids differ from the serial render"
        assert np.array_equal(frame.color, want.color) and np.array_equal(frame.depth, want.depth)


def test_one_renderer_shared_by_a_thread_pool_gives_the_serial_frames(renderer, views):
    """Rule: each call holds the renderer's lock (a context is current in one thread at a
    time). Before it, most of these frames came back blank."""
    serial = [renderer.render(scene, OPTIONS) for scene in views]
    jobs = [k % len(views) for k in range(36)]
    random.Random(0).shuffle(jobs)
    with ThreadPoolExecutor(6) as pool:
        frames = list(pool.map(lambda k: renderer.render(views[k], OPTIONS), jobs))
    assert_same_frames(frames, [serial[k] for k in jobs])
    with ThreadPoolExecutor(4) as pool:  # the other entry points hold the same lock
        counts = list(pool.map(lambda k: renderer.coverage_count(views[k], OPTIONS), jobs[:12]))
    for k, c in zip(jobs[:12], counts):
        assert np.array_equal(c > 0, serial[k].triangle_id >= 0)


def test_gl_render_from_a_thread_pool_gives_the_serial_frames(views):
    serial = [gl.render(scene, OPTIONS) for scene in views]
    jobs = list(range(len(views))) * 4
    with ThreadPoolExecutor(4) as pool:
        frames = list(pool.map(lambda k: gl.render(views[k], OPTIONS), jobs))
    assert_same_frames(frames, [serial[k] for k in jobs])


def test_renderers_of_their_own_render_in_threads_at_once(views):
    renderers = [gl.Renderer() for _ in range(3)]
    try:
        serial = [renderers[0].render(scene, OPTIONS) for scene in views]
        with ThreadPoolExecutor(3) as pool:
            frames = list(pool.map(lambda k: renderers[k % 3].render(views[k % len(views)], OPTIONS), range(18)))
        assert_same_frames(frames, [serial[k % len(views)] for k in range(18)])
    finally:
        for r in renderers:
            r.release()


def test_calls_after_release_say_so(views):
    r = gl.Renderer()
    r.render(views[0], OPTIONS)
    r.release()
    r.release()  # a second release does nothing
    for call in (
        lambda: r.render(views[0], OPTIONS),
        lambda: r.coverage_count(views[0], OPTIONS),
        lambda: r.shadow_maps(views[0], OPTIONS.with_(shadows=True)),
    ):
        with pytest.raises(RendererReleased, match="this Renderer has been released"):
            call()
    with gl.Renderer() as r:
        pass
    with pytest.raises(RendererReleased):
        r.render(views[0], OPTIONS)


def test_a_dropped_renderer_frees_its_context(views):
    r = gl.Renderer()
    r.render(views[0], OPTIONS)
    ctx, finalizer = r.ctx, r._finalizer
    del r
    gc.collect()
    assert not finalizer.alive and isinstance(ctx.mglo, moderngl.InvalidObject)
    # and the memory comes back: measured +4.0 MiB per dropped context without the finalizer
    before = rss_mib()
    for _ in range(8):
        r = gl.Renderer()
        r.render(views[0], OPTIONS)
        del r
        gc.collect()
    assert rss_mib() - before < 12


def test_render_targets_are_bounded_and_memory_levels_off(views):
    """Random frame sizes: the target cache keeps TARGET_CACHE_SIZE targets, and RSS stays
    within 10% from render 100 to 300 (measured −1.1% from render 200 to 2,000 by
    benchmarks/memory.py; before the bound, +450 MB over 300)."""
    rng = np.random.default_rng(7)
    with gl.Renderer() as r:
        for k in range(300):
            w, h = (int(v) for v in rng.integers(16, 384, size=2))
            r.render(views[k % len(views)], RenderOptions(width=w, height=h))
            if k == 99:
                gc.collect()
                at_100 = rss_mib()
            assert len(r.targets.targets) <= resources.TARGET_CACHE_SIZE
        gc.collect()
        assert rss_mib() < at_100 * 1.10
        frame = r.render(views[0], OPTIONS)  # evicted sizes come back correctly
        assert np.array_equal(frame.triangle_id, gl.render(views[0], OPTIONS).triangle_id)


def test_shadow_atlases_are_bounded(renderer, views):
    for resolution in (64, 80, 96, 112):
        renderer.render(views[0], OPTIONS.with_(shadows=True, shadow_resolution=resolution))
    assert len(renderer.shadow_atlases.atlases) <= resources.SHADOW_ATLAS_CACHE_SIZE


def test_a_frame_larger_than_the_memory_is_refused_before_allocating(renderer, views, monkeypatch):
    monkeypatch.setattr(resources, "available_memory", lambda: (2**30, "the cgroup's memory.max"))
    options = RenderOptions(width=8192, height=8192, max_pixels=8192**2)
    with pytest.raises(
        MemoryError,
        match=r"a 8192×8192 frame needs about 4\.00 GiB, but only 1\.00 GiB can be "
        r"allocated, limited by the cgroup's memory.max",
    ):
        renderer.render(views[0], options)
    with pytest.raises(MemoryError, match="a 5000×5000 frame needs about 1.49 GiB"):  # SSAA's samples count
        renderer.render(views[0], RenderOptions(width=1000, height=1000, ssaa=5, max_pixels=5000**2))


def test_the_process_limits_are_read():
    import resource

    free, limit = resources.available_memory()
    assert free > 0 and limit
    soft, hard = resource.getrlimit(resource.RLIMIT_DATA)
    with open("/proc/self/statm") as f:
        in_use = int(f.read().split()[5]) * 4096
    resource.setrlimit(resource.RLIMIT_DATA, (in_use + 2**30, hard))
    try:
        free, limit = resources.available_memory()
    finally:
        resource.setrlimit(resource.RLIMIT_DATA, (soft, hard))
    assert 0.9 * 2**30 < free <= 2**30 and limit == "the process's RLIMIT_DATA limit (ulimit -d)"


def test_a_frame_over_the_driver_limit_is_refused(renderer, views):
    side = renderer.ctx.info["GL_MAX_RENDERBUFFER_SIZE"] + 1
    with pytest.raises(
        ValueError,
        match=rf"a {side}×1 render target is larger than this driver .* at most "
        rf"{side - 1} pixels per side \(GL_MAX_RENDERBUFFER_SIZE\)",
    ):
        renderer.render(views[0], RenderOptions(width=side, height=1))


def test_a_texture_wider_than_the_driver_takes_is_refused(renderer):
    limit = renderer.ctx.info["GL_MAX_TEXTURE_SIZE"]
    wide = Texture(np.full((1, limit + 8, 3), 200, np.uint8), max_size=limit + 8, name="wide.png")
    mesh = Mesh(
        positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]],
        faces=[[0, 1, 2]],
        uvs=np.zeros((3, 2)),
        material=Material(texture=wide),
    )
    with pytest.raises(
        ValueError,
        match=rf"texture 'wide.png' is {limit + 8}×1 texels; this driver .* takes at "
        rf"most {limit} per side \(GL_MAX_TEXTURE_SIZE\)",
    ):
        renderer.render(Scene(meshes=(mesh,)), RenderOptions(width=8, height=8))
