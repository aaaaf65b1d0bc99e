"""Start-up: how long a fresh process takes to its first PNG, `shaderlab render bunny.obj -o
x.png` (the bunny shipped in shaderlab/data, 512², Phong), with a warm probe cache and a cold
one, phase by phase, and pyrender's script for the same picture in the same run.

Phases, timed inside a fresh process that runs the command's own code (shaderlab.cli.main.run)
with a timer around each piece:

  python    the interpreter's start and exit (the process's wall time less the script's)
  imports   every module the command imports (the list taken from a run of the command)
  context   the EGL context (gl/context.py)
  probes    the capability probes: their record read from the cache (warm) or found (cold)
  programs  compiling the frame's GLSL programs
  load      reading the OBJ and framing the camera
  render    the frame and its read-back, less compiling its programs
  encode    the PNG encoded and written (atomically)
  rest      argument parsing, the renderer's caches, messages

then the command end to end (the `shaderlab` script), the median of --runs runs each. Every
process gets bytecode compiled beforehand (PYTHONPYCACHEPREFIX in a temporary folder), as an
installed package has, and a probe cache folder of its own: warm, written by a run before;
cold, empty for each run. pyrender (pip install shaderlab[peers]) renders the same mesh,
camera and directional light with its own OffscreenRenderer in a fresh process and saves
the PNG with Pillow; its row is skipped, saying so, when it is not installed. The bare row is
the floor of any such script: numpy, moderngl over EGL and Pillow with nothing of shaderlab's
(no checks, one Phong program), drawing the same frame. The first line says how the measured
shaderlab was installed: an editable install (pip install -e) starts slower than the
`pip install .` users have; for their figures, run this with a fresh venv's python. Last, the
warm run's PNG encoded again at zlib levels 1-6 (time and size: io.atomic.PNG_COMPRESS_LEVEL).

    python benchmarks/startup.py [--runs 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
from common import machine_line  # noqa: E402

from shaderlab.data import BUNNY  # noqa: E402
from shaderlab.io.atomic import PNG_COMPRESS_LEVEL  # noqa: E402

PHASES = ("python", "imports", "context", "probes", "programs", "load", "render", "encode", "rest")

# Runs `shaderlab render BUNNY -o OUT` through shaderlab.cli.main with timers around its
# pieces; prints {phase: seconds} as JSON on its last line. argv: BUNNY OUT MODULES_FILE.
PHASE_SCRIPT = r"""
import time
start = time.perf_counter()
import importlib, json, sys
bunny, out, modules_file = sys.argv[1:4]
for name in json.load(open(modules_file)):
    importlib.import_module(name)
imported = time.perf_counter()

from shaderlab.cli import main as cli
from shaderlab.gl import probe_cache, programs
gl_render = importlib.import_module("shaderlab.gl.render")  # the module, not gl.render the function
from shaderlab.scene import Frame

spent = dict.fromkeys(("context", "probes", "programs", "load", "render", "encode"), 0.0)
active = []  # the phases running now, outermost first: each counts its time less its timed children's

def timed(owner, attribute, phase):
    original = getattr(owner, attribute)
    def wrapper(*args, **kwargs):
        if "probes" in active:  # the probes draw and compile: all of it is the probes' time
            return original(*args, **kwargs)
        active.append(phase)
        t = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            took = time.perf_counter() - t
            active.pop()
            spent[phase] += took
            if active:
                spent[active[-1]] -= took
    setattr(owner, attribute, wrapper)

timed(gl_render, "create_context", "context")
timed(probe_cache, "find", "probes")
timed(programs, "load_program", "programs")
timed(cli, "_load", "load")
timed(gl_render.Renderer, "render", "render")
timed(Frame, "save", "encode")
code = cli.run(["render", bunny, "-o", out])  # the `shaderlab` script's entry point
assert code == 0, code
end = time.perf_counter()
spent["imports"] = imported - start
spent["rest"] = end - imported - sum(v for k, v in spent.items() if k != "imports")
spent["in_process"] = end - start
print(json.dumps(spent))
"""

# pyrender's equivalent: argv: BUNNY OUT CAMERA_JSON; prints its phases as JSON.
PYRENDER_SCRIPT = r"""
import time
start = time.perf_counter()
import json, os, sys
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
import numpy as np
if not hasattr(np, "infty"):
    np.infty = np.inf  # pyrender 0.1.45 still uses it; NumPy 2 removed it
