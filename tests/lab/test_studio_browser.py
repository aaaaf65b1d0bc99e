"""`shaderlab lab serve` in a real browser: headless Chromium (Debian's, driven by Playwright,
no browser download) on the installed command. The page follows the student's file:
score and hint change when it breaks, flip swaps the pictures, the inspector shows the
reference's values at a pixel (checked against a Grader of this process, not against the
server), orbit re-renders, a compile error shows at its line, a loop is stopped at the time
limit and the page goes on after it, and after a restart of the server."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from .conftest import SOLUTIONS, endless_loop

pytest.importorskip("starlette")
playwright = pytest.importorskip("playwright.sync_api")

CHROMIUM = "/usr/bin/chromium"
EXERCISE = "phong"
MISTAKE = ("ambient-color", "return ka * color * radiance;", "return ka * radiance;")
TIMEOUT_S = 12
"""The studio's time limit per check in this test (a loop is stopped after it). It must
exceed an honest check's time on a loaded machine, or every check times out: 4 s did at a
load average of 10 on 2 cores."""
WAIT_MS = 60_000
"""How long the page may take to show a new grade: a re-grade takes 1-3 s on llvmpipe on a
loaded 2-core machine; the start (a GL context, the reference of every scene) more."""


def command() -> list:
    """The installed `shaderlab` next to this interpreter (what a student runs)."""
    found = Path(sys.executable).with_name("shaderlab")
    return [str(found)] if found.exists() else [shutil.which("shaderlab") or "shaderlab"]


class Server:
    def __init__(self, file: Path, runtime: Path, exercise: str = EXERCISE):
        self.file, self.runtime, self.exercise = file, runtime, exercise
        self.process = None
        self.url = ""

    def start(self):
        env = {**os.environ, "XDG_RUNTIME_DIR": str(self.runtime)}
        self.process = subprocess.Popen(
            command() + ["lab", "serve", self.exercise, str(self.file), "--timeout", str(TIMEOUT_S)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        lines = []
        for line in self.process.stdout:
            lines.append(line)
            m = re.search(r"http://127\.0\.0\.1:\d+/\?token=\S+", line)
            if m:
                self.url = m.group(0)
                return self
        raise AssertionError(f"the studio printed no URL:\n{''.join(lines)}")

    @property
    def origin(self) -> str:
        return self.url.split("/?")[0]

    def stop(self):
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)("headless Chromium is not installed")
    folder = tmp_path_factory.mktemp("studio")
    file = folder / f"{EXERCISE}.glsl"
    shutil.copyfile(SOLUTIONS / f"{EXERCISE}.glsl", file)
    server = Server(file, folder / "runtime").start()
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1920, "height": 1100})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server.url)
        yield server, page, errors
        browser.close()
    server.stop()


def wait_status(page, status: str):
    page.wait_for_selector(f"#status[data-status='{status}']", timeout=WAIT_MS)


def wait_score(page, score: str):
    page.wait_for_function(
        "s => document.getElementById('score').textContent === s && !document.getElementById('status').textContent.includes('…')",
        arg=score,
        timeout=WAIT_MS,
    )


def write(file: Path, text: str):
    """As the student's own editor saves: a new file renamed over the old one."""
    tmp = file.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, file)


def inspector(page, view: str, side: str) -> dict:
    cells = page.locator(f"#inspector table[data-view='{view}'] td[data-side='{side}']").all_inner_texts()
    value, triangle, depth = cells
    return {"value": value.strip(), "triangle": triangle.strip(), "depth": depth.strip()}


def editor_text(page) -> str:
    return page.locator("#editor .CodeMirror").evaluate("el => el.CodeMirror.getValue()")


def shown(channels: np.ndarray) -> str:
    return " ".join(f"{c / 255:.3f}" for c in channels)


