"""The "ray tracing" probe's child process (gl/probes.py, check_ray_tracing and
run_trace_child, which start it by name: nothing imports this module): a draw call cannot
be interrupted, so the trace whose time is judged runs here, in a process the parent kills
when it overruns its budget.

    python -m shaderlab.gl.trace_probe BACKEND     # prints the probe's outcome and seconds

The child makes a Renderer on the same backend (the driver comes from the same
environment, GALLIUM_DRIVER included), without the probe cache, and asks for ray tracing,
whose deferred probe then traces probes.trace_scene() in-process; it prints the probe's
result as JSON."""

from __future__ import annotations

import json
import sys
import time


def main(argv: list[str]) -> int:
    from shaderlab import gl

    start = time.perf_counter()
    renderer = gl.Renderer(backend=argv[0] if argv else None)
    renderer.unavailable("ray tracing")  # runs the deferred probe, which traces here (TRACE_CHILD)
    (result,) = (r for r in renderer.capabilities.results if r.name == "ray tracing")
    renderer.release()
    print(json.dumps({"outcome": result.outcome, "detail": result.detail, "seconds": time.perf_counter() - start}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
