"""What a check tells the student and the staff: the text report, the pictures (your
program | the reference | where they differ), an HTML page, and Gradescope's results.json
(https://gradescope-autograders.readthedocs.io/en/latest/specs/).

Every `result` here is a grading.Result, which imports this module to show itself in a
notebook (Result._repr_html_); so this module reads only the model, never grading.
"""

from __future__ import annotations

import html
import textwrap
from pathlib import Path

import numpy as np

from shaderlab.io.atomic import atomic_write, write_text
from shaderlab.lab.model import FAIL, PASS, SKIPPED, Exercise

HIDDEN_VISIBILITY = "after_published"
"""Gradescope visibility of the hidden scenes' tests: shown once staff publish the grades."""

VISIBILITIES = ("hidden", "after_due_date", "after_published", "visible")
SCALE = 2
"""Pictures are drawn at twice the rendered size."""


# --- Text -----------------------------------------------------------------------------------------


def _cell(stage_result) -> str:
    r = stage_result
    if r.status == SKIPPED:
        return "--"
    if r.possible == 0:
        return "ok" if r.passed else "FAIL"
    return f"{r.points:g}/{r.possible:g}"


def summary_table(result, scenes=None) -> str:
    """Scenes down, stages across: the points of each (or ok / FAIL for the unscored checks)."""
    scenes = result.scenes if scenes is None else scenes
    stages = [s.name for s in result.exercise.stages]
    names = [f"{result.scenes.index(s) + 1}. {s.name}" for s in scenes]
    width = min(max((len(n) for n in names), default=6), 46)
    cols = [max(len(name), 6) for name in stages]
    lines = [" " * (width + 2) + "  ".join(n.rjust(c) for n, c in zip(stages, cols))]
    for name, scene in zip(names, scenes):
        label = name if len(name) <= width else name[: width - 1] + "…"
        lines.append(f"  {label.ljust(width)}" + "  ".join(_cell(r).rjust(c) for r, c in zip(scene.stages, cols)))
    return "\n".join(lines)


def first_failure_text(result, scenes=None) -> str:
    first = result.first_failure if scenes is None else result.first_failure_in(scenes)
    if first is None:
        return "Every stage of every scene matches the reference."
    if first[0] == "compile":
        return "First failing stage: compile."
    name, scene, stage = first
    k = result.scenes.index(scene) + 1
    return f"First failing stage: {name}, in scene {k} ({scene.name}): {stage.describe().split(': ', 1)[1]}."


def hints_text(result, width: int = 100, scenes=None) -> str:
    """The hints, each with the scenes it is about; only those about `scenes` (default
    all), naming only those."""
    lines = []
    shown = {s.name: k + 1 for k, s in enumerate(result.scenes) if scenes is None or s in scenes}
    for d in result.diagnoses:
        where = [shown[w] for w in d.where if w in shown]
        if d.where and not where:
            continue
        at = f" (scene {', '.join(str(k) for k in where)})" if where else ""
        body = textwrap.fill(d.hint, width, initial_indent="    ", subsequent_indent="    ")
        lines.append(f"  * {d.stage}{at}:\n{body}")
    return "\n".join(lines)


def text_report(result, public_only: bool = False) -> str:
    """The report a student reads. public_only: what the visible tests show, no row or
    hint of a hidden scene (Gradescope's top-level output, which students always see)."""
    ex = result.exercise
    out = [f'Exercise "{ex.name}": {ex.title}', f"  {result.path}, on {result.driver}, in {result.seconds:.1f} s", ""]
    if result.error:
        out += ["Score: 0 / 100: the program does not compile (or cannot be used).", "", result.error]
        return "\n".join(out)
    scenes = [s for s in result.scenes if not s.hidden] if public_only else None
    hidden = len(result.scenes) - len(scenes) if scenes is not None else 0
    if hidden:
        out += [f"Score: {result.score:g} / 100, hidden scenes included"]
    else:
        out += [f"Score: {result.score:g} / 100"]
    out += ["", summary_table(result, scenes)]
    if hidden:
        out += [f"  and {hidden} hidden scene{'s' if hidden > 1 else ''}: shown when staff publish them"]
    out += ["", first_failure_text(result, scenes)]
    hints = hints_text(result, scenes=scenes)
    if hints:
        out += ["", "What to do:", hints]
    return "\n".join(out)


# --- Gradescope --------------------------------------------------------------------------------------