def test_the_studio_follows_the_students_file(studio, graders, tmp_path):
    from shaderlab.conventions import to_unorm8
    from shaderlab.lab import EXERCISES

    server, page, errors = studio
    ex = EXERCISES[EXERCISE]
    wait_score(page, "100 / 100")
    assert page.locator("#hints li").count() == 0
    assert page.locator(".scene").count() == len(ex.scenes())

    # the student breaks the file in their own editor: the score drops and the mistake's hint shows
    name, find, replace = MISTAKE
    solution = server.file.read_text()
    broken = solution.replace(find, replace)
    assert broken != solution
    write(server.file, broken)
    page.wait_for_function("() => document.getElementById('score').textContent !== '100 / 100'", timeout=WAIT_MS)
    wait_status(page, "graded")
    expected = graders(EXERCISE).grade(server.file)  # the same grade, in this process
    assert page.inner_text("#score") == f"{expected.score:g} / 100" and expected.score < 100
    assert ex.mistake(name).hint in page.inner_text("#hints")
    assert editor_text(page) == broken  # the in-page editor follows the file

    # flip swaps yours and the reference in place, and back
    first = page.locator(".scene[data-index='0'] figure").first.locator("img")
    assert first.get_attribute("data-kind") == "student" and "/student.png" in first.get_attribute("src")
    page.click("#flip")
    assert first.get_attribute("data-kind") == "reference" and "/reference.png" in first.get_attribute("src")
    page.keyboard.press("f")
    assert first.get_attribute("data-kind") == "student"

    # the page as a student sees it, at 2x and pointing at the sphere (README.md and docs/lab.md show it)
    from tests.conftest import ARTIFACTS

    x, y = 80, 60
    first.hover(position={"x": x * 2 + 1, "y": y * 2 + 1})
    page.wait_for_selector(f"#inspector b:text('pixel ({x}, {y})')", timeout=WAIT_MS)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "studio.png"))

    # the inspector at the sphere's centre: the reference's value, triangle and depth there, and the student's
    page.select_option("#zoom", "4")
    x, y = 76, 57  # another pixel of the sphere: the pointer's pixel at 4x, not the last one read
    first.hover(position={"x": x * 4 + 2, "y": y * 4 + 2})
    page.wait_for_selector(f"#inspector b:text('pixel ({x}, {y})')", timeout=WAIT_MS)
    scene = expected.scenes[0]
    case = scene.case
    for view in ex.views:
        values, _ = case.expected(view)
        ref = inspector(page, view.name, "reference")
        assert ref["value"] == shown(to_unorm8(values[y, x, : view.channels]))
        assert ref["triangle"] == str(int(case.reference_ids(view)[y, x]))
        assert ref["depth"] == str(int(case.reference_depth(view)[y, x]))
    # ...and the student's own where the mistake shows: the ambient term without the material's colour
    ambient = next(r for r in scene.stages if ex.stage_view(r.stage).name == "ambient")
    mine = inspector(page, "ambient", "student")
    assert mine["value"] == shown(ambient.frame.color[y, x, :3])
    assert mine["value"] != inspector(page, "ambient", "reference")["value"]

    # orbit: the server re-renders the scene from a turned camera; reset brings its own back
    def picture():
        return page.request.get(server.origin + first.get_attribute("src")).body()

    before = picture()
    page.click(".scene[data-index='0'] button[title='orbit right']")
    page.wait_for_selector(".scene[data-index='0'] .orbit:text('turned 20°')", timeout=WAIT_MS)
    turned = picture()
    assert turned[:8] == b"\x89PNG\r\n\x1a\n" and turned != before
    page.click(".scene[data-index='0'] button[title='the scene\\'s own camera']")
    page.wait_for_selector(".scene[data-index='0'] .orbit:text('its own camera')", timeout=WAIT_MS)
    assert picture() == before

    # a compile error shows at its line in the editor
    lines = solution.splitlines()
    at = next(k for k, line in enumerate(lines) if "vec3 n = normalize(v_normal);" in line)
    lines[at] = lines[at].replace("vec3 n = normalize(v_normal);", "vec3 n = normalize(v_normal)")  # no ;
    write(server.file, "\n".join(lines) + "\n")
    wait_status(page, "compile error")
    marked = page.locator("#editor .cm-error-line").first
    page.wait_for_selector("#editor .cm-error-line", timeout=WAIT_MS)
    numbers = page.locator(
        "#editor .CodeMirror-code > div:has(.cm-error-line) .CodeMirror-linenumber"
    ).all_inner_texts()
    assert numbers and all(int(n) in (at + 1, at + 2) for n in numbers), numbers  # GLSL reports the ; or the next line
    assert marked.is_visible()

    # the in-page editor saves the fix: the score is back
    page.locator("#editor .CodeMirror").evaluate("(el, text) => el.CodeMirror.setValue(text)", solution)
    page.click("#save")
    wait_score(page, "100 / 100")
    assert server.file.read_text() == solution
    assert page.locator("#editor .cm-error-line").count() == 0
    assert not errors, errors


