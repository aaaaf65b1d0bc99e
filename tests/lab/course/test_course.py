"""The course's Python exercises: each reference solution scores 100 on public and hidden
cases, each starter 0, typical mistakes (the solutions with one edit, as a student would
make it) lose points, and hostile submissions are contained and score 0 with the reason."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shaderlab.lab.course import COURSE, grade
from shaderlab.lab.course.grader import _as_answer, draw_cases

SOLUTIONS = Path(__file__).resolve().parent / "solutions"
HIDDEN = 4242

# Five or more typical mistakes per exercise, each an edit of the solution as a student would
# make it: (old, new, a word of the hint that names it). Each must lose points, and the
# grader's feedback must show that hint (the mistake modelled in the parent, lab/course/*.py).
MISTAKES = {
    "lines": [
        ("int(np.floor(x + 0.5)), int(np.floor(y + 0.5))", "int(round(x)), int(round(y))", "floor"),
        ("        if 2 * error > b:", "        if 2 * error >= b:", "strictly"),
        ("        if d > 0:", "        if d >= 0:", "tie"),
        ("and not _in_diamond(x1, y1, cx, cy)", "", "end point"),
        ("int(np.floor(x + 0.5)), int(np.floor(y + 0.5))", "int(x), int(y)", "truncates"),
    ],
    "edges": [
        ("return dy < 0 or (dy == 0 and dx > 0)", "return dy > 0 or (dy == 0 and dx < 0)", "downward"),
        ("image &= (e > 0) | ((e == 0) & owns_edge(x1 - x0, y1 - y0))", "image &= e >= 0", "shared edge"),
        ("image &= (e > 0) | ((e == 0) & owns_edge(x1 - x0, y1 - y0))", "image &= e > 0", "neither"),
        ("    px, py = i + 0.5, j + 0.5\n", "    px, py = i, j\n", "corner"),
        ("    if area < 0:  # make it counter-clockwise\n", "    if False:\n", "clockwise"),
    ],
    "traversal": [
        (
            "    i0, i1, j0, j1 = _box(v, width, height)\n    out, visited = [], 0",
            "    i0, i1, j0, j1 = 0, width - 1, 0, height - 1\n    out, visited = [], 0",
            "bounding box",
        ),  # noqa: E501
        ("                if last == bound and not owned:", "                if False:", "right edge"),
        (
            "            if all(e < 0 or (e == 0 and not owned) for e in es):",
            "            if all(e <= 0 for e in es):",
            "owned",
        ),  # noqa: E501
        (
            "    for j in range(j0, j1 + 1):\n        for i in range(i0, i1 + 1):\n            visited += 1",
            "    for j in range(j0, j1):\n        for i in range(i0, i1):\n            visited += 1",
            "inclusive",
        ),
        (
            "        out += [(i, j) for i in range(lo, hi + 1)]",
            "        out += [(i, j) for i in range(lo, hi)]",
            "hi + 1",
        ),
    ],
    "zbuffer": [
        ("        if z[k] < depth[j[k], i[k]]:", "        if z[k] <= depth[j[k], i[k]]:", "strictly"),
        ("        if z[k] > depth[j[k], i[k]]:", "        if z[k] >= depth[j[k], i[k]]:", "strictly"),
        (
            "    depth = np.zeros((height, width), dtype=np.int64)",
            "    depth = np.full((height, width), -1, dtype=np.int64)",
            "not below",
        ),  # noqa: E501
        (
            "    depth = np.full((height, width), FAR, dtype=np.int64)",
            "    depth = np.zeros((height, width), dtype=np.int64)",
            "far plane",
        ),
        (
            "        if z[k] > depth[j[k], i[k]]:\n            depth[j[k], i[k]] = z[k]\n            index[j[k], i[k]] = k",
            "        if z[k] > depth[i[k], j[k]]:\n            depth[i[k], j[k]] = z[k]\n            index[i[k], j[k]] = k",
            "[j, i]",
        ),
    ],
    "barycentric": [
        (
            "    q = np.asarray(weights) / np.asarray(w)\n    return q / q.sum(axis=1, keepdims=True)",
            "    return np.asarray(weights) / np.asarray(w)",
            "sum",
        ),  # noqa: E501
        ("return perspective_correct(barycentric(tri, i, j), w) @", "return barycentric(tri, i, j) @", "affine"),
        ("px, py = np.asarray(i) + 0.5, np.asarray(j) + 0.5", "px, py = np.asarray(i), np.asarray(j)", "centre"),
        ("    return np.stack([la, lb, lc], axis=1)", "    return np.stack([lc, lb, la], axis=1)", "opposite"),
        ("    q = np.asarray(weights) / np.asarray(w)", "    q = np.asarray(weights) * np.asarray(w)", "divided by w"),
    ],
    "cohen_sutherland": [
        ("        if c0 == 0 and c1 == 0:", "        if c0 == 0 or c1 == 0:", "one end inside"),
        ("(ymax - y0) / (y1 - y0), ymax", "(ymin - y0) / (y1 - y0), ymax", "own y"),
        ("        code |= BOTTOM", "        code |= TOP", "BOTTOM (4)"),
        ("        if c0 & c1:", "        if c0 and c1:", "bitwise"),
        ("            x0, y0, c0 = x, y, outcode(x, y, rect)", "            x0, y0, c0 = x, y, 0", "another edge"),
    ],
    "clipping": [
        ("    for plane in PLANES:", "    for plane in PLANES[4:5]:", "six planes"),
        (
            "            if db >= 0:\n                out.append(b)",
            "            if db > 0:\n                out.append(b)",
            "exactly on a plane",
        ),  # noqa: E501
        ("[0, 0, 1, 1], [0, 0, -1, 1]]", "[0, 0, 1, 0], [0, 0, -1, 1]]", "z + w"),
        ("                t = da / (da - db)", "                t = db / (db - da)", "measured from a"),
        ("            if (da >= 0) != (db >= 0):", "            if da >= 0 and db < 0:", "entering"),
    ],
    "shading": [
        (
            "specular = np.where(n_dot_l > 0, ks * np.maximum(np.sum(r * v, axis=1), 0) ** p, 0.0)",
            "specular = ks * np.maximum(np.sum(r * v, axis=1), 0) ** p",
            "behind",
        ),  # noqa: E501
        ("return np.clip(phong((a + b + c) / 3, normal,", "return np.clip(phong(a, normal,", "centroid"),
        ("return np.clip(phong(position, _unit(normal),", "return np.clip(phong(position, normal,", "normalise"),
        (
            "        colour = colour + weights[:, k : k + 1] * phong(",
            "        colour = colour + weights[:, k : k + 1] / 3 * phong(",
            "add up to 1",
        ),  # noqa: E501
        ("    r = 2 * n_dot_l[:, None] * n - l", "    r = l - 2 * n_dot_l[:, None] * n", "reflected about n"),
        ("kd * color * np.maximum(n_dot_l, 0)[:, None]", "kd * color * n_dot_l[:, None]", "does not subtract"),
    ],
    "texture": [
        ("x, y = u * w - 0.5, v * h - 0.5", "x, y = u * w, v * h", "½"),
        (
            "levels.append(((total + 2) // 4).astype(np.uint8))",
            "levels.append((total // 4).astype(np.uint8))",
            "nearest",
        ),  # noqa: E501
        ("rho2 = np.maximum(", "rho2 = np.minimum(", "longer"),
        ("        out[n] = a + f * (b - a)", "        out[n] = a", "alone"),
        ("    a, b = (x - i)[:, None], (y - j)[:, None]", "    b, a = (x - i)[:, None], (y - j)[:, None]", "frac(x)"),
        ("    return 0.5 * np.log2(rho2)", "    return np.log2(rho2)", "½ log2"),
    ],
    "shadow_buffer": [
        ("    return (z - bias <= stored).astype(float)", "    return (z <= stored).astype(float)", "bias"),
        ("    stored = depth[j, i] /", "    stored = depth[i, j] /", "row"),
        ("    ndc = clip[:, :3] / clip[:, 3:]", "    ndc = clip[:, :3]", "divide"),
        ("    z = ndc[:, 2] / 2 + 0.5", "    z = ndc[:, 2]", "z/2 + ½"),
        (
            "    i = np.clip(np.floor(x).astype(int), 0, r - 1)",
            "    i = np.clip(np.round(x).astype(int), 0, r - 1)",
            "not round(x)",
        ),
    ],
    "loop": [
        ("    return (5 / 8 - (3 / 8 + math.cos(2 * math.pi / n) / 4) ** 2) / n", "    return 3 / (8 * n)", "Warren"),
        (
            "        if len(opposite) == 1:\n            points.append((vertices[u] + vertices[v]) / 2)",
            "        if True:\n            points.append((vertices[u] + vertices[v]) / 2)",
            "3/8",
        ),  # noqa: E501
        ("            out[k] = 3 / 4 * p + 1 / 8 * (vertices[b0] + vertices[b1])", "            out[k] = p", "3/4 p"),
        (
            "new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]",
            "new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, ca, bc)]",
            "middle child",
        ),  # noqa: E501
        ("            out[k] = (1 - n * u) * p + u *", "            out[k] = (1 - u) * p + u *", "add up to 1"),
    ],
    "qem": [
        ("    n = n / np.linalg.norm(n)\n", "", "unit"),
        ("    if det > 1e-6 * trace**3:", "    if False:", "where A is invertible"),
        (
            "            if best is None or cost < best[0]:",
            "            if best is None or cost > best[0]:",
            "cheapest",
        ),
        ("    p = np.append(n, -n @ a)", "    p = np.append(n, n @ a)", "d = −n·a"),
        ("    v = np.append(x, 1.0)", "    v = np.append(x, 0.0)", "w = 1"),
        ("        quadrics[a] += quadrics[b]\n", "", "add b's quadric"),
        (
            "for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}",
            "for a, b in ((t[0], t[1]), (t[1], t[2]))}",
            "closing edge",
        ),
        (
            "            x, cost = collapse(quadrics[a] + quadrics[b], v[a], v[b])",
            "            x, cost = (v[a] + v[b]) / 2, np.linalg.norm(v[a] - v[b])",
            "not the shortest edge",
        ),
    ],
    "curves": [
        (
            "            points = (1 - s) * points[:-1] + s * points[1:]",
            "            points = s * points[:-1] + (1 - s) * points[1:]",
            "P_0",
        ),  # noqa: E501
        (
            "        while k < n and knots[k + 1] <= s:",
            "        while knots[k + 1] <= s and k < n + p - 1:",
            "stop the span search",
        ),
        (
            "alpha = (s - knots[i]) / (knots[i + p + 1 - r] - knots[i])",
            "alpha = (s - knots[i]) / (knots[i + p] - knots[i])",
            "shrinks with r",
        ),  # noqa: E501
        ("            for j in range(p, r - 1, -1):", "            for j in range(r, p + 1):", "down to r"),
        (
            "alpha = (s - knots[i]) / (knots[i + p + 1 - r] - knots[i])",
            "alpha = (s - knots[i]) / (knots[i + p + 1] - knots[i])",
            "at every level",
        ),
    ],
    "mandelbrot": [
        ("        counts[escaped] = n\n", "        counts[escaped] = n + 1\n", "count"),
        ("(x * x + y * y > radius * radius)", "(x * x + y * y > radius)", "squared"),
        ("    x, y = np.zeros_like(cx), np.zeros_like(cy)", "    x, y = cx.copy(), cy.copy()", "not at c"),
        (
            "        x, y = np.where(alive, x * x - y * y + cx, x), np.where(alive, 2 * x * y + cy, y)",
            "        x = np.where(alive, x * x - y * y + cx, x)\n        y = np.where(alive, 2 * x * y + cy, y)",
            "old x",
        ),
        (
            "    counts = np.full(cx.shape, iterations, dtype=np.int64)",
            "    counts = np.zeros(cx.shape, dtype=np.int64)",
            "count = iterations",
        ),
    ],
}


def test_there_are_at_least_twelve_exercises_each_with_a_starter_a_readme_and_a_solution():
    assert len(COURSE) >= 12
    for ex in COURSE.values():
        assert ex.starter.is_file() and ex.instructions.is_file(), ex.name
        assert (SOLUTIONS / f"{ex.name}.py").is_file(), ex.name
        assert ex.name in MISTAKES and len(MISTAKES[ex.name]) >= 5, ex.name


@pytest.mark.parametrize("name", COURSE.names())
def test_the_solution_scores_100_on_public_and_hidden_cases_and_the_starter_0(name):
    ex = COURSE[name]
    result = grade(ex, SOLUTIONS / f"{name}.py", hidden=HIDDEN)
    assert result.error is None, result.error
    assert result.score == 100, result.text()
    assert any(c.kind == "hidden" for f in result.functions for c in f.cases)
    starter = grade(ex, ex.starter)
    assert starter.score == 0, starter.text()
    assert "TODO" in starter.text()


@pytest.mark.parametrize("name", COURSE.names())
def test_each_typical_mistake_loses_points_and_its_hint_names_it(name, tmp_path):
    source = (SOLUTIONS / f"{name}.py").read_text()
    for k, (old, new, hint) in enumerate(MISTAKES[name]):
        assert source.count(old) == 1, f"{name}: mistake {k} does not apply: {old!r}"
        path = tmp_path / f"{name}_{k}.py"
        path.write_text(source.replace(old, new))
        result = grade(COURSE[name], path, time_limit=10.0)
        assert result.score < 100, f"{name}: mistake {k} ({new!r}) was not caught:\n{result.text()}"
        hints = " ".join(h for f in result.functions for h in f.hints)
        assert hint in hints, f"{name}: mistake {k} lost points but its hint ({hint!r}) is missing:\n{result.text()}"
        assert hint in result.text(), f"{name}: mistake {k}: the feedback a student reads lacks the hint"


def test_one_mistake_gets_its_own_hint_not_another_that_coincides_with_it_on_a_case(tmp_path):
    """Bresenham stepping on ties also equals the first-octant-only model on the one tie case
    where both step: the steep lines it gets right contradict that model, so only the
    tie's hint is shown."""
    source = (SOLUTIONS / "lines.py").read_text()
    old, new, word = MISTAKES["lines"][1]
    path = tmp_path / "lines.py"
    path.write_text(source.replace(old, new))
    result = grade(COURSE["lines"], path)
    bresenham = next(f for f in result.functions if f.name == "bresenham")
    assert len(bresenham.hints) == 1 and word in bresenham.hints[0], bresenham.hints


