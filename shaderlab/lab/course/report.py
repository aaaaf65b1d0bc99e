"""The HTML report of a course check (`shaderlab lab check NAME FILE.py --html DIR`): the
score, the stage table, the hints and, where the exercise has a picture, the student's
image, the reference's, the GPU's where it draws the same scene, and the differences.
DIR/index.html and its PNGs, each written atomically."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from shaderlab.io.atomic import write_png, write_text
from shaderlab.lab.course.pictures import difference, rgb

SCALE = 4
"""Pixels are small: each is drawn as a SCALE × SCALE block."""


def _png(folder: Path, name: str, image: np.ndarray) -> str:
    write_png(folder / name, np.repeat(np.repeat(image, SCALE, 0), SCALE, 1), parents=True)
    return name


def write_html(result, folder) -> Path:
    folder = Path(folder)
    figures = []
    p = result.picture
    if p is not None:
        figures.append(("reference", _png(folder, "reference.png", rgb(p.reference))))
        if p.student is not None:
            figures.insert(0, ("yours", _png(folder, "student.png", rgb(p.student))))
            figures.append(
                (f"difference: {p.differ} pixels", _png(folder, "difference.png", difference(p.student, p.reference)))
            )
        if p.gpu is not None:
            figures.append(("the GPU's (shaderlab.gl)", _png(folder, "gpu.png", rgb(p.gpu))))
            if p.student is not None:
                figures.append(
                    (
                        f"yours vs the GPU's: {p.differ_gpu} pixels",
                        _png(folder, "difference-gpu.png", difference(p.student, p.gpu)),
                    )
                )
    cells = "".join(
        f'<figure><img src="{html.escape(src)}" alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption></figure>'
        for caption, src in figures
    )
    title = f"{result.exercise.name}: {result.score:g} / 100"
    body = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        "<style>body{font-family:sans-serif;margin:2em}figure{display:inline-block;margin:0 1em 1em 0}"
        "img{image-rendering:pixelated;border:1px solid #888}pre{background:#f4f4f4;padding:1em}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><pre>{html.escape(result.text())}</pre>"
        + (f"<h2>The picture: {html.escape(p.title)}</h2>{cells}" if p is not None else "")
        + "</body></html>\n"
    )
    write_text(folder / "index.html", body, parents=True)
    return folder / "index.html"
