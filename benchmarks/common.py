"""What every benchmark script prints and times the same way: the machine line (the
figures are only comparable with its CPU, core count and load) and a median of wall times."""

from __future__ import annotations

import importlib
import os
import platform
import statistics
import time
from pathlib import Path


def machine_line(*modules: str) -> str:
    """CPU model, core count, load, OS, Python, numpy, and the version of each module named."""
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        cpu = platform.processor() or platform.machine() or "unknown CPU"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    versions = "".join(
        f", {name} {getattr(importlib.import_module(name), '__version__', '?')}" for name in ("numpy", *modules)
    )
    return (
        f"machine: {cpu}, {os.cpu_count()} CPUs (load {load:.1f}), {platform.platform()}, "
        f"Python {platform.python_version()}{versions}"
    )


def median_seconds(fn, repeat: int, warm_up: bool = False) -> float:
    """Median wall time of `repeat` calls of fn (after one call not timed, with warm_up)."""
    if warm_up:
        fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