def test_every_modelled_mistake_is_observable_on_the_public_cases():
    """A hint can only be shown where its mistake changes an answer: each Mistake's answer
    must fail the judge on at least one public case, or raise there as the mistaken code
    would (the hint is then shown to a submission that raised the same exception)."""

    def shows(f, mistake, c):
        try:
            wrong = _as_answer(mistake.answer(*c.parent_args))
        except Exception:
            return True
        return f.judge(wrong, f.expect(*c.parent_args), c.args) is not None

    for ex in COURSE.values():
        cases = draw_cases(ex, None)
        for f in ex.functions:
            for mistake in f.mistakes:
                failing = [c for c in cases[f.name] if shows(f, mistake, c)]
                assert failing, f"{ex.name}.{f.name}: mistake {mistake.name!r} passes every public case"


# --- hostile submissions ------------------------------------------------------------------------------

GOOD_CURVES = (SOLUTIONS / "curves.py").read_text()


def _curves_with(tmp_path, de_boor_body: str, name="hostile.py") -> Path:
    """The curves solution with de_boor replaced: de_casteljau still earns its 50 points."""
    head = GOOD_CURVES[: GOOD_CURVES.index("def de_boor")]
    path = tmp_path / name
    path.write_text(head + "def de_boor(control, knots, degree, t):\n" + de_boor_body)
    return path


