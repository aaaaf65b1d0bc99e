"""What a driver does with a fragment shader's endless loop: the iterations it runs before the
draw returns (llvmpipe stops all of one invocation's loops at a cap), or that it was still
running at --wait seconds (softpipe has none). This is why the lab's time-limit tests make
each iteration expensive (tests/lab/conftest.py endless_loop) and why docs/lab.md says a cheap
endless loop is graded on llvmpipe instead of timed out. Each driver in its own process.

    python benchmarks/loop_cap.py [--wait 20]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

LOOPS = {
    "one loop": "for (int i = 0; i < 1; i += int(x > 2.0)) { c += 1.0; }",
    "two nested": "for (int i = 0; i < 1; i += int(x > 2.0)) { for (int j = 0; j < 1; j += int(x > 3.0)) { c += 1.0; } }",
}
DRIVERS = {"llvmpipe": {}, "softpipe": {"GALLIUM_DRIVER": "softpipe"}}


def count(loop: str) -> str:
    """The fragment's iteration count in this process's driver (one pixel, a float target)."""
    import moderngl
    import numpy as np

    ctx = moderngl.create_context(standalone=True, backend="egl")
    fbo = ctx.simple_framebuffer((1, 1), components=1, dtype="f4")
    fbo.use()
    prog = ctx.program(
        vertex_shader="#version 330\nin vec2 p; void main() { gl_Position = vec4(p, 0.0, 1.0); }",
        fragment_shader=f"#version 330\nuniform float x; out float o;\nvoid main() {{ float c = 0.0; {loop} o = c; }}",
    )
    prog["x"] = 0.5  # the loops' exits test x > 2 and x > 3: never true, the compiler cannot know
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], "f4"))
    ctx.vertex_array(prog, [(vbo, "2f", "p")]).render()
    value = np.frombuffer(fbo.read(components=1, dtype="f4"), "f4")[0]
    return f"{ctx.info['GL_RENDERER']}: {value:,.0f} iterations, then the draw returned"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--wait", type=float, default=20.0, help="seconds before a draw counts as endless")
    p.add_argument("--here", help=argparse.SUPPRESS)  # the child: count this loop on this driver
    args = p.parse_args(argv)
    if args.here:
        print(count(LOOPS[args.here]))
        return
    for driver, env in DRIVERS.items():
        for name in LOOPS:
            try:
                out = subprocess.run(
                    [sys.executable, __file__, "--here", name],
                    env={**os.environ, **env},
                    capture_output=True,
                    text=True,
                    timeout=args.wait,
                    check=True,
                ).stdout.strip()
            except subprocess.TimeoutExpired:
                out = f"still running after {args.wait:g} s (no cap)"
            print(f"{driver:<9} {name:<11} {out}")


if __name__ == "__main__":
    main()
