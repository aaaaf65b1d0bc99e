"""Batch rendering: items/s of a plain loop against shaderlab.batch in this process and
with 1 and 2 worker processes; resident memory after 200 and after 2,000 items; the
500-view bunny turntable on a Dask LocalCluster against the local run, byte for byte.

    python benchmarks/batch.py [--items 300] [--memory-items 2000] [--size 128] [--no-cluster]

Every job renders the bunny with Phong shading and saves colour (8-bit PNG), depth and
triangle ids (16-bit PNGs). The throughput jobs are turntables of --items views; the plain
loop is what one writes without batch: one Renderer, render, three PIL saves per item (no
atomic files, no hashes, no resume). The memory job renders --memory-items items over one
scene per 10 items (new Mesh objects each time, so the GPU side uploads and frees meshes)
and prints the RSS of this process and its workers together after 200 items and at the end.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import threading
import time

import numpy as np

from shaderlab import batch, gl
from shaderlab.data import BUNNY, DATA_DIR
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

OUTPUTS = ("color", "depth", "triangle_id")


def bunny_scene(k: int = 0) -> Scene:
    mesh = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7 - 0.002 * (k % 100), 0.6)))
    return Scene(meshes=(mesh,), lights=(PointLight(position=(0.3, 0.4, 0.5)),), camera=Camera.framing(mesh.bounds))


def plain_loop(items, directory) -> float:
    from PIL import Image

    start = time.perf_counter()
    with gl.Renderer() as renderer:
        for item in items:
            scene = Scene(meshes=item.scene.meshes, lights=item.scene.lights, camera=item.camera)
            frame = renderer.render(scene, item.options.with_(profile=renderer.profile))
            Image.fromarray(frame.color).save(os.path.join(directory, f"{item.name}.color.png"))
            Image.fromarray(np.rint(frame.depth * 65535.0).astype(np.uint16)).save(
                os.path.join(directory, f"{item.name}.depth.png")
            )
            Image.fromarray((frame.triangle_id + 1).astype(np.uint16)).save(
                os.path.join(directory, f"{item.name}.triangle_id.png")
            )
    return time.perf_counter() - start


def worker_start() -> float:
    """Seconds from starting a spawn worker to its context being ready (median of 3)."""
    import multiprocessing

    context, times = multiprocessing.get_context("spawn"), []
    for _ in range(3):
        start = time.perf_counter()
        ours, theirs = context.Pipe()
        process = context.Process(target=batch.worker.process_main, args=(theirs, batch.WorkerConfig(threads=1), 1))
        process.start()
        kind, info = ours.recv()
        times.append(time.perf_counter() - start)
        ours.send(None)
        process.join()
    return sorted(times)[1]


def rss_mib() -> float:
    """This process and its children (the workers), resident MiB."""
    import psutil

    me = psutil.Process()
    total = me.memory_info().rss
    for child in me.children(recursive=True):
        try:
            total += child.memory_info().rss
        except psutil.Error:
            pass
    return total / 2**20


def memory(items, directory, **run) -> dict:
    """RSS when the journal reaches 200 items, and at the last item."""
    journal = os.path.join(directory, "manifest.journal")
    marks, stop = {}, threading.Event()
    wanted = [200, len(items)]

    def watch():
        while not stop.is_set() and wanted:
            try:
                with open(journal, "rb") as f:
                    done = f.read().count(b"\n")
            except OSError:
                done = 0
            if done >= wanted[0]:
                marks[wanted.pop(0)] = rss_mib()
            time.sleep(0.02)

    thread = threading.Thread(target=watch)
    thread.start()
    summary = batch.run(items, directory, **run)
    stop.set()
    thread.join()
    assert summary.ok and summary.rendered == len(items), summary.line()
    marks["rate"] = summary.rendered / summary.seconds
    return marks


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=300)
    parser.add_argument("--memory-items", type=int, default=2000)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--no-cluster", action="store_true")
    args = parser.parse_args()
    options = RenderOptions(width=args.size, height=args.size, shading="phong")
    root = tempfile.mkdtemp(prefix="shaderlab-batch-bench-")
    try:
        items = batch.turntable("bunny", bunny_scene(), views=args.items, options=options, outputs=OUTPUTS)
        print(
            f"[1] {args.items} views of the bunny at {args.size}², colour + depth + ids as PNG ({os.cpu_count()} CPUs)"
        )
        os.makedirs(os.path.join(root, "plain"))
        plain = plain_loop(items, os.path.join(root, "plain"))
        print(f"  plain loop (one Renderer, PIL saves)   {args.items / plain:6.1f} items/s   1.00×")
        for workers in (0, 1, 2):
            summary = batch.run(items, os.path.join(root, f"w{workers}"), workers=workers)
            rate = summary.rendered / summary.seconds
            label = (
                "batch, in this process (workers=0)"
                if workers == 0
                else f"batch, {workers} worker process" + ("es" if workers > 1 else "")
            )
            print(f"  {label:<39}{rate:6.1f} items/s   {plain / summary.seconds:.2f}×   (start-up included)")
        reference = batch.outputs.file_names
        same = all(
            open(os.path.join(root, "w0", f), "rb").read() == open(os.path.join(root, d, f), "rb").read()
            for d in ("w1", "w2")
            for item in items
            for f in reference(item.name, item.outputs, item.formats)
        )
        print(f"  files byte-identical across workers=0, 1, 2: {'yes' if same else 'NO'}")
        print(f"  a worker's start (spawn, imports, context, probes): {worker_start():.2f} s")

        n = args.memory_items
        scenes = [bunny_scene(k) for k in range(max(1, n // 10))]
        mem_items = [
            batch.Item(
                f"item_{k:05d}", scenes[k // 10], batch.orbit_camera(scenes[0].bounds, 7.3 * k, 20.0), options, OUTPUTS
            )
            for k in range(n)
        ]
        print(f"[2] RSS over {n} items ({len(scenes)} scenes, 10 views each), this process and its workers")
        for k, (label, run) in enumerate(
            (
                ("in this process", dict(workers=0)),
                ("1 worker, never recycled", dict(workers=1, recycle=10**9)),
                ("2 workers, never recycled", dict(workers=2, recycle=10**9)),
                ("2 workers, recycled every 500 items", dict(workers=2, recycle=500)),
            )
        ):
            marks = memory(mem_items, os.path.join(root, f"mem-{k}"), **run)
            first, last = marks.get(200), marks.get(n)
            print(
                f"  {label:<36} after 200: {first:6.1f} MiB   after {n}: {last:6.1f} MiB   "
                f"({100 * (last / first - 1):+.1f}%)   {marks['rate']:5.1f} items/s"
            )

        if not args.no_cluster:
            from distributed import Client, LocalCluster

            manifest = DATA_DIR / "bunny_turntable.toml"
            job = batch.load_manifest(manifest)
            print(
                f"[3] {manifest.name}: {len(job)} views, the local run against a Dask LocalCluster (2 worker processes)"
            )
            local = batch.run(job, os.path.join(root, "local"), workers=1)
            print(f"  local, 1 worker:  {local.rendered / local.seconds:6.1f} items/s")
            start = time.perf_counter()
            with (
                LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
                Client(cluster) as client,
            ):
                up = time.perf_counter() - start
                dask = batch.run_dask(job, os.path.join(root, "dask"), client)
            print(
                f"  Dask, 2 actors:   {dask.rendered / dask.seconds:6.1f} items/s (the cluster's start, "
                f"{up:.1f} s, not included)"
            )
            files = [f for item in job for f in reference(item.name, item.outputs, item.formats)]
            differ = sum(
                open(os.path.join(root, "local", f), "rb").read() != open(os.path.join(root, "dask", f), "rb").read()
                for f in files
            )
            print(f"  {len(files)} files, {differ} differ")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