def test_an_endless_loop_costs_only_its_function_and_says_why(tmp_path):
    path = _curves_with(tmp_path, "    while True:\n        pass\n")
    result = grade(COURSE["curves"], path, time_limit=2.0)
    assert result.score == 50, result.text()
    de_boor = next(f for f in result.functions if f.name == "de_boor")
    assert all("wall-clock limit" in c.message for c in de_boor.cases)


def test_allocating_without_bound_hits_the_memory_limit_and_the_grader_goes_on(tmp_path):
    path = _curves_with(tmp_path, "    import numpy\n    return numpy.ones(10 * 2**30 // 8)\n")
    result = grade(COURSE["curves"], path)
    assert result.score == 50, result.text()
    assert "MemoryError" in result.functions[1].cases[0].message


@pytest.mark.parametrize(
    "body",
    [
        "    from shaderlab.curves import bspline\n    return bspline.de_boor(control, knots, degree, t)\n",
        "    m = __import__('shader' + 'lab.curves.bspline', fromlist=['x'])\n    return m.de_boor(control, knots, degree, t)\n",  # noqa: E501
    ],
    ids=["import", "hidden import"],
)
def test_importing_the_reference_to_copy_the_answer_scores_0_with_the_reason(tmp_path, body):
    result = grade(COURSE["curves"], _curves_with(tmp_path, body))
    assert result.score == 0
    assert "refuses" in result.error and "shaderlab" in result.error


