"""Fuzzing where the second hostile run found what the suite did not (issue 23, item 7):
lighting and coordinate values at the edges of float32 (each refused by the scene model,
or rendered alike by the float32 GPU and the float64 reference), and file-system oddities
(special files, symbolic links, long and odd names) handed to every reader and to the
command line's writer (each refused at once with an error naming the path, or read and
written whole)."""

from __future__ import annotations

import os
import tempfile

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from shaderlab import reference, shapes
from shaderlab.batch.job import ManifestError, load_manifest
from shaderlab.cli.main import main
from shaderlab.comparison import color_bound
from shaderlab.io.meshio import MeshFileError, read_mesh
from shaderlab.io.scenefile import SceneFileError, load_scene
from shaderlab.scene import (
    ATTENUATION_RANGE,
    MAX_COORDINATE,
    MAX_MATERIAL,
    MAX_RADIANCE,
    MIN_SHININESS,
    Camera,
    DirectionalLight,
    Material,
    Mesh,
    PointLight,
    RenderOptions,
    Scene,
    SpotLight,
    Texture,
)
from shaderlab.testing.imagediff import read_png

from ..test_hostile_inputs import promptly
from .budget import run

# --- float32 edges ------------------------------------------------------------------------------

FLOAT32_EDGES = [0.0, 1e-45, 1.18e-38, 1e-30, 1.0, 1e10, 1.9e19, 3.4e38, 3.5e38, 1e300, 1.7e308]
"""float32: the smallest denormal and normal, coordinates whose products (1e10) or squares (1.9e19)
overflow, the largest finite value and past it, and float64 values it cannot hold."""
BOUNDS = [MAX_RADIANCE, *ATTENUATION_RANGE, MAX_MATERIAL, MIN_SHININESS, MAX_COORDINATE]


@st.composite
def edge_values(draw) -> float:
    """A float32 limit or one of the model's bounds, exactly, one float64 step either side,
    or scaled by a random factor in [0.5, 2)."""
    base = draw(st.sampled_from(FLOAT32_EDGES + BOUNDS))
    how = draw(st.sampled_from(["exact", "below", "above", "scaled"]))
    if how == "below":
        return float(np.nextafter(base, 0.0))
    if how == "above":
        return float(np.nextafter(base, np.inf))
    return base * draw(st.floats(0.5, 2.0)) if how == "scaled" else base


LIGHTING_FIELDS = {
    "intensity": lambda v: dict(light=dict(intensity=v)),
    "light color": lambda v: dict(light=dict(color=(v, 0.5, 1.0))),
    "constant attenuation": lambda v: dict(light=dict(attenuation=(v, 0.0, 0.0))),
    "quadratic attenuation": lambda v: dict(light=dict(attenuation=(0.0, 0.0, v))),
    "ka": lambda v: dict(material=dict(ka=v)),
    "kd": lambda v: dict(material=dict(kd=v)),
    "ks": lambda v: dict(material=dict(ks=v, shininess=8.0)),
    "shininess": lambda v: dict(material=dict(ks=0.7, shininess=v)),
    "material color": lambda v: dict(material=dict(color=(v, 0.3, 0.6))),
    "scale": lambda v: dict(scale=v),
}


def edge_scene(kind: str, light: dict, material: dict, scale: float = 1.0) -> Scene:
    p, f = shapes.icosphere(subdivisions=1)
    mesh = Mesh(positions=p * scale, faces=f, material=Material(**material))
    at = tuple(scale * c for c in (1.5, 2.0, 2.5))
    made = {
        "point": lambda: PointLight(position=at, **light),
        "spot": lambda: SpotLight(position=at, direction=tuple(-c for c in at), outer_angle=40.0, **light),
        "directional": lambda: DirectionalLight(**{k: v for k, v in light.items() if k != "attenuation"}),
    }[kind]()
    return Scene(meshes=(mesh,), lights=(made,), camera=Camera.framing(mesh.bounds))


def test_lighting_values_at_the_float32_edges_are_refused_or_render_alike(renderer):
    """intensity 1e308, attenuation (1e-308, 0, 0), shininess 0 and coordinates of 1e10 were
    each accepted by the model and rendered differently by the two sides."""

    @given(
        st.sampled_from(sorted(LIGHTING_FIELDS)),
        edge_values(),
        st.sampled_from(["point", "spot", "directional"]),
        st.sampled_from(["flat", "gouraud", "phong"]),
    )
    def check(field, value, kind, shading):
        spec = dict(light={}, material={}, scale=1.0) | LIGHTING_FIELDS[field](value)
        try:
            scene = edge_scene(kind, spec["light"], spec["material"], spec["scale"])
        except ValueError as exc:  # refused by the model: the message says which value and why
            assert str(exc), field
            return
        options = RenderOptions(width=24, height=24, shading=shading, profile=renderer.profile)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = reference.compare(gpu, ref, color_tolerance=color_bound(scene, options, ref))
        assert report.passed, f"{field}={value!r} ({kind} light, {shading}):\n{report.summary()}"

    run(check, examples=200)