import pyrender, trimesh
from PIL import Image
imported = time.perf_counter()
bunny, out, camera = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
tm = trimesh.load(bunny, force="mesh", process=False)
scene = pyrender.Scene(ambient_light=np.full(3, 0.1), bg_color=(0, 0, 0, 1))
material = pyrender.MetallicRoughnessMaterial(baseColorFactor=(0.8, 0.72, 0.62, 1.0), metallicFactor=0.0)
scene.add(pyrender.Mesh.from_trimesh(tm, material=material, smooth=True))
scene.add(pyrender.PerspectiveCamera(yfov=camera["yfov"], znear=camera["near"], zfar=camera["far"]),
          pose=np.array(camera["pose"]))
scene.add(pyrender.DirectionalLight(intensity=3.0), pose=np.array(camera["pose"]))
loaded = time.perf_counter()
renderer = pyrender.OffscreenRenderer(512, 512)
context = time.perf_counter()
color, depth = renderer.render(scene)
rendered = time.perf_counter()
Image.fromarray(color).save(out)
end = time.perf_counter()
renderer.delete()
print(json.dumps({"imports": imported - start, "load": loaded - imported, "context": context - loaded,
                  "render": rendered - context, "encode": end - rendered, "in_process": end - start}))
"""


# The floor: the least a Python script can do for the same frame, with the same libraries and
# nothing of shaderlab: numpy, moderngl over EGL, Pillow; the OBJ read without checks, one
# Phong program, read back, flipped and saved (the same zlib level). argv: BUNNY OUT CAMERA_JSON.
BARE_SCRIPT = r"""
import time
start = time.perf_counter()
import json, sys
import numpy as np, moderngl
from PIL import Image
imported = time.perf_counter()
bunny, out, camera = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
v, f = [], []
for line in open(bunny):
    if line.startswith("v "):
        v.append(line.split()[1:4])
    elif line.startswith("f "):
        f.append([w.split("/")[0] for w in line.split()[1:4]])
positions, faces = np.array(v, np.float32), np.array(f, np.int32) - 1
corners = positions[faces]
face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
normals = np.zeros_like(positions)
for k in range(3):
    np.add.at(normals, faces[:, k], face_normals)
normals /= np.linalg.norm(normals, axis=1, keepdims=True)
loaded = time.perf_counter()
ctx = moderngl.create_context(standalone=True, backend="egl", require=330)
context = time.perf_counter()
program = ctx.program(
    vertex_shader="#version 330 core\nuniform mat4 mvp; in vec3 p; in vec3 n; out vec3 wp; out vec3 wn;\n"
    "void main() { wp = p; wn = n; gl_Position = mvp * vec4(p, 1.0); }",
    fragment_shader="#version 330 core\nuniform vec3 eye; uniform vec3 light; in vec3 wp; in vec3 wn; out vec4 c;\n"
    "void main() { vec3 n = normalize(wn), l = normalize(light - wp), e = normalize(eye - wp);\n"
    "  float s = pow(max(dot(reflect(-l, n), e), 0.0), 32.0);\n"
    "  c = vec4(vec3(0.8, 0.72, 0.62) * (0.1 + 0.8 * max(dot(n, l), 0.0)) + 0.4 * s, 1.0); }",
)
program["mvp"].write(np.array(camera["mvp"], np.float32).T.tobytes())
program["eye"].value, program["light"].value = camera["eye"], camera["light"]
vao = ctx.vertex_array(program, [(ctx.buffer(positions.tobytes()), "3f", "p"), (ctx.buffer(normals.tobytes()), "3f", "n")],
                       ctx.buffer(faces.tobytes()))
fbo = ctx.simple_framebuffer((512, 512))
fbo.use()
ctx.enable(moderngl.DEPTH_TEST)
fbo.clear(0.0, 0.0, 0.0, 1.0)
vao.render()
color = np.frombuffer(fbo.read(components=4), np.uint8).reshape(512, 512, 4)[::-1]
rendered = time.perf_counter()
Image.fromarray(np.ascontiguousarray(color)).save(out, compress_level=4)
end = time.perf_counter()
print(json.dumps({"imports": imported - start, "load": loaded - imported, "context": context - loaded,
                  "render": rendered - context, "encode": end - rendered, "in_process": end - start}))