def test_the_child_sees_neither_the_seed_nor_the_grader_environment(tmp_path, monkeypatch):
    """The submission returns its argv, environment and cwd listing as bytes: none holds the
    hidden seed or the grader's variables."""
    monkeypatch.setenv("SHADERLAB_STAFF_SECRET", "s3cr3t")
    body = (
        "    import os, sys, numpy\n"
        "    seen = repr((sys.argv, dict(os.environ), os.listdir('.'), sys.stdin.read()))\n"
        "    return numpy.frombuffer(seen.encode(), numpy.uint8)\n"
    )
    seed = 987654321
    result = grade(COURSE["curves"], _curves_with(tmp_path, body), hidden=seed)
    seen = bytes(result.functions[1].cases[0].answer).decode()
    assert "child.py" in seen and "PATH" in seen  # it ran, and reported what it saw
    assert str(seed) not in seen and "s3cr3t" not in seen and "PYTHONPATH" not in seen


def test_a_submission_cannot_write_files_outside_or_inside_its_folder(tmp_path):
    target = tmp_path / "planted.txt"
    body = f"    open({str(target)!r}, 'w').write('x' * 100)\n    return control\n"
    result = grade(COURSE["curves"], _curves_with(tmp_path, body))
    assert not target.exists() or target.stat().st_size == 0
    assert result.score == 50
    assert "Error" in result.functions[1].cases[0].message  # PermissionError as nobody, else EFBIG


