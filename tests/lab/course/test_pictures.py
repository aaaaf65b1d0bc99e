"""The picture stage: the student's functions draw the exercise's scene, set beside the
reference's and (edges, zbuffer) the GPU's; a mistake shows where it should, and --html
writes the three images and the differences."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shaderlab.lab.course import COURSE, grade
from shaderlab.lab.course.pictures import OVERLAP, PICTURES

SOLUTIONS = Path(__file__).resolve().parent / "solutions"


@pytest.mark.parametrize("name", sorted(PICTURES))
def test_the_solution_draws_the_reference_picture_and_the_gpu_draws_it_too(name):
    p = grade(COURSE[name], SOLUTIONS / f"{name}.py", picture=True).picture
    assert p is not None and p.student is not None, p and p.message
    pixels = p.reference.shape[0] * p.reference.shape[1]
    if p.reference.ndim == 2:  # ids from integer arithmetic on the pixel grid: exact
        assert p.differ == 0, p.text()
    else:  # colours of a float mesh: the solution's sums may round a last bit the other way
        assert p.differ <= pixels // 100, p.text()
    assert _drawn(p.reference).sum() > pixels // 10  # the scene draws something
    if PICTURES[name].gpu is not None:
        assert p.gpu is not None, p.message  # llvmpipe draws the same scene here
        assert p.differ_gpu <= (0 if p.reference.ndim == 2 else pixels // 100), p.text()
        assert p.ambiguous.sum() < p.reference.size // 20  # the unjudged pixels are few: the judge can see


def _drawn(image):
    return image >= 0 if image.ndim == 2 else image.max(axis=2) > 0


def test_loop_without_the_vertex_rule_shows_a_different_ball(tmp_path):
    old = "            out[k] = (1 - n * u) * p + u * sum(vertices[q] for q in neighbours[k])"
    p = grade(COURSE["loop"], _mistaken(tmp_path, "loop", old, "            out[k] = p"), picture=True).picture
    assert p.differ > _drawn(p.reference).sum() // 20, p.text()
    if p.gpu is not None:
        assert p.differ_gpu > _drawn(p.reference).sum() // 20


def test_clipping_with_t_from_the_wrong_end_fills_the_wrong_polygon(tmp_path):
    path = _mistaken(tmp_path, "clipping", "                t = da / (da - db)", "                t = db / (db - da)")
    p = grade(COURSE["clipping"], path, picture=True).picture
    assert p.differ > _drawn(p.reference).sum() // 10, p.text()
    if p.gpu is not None:  # the GPU's own clipper agrees with the reference, not with the mistake
        assert p.differ_gpu > _drawn(p.reference).sum() // 10


def test_phong_shading_with_the_unclamped_diffuse_term_shows_on_the_dark_side(tmp_path):
    old = "kd * color * np.maximum(n_dot_l, 0)[:, None]"
    path = _mistaken(tmp_path, "shading", old, "kd * color * n_dot_l[:, None]")
    p = grade(COURSE["shading"], path, picture=True).picture
    assert p.differ > 50, p.text()  # the rim facing away from the light (about 100 of the sphere's 1,900)


def _mistaken(tmp_path, name, old, new) -> Path:
    source = (SOLUTIONS / f"{name}.py").read_text()
    assert source.count(old) == 1
    path = tmp_path / f"{name}.py"
    path.write_text(source.replace(old, new))
    return path


def test_no_fill_rule_draws_the_shared_edges_twice_and_differs_from_reference_and_gpu(tmp_path):
    path = _mistaken(
        tmp_path, "edges", "image &= (e > 0) | ((e == 0) & owns_edge(x1 - x0, y1 - y0))", "image &= e >= 0"
    )
    p = grade(COURSE["edges"], path, picture=True).picture
    twice = p.student == OVERLAP
    # the shared edge from the centre (32.5, 24.5) to (52.5, 24.5) runs through the centres of row 24
    assert (p.student[24, 33:52] == OVERLAP).all() and (p.reference[24, 33:52] >= 0).all()
    assert twice.sum() > 20 and p.differ >= twice.sum()
    if p.gpu is not None:
        assert p.differ_gpu > 0  # outside the pixels a driver may legally give either triangle


def test_a_zbuffer_cleared_to_near_draws_nothing_and_the_picture_says_so(tmp_path):
    old = "    depth = np.full((height, width), FAR, dtype=np.int64)"
    path = _mistaken(tmp_path, "zbuffer", old, "    depth = np.zeros((height, width), dtype=np.int64)")
    p = grade(COURSE["zbuffer"], path, picture=True).picture
    assert (p.student < 0).all() and p.differ == (p.reference >= 0).sum()


def test_a_function_that_raises_gets_no_picture_and_the_reason(tmp_path):
    path = _mistaken(tmp_path, "lines", "    error, out = 0, []\n", "    raise ValueError('not today')\n")
    p = grade(COURSE["lines"], path, picture=True).picture
    assert p.student is None and "not today" in p.message
    assert "not drawn" in p.text()


def test_check_html_writes_the_three_pictures_and_the_differences(tmp_path):
    shaderlab = Path(sys.executable).with_name("shaderlab")
    out = tmp_path / "report"
    run = subprocess.run(
        [str(shaderlab), "lab", "check", "edges", str(SOLUTIONS / "edges.py"), "--html", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    page = (out / "index.html").read_text()
    for png in ("student.png", "reference.png", "difference.png", "gpu.png", "difference-gpu.png"):
        assert png in page and (out / png).is_file(), png
    from PIL import Image

    student = np.asarray(Image.open(out / "student.png"))
    assert student.shape[:2] == (4 * 48, 4 * 64) and np.array_equal(
        student, np.asarray(Image.open(out / "reference.png"))
    )
