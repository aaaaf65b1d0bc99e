"""The tutorial notebooks (docs/*.ipynb) run top to bottom in a fresh kernel (nbclient), and
show pictures, not reprs: every Frame, Comparison and lab result displayed comes out as
a PNG (or HTML holding PNG data URIs) of the rendered size. And the reprs themselves:
a Frame's is its colour; a Comparison's holds its three images and its stage counts."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
NOTEBOOKS = sorted(DOCS.glob("tutorial-*.ipynb"))
DATA_URI = re.compile(r"data:image/png;base64,([A-Za-z0-9+/=]+)")


def png_size(data: bytes) -> tuple:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as img:
        return img.size


def pictures(outputs) -> list:
    """(kind, (w, h)) of every picture a cell's outputs show."""
    out = []
    for o in outputs:
        data = o.get("data", {})
        if "image/png" in data:
            out.append(("png", png_size(base64.b64decode(data["image/png"]))))
        for m in DATA_URI.finditer(data.get("text/html", "")):
            out.append(("html", png_size(base64.b64decode(m.group(1)))))
    return out


def test_there_is_a_notebook_per_use():
    assert [p.stem for p in NOTEBOOKS] == ["tutorial-image-diff", "tutorial-lab", "tutorial-offscreen"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_a_tutorial_notebook_runs_and_shows_pictures(path, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(
        nb, timeout=180, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    cells = [c for c in nb.cells if c.cell_type == "code"]
    for cell in cells:
        for o in cell.outputs:
            assert o.output_type != "error", o
            text = o.get("data", {}).get("text/plain", "")
            # an object shown as its repr only: the rich display did not happen
            assert not (set(o.get("data", {})) == {"text/plain"} and "shaderlab" in text), text
    shown = [p for c in cells for p in pictures(c.outputs)]
    if path.stem == "tutorial-offscreen":
        assert shown == [("png", (192, 144)), ("png", (192, 144))]
    elif path.stem == "tutorial-image-diff":
        assert [k for k, _ in shown] == ["html"] * 6 and {s for _, s in shown} == {(160, 120)}
        widget = cells[-1].outputs[-1]["data"]
        assert "application/vnd.jupyter.widget-view+json" in widget
    else:
        assert len(shown) >= 2 and all(k == "html" for k, _ in shown)


def test_a_frame_shows_as_its_colour_and_without_colour_as_its_depth():
    from PIL import Image

    from shaderlab.scene import Frame

    color = np.zeros((6, 8, 4), np.uint8)
    color[2:4, 3:5] = (250, 10, 20, 255)
    depth = np.ones((6, 8), np.float32)
    depth[1, 1] = 0.0
    shown = np.asarray(Image.open(io.BytesIO(Frame(color=color, depth=depth)._repr_png_())))
    assert shown.shape == (6, 8, 3) and (shown == color[..., :3]).all()
    grey = np.asarray(Image.open(io.BytesIO(Frame(depth=depth)._repr_png_())))
    assert grey[1, 1].tolist() == [255, 255, 255] and grey[0, 0].tolist() == [0, 0, 0]


def test_a_comparison_shows_its_three_images_and_its_counts():
    from PIL import Image

    from shaderlab.comparison import compare
    from shaderlab.scene import Frame

    color = np.full((4, 5, 4), 100, np.uint8)
    ids = np.zeros((4, 5), np.int32)
    depth = np.full((4, 5), 0.5, np.float32)
    ref = Frame(color=color, depth=depth, triangle_id=ids, ambiguous=np.zeros((4, 5), bool))
    wrong = color.copy()
    wrong[1, 2] = (160, 100, 100, 255)
    page = compare(Frame(color=wrong, depth=depth, triangle_id=ids), ref)._repr_html_()
    images = [np.asarray(Image.open(io.BytesIO(base64.b64decode(m)))) for m in DATA_URI.findall(page)]
    assert [i.shape for i in images] == [(4, 5, 3)] * 3
    assert (images[0] == wrong[..., :3]).all() and (images[1] == color[..., :3]).all()
    assert images[2][1, 2].max() == 255 and images[2][0, 0].max() == 0  # the difference, where it is
    assert "FAILED: first differing stage is color" in page and "1 pixels over bound" in page


def test_the_lab_notebook_shows_the_score_rise_after_its_todo():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(DOCS / "tutorial-lab.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=180, kernel_name="python3").execute()
    scores = [
        float(m.group(1))
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        for m in re.finditer(r"Score: ([\d.]+) / 100</h2>", o.get("data", {}).get("text/html", ""))
    ]
    assert len(scores) == 2 and scores[0] == 0 and 0 < scores[1] < 100, scores


def test_the_orbit_widget_turns_and_flips():
    pytest.importorskip("anywidget")
    from PIL import Image

    from shaderlab import reference
    from shaderlab.io.scenefile import demo_scene
    from shaderlab.lab.studio.notebook import orbit_widget

    scene, options = demo_scene()
    options = options.with_(width=64, height=48)
    widget = orbit_widget(scene, options)

    def image():
        return np.asarray(Image.open(io.BytesIO(widget.png)))

    front = image()
    assert (front == widget.frames["gpu"].color[..., :3]).all() and widget.summary == "passed"
    widget.azimuth = 40.0
    turned = image()
    assert not (turned == front).all()
    assert (turned == reference.render(widget.scene, options).color[..., :3]).sum() > 0.9 * turned.size
    widget.side = "reference"
    assert (image() == widget.frames["reference"].color[..., :3]).all()
    with pytest.raises(Exception, match="gpu"):
        widget.side = "webgl"
