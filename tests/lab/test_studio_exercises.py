"""The studio's page works for every exercise, GLSL and Python: the app (in-process, through
Starlette's TestClient, with its real grading child) serves the page, grades the starter
(0), and after the solution is saved through the page's own POST grades it 100 and serves
every scene's pictures (GLSL) or the stage table (Python)."""

from __future__ import annotations

import shutil
import time

import pytest

from .conftest import SOLUTIONS

pytest.importorskip("starlette")
pytest.importorskip("httpx")  # Starlette's TestClient

from shaderlab.lab import EXERCISES  # noqa: E402
from shaderlab.lab.course import COURSE  # noqa: E402
from shaderlab.lab.course.pictures import PICTURES  # noqa: E402

COURSE_SOLUTIONS = SOLUTIONS.parent / "course" / "solutions"
PORT = 8765  # the Host the client sends; nothing listens there (the app runs in-process)
TOKEN = "t0ken-for-the-test"
WAIT_S = 120.0
"""How long one grade may take: the first includes the child's start (a GL context, the
reference of every scene), 5-20 s on a loaded 2-core machine."""


def wait_graded(client, after: int) -> dict:
    """The state once a grade newer than version `after` is done."""
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        state = client.get("/api/state").json()
        if state["version"] > after and not state["busy"] and state["status"] != "starting":
            return state
        time.sleep(0.1)
    raise AssertionError(f"no grade within {WAIT_S:g} s: {state}")


def run_studio(exercise, tmp_path, solution, suffix):
    from starlette.testclient import TestClient

    from shaderlab.lab.studio.app import Studio, create_app

    mine = tmp_path / f"{exercise.name}{suffix}"
    shutil.copyfile(exercise.starter, mine)
    studio = Studio(exercise, mine)
    app = create_app(studio, TOKEN, PORT)
    with TestClient(app, base_url=f"http://127.0.0.1:{PORT}") as client:
        assert client.get("/api/state").status_code == 403  # no token, no state
        page = client.get(f"/?token={TOKEN}")
        assert page.status_code == 200 and "<html" in page.text.lower()
        started = wait_graded(client, 0)
        assert started["status"] == "graded", started["text"]
        assert started["score"] == 0, f"the starter scores {started['score']}: {started['text']}"
        assert client.get("/api/source").json()["text"] == exercise.starter.read_text()

        text = solution.read_text()
        saved = client.post("/api/source", json={"text": text}, headers={"x-studio-token": TOKEN})
        assert saved.status_code == 200, saved.text
        state = wait_graded(client, client.get("/api/state").json()["version"])
        assert mine.read_text() == text
        assert state["status"] == "graded" and state["score"] == 100, state["text"]
        assert state["rows"] and all(row["cells"] for row in state["rows"])
        yield client, state


@pytest.mark.parametrize("name", sorted(EXERCISES))
def test_every_glsl_exercise_starts_at_0_and_its_solution_scores_100_with_its_pictures(name, tmp_path):
    exercise = EXERCISES[name]
    for client, state in run_studio(exercise, tmp_path, SOLUTIONS / f"{name}.glsl", ".glsl"):
        assert len(state["scenes"]) == len(exercise.scenes()) == len(state["rows"])
        for scene in state["scenes"]:
            # every stage drawn has its three pictures: none missing, as the page would show a hole
            assert scene["pictured"] == [c["stage"] for c in scene["cells"]], scene["name"]
            for stage in scene["pictured"]:
                k = [c["stage"] for c in scene["cells"]].index(stage)
                for kind in ("student", "reference", "heat"):
                    png = client.get(f"/api/picture/{scene['index']}/{k}/{kind}.png")
                    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n", (scene, stage, kind)
            pixel = client.get(f"/api/pixel?scene={scene['index']}&x=0&y={scene['height'] - 1}")
            assert pixel.status_code == 200 and pixel.json()["views"], scene["name"]


@pytest.mark.parametrize("name", sorted(COURSE))
def test_every_python_exercise_starts_at_0_and_its_solution_scores_100_with_its_table(name, tmp_path):
    exercise = COURSE[name]
    for client, state in run_studio(exercise, tmp_path, COURSE_SOLUTIONS / f"{name}.py", ".py"):
        assert [row["name"].split(" (")[0] for row in state["rows"]] == [f.name for f in exercise.functions]
        assert all(c["status"] == "pass" for row in state["rows"] for c in row["cells"] if c["status"] != "skipped")
        # the picture stage where the course has one: the solution draws the reference's picture
        # (and the GPU's, where it draws the same scene), and the page gets its three pictures
        assert len(state["scenes"]) == (name in PICTURES)
        for scene in state["scenes"]:
            assert scene["pictured"] == [c["stage"] for c in scene["cells"]] and "picture" in scene["pictured"]
            assert all(c["status"] == "pass" for c in scene["cells"]), scene["cells"]
            for k in range(len(scene["cells"])):
                for kind in ("student", "reference", "heat"):
                    png = client.get(f"/api/picture/{scene['index']}/{k}/{kind}.png")
                    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n", (scene, k, kind)
