"""`shaderlab batch`: exit status 0 when all is done, 1 when an item failed, 2 for bad input."""

from __future__ import annotations

import json

from shaderlab.cli.main import main
from shaderlab.data import BUNNY

MANIFEST = """
outputs = ["color", "triangle_id"]
[render]
width = 24
height = 24
[[turntable]]
name = "spin"
scene = "bunny.obj"
views = 3
[[item]]
name = "too_wide"
scene = "bunny.obj"
render = { width = 20000, height = 1 }
"""


def test_exit_status_and_messages(tmp_path, capsys):
    (tmp_path / "bunny.obj").write_bytes(BUNNY.read_bytes())
    job = tmp_path / "job.toml"
    job.write_text(MANIFEST)
    out = tmp_path / "out"
    assert main(["batch", str(job), "-o", str(out), "--workers", "0", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert "4 items: 0 already done, 3 rendered" in captured.out and "1 failed" in captured.out
    assert "shaderlab: too_wide failed: ValueError: a 20000×1 render target is larger than this driver" in captured.err
    manifest = json.loads((out / "manifest.json").read_text())
    assert [e["name"] for e in manifest["items"]] == ["too_wide", "spin_000", "spin_001", "spin_002"]
    assert sorted(manifest["items"][1]["files"]) == ["spin_000.color.png", "spin_000.triangle_id.png"]

    job.write_text(MANIFEST.replace("render = { width = 20000, height = 1 }", ""))
    assert main(["batch", str(job), "-o", str(out), "--workers", "0", "--no-progress"]) == 0
    assert "4 items: 3 already done, 1 rendered" in capsys.readouterr().out

    job.write_text(MANIFEST.replace("views = 3", "views = 3\nspeed = 2"))
    assert main(["batch", str(job), "-o", str(out), "--workers", "0"]) == 2
    assert capsys.readouterr().err.strip() == (
        f"shaderlab: error: {job}: [[turntable]] #1 ('spin'): unknown key speed; allowed: distance, elevation, "
        f"formats, fov_y, name, outputs, render, scene, start, target, views"
    )
    assert main(["batch", str(tmp_path / "missing.toml"), "-o", str(out)]) == 2
    assert "batch manifest not found" in capsys.readouterr().err
    (tmp_path / "plain").write_text("")
    job.write_text(MANIFEST)
    assert main(["batch", str(job), "-o", str(tmp_path / "plain"), "--workers", "0"]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