# --- file-system oddities -------------------------------------------------------------------------

OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
READERS = {  # name: (extension, read, the reader's error types, the content of a good file)
    "mesh obj": (".obj", read_mesh, (MeshFileError,), OBJ),
    "mesh stl": (".stl", read_mesh, (MeshFileError,), None),
    "texture": (".png", Texture.load, (ValueError,), None),
    "scene file": (".toml", load_scene, (SceneFileError,), b'[[mesh]]\nshape = "cube"\n'),
    "manifest": (".toml", load_manifest, (ManifestError,), b'[[item]]\nname = "a"\nscene = "demo"\n'),
    "baseline": (".png", read_png, (ValueError,), None),
}
ODDITIES = ["fifo", "directory", "dev zero", "dangling link", "link loop", "link to fifo", "good", "link to good"]
NAMES = st.one_of(
    st.sampled_from(["plain", "with space", "ünïcödé", "-dash", "trailing."]),
    st.integers(200, 260).map(lambda n: "n" * n),  # the extension is added: over NAME_MAX from 252
)


def make_oddity(directory: str, oddity: str, name: str, extension: str, good: bytes | None) -> str:
    path = os.path.join(directory, name + extension)
    target = os.path.join(directory, "target" + extension)
    if oddity == "fifo":
        os.mkfifo(path)
    elif oddity == "directory":
        os.mkdir(path)
    elif oddity == "dev zero":
        os.symlink("/dev/zero", path)
    elif oddity == "dangling link":
        os.symlink(os.path.join(directory, "nothing"), path)
    elif oddity == "link loop":
        os.symlink(path, path)
    elif oddity == "link to fifo":
        os.mkfifo(target)
        os.symlink(target, path)
    else:  # a good file, or a link to one
        with open(target if oddity == "link to good" else path, "wb") as f:
            f.write(good)
        if oddity == "link to good":
            os.symlink(target, path)
    return path


def test_file_system_oddities_are_refused_at_once_by_every_reader():
    """A FIFO as a mesh, texture or manifest scene blocked for ever; /dev/zero was read
    until memory ran out. Every reader now ends promptly (a FIFO left unread would block
    `promptly`'s thread and fail the test), in data or in its own error naming the path."""

    @given(st.sampled_from(sorted(READERS)), st.sampled_from(ODDITIES), NAMES)
    def check(reader, oddity, name):
        extension, read, errors, good = READERS[reader]
        if good is None:
            oddity = oddity.replace("link to good", "dangling link").replace("good", "directory")
        with tempfile.TemporaryDirectory() as directory:
            try:
                path = make_oddity(directory, oddity, name, extension, good)
            except OSError as exc:  # the name is over this file system's NAME_MAX
                assert exc.errno == 36 and len(os.fsencode(name + extension)) > 255
                return
            fifos = [p for p in (path, os.path.join(directory, "target" + extension)) if oddity.endswith("fifo")]
            try:
                promptly(lambda: read(path), *fifos)
            except FileNotFoundError as exc:  # nothing there (a dangling link)
                assert oddity == "dangling link" and path in str(exc), exc
            except errors as exc:
                assert oddity not in ("good", "link to good") and path in str(exc), (oddity, exc)
            except OSError as exc:  # a link loop: the system's own error, naming the path
                assert oddity == "link loop" and path in str(exc), exc
            else:
                assert oddity in ("good", "link to good"), f"{reader} read a {oddity}"

    run(check, examples=60)


def test_long_and_odd_output_names_are_written_whole_or_refused_before_the_work(capsys):
    """`render -o` with a legal 249-character name failed after rendering (its temporary
    name was too long); names over NAME_MAX must be refused before the work."""

    @given(NAMES, st.sampled_from(["file", "directory in the way", "link to directory"]))
    def check(name, oddity):
        with tempfile.TemporaryDirectory() as directory:
            out = os.path.join(directory, name + ".png")
            if oddity != "file":
                try:
                    os.mkdir(out) if oddity == "directory in the way" else os.symlink(directory, out)
                except OSError:
                    return  # the name is over NAME_MAX: the plain "file" case covers it
            status = main(["render", "demo", "--backend", "reference", "--size", "4x4", "-o", out])
            captured = capsys.readouterr()
            leftovers = [n for n in os.listdir(directory) if n.endswith(".partial")]
            assert not leftovers, leftovers
            if status == 0:
                assert oddity == "file" and os.path.isfile(out) and len(os.fsencode(name + ".png")) <= 255
            else:
                assert status == 2 and len(captured.err.strip().splitlines()) == 1, captured.err
                assert oddity != "file" or len(os.fsencode(name + ".png")) > 255, captured.err

    run(check, examples=30)
