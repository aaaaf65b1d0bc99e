"""Running jobs locally: resume by manifest entry and hash, failures, workers, determinism."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import pytest

from shaderlab import batch
from shaderlab.io import outputs
from shaderlab.scene import RenderOptions

from ..refused_spawn import refused_spawn
from .conftest import read_all, small_job


def manifest(directory):
    return json.loads((directory / "manifest.json").read_text())


def test_a_rerun_renders_only_what_is_not_done(tmp_path, bunny_scene):
    items = small_job(bunny_scene, views=4)
    first = batch.run(items, tmp_path, workers=0)
    assert (first.total, first.skipped, first.rendered, first.failed) == (4, 0, 4, [])
    files = read_all(tmp_path)
    assert len(files) == 16  # three PNGs and an NPZ per item
    m = manifest(tmp_path)
    assert m["done"] == 4 and m["failed"] == 0 and list(m["drivers"].values()) == [4]
    entry = m["items"][0]
    assert entry["profile"] in m["profiles"] and entry["driver"] in m["drivers"]
    assert entry["files"] == {name: outputs.sha256(files[name]) for name in entry["files"]}
    assert not (tmp_path / "manifest.journal").stat().st_size  # all of it is in the manifest

    again = batch.run(items, tmp_path, workers=0)
    assert (again.skipped, again.rendered) == (4, 0) and read_all(tmp_path) == files

    # a file that no longer matches its hash, and one that is gone: those two items again
    (tmp_path / "bunny_001.depth.png").write_bytes(b"not a png")
    os.unlink(tmp_path / "bunny_003.npz")
    mtime = (tmp_path / "bunny_000.color.png").stat().st_mtime_ns
    repaired = batch.run(items, tmp_path, workers=0)
    assert (repaired.skipped, repaired.rendered) == (2, 2) and read_all(tmp_path) == files
    assert (tmp_path / "bunny_000.color.png").stat().st_mtime_ns == mtime  # a done item is not rewritten

    # other options are another item under the same name: rendered again
    flat = [batch.Item(i.name, i.scene, i.camera, i.options.with_(shading="flat"), i.outputs, i.formats) for i in items]
    assert batch.run(flat, tmp_path, workers=0).rendered == 4
    assert read_all(tmp_path)["bunny_000.color.png"] != files["bunny_000.color.png"]


def test_a_failing_item_is_reported_and_the_rest_go_on(tmp_path, bunny_scene):
    items = small_job(bunny_scene, views=3, formats=("png",))
    too_wide = items[1].options.with_(width=20000, height=1)  # over llvmpipe's and softpipe's render target side
    items[1] = batch.Item(items[1].name, items[1].scene, items[1].camera, too_wide, items[1].outputs, items[1].formats)
    summary = batch.run(items, tmp_path, workers=0)
    assert summary.rendered == 2 and [name for name, _ in summary.failed] == ["bunny_001"]
    assert "larger than this driver" in summary.failed[0][1] and "GL_MAX_RENDERBUFFER_SIZE" in summary.failed[0][1]
    m = manifest(tmp_path)
    assert m["done"] == 2 and m["failed"] == 1 and "larger than this driver" in m["items"][1]["error"]
    assert not any(name.startswith("bunny_001") for name in os.listdir(tmp_path))
    assert batch.run(items, tmp_path, workers=0).failed  # a failed item is tried again, and fails again


def test_leftovers_of_a_killed_run_are_removed_and_the_directory_is_locked(tmp_path, bunny_scene):
    items = small_job(bunny_scene, views=1, formats=("png",))
    stale = tmp_path / ".bunny_000.color.png.abc123.partial"
    stale.write_bytes(b"half")
    foreign = tmp_path / ".notes.txt.partial"  # not one of the job's files: left alone
    foreign.write_bytes(b"mine")
    (tmp_path / "manifest.journal").write_text('{"name": "bunny_000", "key": "torn')  # a torn last line
    assert batch.run(items, tmp_path, workers=0).rendered == 1
    assert not stale.exists() and foreign.exists()

    import fcntl

    with open(tmp_path / ".batch.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        with pytest.raises(OSError, match="another shaderlab batch run is writing there"):
            batch.run(items, tmp_path, workers=0)


def test_workers_give_the_same_bytes_as_this_process(tmp_path, bunny_scene):
    """Two spawned workers, each recycled every 2 items (so 4 processes in all), and the
    in-process loop write identical files."""
    items = small_job(bunny_scene, views=5)
    here = batch.run(items, tmp_path / "here", workers=0)
    pool = batch.run(items, tmp_path / "pool", workers=2, recycle=2, threads=1)
    assert here.rendered == pool.rendered == 5 and not pool.failed
    assert read_all(tmp_path / "here") == read_all(tmp_path / "pool")
    entries = manifest(tmp_path / "pool")["items"]
    assert {e["driver"] for e in entries} == set(here.drivers)


def test_each_worker_caps_llvmpipe_threads(bunny_scene):
    """LP_NUM_THREADS, set in the worker before its context: llvmpipe (Mesa 22.3) starts
    2n + 1 threads of its own for n (measured: 3 for n = 1, 5 for n = 2, 1 for n = 0)."""
    import multiprocessing

    def context_threads(n):
        context = multiprocessing.get_context("spawn")
        ours, theirs = context.Pipe()
        process = context.Process(target=batch.worker.process_main, args=(theirs, batch.WorkerConfig(threads=n), 1))
        process.start()
        kind, info = ours.recv()
        ours.send(None)
        process.join()
        assert kind == "ready", info
        return info

    info = context_threads(1)
    if not info["driver"].startswith("llvmpipe"):
        pytest.skip(f"LP_NUM_THREADS is llvmpipe's; this driver is {info['driver']}")
    assert info["lp_num_threads"] == "1" and info["context_threads"] == 3
    assert context_threads(2)["context_threads"] == 5


def test_a_worker_that_dies_costs_only_its_item(tmp_path, bunny_scene):
    """The worker is stopped (SIGSTOP) once two items are done; by 0.3 s later this process
    has sent it its next item whatever it was doing, so the SIGKILL then always lands on an
    item in flight: that item fails with how its worker ended, a new worker does the rest."""
    psutil = pytest.importorskip("psutil")
    items = small_job(bunny_scene, views=12, formats=("png",), size=64)
    journal = tmp_path / "manifest.journal"
    killed = []

    def kill_a_worker():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if journal.exists() and journal.read_text().count("\n") >= 2:
                worker = next(
                    p
                    for p in psutil.Process().children()  # not multiprocessing's resource tracker
                    if "spawn_main" in " ".join(p.cmdline())
                )
                os.kill(worker.pid, signal.SIGSTOP)
                time.sleep(0.3)
                os.kill(worker.pid, signal.SIGKILL)
                killed.append(worker.pid)
                return
            time.sleep(0.002)

    thread = threading.Thread(target=kill_a_worker)
    thread.start()
    summary = batch.run(items, tmp_path, workers=1)
    thread.join()
    assert killed and summary.rendered == 11 and len(summary.failed) == 1
    assert f"(pid {killed[0]}) was killed by signal 9 while rendering it" in summary.failed[0][1]
    rerun = batch.run(items, tmp_path, workers=1)
    assert (rerun.skipped, rerun.rendered) == (11, 1) and rerun.ok


@pytest.mark.parametrize("backend", ["osmesa"])
def test_egl_and_osmesa_write_the_same_bytes(tmp_path, bunny_scene, backend):
    """Determinism across backends on one driver (both are llvmpipe here unless
    GALLIUM_DRIVER chooses another for both)."""
    items = small_job(bunny_scene, views=3)
    egl = batch.run(items, tmp_path / "egl", workers=0, backend="egl")
    other = batch.run(items, tmp_path / backend, workers=0, backend=backend)
    if set(egl.drivers) != set(other.drivers):
        pytest.skip(f"the backends give different drivers: {egl.drivers} and {other.drivers}")
    assert read_all(tmp_path / "egl") == read_all(tmp_path / backend)
    entries = [manifest(tmp_path / d)["items"][0] for d in ("egl", backend)]
    assert [e["backend"] for e in entries] == ["egl", backend]
    assert entries[0]["files"] == entries[1]["files"] and entries[0]["profile"] == entries[1]["profile"]


def test_progress_bar_counts_items(tmp_path, bunny_scene):
    import io

    out = io.StringIO()
    batch.run(small_job(bunny_scene, views=2, formats=("png",)), tmp_path, workers=0, progress=True, progress_file=out)
    assert "2/2" in out.getvalue()
    out = io.StringIO()
    batch.run(small_job(bunny_scene, views=3, formats=("png",)), tmp_path, workers=0, progress=True, progress_file=out)
    assert "3/3" in out.getvalue()  # started at 2 done


def test_bad_arguments(tmp_path, bunny_scene):
    items = small_job(bunny_scene, views=1)
    for kwargs, message in (
        (dict(workers=-1), "workers must be an integer >= 0"),
        (dict(recycle=0), "recycle must be a positive number"),
    ):
        with pytest.raises(ValueError, match=message):
            batch.run(items, tmp_path, **kwargs)
    (tmp_path / "file").write_text("")
    with pytest.raises(NotADirectoryError, match="exists and is not a directory"):
        batch.run(items, tmp_path / "file", workers=0)
    with pytest.raises(TypeError, match="not a batch Item"):
        batch.run([RenderOptions()], tmp_path, workers=0)


def test_a_worker_done_with_a_scene_frees_its_uploads(bunny_scene):
    """In the calling process (workers=0) the job's scenes live on in its items; the worker
    drops the GPU copies of each scene it is done with, so a job over many scenes keeps one
    scene uploaded, not all (RSS over 2,000 items of 200 scenes: benchmarks/batch.py)."""
    from shaderlab.batch.worker import RenderWorker, Task, WorkerConfig
    from shaderlab.scene import Mesh, Scene

    triangle = Mesh(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]])
    other = Scene(meshes=(triangle,), lights=bunny_scene.lights, camera=bunny_scene.camera)
    shared = Scene(
        meshes=(bunny_scene.meshes[0], other.meshes[0]), lights=bunny_scene.lights, camera=bunny_scene.camera
    )
    options = RenderOptions(width=16, height=16)
    worker = RenderWorker(WorkerConfig())
    try:
        uploaded = worker.renderer.meshes.entries
        for key, scene, expect in (
            ("a", bunny_scene, {bunny_scene.meshes[0]}),
            ("b", other, {other.meshes[0]}),
            ("c", shared, set(shared.meshes)),
            ("a", bunny_scene, {bunny_scene.meshes[0]}),
        ):
            result = worker.render(Task(f"item_{key}", key, scene, None, options, ("color",), ("png",)))
            assert result.error is None
            assert set(uploaded) == {id(m) for m in expect}, key
    finally:
        worker.release()


def test_a_worker_that_cannot_start_leaves_nothing_to_stop():
    """A worker process that fails to start (fork limit, out of file descriptors) leaves its
    slot empty: run()'s cleanup then stops the other workers and the start's own error is what
    the user sees, not an AssertionError from joining a process that never started."""
    from shaderlab.batch.run import _Slot
    from shaderlab.batch.worker import WorkerConfig

    context, pipes = refused_spawn(24, "Too many open files")
    slot = _Slot(WorkerConfig(), 1, context)
    with pytest.raises(OSError, match="Too many open files"):
        slot.start()
    slot.stop()  # what run()'s cleanup does for every slot
    assert slot.process is None and slot.connection is None
    assert all(end.closed for ends in pipes for end in ends), "the pipe to a worker that never ran is closed"
