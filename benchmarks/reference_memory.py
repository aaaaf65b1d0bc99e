"""The reference renderer's time and peak memory by the outputs asked for: the bunny
(3,674 triangles, Phong, one point light) at 512², 1024² and 2048², asking for every
default output (colour, depth, ids), colour and depth, depth only, and ids only.

Each row runs in a fresh process (so no row inherits another's heap): one warm-up render
at 64² (imports, first-use caches), then the row's render timed (the median of --repeats),
then once more under tracemalloc, which numpy reports its buffers to: "peak" is the
largest traced total during that render above what was held before it, and "B/px" that
divided by the pixels. "maxrss" is the process's resident high-water mark
(resource.getrusage) above its resident size before the first render at the row's size:
it counts what tracemalloc cannot (allocator slack), but only grows, so it is the row's
largest footprint, not one render's.

    python benchmarks/reference_memory.py [--sizes 512,1024,2048] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROWS = {
    "all (color, depth, ids)": ("color", "depth", "triangle_id"),
    "color + depth": ("color", "depth"),
    "depth only": ("depth",),
    "ids only": ("triangle_id",),
}


def child(size: int, outputs: tuple, repeats: int) -> dict:
    """One row, in this (fresh) process."""
    import resource
    import tracemalloc

    from shaderlab import reference
    from shaderlab.data import BUNNY
    from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

    bunny = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6)))
    scene = Scene(meshes=(bunny,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(bunny.bounds))
    options = RenderOptions(width=size, height=size, shading="phong", outputs=outputs)
    reference.render(scene, options.with_(width=64, height=64))

    def rss_kib() -> int:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024

    before_rss = rss_kib()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        reference.render(scene, options)
        times.append(time.perf_counter() - start)
    tracemalloc.start()
    held = tracemalloc.get_traced_memory()[0]
    reference.render(scene, options)
    peak = tracemalloc.get_traced_memory()[1] - held
    tracemalloc.stop()
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {"time": statistics.median(times), "peak": peak, "maxrss": (maxrss - before_rss) * 1024}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="512,1024,2048")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        size, outputs = json.loads(args.child)
        print(json.dumps(child(size, tuple(outputs), args.repeats)))
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    print(f"{'outputs':<24} {'size':>6} {'time s':>8} {'peak MiB':>9} {'B/px':>6} {'maxrss MiB':>11}")
    for size in sizes:
        for label, outputs in ROWS.items():
            done = subprocess.run(
                [sys.executable, __file__, "--repeats", str(args.repeats), "--child", json.dumps([size, outputs])],
                capture_output=True,
                text=True,
                check=True,
            )
            row = json.loads(done.stdout.splitlines()[-1])
            print(
                f"{label:<24} {f'{size}²':>6} {row['time']:8.3f} {row['peak'] / 2**20:9.1f}"
                f" {row['peak'] / size**2:6.1f} {row['maxrss'] / 2**20:11.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
