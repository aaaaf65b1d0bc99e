"""What `pip install .` puts into site-packages: one top-level package, shaderlab, whose
subpackages are the repository's folders, with the shaders and data as package files."""

import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "shaderlab", "gl", "reference", "shaders")


def test_the_wheel_installs_exactly_one_top_level_package(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in SOURCES:  # a copy, so that the build leaves nothing in the checkout
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy(ROOT / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(
        pip + ["wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp_path / "dist"), str(source)],
        check=True,
        capture_output=True,
    )
    wheel = next((tmp_path / "dist").glob("shaderlab-*.whl"))
    target = tmp_path / "site-packages"
    subprocess.run(
        pip + ["install", "--no-deps", "--no-compile", "--target", str(target), str(wheel)],
        check=True,
        capture_output=True,
    )

    dist = next(metadata.distributions(path=[str(target)]))
    installed = [Path(str(f)) for f in dist.files]
    top = {f.parts[0] for f in installed if not f.parts[0].endswith(".dist-info") and f.parts[0] != ".."}
    assert top == {"shaderlab"}, f"top-level names installed: {sorted(top)}"
    names = {f.as_posix() for f in installed}
    for expected in (
        "shaderlab/__init__.py",
        "shaderlab/gl/render.py",
        "shaderlab/reference/render.py",
        "shaderlab/reference/geometry/__init__.py",
        "shaderlab/shaders/phong.glsl",
        "shaderlab/shaders/include/lighting.glsl",
        "shaderlab/reference/data/bunny.obj",
        "shaderlab/reference/data/demo.toml",
        "shaderlab/reference/data/teapot.txt",
        "shaderlab/reference/curves/patches.py",
        "shaderlab/reference/fractals.py",
        "shaderlab/shaders/bezier_patch.glsl",
        "shaderlab/shaders/fractal.glsl",
        "shaderlab/gl/lab/grading.py",
        "shaderlab/gl/lab/exercises/phong.py",
        "shaderlab/shaders/lab/phong/phong.glsl",
        "shaderlab/shaders/lab/phong/README.md",
    ):
        assert expected in names, f"{expected} is not installed"
    assert not [n for n in names if "solutions" in n or "mistakes.toml" in n], "the lab's solutions are installed"
    entry = next(e for e in dist.entry_points if e.name == "shaderlab")
    assert entry.value == "shaderlab.cli.main:main"

    # the installed copy runs on its own: shaders and data are found through the package
    code = (
        "from shaderlab.gl.programs import SHADER_DIR; from shaderlab.data import BUNNY;"
        "print(SHADER_DIR.is_dir(), BUNNY.is_file(), SHADER_DIR.as_posix())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(target)},
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert out[:2] == ["True", "True"] and out[2].startswith(target.as_posix())