"""


def environment(cache: str, pycache: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "SHADERLAB_NO_CACHE")}
    return {**env, "SHADERLAB_CACHE_DIR": cache, "PYTHONPYCACHEPREFIX": pycache}


def run(command: list, env: dict) -> tuple:
    """(wall seconds, the JSON of its last line or None)."""
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode:
        sys.exit(f"{' '.join(command[:2])}... failed:\n{done.stderr}")
    last = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
    return wall, (json.loads(last) if last.startswith("{") else None)


def phases_of(wall: float, spent: dict) -> dict:
    return {**{k: v for k, v in spent.items() if k != "in_process"}, "python": wall - spent["in_process"], "wall": wall}


def median_row(rows: list) -> dict:
    return {k: statistics.median(r[k] for r in rows) for k in rows[0]}


def ms(seconds: float) -> str:
    return f"{1000 * seconds:7.0f}"


def pyrender_installed(env: dict) -> str | None:
    """None when pyrender imports in a fresh process, else why not."""
    done = subprocess.run([sys.executable, "-c", "import pyrender"], env=env, capture_output=True, text=True)
    return None if done.returncode == 0 else (done.stderr.strip().splitlines() or ["failed"])[-1]


def pyrender_camera() -> str:
    """The camera shaderlab frames the bunny with (Camera.framing), as pyrender takes it."""
    import numpy as np

    from shaderlab.scene import Camera, Mesh

    camera = Camera.framing(Mesh.load(BUNNY).bounds, aspect=1.0)
    p = camera.projection
    near, far = (p[2, 3] / (p[2, 2] + s) for s in (-1, 1))
    return json.dumps(
        {
            "yfov": float(2 * np.arctan(1 / p[1, 1])),
            "near": float(near),
            "far": float(far),
            "pose": np.linalg.inv(camera.view).tolist(),
        }
    )


def bare_camera() -> str:
    """The bunny's framing camera and default light, as the bare script takes them."""
    import numpy as np

    from shaderlab.scene import Camera, Mesh, default_light

    bounds = Mesh.load(BUNNY).bounds
    camera = Camera.framing(bounds, aspect=1.0)
    return json.dumps(
        {
            "mvp": (camera.projection @ camera.view).tolist(),
            "eye": np.linalg.inv(camera.view)[:3, 3].tolist(),
            "light": list(default_light(camera, bounds.mean(axis=0)).position),
        }
    )


def png_levels(path: str, repeats: int = 7) -> list:
    """(level, median ms, bytes) of encoding the PNG at `path` again at zlib levels 1-6 (Pillow's
    default is 6; io.atomic.PNG_COMPRESS_LEVEL is shaderlab's)."""
    import io

    import numpy as np
    from PIL import Image

    with Image.open(path) as image:
        pixels = np.asarray(image)
    rows = []
    for level in range(1, 7):
        times = []
        for _ in range(repeats):
            buffer = io.BytesIO()
            start = time.perf_counter()
            Image.fromarray(pixels).save(buffer, format="PNG", compress_level=level)
            times.append(time.perf_counter() - start)
        rows.append((level, 1000 * statistics.median(times), len(buffer.getvalue())))
    return rows


