"""The image-comparison report: one self-contained HTML page (every image embedded), a
JSON summary and the list of failed images' paths, for a CI job to upload.

A comparison is a plain dict (a "record", JSON-ready, so that pytest-xdist can carry it
from a worker to the controller); its images are PNG files written when it is made.

    <dir>/index.html          the page
    <dir>/summary.json        every record, the environment, the totals
    <dir>/failed-images.txt   one path per line: the images of the failed comparisons
    <dir>/images/<test>/<name>-<role>.png
"""

from __future__ import annotations

import base64
import html
import json
import os
import shutil
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from shaderlab.io.atomic import write_png, write_text
from shaderlab.testing.baselines import safe_name

OWN_FILES = ("index.html", "summary.json", "failed-images.txt")
OWN_DIRS = ("images",)
MARKER = ".shaderlab-report"
"""Marks a folder as a report's, so that a later run may clear what an earlier one wrote."""

CAPTIONS = {
    "expected": "baseline (expected)",
    "obtained": "obtained",
    "diff": "amplified difference",
    "flip": "FLIP error map",
    "reference": "reference renderer",
    "gpu": "GPU",
    "ambiguity": "ambiguity overlay",
}
LEGENDS = {
    "baseline": "Difference: grey = d·64 within max_diff, amber = counted against a fuzzy budget, "
    "red = beyond every bound; size mismatch: magenta = only one image has the pixel.",
    "reference": "Difference: grey = colour d·64, blue tint = ambiguous, red = coverage, magenta = "
    "triangle id, yellow = depth mismatch. Overlay: the reference dimmed, ambiguous pixels in "
    "cyan, pixels that fail outside the ambiguous mask in red.",
}
STATUS_ORDER = {"failed": 0, "error": 1, "missing": 2, "written": 3, "passed": 4}
FAILING = ("failed", "error", "missing")


def prepare(directory: Path) -> None:
    """Make `directory` ready for this run's report: remove what an earlier report wrote
    there, and nothing else. A folder that holds files of those names without having been
    a report is refused rather than cleared."""
    directory = Path(directory)
    ours = [directory / n for n in OWN_FILES + OWN_DIRS if (directory / n).exists()]
    if ours and not (directory / MARKER).exists():
        raise FileExistsError(
            f"{directory} holds {', '.join(p.name for p in ours)} but is not a shaderlab report "
            f"folder; choose an empty folder (or one an earlier report wrote) for the report"
        )
    for path in ours:
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    directory.mkdir(parents=True, exist_ok=True)
    write_text(directory / MARKER, "written by shaderlab's pytest plugin; cleared at the start of each run\n")


def write_images(directory: Path, nodeid: str, name: str, images: dict) -> dict:
    """Write {role: (H, W, 3|4) uint8} as <directory>/<test>/<name>-<role>.png; return
    {role: path}."""
    folder = Path(directory) / safe_name(nodeid, limit=120, readable=nodeid.replace("::", ".").replace("/", "."))
    return {
        role: str(write_png(folder / f"{safe_name(name)}-{role}.png", image, parents=True))
        for role, image in images.items()
        if image is not None
    }