def gradescope_results(result, hidden_visibility: str = HIDDEN_VISIBILITY) -> dict:
    """The result in the format of Gradescope's results.json: the score out of 100 at the
    top, one test per scene and stage (points as the score shows them; the unscored checks
    as tests with no points and a passed/failed status), the hints as the output."""
    if hidden_visibility not in VISIBILITIES:
        raise ValueError(f"visibility must be one of {', '.join(VISIBILITIES)}, got {hidden_visibility!r}")
    ex = result.exercise
    data = {
        "score": result.score,
        "execution_time": round(result.seconds, 3),
        "output": text_report(result, public_only=hidden_visibility != "visible"),
        "output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "extra_data": {
            "exercise": ex.name,
            "driver": result.driver,
            "first_failing_stage": (result.first_failure or (None,))[0],
            "mistakes": result.mistakes,
        },
    }
    if result.error:
        data["tests"] = [
            {
                "name": "compile",
                "number": "0",
                "score": 0.0,
                "max_score": 100.0,
                "status": "failed",
                "output": result.error,
                "visibility": "visible",
            }
        ]
        return data
    total = result.possible
    tests = []
    for i, scene in enumerate(result.scenes, start=1):
        for j, r in enumerate(scene.stages, start=1):
            test = {
                "name": f"{'hidden scene' if scene.hidden else 'scene'} {i} ({scene.name}): {r.stage.name}",
                "number": f"{i}.{j}",
                "status": "passed" if r.passed else "failed",
                "output": _test_output(result, scene, r),
                "tags": [r.stage.name],
                "visibility": hidden_visibility if scene.hidden else "visible",
            }
            if r.possible:
                test["score"] = round(100.0 * r.points / total, 4)
                test["max_score"] = round(100.0 * r.possible / total, 4)
            tests.append(test)
    data["tests"] = tests
    return data


def _test_output(result, scene, r) -> str:
    """A test's own text: the stage's outcome, what it checks and, where it fails, the hint
    about it (so a hidden scene's hint is seen only with its hidden test)."""
    if r.passed or r.status == SKIPPED:
        return r.describe()
    hint = next((d.hint for d in result.diagnoses if d.stage == r.stage.name and scene.name in d.where), None)
    return r.describe() + f"\nIt checks {r.stage.what}." + (f"\n{hint}" if hint else "")


def failure_results(exercise: Exercise, message: str) -> dict:
    """results.json for a submission that could not be graded."""
    return {
        "score": 0.0,
        "output": message,
        "output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": [
            {
                "name": "graded",
                "score": 0.0,
                "max_score": 100.0,
                "status": "failed",
                "output": message,
                "visibility": "visible",
            }
        ],
        "extra_data": {"exercise": exercise.name, "first_failing_stage": None, "mistakes": []},
    }


# --- Pictures ---------------------------------------------------------------------------------------


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: one bitmap size
        return ImageFont.load_default()


def stage_picture(result, scene, stage_result, hint: str | None = None):
    """A PIL image: what the stage compares, your program | the reference | the difference
    (the reference dimmed, pixels over the tolerance from yellow to red, another triangle
    or none magenta, ambiguous pixels, which are not compared, blue), with a title and,
    if given, the hint."""
    from PIL import Image, ImageDraw

    images = [
        np.repeat(np.repeat(stage_result.images[k], SCALE, axis=0), SCALE, axis=1)
        for k in ("student", "reference", "heat")
    ]
    h, w = images[0].shape[:2]
    gap, margin, title_h = 8, 10, 44
    wrapped = textwrap.wrap(hint, 100) if hint else []
    hint_h = 18 * len(wrapped) + (10 if wrapped else 0)
    width = 3 * w + 2 * gap + 2 * margin
    canvas = Image.new("RGB", (width, title_h + h + 22 + hint_h + margin), (250, 250, 248))
    draw = ImageDraw.Draw(canvas)
    k = result.scenes.index(scene) + 1
    status = {PASS: "ok", FAIL: "fails", SKIPPED: "not graded"}[stage_result.status]
    draw.text((margin, 6), f"scene {k}: {scene.name}", fill=(20, 20, 20), font=_font(15))
    draw.text(
        (margin, 25),
        f'stage "{stage_result.stage.name}" {status}: {stage_result.describe().split(": ", 1)[1]}',
        fill=(150, 20, 20) if stage_result.status == FAIL else (20, 110, 20),
        font=_font(13),
    )
    for n, (image, label) in enumerate(zip(images, ("your program", "the reference", "difference"))):
        x = margin + n * (w + gap)
        canvas.paste(Image.fromarray(np.ascontiguousarray(image)), (x, title_h))
        draw.text((x, title_h + h + 3), label, fill=(60, 60, 60), font=_font(13))
    for n, line in enumerate(wrapped):
        draw.text((margin, title_h + h + 26 + 18 * n), line, fill=(20, 20, 90), font=_font(14))
    return canvas


def pictured_stages(result, scene) -> list:
    """The stages of a scene worth a picture: every failing one, or the last one (the
    full image) when all pass."""
    failing = [r for r in scene.stages if r.status == FAIL]
    return failing or [scene.stages[-1]]


