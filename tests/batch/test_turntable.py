"""The 500-view bunny turntable (shaderlab/data/bunny_turntable.toml): `shaderlab batch`
killed halfway and resumed, then the same manifest's views on a Dask LocalCluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from PIL import Image

from shaderlab import batch
from shaderlab.data import DATA_DIR
from shaderlab.io import outputs

MANIFEST = DATA_DIR / "bunny_turntable.toml"
VIEWS = 500


def journal_entries(directory) -> dict:
    entries = {}
    path = directory / "manifest.journal"
    for line in path.read_text().splitlines() if path.exists() else ():
        try:
            entry = json.loads(line)
        except ValueError:
            continue
        entries[entry["name"]] = entry
    return entries


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    """Run `shaderlab batch` on the manifest, SIGKILL it once half the views are in its
    journal, look at what it left, then run it again."""
    out = tmp_path_factory.mktemp("turntable")
    command = [sys.executable, "-m", "shaderlab.cli.main", "batch", str(MANIFEST), "-o", str(out), "--no-progress"]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(journal_entries(out)) < VIEWS // 2:
        assert first.poll() is None, first.communicate()
        assert time.monotonic() < deadline, "the first run did not get halfway in 120 s"
        time.sleep(0.01)
    first.send_signal(signal.SIGKILL)
    first.communicate()  # waits, and closes its pipes
    left = {
        "journal": journal_entries(out),
        "files": sorted(os.listdir(out)),
        "mtimes": {f: (out / f).stat().st_mtime_ns for f in os.listdir(out)},
    }
    for name in left["files"]:  # whatever stands under a final name is a whole file
        if name.endswith(".png") and not name.startswith("."):
            with Image.open(out / name) as picture:
                picture.load()
    second = subprocess.run(command, capture_output=True, text=True, timeout=300)
    return out, left, second


def test_a_killed_run_resumes_without_redoing_finished_items(killed_and_resumed):
    out, left, second = killed_and_resumed
    assert second.returncode == 0, second.stderr
    done_before = {name for name, e in left["journal"].items() if "files" in e}
    assert VIEWS // 2 <= len(done_before) < VIEWS, "the kill did not land halfway"
    # the rerun skipped exactly what the journal had, and rendered the rest
    assert f"{VIEWS} items: {len(done_before)} already done, {VIEWS - len(done_before)} rendered" in second.stdout
    for name in done_before:
        for file in left["journal"][name]["files"]:
            assert (out / file).stat().st_mtime_ns == left["mtimes"][file], f"{file} was written again"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["done"] == VIEWS and manifest["failed"] == 0 and len(manifest["items"]) == VIEWS
    names = sorted(os.listdir(out))
    assert not [n for n in names if n.endswith(".partial")]  # the kill's temporary files are gone
    assert len([n for n in names if n.startswith("bunny_")]) == 3 * VIEWS
    for entry in manifest["items"]:
        for file, digest in entry["files"].items():
            assert outputs.file_sha256(out / file) == digest
    assert manifest["drivers"] and manifest["profiles"]


def test_the_same_manifest_on_a_dask_local_cluster_gives_the_same_bytes(killed_and_resumed, tmp_path):
    """Every 25th view of the manifest (20 of them) rendered by two Dask worker processes,
    one actor and GL context each, against the files the local run wrote."""
    distributed = pytest.importorskip("distributed")
    out, _, second = killed_and_resumed
    assert second.returncode == 0
    items = batch.load_manifest(MANIFEST)[::25]
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        summary = batch.run_dask(items, tmp_path, client)
        assert summary.rendered == 20 and summary.ok
        again = batch.run_dask(items, tmp_path, client)
        assert (again.skipped, again.rendered) == (20, 0)
    files = [f for item in items for f in outputs.file_names(item.name, item.outputs, item.formats)]
    assert len(files) == 60
    for name in files:
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name
    local = {e["name"]: e for e in json.loads((out / "manifest.json").read_text())["items"]}
    for entry in json.loads((tmp_path / "manifest.json").read_text())["items"]:
        assert entry["files"] == local[entry["name"]]["files"] and entry["key"] == local[entry["name"]]["key"]
        assert entry["driver"] == local[entry["name"]]["driver"]
