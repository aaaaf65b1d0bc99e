"""Jobs keep their records (issue 23, item 2): a second job in the same directory keeps the
first job's records beside its own; an item whose files cannot be written fails alone, by
name, and the job goes on; a lost Dask worker is replaced, and where none can take its
place the items left are reported unrendered, in the summary, the manifest and the exit
status."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sys
import threading
import time

import pytest

from shaderlab import batch
from shaderlab.cli.main import main

from .conftest import small_job


def manifest(directory):
    return json.loads((directory / "manifest.json").read_text())


def renamed(items, prefix):
    return [
        batch.Item(f"{prefix}_{k}", i.scene, i.camera, i.options, ("color",), ("png",)) for k, i in enumerate(items)
    ]


def test_a_second_job_keeps_the_first_jobs_records_and_a_rerun_of_the_first_skips_them(tmp_path, bunny_scene):
    first = renamed(small_job(bunny_scene, views=2), "first")
    second = renamed(small_job(bunny_scene, views=3), "second")
    assert batch.run(first, tmp_path, workers=0).rendered == 2
    files = {name: (tmp_path / name).stat().st_mtime_ns for name in ("first_0.color.png", "first_1.color.png")}
    summary = batch.run(second, tmp_path, workers=0)
    assert (summary.rendered, summary.kept) == (3, 2) and "2 other items' records kept beside them" in summary.line()
    m = manifest(tmp_path)
    assert [e["name"] for e in m["items"]] == ["second_0", "second_1", "second_2", "first_0", "first_1"]
    assert (m["items_total"], m["done"], m["unrendered"]) == (5, 5, 0)
    again = batch.run(first, tmp_path, workers=0)  # before: every item rendered again, without a word
    assert (again.skipped, again.rendered) == (2, 0)
    assert {name: (tmp_path / name).stat().st_mtime_ns for name in files} == files
    assert [e["name"] for e in manifest(tmp_path)["items"]][:2] == ["first_0", "first_1"]
    assert len(manifest(tmp_path)["items"]) == 5


def test_an_item_of_the_same_name_with_other_settings_is_counted_as_replacing_a_record(tmp_path, bunny_scene):
    items = renamed(small_job(bunny_scene, views=2), "v")
    batch.run(items, tmp_path, workers=0)
    flat = [batch.Item(i.name, i.scene, i.camera, i.options.with_(shading="flat"), i.outputs, i.formats) for i in items]
    summary = batch.run(flat[:1] + items[1:], tmp_path, workers=0)
    assert (summary.skipped, summary.rendered, summary.replaced) == (1, 1, ["v_0"])
    assert "1 replacing records of other settings" in summary.line()


def test_an_item_that_cannot_be_written_fails_alone_and_the_job_goes_on(tmp_path, bunny_scene):
    """A name too long for the file system, a folder standing at an output name: before,
    the whole job stopped at that item, on every rerun. A 240-character name is legal (its
    file name is 250 bytes) and is written, though its old temporary name was too long."""
    base = renamed(small_job(bunny_scene, views=4), "ok")
    legal, too_long = "l" * 240, "t" * 250  # + ".color.png": 250 and 260 bytes (NAME_MAX 255)
    items = [base[0], dataclasses.replace(base[1], name=legal), dataclasses.replace(base[2], name=too_long), base[3]]
    (tmp_path / "ok_3.color.png").mkdir()
    summary = batch.run(items, tmp_path, workers=0)
    assert summary.rendered == 2 and [name for name, _ in summary.failed] == [too_long, "ok_3"]
    assert (
        f"{too_long}.color.png: the file name is 260 bytes long, over this file system's limit" in summary.failed[0][1]
    )
    assert "ok_3.color.png: a directory stands at this output name; move it away" in summary.failed[1][1]
    assert (tmp_path / f"{legal}.color.png").is_file()
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".partial")]
    (tmp_path / "ok_3.color.png").rmdir()
    rerun = batch.run(items, tmp_path, workers=0)
    assert (rerun.skipped, rerun.rendered, [n for n, _ in rerun.failed]) == (2, 1, [too_long])


def test_the_exit_status_says_when_items_were_not_rendered(tmp_path, capsys, monkeypatch):
    run_module = sys.modules["shaderlab.batch.run"]  # (shaderlab.batch.run is also the function)

    (tmp_path / "job.toml").write_text('[[item]]\nname = "a"\nscene = "demo"\n')
    lost = run_module.Summary(total=3, rendered=1, unrendered=["b", "c"], manifest="m.json")
    monkeypatch.setattr(run_module, "run", lambda *args, **kwargs: lost)
    assert main(["batch", str(tmp_path / "job.toml"), "-o", str(tmp_path / "out"), "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert "3 items: 0 already done, 1 rendered" in captured.out and "2 NOT rendered" in captured.out
    assert "shaderlab: 2 items were NOT rendered (their workers were lost" in captured.err and "b, c" in captured.err


# --- Dask: a lost worker ------------------------------------------------------------------------


def kill_the_worker_after(journal, count: int, pids: list, killed: list):
    """SIGKILL the Dask worker process once `count` items are in the journal."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_text().count("\n") >= count:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(journal.read_text().count("\n"))
            return
        time.sleep(0.002)


@pytest.mark.parametrize("replacements", [3, 0])
def test_losing_the_only_dask_worker_is_replaced_or_reported(tmp_path, bunny_scene, replacements):
    """One worker (`--dask local --workers 1`), killed after two items. Before, the job
    reported the items done and one failed, and never mentioned the others. Now a new actor
    on the restarted worker renders them; with no replacement allowed they are unrendered."""
    distributed = pytest.importorskip("distributed")
    items = small_job(bunny_scene, views=12, formats=("png",), size=64)
    killed = []
    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        pids = list(client.run(os.getpid).values())
        watcher = threading.Thread(target=kill_the_worker_after, args=(tmp_path / "manifest.journal", 2, pids, killed))
        watcher.start()
        summary = batch.run_dask(items, tmp_path, client, replacements=replacements)
        watcher.join()
    assert killed, "the worker was not killed"
    assert all("the Dask worker was lost" in error for _, error in summary.failed)
    assert summary.rendered + len(summary.failed) + len(summary.unrendered) == 12 and not summary.ok
    m = manifest(tmp_path)
    assert m["unrendered"] == len(summary.unrendered) and len(m["items"]) == 12 - len(summary.unrendered)
    if replacements:
        assert not summary.unrendered and summary.rendered > killed[0]  # the job went on after the kill
    else:
        assert summary.unrendered and summary.rendered <= killed[0]
        assert "NOT rendered" in summary.line()


def test_a_killed_runs_temporary_file_of_a_long_name_is_found_and_removed(tmp_path, bunny_scene):
    """A long name's temporary files are named with a digest (io.atomic.partial_prefix),
    so the next run still recognises them as its own leftovers."""
    from shaderlab.io.atomic import partial_prefix

    item = dataclasses.replace(renamed(small_job(bunny_scene, views=1), "x")[0], name="l" * 240)
    stale = tmp_path / (partial_prefix(f"{item.name}.color.png") + "abcdefgh.partial")
    assert len(stale.name) <= 255 and "~" in stale.name  # too long for ".NAME.random.partial"
    stale.write_bytes(b"half")
    foreign = tmp_path / (partial_prefix("l" * 239 + ".color.png") + "abcdefgh.partial")  # another name's
    foreign.write_bytes(b"mine")
    assert batch.run([item], tmp_path, workers=0).rendered == 1
    assert not stale.exists() and foreign.exists()
