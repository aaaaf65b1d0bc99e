"""How each output is saved: 8-bit PNG, 16-bit PNG, NPZ; read back; the same bytes twice."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from shaderlab.io import outputs
from shaderlab.io.outputs import OUTPUTS, check_request, encode, file_names, png_kind
from shaderlab.scene import Frame


def frame(ids=None):
    rng = np.random.default_rng(7)
    depth_units = rng.integers(0, 2**24, size=(5, 7))
    depth_units[0, 0], depth_units[0, 1] = 0, 2**24 - 1
    return Frame(
        color=rng.integers(0, 256, size=(5, 7, 4), dtype=np.uint8),
        depth=(depth_units / np.float32(2**24 - 1)).astype(np.float32),
        triangle_id=np.array(ids if ids is not None else rng.integers(-1, 5000, size=(5, 7)), np.int32),
    )


def test_each_output_has_its_kind():
    assert {name: png_kind(name) for name in OUTPUTS} == {
        "color": "png8",
        "depth": "png16",
        "triangle_id": "png16",
        "position": None,
        "normal": None,
        "uv": None,
        "barycentrics": None,
        "mesh_id": "png16",
        "direct": "png8",
        "reflected": "png8",
        "transmitted": "png8",
    }  # the G-buffer's floats go to the NPZ only; the tracer's components to look at, too
    assert file_names("a", ("mesh_id", "normal"), ("png", "npz")) == ["a.mesh_id.png", "a.npz"]
    with pytest.raises(ValueError, match="output 'normal' has no PNG form.*add \"npz\""):
        outputs.check_request(("mesh_id", "normal"), ("png",), "item 3")
    assert file_names("a", ("color", "depth", "triangle_id"), ("png", "npz")) == [
        "a.color.png",
        "a.depth.png",
        "a.triangle_id.png",
        "a.npz",
    ]


def test_png_files_read_back(tmp_path):
    f = frame()
    files = encode(f, "a", ("color", "depth", "triangle_id"), ("png",))
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    color = Image.open(tmp_path / "a.color.png")
    assert color.mode == "RGBA" and np.array_equal(np.asarray(color), f.color)
    ids = outputs.read_png16(tmp_path / "a.triangle_id.png", "triangle_id")
    with Image.open(tmp_path / "a.triangle_id.png") as saved:
        assert saved.mode.startswith("I;16")
    assert ids.dtype == np.int32 and np.array_equal(ids, f.triangle_id)  # ids exactly, -1 included
    depth = outputs.read_png16(tmp_path / "a.depth.png", "depth")
    # 16 of the 24 bits: within half a 16-bit step, and the extremes exact
    assert np.abs(depth.astype(np.float64) - f.depth).max() <= 0.5 / 65535 + 1e-7
    assert depth[0, 0] == 0.0 and depth[0, 1] == 1.0


def test_npz_is_exact_and_deterministic():
    f = frame()
    first = encode(f, "a", ("color", "depth", "triangle_id"), ("npz",))["a.npz"]
    assert first == encode(frame(), "a", ("color", "depth", "triangle_id"), ("npz",))["a.npz"]
    import zipfile

    assert {i.date_time for i in zipfile.ZipFile(io.BytesIO(first)).infolist()} == {(1980, 1, 1, 0, 0, 0)}
    loaded = np.load(io.BytesIO(first))
    assert sorted(loaded.files) == ["color", "depth", "triangle_id"]
    for name in loaded.files:
        assert loaded[name].dtype == getattr(f, name).dtype and np.array_equal(loaded[name], getattr(f, name))


def test_ids_past_16_bits_are_refused_with_the_fix():
    with pytest.raises(ValueError, match="more than a 16-bit PNG holds.*npz"):
        encode(frame(ids=np.full((5, 7), 70000)), "a", ("triangle_id",), ("png",))
    # 65534 is the largest id a 16-bit PNG holds (0 stands for nothing drawn)
    data = encode(frame(ids=np.full((5, 7), 65534)), "a", ("triangle_id",), ("png",))["a.triangle_id.png"]
    assert np.asarray(Image.open(io.BytesIO(data))).max() == 65535


def test_requests_are_checked():
    assert check_request("color", "png", "x") == (("color",), ("png",))
    for outputs_, formats, message in (
        (("normals",), ("png",), "unknown output 'normals'"),
        ((), ("png",), "outputs is empty"),
        (("color", "color"), ("png",), "names one twice"),
        (("color",), ("jpeg",), "unknown format 'jpeg'"),
    ):
        with pytest.raises(ValueError, match=message):
            check_request(outputs_, formats, "item 'x'")


def test_an_output_without_png_form_needs_npz():
    from shaderlab.registry import Output

    vector = Output(
        "a_vector", "float32", (3,), 0.0, reference=lambda surface: None, location=None, define=None, read=(3, "f4")
    )
    with OUTPUTS.registered(vector):
        assert png_kind("a_vector") is None
        with pytest.raises(ValueError, match="'a_vector' has no PNG form.*add \"npz\""):
            check_request(("color", "a_vector"), ("png",), "item 'x'")
        assert check_request(("color", "a_vector"), ("png", "npz"), "x")[0] == ("color", "a_vector")
        assert file_names("a", ("color", "a_vector"), ("png", "npz")) == ["a.color.png", "a.npz"]
