"""The studio's parts without a browser: which exercise and file `lab serve` takes, a compile
error's lines in the student's file, the orbited camera, and the child's limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shaderlab.lab.grading import LabError


def test_serve_finds_the_exercise_and_the_file_or_says_what_to_do(tmp_path, monkeypatch):
    from shaderlab.cli.lab import serve_target
    from shaderlab.lab import EXERCISES

    monkeypatch.chdir(tmp_path)
    with pytest.raises(LabError, match="shaderlab lab start phong"):
        serve_target("phong", None)
    (tmp_path / "phong").mkdir()
    (tmp_path / "phong" / "phong.glsl").write_text("x")
    assert serve_target("phong", None) == (
        EXERCISES["phong"],
        tmp_path.joinpath("phong", "phong.glsl").relative_to(tmp_path),
    )
    assert serve_target("phong/phong.glsl", None)[0] is EXERCISES["phong"]  # the file alone: its name says
    (tmp_path / "mine.glsl").write_text("x")
    with pytest.raises(LabError, match="which exercise"):
        serve_target("mine.glsl", None)
    with pytest.raises(LabError, match="no exercise 'phongg'; known: "):
        serve_target("phongg", "mine.glsl")
    with pytest.raises(LabError, match="nothere.glsl: no such file"):
        serve_target("phong", "nothere.glsl")


def test_compile_errors_are_placed_on_the_students_lines_only(tmp_path):
    from shaderlab.lab.studio.worker import error_lines

    mine = tmp_path / "phong.glsl"
    error = (
        f"{mine}: fragment stage does not compile:\n"
        f"{mine}:121(2): error: syntax error, unexpected BASIC_TYPE_TOK\n"
        "shaders/include/lighting.glsl:12(5): error: in an include, not the student's\n"
        f"{mine}:7: warning: something"
    )
    assert error_lines(error, mine) == [
        (121, "column 2: error: syntax error, unexpected BASIC_TYPE_TOK"),
        (7, "warning: something"),
    ]


def test_the_orbited_camera_turns_about_the_centre_and_keeps_its_distance():
    from shaderlab.lab.studio.worker import orbit_centre, orbited_camera
    from shaderlab.scene import Camera, Mesh, Scene

    eye = np.array([0.0, 1.0, 4.0])
    camera = Camera.look_at(eye=eye, target=(0, 0, 0), fov_y=40, near=0.5, far=20)
    scene = Scene(
        meshes=(Mesh(np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], float), np.array([[0, 1, 2]])),), camera=camera
    )
    centre = orbit_centre(scene)
    # on the line of sight, level with the triangle's centre
    forward = -np.asarray(camera.view)[2, :3]
    assert np.allclose(np.cross(centre - eye, forward), 0, atol=1e-12) and np.dot(centre - eye, forward) > 0
    same = orbited_camera(camera, centre, 0.0, 0.0)
    assert np.allclose(same.view, camera.view, atol=1e-12)
    for azimuth, elevation in ((90.0, 0.0), (0.0, 45.0), (30.0, -60.0)):
        turned = orbited_camera(camera, centre, azimuth, elevation)
        new_eye = np.linalg.inv(turned.view)[:3, 3]
        assert np.isclose(np.linalg.norm(new_eye - centre), np.linalg.norm(eye - centre))
        # the eye turned about two axes perpendicular to the line of sight: cos θ = cos(az) cos(el)
        cos = np.dot(new_eye - centre, eye - centre) / np.linalg.norm(eye - centre) ** 2
        assert np.isclose(cos, np.cos(np.radians(azimuth)) * np.cos(np.radians(elevation)))
        # still looking at the centre
        assert np.allclose(np.cross(centre - new_eye, -np.asarray(turned.view)[2, :3]), 0, atol=1e-9)
        assert np.array_equal(turned.projection, camera.projection)


def test_serve_takes_a_glsl_exercise_and_a_python_one(tmp_path, monkeypatch):
    from shaderlab.cli.lab import serve_target
    from shaderlab.lab import EXERCISES
    from shaderlab.lab.course import COURSE

    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.glsl").write_text("x")
    (tmp_path / "shading").mkdir()
    (tmp_path / "shading" / "shading.py").write_text("x")
    assert serve_target("phong", "mine.glsl")[0] is EXERCISES["phong"]
    assert serve_target("shading", None) == (COURSE["shading"], Path("shading/shading.py"))


def test_the_course_picture_is_a_scene_of_the_page_judged_against_the_reference_and_the_gpu():
    import io

    from PIL import Image

    from shaderlab.lab.course.pictures import PictureResult
    from shaderlab.lab.studio.worker import picture_view

    reference = np.full((3, 4), 1)
    student = reference.copy()
    student[0, 2] = 5  # one pixel wrong
    gpu = student.copy()  # the GPU agrees with the student there
    gpu[2, 0] = 7  # and differs where its rules may legally differ
    ambiguous = np.zeros(reference.shape, bool)
    ambiguous[2, 0] = True
    view = picture_view(PictureResult("a fan", student, reference, gpu, ambiguous))
    assert view is not None and view.size == (4, 3) and view.focus == "picture"
    assert [(c["stage"], c["status"], c["shown"]) for c in view.cells] == [
        ("picture", "fail", "1 px"),
        ("vs the GPU", "pass", "0 px"),
    ]
    for stage in ("picture", "vs the GPU"):
        assert set(view.pictures[stage]) == {"student", "reference", "heat"}
    red = [
        (np.asarray(Image.open(io.BytesIO(view.pictures[s]["heat"]))) == (255, 40, 40)).all(axis=2)
        for s in ("picture", "vs the GPU")
    ]
    assert red[0].sum() == 1 and red[0][2, 2]  # row 0 at the bottom: the PNG's last row
    assert not red[1].any()  # the one difference from the GPU is excused, as its count says
    assert picture_view(PictureResult("a fan", None, reference, message="it raised")) is None  # the table says why
    assert picture_view(None) is None  # an exercise without a picture