def test_a_loop_is_stopped_and_the_page_goes_on_and_survives_a_restart(studio):
    server, page, errors = studio
    solution = (SOLUTIONS / f"{EXERCISE}.glsl").read_text()
    # a loop the compiler cannot drop (an empty one it may: it has no effect), which never ends: |n.x| <= 1
    loop = endless_loop("n = normalize(n + vec3(1e-7));", never="n.x > 2.0")
    looping = solution.replace("vec3 n = normalize(v_normal);", "vec3 n = normalize(v_normal); " + loop)
    assert looping != solution
    write(server.file, looping)
    wait_status(page, "timed out")
    assert f"more than {TIMEOUT_S:g} s" in page.inner_text("#error")
    write(server.file, solution)
    wait_score(page, "100 / 100")

    # the server stops and starts again: the page left open finds it (the same port and token)
    url = server.url
    server.stop()
    wait_status(page, "offline")
    server.start()
    assert server.url == url
    write(server.file, solution.replace(*MISTAKE[1:]))
    page.wait_for_function("() => document.getElementById('score').textContent !== '100 / 100'", timeout=WAIT_MS)
    wait_status(page, "graded")
    assert not errors, errors


def test_without_the_token_or_outside_the_exercise_nothing_is_served(studio):
    import httpx

    server, _, _ = studio
    token = server.url.split("token=")[1]
    origin = server.origin
    with httpx.Client(timeout=10) as client:
        # the token opens everything the page needs (so that a server refusing all would fail here)
        assert client.get(server.url).status_code == 200
        for path in ("/api/state", "/api/source", "/static/studio.js", "/static/codemirror/LICENSE"):
            assert client.get(origin + path, headers={"X-Studio-Token": token}).status_code == 200, path
        # without it, or with another, nothing
        for path in ("/", "/api/state", "/api/source", "/static/studio.js", "/api/picture/0/0/student.png"):
            assert httpx.get(origin + path).status_code == 403, path
            assert httpx.get(origin + path + "?token=" + token[:-1] + "x").status_code == 403, path
        # a POST needs the token in a header, not only the cookie a page of another site would send
        cookie_only = httpx.post(origin + "/api/source", json={"text": "x"}, cookies=client.cookies)
        assert cookie_only.status_code == 403 and server.file.read_text() != "x"
        # another Host: a DNS-rebinding page
        assert client.get(server.url, headers={"Host": "attacker.example:80"}).status_code == 403
        # paths outside the page's files and the student's file
        for path in (
            "/static/%2e%2e/app.py",
            "/static/..%2fapp.py",
            "/static/../../pyproject.toml",
            "/etc/passwd",
            "/api/source/../../etc/passwd",
            "/" + str(server.file),
            "/api/picture/99/0/student.png",
            "/api/picture/0/0/secret.png",
        ):
            url = httpx.URL(origin + path + f"?token={token}")
            response = client.send(client.build_request("GET", url))
            assert response.status_code == 404, (path, response.status_code)


def test_a_python_exercise_is_served_too(studio, tmp_path):
    """The course's Python exercises: the same page, functions down and case classes across,
    the course's picture once the functions draw it (the starter draws none); the
    traceback's line marked in the editor."""
    from shaderlab.lab.course import COURSE

    _, page, errors = studio
    file = tmp_path / "lines.py"
    shutil.copyfile(COURSE["lines"].starter, file)
    server = Server(file, tmp_path / "runtime", exercise="lines").start()
    try:
        page.goto(server.url)
        wait_status(page, "graded")
        assert page.inner_text("#score") != "100 / 100" and page.locator(".scene").count() == 0
        assert "function" in page.inner_text("#table") and "dda" in page.inner_text("#table")
        solution = (SOLUTIONS / "../course/solutions/lines.py").resolve().read_text()
        write(file, solution)
        wait_score(page, "100 / 100")
        assert page.locator(".scene").count() == 1  # the fan of segments: yours, the reference's, the difference
        page.wait_for_function(
            "() => { const imgs = [...document.querySelectorAll('.scene img')];"
            " return imgs.length === 3 && imgs.every((i) => i.complete && i.naturalWidth > 0); }",
            timeout=WAIT_MS,
        )
        write(file, solution + "\n\ndef broken(:\n    pass\n")
        wait_status(page, "compile error")
        page.wait_for_selector("#editor .cm-error-line", timeout=WAIT_MS)
    finally:
        server.stop()
    assert not errors, errors