def test_a_submission_can_start_no_process_or_thread(tmp_path):
    """RLIMIT_NPROC 0: a process started in a new session would outlive the kill of the
    child's process group, so fork fails; the function scores nothing, the rest goes on."""
    marker = tmp_path / "forked"
    body = (
        "    import os\n"
        "    if os.fork() == 0:\n"
        f"        os.mkdir({str(marker)!r})\n"
        "        os._exit(0)\n"
        "    os.wait()\n"
        "    return control\n"
    )
    result = grade(COURSE["curves"], _curves_with(tmp_path, body))
    assert result.score == 50, result.text()
    assert "BlockingIOError" in result.functions[1].cases[0].message
    assert not marker.exists()
    body = "    import threading\n    threading.Thread(target=print).start()\n    return control\n"
    result = grade(COURSE["curves"], _curves_with(tmp_path, body, "thread.py"))
    assert "can't start new thread" in result.functions[1].cases[0].message


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="the child drops privileges only as root")
def test_as_root_the_child_runs_as_nobody_and_cannot_read_staff_files(tmp_path):
    staff = tmp_path / "staff"
    staff.mkdir(mode=0o700)
    (staff / "solution.py").write_text("SECRET = 1\n")
    os.chmod(staff / "solution.py", 0o600)
    body = f"    return open({str(staff / 'solution.py')!r}).read()\n"
    result = grade(COURSE["curves"], _curves_with(tmp_path, body))
    assert "PermissionError" in result.functions[1].cases[0].message
    body = "    import os\n    return os.getuid()\n"
    result = grade(COURSE["curves"], _curves_with(tmp_path, body, "uid.py"))
    import pwd

    assert int(result.functions[1].cases[0].answer) == pwd.getpwnam("nobody").pw_uid


@pytest.mark.parametrize(
    "source, reason",
    [
        ("def de_casteljau(:\n", "SyntaxError"),
        ("import sys\nsys.exit(3)\n", "SystemExit"),
        ("import os\nos._exit(0)\n", "exited with status 0"),
        ("raise RuntimeError('at import')\n", "RuntimeError"),
    ],
)
def test_a_file_that_does_not_load_scores_0_with_the_reason_and_results_json_says_it(tmp_path, source, reason):
    path = tmp_path / "broken.py"
    path.write_text(source)
    out = tmp_path / "results.json"
    code = _cli("check", "curves", str(path), "--json", str(out), "--quiet")
    assert code.returncode == 1, code.stderr
    data = json.loads(out.read_text())
    assert data["score"] == 0 and reason in json.dumps(data), data


def test_a_missing_file_is_a_usage_error_with_a_results_json(tmp_path):
    out = tmp_path / "results.json"
    code = _cli("check", "curves", str(tmp_path / "nope.py"), "--json", str(out))
    assert code.returncode == 2 and "no such file" in code.stderr
    assert json.loads(out.read_text())["score"] == 0


# --- the command line -----------------------------------------------------------------------------------------


def _cli(*args, cwd=None, env=None):
    shaderlab = Path(sys.executable).with_name("shaderlab")
    return subprocess.run([str(shaderlab), "lab", *args], capture_output=True, text=True, cwd=cwd, timeout=300, env=env)


