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
    # every Python module of the source tree is installed, at its place in the one namespace
    for folder, package in (("shaderlab", "shaderlab"), ("gl", "shaderlab/gl"), ("reference", "shaderlab/reference")):
        for module in (ROOT / folder).rglob("*.py"):
            expected = f"{package}/{module.relative_to(ROOT / folder).as_posix()}"
            assert expected in names, f"{expected} is not installed (a package missing from pyproject's packages?)"
    for expected in (
        "shaderlab/shaders/phong.glsl",
        "shaderlab/shaders/include/lighting.glsl",
        "shaderlab/shaders/include/outputs.glsl",
        "shaderlab/data/bunny.obj",
        "shaderlab/data/demo.toml",
        "shaderlab/data/teapot.txt",
        "shaderlab/shaders/bezier_patch.glsl",
        "shaderlab/shaders/fractal.glsl",
        "shaderlab/shaders/lab/phong/phong.glsl",
        "shaderlab/shaders/lab/phong/README.md",
        # the studio's page and its vendored editor, with the editor's licence
        "shaderlab/lab/studio/static/index.html",
        "shaderlab/lab/studio/static/studio.js",
        "shaderlab/lab/studio/static/codemirror/codemirror.js",
        "shaderlab/lab/studio/static/codemirror/mode/clike.js",
        "shaderlab/lab/studio/static/codemirror/LICENSE",
    ):
        assert expected in names, f"{expected} is not installed"
    assert "shaderlab/py.typed" in names, "the package does not say it is typed (PEP 561)"
    # the core needs four packages (platformdirs for the probe cache's folder); everything else comes with an extra
    core = sorted(r.split(">")[0].split("=")[0].strip() for r in dist.requires or [] if "extra ==" not in r)
    assert core == ["moderngl", "numpy", "pillow", "platformdirs"]
    extras = set(dist.metadata.get_all("Provides-Extra") or [])
    assert {"formats", "geometry", "batch", "cluster", "perceptual", "studio", "notebook", "all", "test"} <= extras
    entry = next(e for e in dist.entry_points if e.name == "shaderlab" and e.group == "console_scripts")
    assert entry.value == "shaderlab.cli.main:run"
    plugin = next(e for e in dist.entry_points if e.group == "pytest11")
    assert plugin.value == "shaderlab.testing.plugin"
    assert not [n for n in names if "solutions" in n or "mistakes.toml" in n], "the lab's solutions are installed"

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