def write(
    directory: Path,
    records: list,
    environment: dict,
    *,
    unused: Sequence[Path] = (),
    cwd: Path | None = None,
    failed_tests: Sequence[str] = (),
) -> dict:
    """Write the page, the summary and the failed-image list into `directory`; return
    their paths. failed_tests: every test pytest reported failed (in any phase); those
    without a failing comparison are listed apart, so the report counts what pytest does."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    records = sorted(records, key=lambda r: (STATUS_ORDER.get(r["status"], 9), r["nodeid"], r["name"]))
    failed = [p for r in records if r["status"] in FAILING for p in r["images"].values()]
    compared = {r["nodeid"] for r in records if r["status"] in FAILING}
    elsewhere = [n for n in failed_tests if n not in compared]
    cwd = Path(cwd or os.getcwd())
    listed = [_relative(p, cwd) for p in failed]
    totals = {s: sum(r["status"] == s for r in records) for s in STATUS_ORDER}
    summary = {
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "environment": environment,
        "totals": {"comparisons": len(records), **totals, "tests_failed": len(failed_tests)},
        "comparisons": records,
        "failed_elsewhere": elsewhere,
        "failed_images": listed,
        "unused_baselines": [str(p) for p in unused],
    }
    paths = {
        "html": directory / "index.html",
        "json": directory / "summary.json",
        "failed": directory / "failed-images.txt",
    }
    _write_text(paths["json"], json.dumps(summary, indent=2, default=_json_default) + "\n")
    _write_text(paths["failed"], "".join(f"{p}\n" for p in listed))
    _write_text(paths["html"], render_html(records, environment, totals, unused, cwd, elsewhere, len(failed_tests)))
    return paths


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _relative(path: str, cwd: Path) -> str:
    try:
        return Path(path).resolve().relative_to(cwd.resolve()).as_posix()
    except ValueError:
        return str(path)


def _write_text(path: Path, text: str) -> None:
    write_text(path, text)  # all or nothing (reference.atomic)


# --- The page ---------------------------------------------------------------------------------

STYLE = """
body { font: 14px/1.4 "DejaVu Sans", Helvetica, Arial, sans-serif; margin: 16px; background: #fff; color: #222; }
h1 { font-size: 20px; margin: 0 0 4px; }
.meta { color: #555; margin-bottom: 12px; }
.totals span { display: inline-block; margin-right: 12px; }
section { border: 1px solid #ccc; border-left: 6px solid #999; margin: 12px 0; padding: 8px 12px; }
section.failed, section.error { border-left-color: #c62828; } section.missing { border-left-color: #ef6c00; }
section.passed { border-left-color: #2e7d32; } section.written { border-left-color: #1565c0; }
h2 { font-size: 15px; margin: 0 0 6px; word-break: break-all; }
.status { font-weight: bold; text-transform: uppercase; margin-right: 8px; }
.failed .status, .error .status { color: #c62828; } .missing .status { color: #ef6c00; }
.passed .status { color: #2e7d32; } .written .status { color: #1565c0; }
.images { display: flex; flex-wrap: wrap; gap: 12px; margin: 8px 0; }
figure { margin: 0; } figcaption { font-size: 12px; color: #444; }
img { image-rendering: pixelated; border: 1px solid #bbb; display: block; max-width: 100%; height: auto; }
pre { background: #f5f5f5; padding: 6px 8px; margin: 6px 0; white-space: pre-wrap; font-size: 12px; }
code { background: #f0f0f0; padding: 1px 4px; word-break: break-all; }
.legend { font-size: 12px; color: #555; }
dl { margin: 4px 0; display: grid; grid-template-columns: max-content 1fr; gap: 2px 10px; }
dt { color: #555; } dd { margin: 0; word-break: break-all; }
"""

DISPLAY = 256
"""Images are shown at an integer zoom that makes the longer side about this many CSS pixels."""


def render_html(
    records: list,
    environment: dict,
    totals: dict,
    unused=(),
    cwd: Path | None = None,
    elsewhere=(),
    tests_failed: int = 0,
) -> str:
    """The page: the environment, the totals, the tests that failed outside any image
    comparison, then one section per comparison (failed first) with its images embedded;
    paths are shown relative to `cwd`."""
    cwd = Path(cwd or os.getcwd())
    e = html.escape
    head = (
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>shaderlab image comparisons"
        f"</title><style>{STYLE}</style></head><body>"
    )
    parts = [
        head,
        "<h1>shaderlab image comparisons</h1>",
        f"<div class='meta'>environment key <code>{e(environment.get('slug', '?'))}</code>: "
        f"{e(environment.get('description', ''))}</div>",
        "<div class='totals'>"
        + "".join(f"<span>{e(status)}: <b>{n}</b></span>" for status, n in totals.items())
        + f"<span>tests failed: <b>{tests_failed}</b></span>"
        + "</div>",
    ]
    if elsewhere:
        listed = "\n".join(elsewhere)
        parts.append(
            f"<section class='failed'><h2>{len(elsewhere)} tests failed outside an image comparison</h2>"
            f"<pre>{e(listed)}</pre></section>"
        )
    if not records:
        parts.append("<p>No image comparisons ran.</p>")
    for r in records:
        parts.append(_section(r, cwd))
    if unused:
        listed = "\n".join(_relative(p, cwd) for p in unused)
        parts.append(f"<section><h2>Unused baselines</h2><pre>{e(listed)}</pre></section>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _section(r: dict, cwd: Path) -> str:
    e = html.escape
    failing = r["status"] in FAILING
    figures = []
    for role, path in r["images"].items():
        figures.append(_figure(path, CAPTIONS.get(role, role), role))
    rows = [("environment key", f"<code>{e(r['key'])}</code> ({e(r['key_description'])})")]
    if r.get("baselines"):
        rows.append(("baselines", "<br>".join(f"<code>{e(_relative(p, cwd))}</code>" for p in r["baselines"])))
    if r.get("written"):
        rows.append(("written", "<br>".join(f"<code>{e(_relative(p, cwd))}</code>" for p in r["written"])))
    if failing and r.get("update_command"):
        label = "create this baseline" if r["status"] == "missing" else "update this baseline"
        rows.append((label, f"<code>{e(r['update_command'])}</code>"))
    if failing and r.get("add_command"):
        rows.append(("accept as another baseline", f"<code>{e(r['add_command'])}</code>"))
    dl = "<dl>" + "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in rows) + "</dl>"
    legend = f"<div class='legend'>{e(LEGENDS[r['kind']])}</div>" if figures else ""
    return (
        f"<section class='{e(r['status'])}'><h2><span class='status'>{e(r['status'])}</span>"
        f"{e(r['nodeid'])} · {e(r['name'])}</h2>{dl}"
        f"<div class='images'>{''.join(figures)}</div>{legend}<pre>{e(r['summary'])}</pre></section>"
    )


def _figure(path: str, caption: str, role: str) -> str:
    from PIL import Image

    data = Path(path).read_bytes()
    with Image.open(path) as img:
        w, h = img.size
    zoom = max(1, DISPLAY // max(w, h))
    src = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    return (
        f"<figure><img class='{html.escape(role)}' src='{src}' width='{w * zoom}' height='{h * zoom}' "
        f"alt='{html.escape(caption)}'><figcaption>{html.escape(caption)} · {w}×{h}"
        f"{f' · ×{zoom}' if zoom > 1 else ''}</figcaption></figure>"
    )