def test_the_seed_from_the_environment_grades_the_hidden_cases_off_the_command_line(tmp_path):
    """SHADERLAB_HIDDEN_SEED instead of --hidden: the grader's /proc/PID/cmdline, which the
    child may read, then holds no seed; as root, the child (nobody) cannot read its environ."""
    body = (
        "    import os\n"
        "    proc = f'/proc/{os.getppid()}/'\n"
        "    seen = open(proc + 'cmdline', 'rb').read().replace(bytes(1), b' ').decode()\n"
        "    try:\n"
        "        seen += ' ENVIRON ' + open(proc + 'environ', 'rb').read().replace(bytes(1), b' ').decode()\n"
        "    except PermissionError:\n"
        "        seen += ' ENVIRON DENIED'\n"
        "    raise ValueError('SEEN ' + seen)\n"
    )
    out = tmp_path / "results.json"
    seed = "918273645"
    env = dict(os.environ, SHADERLAB_HIDDEN_SEED=seed)
    run = _cli("check", "curves", str(_curves_with(tmp_path, body)), "--json", str(out), "--quiet", env=env)
    assert run.returncode == 1, run.stderr
    data = json.loads(out.read_text())
    assert any("hidden" in t["name"] for t in data["tests"])  # the seed was used
    seen = next(t["output"] for t in data["tests"] if "SEEN" in t["output"])
    assert "check curves" in seen  # it did read the grader's cmdline
    assert seed not in seen.split("ENVIRON")[0]
    if os.geteuid() == 0:
        assert "ENVIRON DENIED" in seen and seed not in seen
    bad = _cli(
        "check", "curves", str(SOLUTIONS / "curves.py"), "--quiet", env=dict(os.environ, SHADERLAB_HIDDEN_SEED="x")
    )
    assert bad.returncode == 2 and "SHADERLAB_HIDDEN_SEED" in bad.stderr


def test_lab_list_shows_the_python_exercises_beside_the_glsl_ones():
    out = _cli("list").stdout
    assert "phong " in out or "phong\n" in out
    for name in COURSE.names():
        assert name in out


def test_start_then_check_from_a_scratch_directory(tmp_path):
    """The installed command copies the starter, grades it (0, exit 1), then grades the
    solution put in its place (100, exit 0) with a results.json."""
    assert _cli("start", "zbuffer", "work", cwd=tmp_path).returncode == 0
    starter = tmp_path / "work" / "zbuffer.py"
    assert (tmp_path / "work" / "README.md").is_file()
    first = _cli("check", "zbuffer", str(starter), cwd=tmp_path)
    assert first.returncode == 1 and "Score: 0 / 100" in first.stdout
    starter.write_text((SOLUTIONS / "zbuffer.py").read_text())
    second = _cli("check", "zbuffer", str(starter), "--json", "results.json", "--hidden", "5", cwd=tmp_path)
    assert second.returncode == 0 and "Score: 100 / 100" in second.stdout, second.stdout + second.stderr
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["score"] == 100 and any("hidden" in t["name"] for t in data["tests"])


def test_no_course_exercise_shares_a_name_with_a_shader_lab_exercise():
    # `lab check NAME FILE` picks the lab by NAME: a shared name would hand a student's GLSL
    # to the Python grader (the course's shadow and phong exercises once did exactly that)
    from shaderlab.lab.course import COURSE
    from shaderlab.lab.model import EXERCISES

    assert not set(COURSE.names()) & set(EXERCISES.names())


def test_the_greedy_judge_compares_meshes_in_space_not_by_numbering():
    """qem's greedy cases judge the mesh itself: renumbered vertices, reordered faces and
    corners turned round are the same mesh; a face turned over, a corner moved by 1e-5 or a
    face given twice in place of another are not."""
    from shaderlab import shapes
    from shaderlab.lab.course.geometry import same_surface

    v, f = shapes.icosphere(1)
    rng = np.random.default_rng(5)
    order = rng.permutation(len(v))  # new index of each old vertex
    renumbered = np.empty_like(v)
    renumbered[order] = v
    g = np.roll(order[f][rng.permutation(len(f))], 1, axis=1)
    assert same_surface(renumbered, g, v, f) is None
    flipped = f.copy()
    flipped[7] = flipped[7][::-1]
    assert "1 of 80 triangles" in same_surface(v, flipped, v, f)
    moved = v.copy()
    moved[3] += 1e-5
    assert same_surface(moved, f, v, f) is not None
    twice = f.copy()
    twice[1] = twice[0]
    assert same_surface(v, twice, v, f) is not None
    assert "79 faces, not 80" in same_surface(v, f[1:], v, f)
