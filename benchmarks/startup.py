"""Start-up: wall time of `shaderlab render bunny.obj -o x.png` from a fresh process to
the PNG on disk (the bunny shipped in shaderlab/data), the median of several runs, and
what importing trimesh alone would add (it is imported only for PLY, OFF and glTF).

    python benchmarks/startup.py [--runs 7]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

from shaderlab.data import BUNNY


def wall(command: list) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs, Python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "x.png")
        render = [sys.executable, "-m", "shaderlab.cli.main", "render", str(BUNNY), "-o", out]
        wall(render)  # warm the file cache
        times = [wall(render) for _ in range(args.runs)]
        print(
            f"shaderlab render bunny.obj -o x.png: median {statistics.median(times):.3f} s "
            f"(min {min(times):.3f}, max {max(times):.3f}, {args.runs} runs)"
        )
        bare = [wall([sys.executable, "-c", "pass"]) for _ in range(args.runs)]
        print(f"python -c pass: median {statistics.median(bare):.3f} s")
        with_trimesh = [wall([sys.executable, "-c", "import trimesh"]) for _ in range(args.runs)]
        print(f"python -c 'import trimesh': median {statistics.median(with_trimesh):.3f} s (not paid for OBJ and STL)")


if __name__ == "__main__":
    main()
