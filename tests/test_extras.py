"""Each optional feature, with its extra's packages absent, fails with one line that names
the extra and the pip command, and the core (render, compare, OBJ/STL, scene files) needs
none of them. Absence is simulated in a fresh interpreter by blocking the imports."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

BLOCK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, Block())
for name in list(sys.modules):
    if name.split(".")[0] in BLOCKED:
        del sys.modules[name]
"""


def run_without(blocked: set, code: str, tmp_path):
    script = f"BLOCKED = {sorted(blocked)!r}\n" + BLOCK + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=120)


FEATURES = {
    "formats": (
        {"trimesh"},
        """
        import numpy as np
        from shaderlab.scene import Mesh
        open("tri.ply", "w").write("ply\\nformat ascii 1.0\\nelement vertex 3\\nproperty float x\\nproperty float y\\n"
                                   "property float z\\nelement face 1\\nproperty list uchar int vertex_indices\\n"
                                   "end_header\\n0 0 0\\n1 0 0\\n0 1 0\\n3 0 1 2\\n")
        Mesh.load("tri.ply")
    """,
    ),
    "geometry": (
        {"scipy"},
        """
        from shaderlab.geometry import loop_subdivide
    """,
    ),
    "batch": (
        {"tqdm"},
        """
        from shaderlab.batch.run import _progress
        _progress(10, 0, enabled=True)
    """,
    ),
    "cluster": (
        {"distributed", "dask"},
        """
        from shaderlab.cli.main import main
        from shaderlab.data import BUNNY
        open("job.toml", "w").write(f'[[turntable]]\\nname = "b"\\nscene = "{BUNNY.as_posix()}"\\nviews = 2\\n')
        raise SystemExit(main(["batch", "job.toml", "-o", "out", "--dask", "local"]))
    """,
    ),
    "perceptual": (
        {"skimage", "flip_evaluator"},
        """
        import numpy as np
        from shaderlab.testing.imagediff import ssim
        ssim(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8, 3), np.uint8))
    """,
    ),
    "studio": (
        {"starlette", "uvicorn"},
        """
        import shutil
        from shaderlab.cli.main import main
        from shaderlab.lab import EXERCISES
        shutil.copyfile(EXERCISES["phong"].starter, "phong.glsl")
        raise SystemExit(main(["lab", "serve", "phong", "phong.glsl"]))
    """,
    ),
    "notebook": (
        {"anywidget"},
        """
        from shaderlab.io.scenefile import demo_scene
        from shaderlab.lab.studio.notebook import orbit_widget
        orbit_widget(*demo_scene())
    """,
    ),
}


@pytest.mark.parametrize("extra", sorted(FEATURES))
def test_a_feature_without_its_extra_names_it_in_one_line(extra, tmp_path):
    blocked, code = FEATURES[extra]
    result = run_without(blocked, code, tmp_path)
    assert result.returncode != 0
    lines = [line for line in (result.stderr + result.stdout).strip().splitlines() if f"shaderlab[{extra}]" in line]
    assert lines, result.stderr[-2000:]
    assert f"pip install 'shaderlab[{extra}]'" in lines[-1]


def test_the_core_renders_compares_and_reads_scene_files_with_no_extra(tmp_path):
    blocked = {"trimesh", "scipy", "tqdm", "distributed", "dask", "skimage", "flip_evaluator", "starlette", "uvicorn"}
    blocked |= {"anywidget"}
    result = run_without(
        blocked,
        """
        from shaderlab import Camera, Mesh, PointLight, RenderOptions, Scene, compare, reference, render
        from shaderlab.data import BUNNY
        from shaderlab.io.scenefile import demo_scene
        mesh = Mesh.load(BUNNY)
        scene = Scene(meshes=(mesh,), lights=(PointLight(position=(2, 3, 4)),), camera=Camera.framing(mesh))
        options = RenderOptions(width=48, height=48, shading="phong")
        assert compare(render(scene, options), reference.render(scene, options)).passed
        scene, options = demo_scene()
        print("ok")
    """,
        tmp_path,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip().endswith("ok")