def hint_for(result, scene, stage_result) -> str | None:
    for d in result.diagnoses:
        if d.stage == stage_result.stage.name and scene.name in d.where:
            return d.hint
    return next((d.hint for d in result.diagnoses if scene.name in d.where), None)


STYLE = (
    ".shaderlab-feedback td,.shaderlab-feedback th{padding:3px 9px;text-align:right}"
    ".shaderlab-feedback td:first-child,.shaderlab-feedback th:first-child{text-align:left}"
    ".shaderlab-feedback .pass{color:#176b17}.shaderlab-feedback .fail{color:#a01010;font-weight:600}"
    ".shaderlab-feedback .skipped{color:#888}"
    ".shaderlab-feedback pre{background:#f4f4f0;padding:1em;white-space:pre-wrap}.shaderlab-feedback img{max-width:100%}"
)
"""The feedback's style, scoped to its <div>: a notebook shows the same HTML inside its own page."""


def feedback_html(result, picture_src) -> str:
    """A check's feedback as one <div> (its style scoped to it): the score, the stage table,
    the hints, and each public scene's stages with the pictures worth showing.
    picture_src(name, picture) gives an <img>'s src for a stage picture (a PIL image): a file
    written beside the page (write_html) or the picture inline (Result._repr_html_)."""
    ex = result.exercise
    esc = html.escape
    parts = [
        f"<div class='shaderlab-feedback'><style>{STYLE}</style>",
        f"<h1>{esc(ex.title)}</h1><p>{esc(str(result.path))}, on {esc(result.driver)}</p>",
    ]
    if result.error:
        parts.append(
            f"<h2>Score: 0 / 100</h2><p class='fail'>The program does not compile.</p><pre>{esc(result.error)}</pre>"
        )
    else:
        parts.append(f"<h2>Score: {result.score:g} / 100</h2><p>{esc(first_failure_text(result))}</p>")
        header = "".join(f"<th>{esc(s.name)}</th>" for s in ex.stages)
        rows = []
        for k, scene in enumerate(result.scenes, start=1):
            cells = "".join(f"<td class='{r.status}'>{esc(_cell(r))}</td>" for r in scene.stages)
            rows.append(f"<tr><td>{k}. {esc(scene.name)}</td>{cells}</tr>")
        parts.append(f"<table><tr><th>scene</th>{header}</tr>{''.join(rows)}</table>")
        if result.diagnoses:
            parts.append(
                "<h2>What to do</h2><ul>"
                + "".join(f"<li><b>{esc(d.stage)}</b>: {esc(d.hint)}</li>" for d in result.diagnoses)
                + "</ul>"
            )
        parts.append(
            "<p>In each picture: your program, the reference, and where they differ: the reference "
            "dimmed, pixels over the tolerance from yellow (just over) to red, another triangle or none "
            "magenta, and in blue the pixels that are not compared (on an edge, or where a comparison is within rounding).</p>"
        )
        for k, scene in enumerate(result.scenes, start=1):
            if scene.hidden:
                continue
            parts.append(
                f"<h3>Scene {k}: {esc(scene.name)}</h3><ul>"
                + "".join(f"<li class='{r.status}'>{esc(r.describe())}</li>" for r in scene.stages)
                + "</ul>"
            )
            for r in pictured_stages(result, scene):
                name = f"scene{k}_{r.stage.name.replace(' ', '_')}.png"
                picture = stage_picture(result, scene, r, hint_for(result, scene, r) if r.status == FAIL else None)
                parts.append(f"<p><img src='{esc(picture_src(name, picture))}' alt='{esc(r.stage.name)}'></p>")
    parts.append("</div>")
    return "\n".join(parts)


def notebook_html(result) -> str:
    """feedback_html with the pictures inline (PNG data URIs): what Result._repr_html_ shows."""
    import base64
    import io

    def inline(name, picture) -> str:
        buffer = io.BytesIO()
        picture.save(buffer, format="PNG")
        return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")

    return feedback_html(result, inline)


def write_html(result, directory) -> Path:
    """DIRECTORY/index.html and its pictures (public scenes only). Returns the page's path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)

    def beside(name, picture) -> str:
        atomic_write(directory / name, lambda f: picture.save(f, format="PNG"), parents=True)
        return name

    title = f"{result.exercise.name}: {result.score:g}/100"
    page = directory / "index.html"
    write_text(
        page,
        f"<!doctype html><meta charset='utf-8'><title>{html.escape(title)}</title>"
        "<style>body{font:15px/1.45 system-ui,sans-serif;max-width:1100px;margin:2em auto;color:#222}</style>\n"
        + feedback_html(result, beside)
        + "\n",
        parents=True,
    )
    return page
