"""Make the README's picture of a failure report: a small downstream project whose GPU
render no longer matches its baseline (the specular exponent changed) and whose own unlit
program darkens the right half of the image (the reference catches it), run by pytest with
--shaderlab-report, then photographed by headless Chromium.

    python -m tests.plugin.report_picture docs/plugin_report.png
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from shaderlab.gl.programs import SHADER_DIR

from .chromium import screenshot

TESTS = """
from pathlib import Path

from shaderlab import shapes
from shaderlab.data import BUNNY
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

SHININESS = {shininess}


def test_bunny(shaderlab_renderer, image_baseline):
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.55), ks=0.5, shininess=SHININESS))
    scene = Scene(meshes=(bunny,), lights=(PointLight(position=(6, 10, 12)),),
                  camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)))
    options = RenderOptions(width=160, height=128, shading="phong", profile=shaderlab_renderer.profile)
    image_baseline(shaderlab_renderer.render(scene, options), name="phong")


def test_my_unlit(assert_matches_reference):
    p, f = shapes.icosphere(3)
    scene = Scene(meshes=(Mesh(positions=p, faces=f, material=Material(color=(0.3, 0.6, 0.9))),),
                  camera=Camera.look_at(eye=(0.4, 0.3, 3.2)))
    mine = {{"unlit": str(Path(__file__).parent / "my_unlit.glsl")}}
    assert_matches_reference(scene, RenderOptions(width=128, height=128, shading="unlit"), programs=mine)
"""


def main(out: str) -> None:
    with tempfile.TemporaryDirectory(prefix="shaderlab-report-picture-") as tmp:
        project = Path(tmp)
        (project / "pyproject.toml").write_text("[project]\nname = 'downstream'\n")
        unlit = (SHADER_DIR / "unlit.glsl").read_text()
        (project / "my_unlit.glsl").write_text(
            unlit.replace(
                "shaded = color * sample_color_texture(v_uv);",
                "shaded = color * sample_color_texture(v_uv) * (gl_FragCoord.x < 64.0 ? 1.0 : 0.98);",
            )
        )
        run = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        (project / "test_scenes.py").write_text(textwrap.dedent(TESTS.format(shininess=24)))
        subprocess.run(run + ["--shaderlab-update", "-k", "bunny"], cwd=project, check=True)
        (project / "test_scenes.py").write_text(textwrap.dedent(TESTS.format(shininess=64)))
        subprocess.run(run + ["--shaderlab-report", "report"], cwd=project)
        screenshot(project / "report" / "index.html", Path(out).resolve(), size=(1150, 1160))
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/plugin_report.png")
