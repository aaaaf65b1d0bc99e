"""Random bad input through the loaders and the command line: mangled mesh files, images
and scene files, and random command lines. Each must end in data, or in an error of the
loader's own type whose message names the file; the CLI in exit status 0, 1 or 2, with
exactly one error line for 2 — never a traceback from inside a dependency."""

from __future__ import annotations

import io
import os
import tempfile

import numpy as np
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from shaderlab.cli.main import main
from shaderlab.data import BUNNY
from shaderlab.io.meshio import MeshFileError
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.scene import Mesh, Texture

from .budget import run


def _mesh_files() -> dict:
    box = trimesh.creation.box()
    out = {
        ".obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
        b"f 1/1/1 2/2/1 3/3/1\nf 2/2/1 4/2/1 3/3/1\n"
    }
    for ext in (".stl", ".ply", ".off"):
        data = box.export(file_type=ext[1:])
        out[ext] = data if isinstance(data, bytes) else data.encode()
    out[".stl_ascii"] = trimesh.exchange.stl.export_stl_ascii(box).encode()
    return out


MESH_FILES = _mesh_files()


@st.composite
def mangled(draw, original: bytes) -> bytes:
    """Bytes of `original` cut, overwritten, duplicated or salted with tokens."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        how = draw(st.sampled_from(["cut", "flip", "insert", "repeat"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if how == "cut":
            data = data[:at]
        elif how == "flip" and data:
            data[at] = draw(st.integers(0, 255))
        elif how == "insert":
            token = draw(
                st.sampled_from(
                    [
                        b"nan",
                        b"-1",
                        b"0",
                        b"1e400",
                        b"/",
                        b"//",
                        b"f ",
                        b"v ",
                        b"\n",
                        b" ",
                        b"\x00",
                        b"\xff\xfe",
                        b"99999999999",
                        b"inf",
                        b"solid",
                        b"endsolid",
                    ]
                )
            )
            data[at:at] = token
        else:
            data[at:at] = data[at : at + draw(st.integers(1, 64))]
    return bytes(data)


def _within(directory: str, name: str, data: bytes) -> str:
    path = os.path.join(directory, name)
    with open(path, "wb") as f:
        f.write(data)
    return path


def test_mangled_mesh_files_load_or_say_what_is_wrong():
    @given(st.sampled_from(sorted(MESH_FILES)).flatmap(lambda k: st.tuples(st.just(k), mangled(MESH_FILES[k]))))
    def check(case):
        kind, data = case
        with tempfile.TemporaryDirectory() as tmp:
            path = _within(tmp, "m" + kind.replace("_ascii", ""), data)
            try:
                mesh = Mesh.load(path)
            except MeshFileError as exc:
                assert path in str(exc), str(exc)
            except ValueError as exc:  # the file parsed, the scene model refused it (e.g. a degenerate face)
                assert "mesh 'm." in str(exc), str(exc)
            else:
                assert len(mesh.faces) > 0 and np.all(np.isfinite(mesh.positions))

    run(check, examples=300)


def _image_files() -> dict:
    out = {}
    for name, array in (
        ("rgb.png", np.random.default_rng(0).integers(0, 256, (6, 5, 3), dtype=np.uint8)),
        ("g16.png", np.full((4, 3), 40000, np.uint16)),
        ("f.tiff", np.full((3, 3), 0.25, np.float32)),
    ):
        buffer = io.BytesIO()
        Image.fromarray(array).save(buffer, format="PNG" if name.endswith("png") else "TIFF")
        out[name] = buffer.getvalue()
    return out


IMAGE_FILES = _image_files()


def test_mangled_images_load_or_say_what_is_wrong():
    @given(st.sampled_from(sorted(IMAGE_FILES)).flatmap(lambda k: st.tuples(st.just(k), mangled(IMAGE_FILES[k]))))
    def check(case):
        name, data = case
        with tempfile.TemporaryDirectory() as tmp:
            path = _within(tmp, name, data)
            try:
                texture = Texture.load(path)
            except ValueError as exc:
                assert path in str(exc), str(exc)
            else:
                assert texture.image.dtype == np.uint8 and texture.image.shape[2] == 4

    run(check, examples=200)


KEYS = [
    "camera",
    "render",
    "mesh",
    "light",
    "eye",
    "target",
    "fov_y",
    "near",
    "far",
    "width",
    "height",
    "shading",
    "file",
    "shape",
    "scale",
    "rotate",
    "translate",
    "material",
    "uvs",
    "uv_scale",
    "type",
    "position",
    "direction",
    "color",
    "intensity",
    "texture",
    "filter",
    "ssaa",
    "shadows",
    "subdivisions",
    "size",
    "bogus",
]
VALUES = st.recursive(
    st.one_of(
        st.integers(-3, 5000),
        st.floats(allow_nan=True, allow_infinity=True),
        st.booleans(),
        st.sampled_from(
            [
                "phong",
                "cube",
                "icosphere",
                "point",
                "spot",
                "spherical",
                "x.png",
                "missing.obj",
                "bunny.obj",
                "",
                "nearest",
            ]
        ),
    ),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(KEYS), inner, max_size=4)),
    max_leaves=12,
)


def _toml(data: dict) -> str:
    import json

    def value(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if v != v else ("inf" if v > 0 else "-inf") if abs(v) == float("inf") else repr(v)
        return json.dumps(v) if isinstance(v, str) else str(v)

    return "\n".join(f"{k} = {value(v)}" for k, v in data.items()) + "\n"


def test_random_scene_files_load_or_name_the_problem():
    @given(
        st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=5),
        st.sampled_from(["", '[[mesh]]\nshape = "cube"\n', f'[[mesh]]\nfile = "{BUNNY}"\n']),
    )
    def check(data, tail):
        with tempfile.TemporaryDirectory() as tmp:
            path = _within(tmp, "s.toml", (_toml(data) + tail).encode())
            try:
                scene, options = load_scene(path)
            except SceneFileError as exc:
                assert str(exc).startswith(path), str(exc)
            except FileNotFoundError as exc:  # a mesh or texture the file names does not exist
                assert "not found" in str(exc), str(exc)
            else:
                assert scene.meshes and options.width > 0

    run(check, examples=300)


FLAGS = st.sampled_from(
    [
        ["--size", "8x8"],
        ["--size", "0x4"],
        ["--size", "axb"],
        ["--shading", "phong"],
        ["--shading", "nope"],
        ["--simplify", "0"],
        ["--simplify", "0.5"],
        ["--subdivide", "1"],
        ["--subdivide", "-2"],
        ["--subdivide", "12"],
        ["--ssaa", "2"],
        ["--ssaa", "0"],
        ["--color-space", "srgb"],
        ["--shadows", "pcf"],
        ["--cull"],
        ["--max-pixels", "10"],
        ["--max-faces", "5"],
        ["--stem", "../up"],
        ["--profile", "exact"],
        ["--backend", "reference"],
        ["--traversal", "quadtree"],
        ["--depth-tolerance", "-1"],
    ]
)


def test_random_command_lines_end_in_a_status_and_at_most_one_error_line(capsys):
    @given(
        st.sampled_from(["render", "compare", "demo"]),
        st.sampled_from(["demo", str(BUNNY), "missing.obj", "scene.toml", "dir", "notes.txt"]),
        st.lists(FLAGS, max_size=4),
        st.sampled_from(["out.png", "dir", "sub/out.png", "out.jpg"]),
    )
    def check(command, scene, flags, output):
        with tempfile.TemporaryDirectory() as tmp:
            os.mkdir(os.path.join(tmp, "dir"))
            _within(tmp, "scene.toml", b'[[mesh]]\nshape = "icosphere"\nsubdivisions = 1\n')
            _within(tmp, "notes.txt", b"hello")
            argv = [command] + (
                []
                if command == "demo"
                else [os.path.join(tmp, scene) if scene != "demo" and not os.path.isabs(scene) else scene]
            )
            argv += ["-o", os.path.join(tmp, output)]
            argv += [
                word
                for flag in flags
                for word in flag
                if not (flag[0] == "--stem" and command != "compare")
                and not (flag[0] == "--depth-tolerance" and command != "compare")
                and not (flag[0] == "--backend" and command == "compare")
            ]
            if "--size" not in argv:
                argv += ["--size", "12x10"]
            capsys.readouterr()
            try:
                status = main(argv)
            except SystemExit as exc:  # argparse: a usage error, exit 2 with its usage lines
                assert exc.code == 2
                return
            err = capsys.readouterr().err.strip().splitlines()
            assert status in (0, 1, 2), argv
            if status == 2:
                assert len(err) == 1 and err[0].startswith("shaderlab: error: "), (argv, err)
            else:
                assert err == [], (argv, err)
            assert not os.path.exists(os.path.join(os.path.dirname(tmp), "up_gpu.png"))

    run(check, examples=100)
