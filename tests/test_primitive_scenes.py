"""Lines and points at the front door: the scene-file keys (primitive, point_size,
wireframe, shading, depth_offset; the curve and fractal shapes) and the command line's
--primitive, --points and --wireframe, each read from registry.PRIMITIVES."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from shaderlab import reference
from shaderlab.cli.main import main, parser
from shaderlab.data import BUNNY
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.registry import PRIMITIVES

SCENE = """
[render]
width = 48
height = 48
shading = "phong"

[[mesh]]
shape = "icosphere"
subdivisions = 1
wireframe = { color = [1.0, 1.0, 0.0] }

[[mesh]]
shape = "curve"
kind = "bspline"
control_points = [[-1, -1], [0, 1], [1, -1], [1.5, 0.5]]
degree = 3
knots = [0, 0, 0, 0, 1, 1, 1, 1]
samples = 50
shading = "unlit"

[[mesh]]
shape = "fern"
count = 500
scale = 0.1
point_size = 2
shading = "unlit"

[[mesh]]
shape = "koch_snowflake"
level = 2
shading = "unlit"

[[mesh]]
shape = "lsystem"
system = "plant"
iterations = 2
scale = 0.05
shading = "gouraud"

[[mesh]]
shape = "cube"
primitive = "points"
point_size = 3
depth_offset = [2.0, 1.0]

[[light]]
position = [2, 3, 4]
"""


def test_scene_file_keys_make_lines_and_points(tmp_path):
    path = tmp_path / "figures.toml"
    path.write_text(SCENE)
    scene, options = load_scene(path)
    drawn = [(m.name, m.primitive, m.primitive_count, m.shading) for m in scene.meshes]
    assert drawn == [
        ("icosphere", "triangles", 80, None),
        ("icosphere wireframe", "lines", 120, "unlit"),
        ("curve", "lines", 49, "unlit"),
        ("fern", "points", 500, "unlit"),
        ("koch_snowflake", "lines", 48, "unlit"),
        ("lsystem", "lines", 18, "gouraud"),
        ("cube", "points", 24, None),
    ]
    assert scene.meshes[0].depth_offset == (1.0, 1.0) and scene.meshes[-1].depth_offset == (2.0, 1.0)
    assert scene.meshes[1].material.color[:3] == (1.0, 1.0, 0.0)
    frame = reference.render(scene, options)
    assert len(np.unique(frame.triangle_id)) > 50


@pytest.mark.parametrize(
    "entry, message",
    [
        ('shape = "cube"\nprimitive = "strips"', "primitive must be one of triangles, lines, points"),
        ('shape = "curve"', "needs control_points"),
        ('shape = "curve"\nkind = "spiral"\ncontrol_points = [[0, 0], [1, 1]]', "unknown curve kind 'spiral'"),
        ('shape = "curve"\ncontrol_points = [[0, 0], [1, 1]]\nalpha = 0.5', "takes no parameters; got alpha"),
        ('shape = "cube"\nwireframe = "yes"', "wireframe must be true, false or a table"),
        ('shape = "cube"\nwireframe = { colour = [1, 0, 0] }', "unknown key colour"),
        ('shape = "fern"\nwireframe = true', "drawn as points"),
        ('shape = "cube"\ndepth_offset = 1.0', r"depth_offset must be \[factor, units\]"),
        ('shape = "cube"\nprimitive = "points"\npoint_size = 0', "point_size"),
        ('shape = "lsystem"\nsystem = "tree"', "unknown L-system 'tree'"),
    ],
)
def test_scene_file_errors_name_the_mesh(tmp_path, entry, message):
    path = tmp_path / "bad.toml"
    path.write_text(f"[[mesh]]\n{entry}\n")
    with pytest.raises((SceneFileError, ValueError), match=message) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_cli_flags_read_the_registry():
    render = next(a for a in parser()._subparsers._group_actions[0].choices["render"]._actions if a.dest == "primitive")
    assert tuple(render.choices) == PRIMITIVES.names()


def test_wireframe_and_points_flags(tmp_path, capsys, renderer):
    """--wireframe overlays the edges on the surface (both renderers draw the same
    picture: the reference under the driver's profile, as the GPU side picks it),
    --points draws the vertices, --primitive lines the edges alone."""
    for backend in ("gpu", "reference"):
        assert (
            main(
                [
                    "render",
                    str(BUNNY),
                    "-o",
                    str(tmp_path / f"{backend}.png"),
                    "--size",
                    "80x80",
                    "--wireframe",
                    "--backend",
                    backend,
                    "--profile",
                    renderer.profile.name,
                ]
            )
            == 0
        )
        assert "3674 triangles, 5511 lines and points" in capsys.readouterr().out
    a, b = (np.asarray(Image.open(tmp_path / f"{k}.png")) for k in ("gpu", "reference"))
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 2  # the Phong bound
    assert (
        main(["compare", str(BUNNY), "-o", str(tmp_path), "--size", "64x64", "--points", "3", "--simplify", "0.2"]) == 0
    )
    assert "PASSED" in capsys.readouterr().out
    assert (
        main(
            [
                "render",
                "demo",
                "-o",
                str(tmp_path / "l.png"),
                "--size",
                "64x64",
                "--primitive",
                "lines",
                "--shading",
                "unlit",
            ]
        )
        == 0
    )
    plain = np.asarray(Image.open(tmp_path / "l.png"))
    assert 0.02 < (plain != plain[0, 0]).any(axis=2).mean() < 0.6  # thin lines over the background


def test_flags_refuse_clearly(tmp_path, capsys):
    assert main(["render", "demo", "-o", str(tmp_path / "x.png"), "--points", "100"]) == 2
    assert "--points takes a point size in pixels, in (0, 64]" in capsys.readouterr().err
    assert main(["render", "demo", "-o", str(tmp_path / "x.png"), "--primitive", "lines", "--shading", "flat"]) == 2
    assert "cannot draw (its program lights whole triangles" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(SystemExit):
        main(["render", "demo", "--points", "2", "--primitive", "lines"])