def installed_as() -> str:
    """How the shaderlab this interpreter imports was installed (pip's direct_url.json)."""
    from importlib import metadata

    url = metadata.distribution("shaderlab").read_text("direct_url.json")
    if url and json.loads(url).get("dir_info", {}).get("editable"):
        return (
            "editable (pip install -e): its import finder runs at python's start and imports pathlib and re "
            "there, which the command imports anyway (users' `pip install .` has no finder)"
        )
    return "not editable (pip install ., as users have it)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    print(machine_line())
    print(f"shaderlab installed: {installed_as()}")
    print(
        "load average at the start: {:.2f} {:.2f} {:.2f} (timings scale with it on a shared machine)".format(
            *os.getloadavg()
        )
    )
    shaderlab = Path(sys.executable).parent / "shaderlab"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        out, modules = str(tmp / "x.png"), tmp / "modules.json"
        warm_cache, pycache = str(tmp / "warm"), str(tmp / "pycache")
        env = environment(warm_cache, pycache)
        # one run of the command lists what it imports, compiles the bytecode and warms the cache
        listing = (
            "import json, sys; from shaderlab.cli.main import main; main(sys.argv[1:]); "
            "json.dump(sorted(m for m, v in list(sys.modules.items()) if m != '__main__' and "
            f"getattr(v, '__spec__', None) is not None), open({str(modules)!r}, 'w'))"
        )
        subprocess.run(
            [sys.executable, "-c", listing, "render", str(BUNNY), "-o", out], env=env, check=True, capture_output=True
        )
        phase_command = [sys.executable, "-c", PHASE_SCRIPT, str(BUNNY), out, str(modules)]
        rows, ends = {}, {}
        for state in ("warm", "cold"):
            phases, walls = [], []
            for i in range(args.runs):
                cache = warm_cache if state == "warm" else str(tmp / f"cold-{i}")
                wall, spent = run(phase_command, environment(cache, pycache))
                phases.append(phases_of(wall, spent))
                cache = warm_cache if state == "warm" else str(tmp / f"cold-end-{i}")
                walls.append(run([str(shaderlab), "render", str(BUNNY), "-o", out], environment(cache, pycache))[0])
            rows[state], ends[state] = median_row(phases), walls
        levels = png_levels(out)
        floors = {
            "python -c pass": [sys.executable, "-c", "pass"],
            "python -c 'import numpy, moderngl, PIL.Image'": [
                sys.executable,
                "-c",
                "import numpy, moderngl, PIL.Image",
            ],
        }
        for name, command in floors.items():
            run(command, env)
            ends[name] = [run(command, env)[0] for _ in range(args.runs)]

        def timed_script(script):
            """The median phases and each run's wall time of a script, after one run not
            timed (its bytecode, its shader cache if any, the file cache)."""
            run(script, env)
            phases, walls = [], []
            for _ in range(args.runs):
                wall, spent = run(script, env)
                phases.append(phases_of(wall, spent))
                walls.append(wall)
            return median_row(phases), walls

        bare = [sys.executable, "-c", BARE_SCRIPT, str(BUNNY), str(tmp / "b.png"), bare_camera()]
        rows["bare"], ends["bare moderngl script"] = timed_script(bare)
        missing = pyrender_installed(env)
        if missing is None:
            script = [sys.executable, "-c", PYRENDER_SCRIPT, str(BUNNY), str(tmp / "p.png"), pyrender_camera()]
            rows["pyrender"], ends["pyrender"] = timed_script(script)

    print(f"\nfirst PNG of the bunny (512², Phong) from a fresh process, ms, medians of {args.runs} runs")
    print(f"{'':<18}" + "".join(f"{p:>9}" for p in PHASES) + f"{'sum':>9}")
    for name, row in rows.items():
        label = {
            "warm": "shaderlab, warm",
            "cold": "shaderlab, cold",
            "bare": "bare moderngl",
            "pyrender": "pyrender script",
        }[name]
        cells = "".join(f"  {ms(row[p])}" if p in row else f"{'-':>9}" for p in PHASES)
        print(f"{label:<18}{cells}  {ms(sum(row[p] for p in PHASES if p in row))}")
    print(
        "\nend to end, s: `shaderlab render bunny.obj -o x.png` (warm, cold), pyrender's script, and the floors "
        "any such script stands on"
    )
    for name, walls in ends.items():
        print(
            f"  {name:<48} median {statistics.median(walls):.3f}  (min {min(walls):.3f}, max {max(walls):.3f}, "
            f"{len(walls)} runs)"
        )
    print(f"\nthe PNG encoded again at zlib levels 1-6, in this process (shaderlab's: {PNG_COMPRESS_LEVEL})")
    for level, took, size in levels:
        print(f"  level {level}: {took:5.1f} ms, {size:,} bytes")
    print("load average at the end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    warm = statistics.median(ends["warm"])
    print(f"  shaderlab warm / the bare script: {warm / statistics.median(ends['bare moderngl script']):.2f}×")
    if "pyrender" in ends:
        print(f"  pyrender / shaderlab warm: {statistics.median(ends['pyrender']) / warm:.1f}×")
    else:
        print(f"  pyrender: skipped, not importable here ({missing}); pip install 'shaderlab[peers]'")


if __name__ == "__main__":
    main()
