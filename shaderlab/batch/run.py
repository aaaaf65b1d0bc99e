"""Running a job: the output directory (resume, atomic files, the output manifest) and the
local workers.

The output directory holds each item's files, `manifest.json` (the output manifest: every
item's files and their SHA-256, the driver, GL version, backend, device and profile that
rendered it, its camera's matrices, or its error) and, while a run is going or after one
was killed, `manifest.journal`: one JSON line per finished item, flushed to disk after the
item's files, so a killed run loses at most the items in flight. A run reads both, and an
item is done when its entry there has the item's key (job.item_key: scene, camera,
options, outputs, formats) and every file it lists is present with the SHA-256 it lists;
everything else is rendered again. Files are written with reference.atomic (a temporary
file renamed over the name once complete), so no partial file ever stands under a final
name; the temporary files a killed run leaves (`.NAME.*.partial`) are removed by the next
run. A lock (`.batch.lock`, flock) keeps two runs out of one directory.

A directory keeps every job's records side by side: manifest.json lists this run's items
(in job order) and then, as they were, the records of every other item found there, so a
second job run into the same directory leaves the first job's files listed and a rerun of
the first job skips them. An item is known by its name alone: an item of the same name
with other settings (another key) is rendered again and replaces the old record, and the
summary counts those (`replaced`). No item is silently left out: one whose render, write or
worker failed is recorded with its error, and one that got no record at all (its worker or
Dask actor lost with none left to take it) is counted `unrendered` in the summary, the
manifest and the exit status.

Local workers are processes started with `spawn` (no GL state, lock or thread is ever
inherited from the parent), each making its own context after setting LP_NUM_THREADS
(worker.RenderWorker) and exiting after `recycle` items, when a fresh one takes its place,
so memory stays flat over any number of items. Each worker talks to this process over its
own pipe, and this process waits on every pipe and every worker's exit at once: a worker
that dies (a driver crash, the OOM killer) costs the item it was rendering, which is
reported failed with the exit status, and a new worker takes its place. (The standard
pools were tried first: multiprocessing.Pool never returns the result of a task whose
worker died, and ProcessPoolExecutor's max_tasks_per_child deadlocks on Python 3.11-3.13,
cpython issue 115634.)
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from multiprocessing import connection as mp_connection
from multiprocessing.process import BaseProcess
from typing import Any, cast

from shaderlab.batch.job import Item, check_names, item_key, scene_key
from shaderlab.batch.worker import RenderWorker, Result, Task, WorkerConfig, process_main
from shaderlab.extras import require
from shaderlab.io.atomic import PARTIAL, atomic_write, partial_prefix, partial_target_prefix, write_text
from shaderlab.io.outputs import file_names, file_sha256, sha256

MANIFEST = "manifest.json"
JOURNAL = "manifest.journal"
LOCK = ".batch.lock"
MANIFEST_VERSION = 1
DEFAULT_RECYCLE = 1000

_Waitable = mp_connection.Connection | int  # a worker's pipe, or its process's sentinel (an fd)


class WorkerStartError(RuntimeError):
    """A worker could not make its GL context (the message is the worker's error)."""


@dataclass
class Summary:
    """What a run did: items done before it (skipped), rendered now, those that failed
    (name, error), those that got no record at all (unrendered: names), those whose earlier
    record under the same name had other settings (replaced: names), and how many other
    items' records the directory keeps beside this job's (kept)."""

    total: int
    skipped: int = 0
    rendered: int = 0
    failed: list = field(default_factory=list)
    unrendered: list = field(default_factory=list)
    replaced: list = field(default_factory=list)
    kept: int = 0
    seconds: float = 0.0
    drivers: dict = field(default_factory=dict)
    manifest: str = ""

    @property
    def ok(self) -> bool:
        return not self.failed and not self.unrendered

    def line(self) -> str:
        rate = f" ({self.rendered / self.seconds:.1f} items/s)" if self.rendered and self.seconds > 0 else ""
        failed = f", {len(self.failed)} failed" if self.failed else ""
        unrendered = f", {len(self.unrendered)} NOT rendered" if self.unrendered else ""
        replaced = f" ({len(self.replaced)} replacing records of other settings)" if self.replaced else ""
        kept = f" ({self.kept} other items' records kept beside them)" if self.kept else ""
        return (
            f"{self.total} items: {self.skipped} already done, {self.rendered} rendered{replaced} in "
            f"{self.seconds:.1f} s{rate}{failed}{unrendered}; {self.manifest}{kept}"
        )


class OutputStore:
    """The output directory of a job (module docstring): what is done, writing results,
    the journal and the output manifest. Use it as a context manager (it holds the lock)."""

    def __init__(self, directory):
        self.directory = os.fspath(directory)
        self.previous = {}  # name -> entry, from the manifest and the journal
        self.entries = {}  # name -> entry written by this run
        self._lock = self._journal = None

    def __enter__(self):
        if os.path.exists(self.directory) and not os.path.isdir(self.directory):
            raise NotADirectoryError(f"-o {self.directory}: exists and is not a directory")
        os.makedirs(self.directory, exist_ok=True)
        self._lock = open(os.path.join(self.directory, LOCK), "a")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise OSError(
                f"{self.directory}: another shaderlab batch run is writing there (it holds "
                f"{LOCK}); wait for it or choose another directory"
            ) from None
        self.previous = self._read_previous()
        self._journal = open(os.path.join(self.directory, JOURNAL), "a", encoding="utf-8")
        return self

    def __exit__(self, *exc):
        self._journal.close()
        self._lock.close()  # releases the flock

    def path(self, name: str) -> str:
        return os.path.join(self.directory, name)

    def _read_previous(self) -> dict:
        entries = {}
        manifest = self.path(MANIFEST)
        if os.path.exists(manifest):
            try:
                with open(manifest, encoding="utf-8") as f:
                    for entry in json.load(f)["items"]:
                        entries[entry["name"]] = entry
            except (ValueError, KeyError, TypeError) as exc:
                raise ValueError(
                    f"{manifest}: not a shaderlab batch output manifest ({exc}); move it away or "
                    f"choose another directory"
                ) from None
        journal = self.path(JOURNAL)
        if os.path.exists(journal):
            with open(journal, encoding="utf-8", errors="replace") as f:
                for line in f:
                    try:
                        entry = json.loads(line)
                        entries[entry["name"]] = entry
                    except (ValueError, KeyError, TypeError):
                        continue  # the torn last line of a killed run: that item is rendered again
        return entries

    def done(self, item, key: str) -> bool:
        """Whether `item` (whose key is `key`) is finished here: its entry has the key and
        no error, and every file it lists is present with the hash it lists."""
        entry = self.previous.get(item.name)
        if (
            not entry
            or entry.get("key") != key
            or entry.get("error")
            or sorted(entry.get("files", {})) != sorted(file_names(item.name, item.outputs, item.formats))
        ):
            return False
        for name, digest in entry["files"].items():
            path = self.path(name)
            if not os.path.isfile(path) or file_sha256(path) != digest:
                return False
        return True

    def remove_partials(self, items):
        """The temporary files (atomic_write's `.NAME.*.partial`) of these items' files that a
        killed run left behind."""
        wanted = {partial_prefix(f) for item in items for f in file_names(item.name, item.outputs, item.formats)}
        for entry in os.scandir(self.directory):
            if entry.name.endswith(PARTIAL) and partial_target_prefix(entry.name) in wanted:
                os.unlink(entry.path)

    def replaces(self, item, key: str) -> bool:
        """Whether rendering `item` replaces a record of the same name made with other settings."""
        entry = self.previous.get(item.name)
        return bool(entry) and entry.get("key") != key

    def _write_files(self, files: dict) -> str | None:
        """Write an item's files, each atomically; on a failure (a name too long for the file
        system, a folder in the way, a full disk) remove the ones this call wrote and return
        the error, so that the item fails alone and leaves nothing of itself behind."""
        written = []
        try:
            for name, data in files.items():
                atomic_write(self.path(name), lambda f, data=data: f.write(data), durable=False)
                written.append(name)
        except OSError as exc:
            for done in written:
                os.unlink(self.path(done))
            if isinstance(exc, IsADirectoryError):
                return f"OSError: cannot write {self.path(name)}: a directory stands at this output name; move it away"
            return f"OSError: {exc.filename}: {exc.strerror}" if exc.filename and exc.strerror else f"OSError: {exc}"
        return None

    def record(self, item, key: str, result: Result, worker: dict) -> Result:
        """Write an item's files (each atomically), then its journal line. Returns the
        result, with the write's error in it if the files could not be written."""
        entry = {"name": item.name, "key": key}
        if result.error is None:
            error = self._write_files(result.files)
            if error is not None:
                result = Result(item.name, error=error, seconds=result.seconds)
        if result.error is None:
            entry["files"] = {name: sha256(data) for name, data in result.files.items()}
        else:
            entry["error"] = result.error
        entry.update({k: worker.get(k) for k in ("driver", "gl_version", "backend", "device", "profile")})
        entry["outputs"], entry["formats"] = list(item.outputs), list(item.formats)
        view = item.view
        entry["camera"] = {"view": view.view.tolist(), "projection": view.projection.tolist()}
        if item.meta:
            entry["meta"] = item.meta
        self._journal.write(json.dumps(entry) + "\n")
        self._journal.flush()  # survives a killed process; after a power loss the hashes decide
        self.entries[item.name] = entry
        return result

    def others(self, items) -> list:
        """The records found here of items that are not among `items` (other jobs')."""
        names = {i.name for i in items}
        return [e for name, e in self.previous.items() if name not in names]

    def write_manifest(self, items, unrendered: int = 0) -> str:
        """manifest.json: the job's items in job order (those with no record left out and
        counted in `unrendered`), then every other item's record as it was found (module
        docstring); then the journal is emptied: everything in it is in the manifest."""
        from shaderlab import __version__

        listed = [self.entries.get(i.name) or self.previous.get(i.name) for i in items]
        listed = [e for e in listed if e] + self.others(items)
        ok = [e for e in listed if not e.get("error")]

        def count(key):
            return {v: sum(1 for e in ok if e.get(key) == v) for v in sorted({e.get(key) for e in ok}, key=str)}

        manifest = {
            "shaderlab": __version__,
            "manifest_version": MANIFEST_VERSION,
            "items_total": len(items) + len(self.others(items)),
            "done": len(ok),
            "failed": len(listed) - len(ok),
            "unrendered": unrendered,
            "drivers": count("driver"),
            "profiles": count("profile"),
            "items": listed,
        }
        head = json.dumps({k: v for k, v in manifest.items() if k != "items"}, indent=1)[:-2]
        body = ",\n".join("  " + json.dumps(e) for e in listed)  # one line per item
        path = write_text(self.path(MANIFEST), f'{head},\n "items": [\n{body}\n ]\n}}\n')
        self._journal.truncate(0)
        return path


class _NoProgress:
    """The bar when none is shown: no tqdm needed."""

    def set_postfix(self, **_):
        pass

    def update(self, _):
        pass

    def close(self):
        pass


def _progress(total: int, initial: int, enabled: bool, file=None):
    if not enabled:
        return _NoProgress()
    tqdm = require("tqdm", "batch").tqdm
    return tqdm(
        total=total,
        initial=initial,
        unit="item",
        file=file or sys.stderr,
        dynamic_ncols=True,
        desc="batch",
    )


class SceneHolder:
    """The scene a worker holds: a task carries its scene only when it changes."""

    scene_key: str | None = None

    def task(self, item: Item, digest: str) -> Task:
        scene = None if digest == self.scene_key else item.scene
        self.scene_key = digest
        return Task(item.name, digest, scene, item.camera, item.options, item.outputs, item.formats)


def prepare(items, store: OutputStore, redo: bool = False):
    """(pending [(item, key, scene digest)], skipped count) after checking names and what is done."""
    items = check_names(items)
    digests: dict[int, str] = {}  # id(scene): its digest, each scene hashed once
    pending, skipped = [], 0
    for item in items:
        digest = digests.get(id(item.scene))
        if digest is None:
            digest = digests[id(item.scene)] = scene_key(item.scene)
        key = item_key(item, digest)
        if not redo and store.done(item, key):
            skipped += 1
        else:
            pending.append((item, key, digest))
    store.remove_partials([p[0] for p in pending])
    return items, pending, skipped


def _sink(store, summary, bar, item, key, result, worker: dict):
    """Record one result and count it."""
    if store.replaces(item, key):
        summary.replaced.append(item.name)
    result = store.record(item, key, result, worker)
    if result.error is None:
        summary.rendered += 1
        summary.drivers[worker.get("driver")] = summary.drivers.get(worker.get("driver"), 0) + 1
    else:
        summary.failed.append((item.name, result.error))
        bar.set_postfix(failed=len(summary.failed))
    bar.update(1)


def default_threads(workers: int) -> int:
    """llvmpipe threads per worker: this process's cores shared out, at least one."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores // max(workers, 1))


def run(
    items,
    directory,
    *,
    workers: int = 1,
    recycle: int = DEFAULT_RECYCLE,
    backend: str | None = None,
    devices=None,
    threads: int | None = None,
    progress: bool = False,
    redo: bool = False,
    progress_file=None,
) -> Summary:
    """Render `items` into `directory` (see the module docstring) with `workers` processes
    (0: in this process), each recycled after `recycle` items. devices: EGL device indices,
    dealt to the workers in turn (worker k renders on devices[k % len(devices)]); threads:
    LP_NUM_THREADS per worker (default: the cores shared out among the workers, unless the
    environment sets it). progress: a tqdm bar on stderr. redo: render even what is done."""
    if not isinstance(workers, int) or workers < 0:
        raise ValueError(f"workers must be an integer >= 0 (0: render in this process), got {workers!r}")
    if not isinstance(recycle, int) or recycle < 1:
        raise ValueError(f"recycle must be a positive number of items, got {recycle!r}")
    devices = list(devices) if devices else [None]
    if threads is None and workers and "LP_NUM_THREADS" not in os.environ:
        threads = default_threads(workers)
    start = time.perf_counter()
    items = check_names(items)  # before the directory is made
    with OutputStore(directory) as store:
        items, pending, skipped = prepare(items, store, redo)
        summary = Summary(total=len(items), skipped=skipped, kept=len(store.others(items)))
        bar = _progress(len(items), skipped, progress, progress_file)

        def sink(item, key, result, worker):
            _sink(store, summary, bar, item, key, result, worker)

        try:
            if pending and workers == 0:
                _run_here(pending, WorkerConfig(backend, devices[0], threads), sink)
            elif pending:
                configs = [WorkerConfig(backend, devices[k % len(devices)], threads) for k in range(workers)]
                _run_processes(pending, configs, recycle, sink)
        finally:
            finish(store, summary, bar, items, pending, start)
    return summary


def finish(store, summary, bar, items, pending, start):
    """The end of every run, however it ends: the items that got no record are named
    unrendered, and the manifest is written."""
    bar.close()
    summary.unrendered = [item.name for item, _, _ in pending if item.name not in store.entries]
    summary.manifest = store.write_manifest(items, len(summary.unrendered))
    summary.seconds = time.perf_counter() - start


def _run_here(pending, config: WorkerConfig, sink):
    worker = RenderWorker(config)
    try:
        info, holder = worker.describe(), SceneHolder()
        for item, key, digest in pending:
            sink(item, key, worker.render(holder.task(item, digest)), info)
    finally:
        worker.release()


class _Slot(SceneHolder):
    """One worker process at a time, for one config: starting, idle, or rendering `item`."""

    def __init__(self, config: WorkerConfig, recycle: int, context):
        self.config, self.recycle, self.context = config, recycle, context
        self.process: BaseProcess | None = None
        # our end of the worker's pipe: tasks (None: exit) go out, (kind, payload) comes back
        self.connection: mp_connection.Connection[Task | None, tuple[str, Any]] | None = None
        self.info: dict | None = None  # the worker's describe(), once it is ready
        self.item: tuple[Item, str] | None = None  # (item, key) being rendered
        self.sent = 0

    def running(self) -> tuple[BaseProcess, mp_connection.Connection[Task | None, tuple[str, Any]]]:
        """The process and our end of its pipe, which a started slot has until stop()."""
        if self.process is None or self.connection is None:
            raise RuntimeError("a batch worker slot was used while no process was running (a dispatch bug)")
        return self.process, self.connection

    def take(self) -> tuple[Item, str]:
        """The (item, key) the worker was rendering, which it is done with now."""
        if self.item is None:
            raise RuntimeError("a batch worker answered while it was given nothing to render (a dispatch bug)")
        taken, self.item = self.item, None
        return taken

    def start(self):
        ours, theirs = self.context.Pipe()
        process = self.context.Process(
            target=process_main, args=(theirs, self.config, self.recycle), daemon=True, name="shaderlab-batch-worker"
        )
        try:
            with _interrupts_ignored():
                process.start()
        except BaseException:  # not started: the slot stays empty, so stop() has nothing to join
            ours.close()
            raise
        finally:
            theirs.close()
        self.process, self.connection = process, ours
        self.info, self.item, self.sent, self.scene_key = None, None, 0, None

    def send(self, item: Item, key: str, digest: str):
        _, connection = self.running()
        self.item = (item, key)
        self.sent += 1
        connection.send(self.task(item, digest))

    def stop(self, graceful: bool = True):
        """End the process: asked to (None) when it is ready and idle, else killed."""
        if self.process is None:
            return
        process, connection = self.running()
        if graceful and process.is_alive() and self.item is None and self.info is not None:
            try:
                connection.send(None)
            except OSError:
                pass
            process.join(5.0)
        if process.is_alive():
            process.kill()
        process.join()
        connection.close()
        self.process = self.connection = None

    def died(self) -> str:
        process, _ = self.running()
        process.join()
        code = process.exitcode
        how = f"was killed by signal {-code}" if code is not None and code < 0 else f"exited with status {code}"
        return f"the worker process (pid {process.pid}) {how} while rendering it"


@contextlib.contextmanager
def _interrupts_ignored():
    """SIGINT ignored while a worker starts: the spawned interpreter inherits it ignored
    (kept across exec, and Python then installs no KeyboardInterrupt handler), so a Ctrl-C at
    the terminal, which reaches the whole process group, is this process's alone to handle
    (it stops the workers) and no worker prints a traceback, even while it is importing."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: the signal disposition is not ours to change
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _run_processes(pending, configs, recycle: int, sink):
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    queue = list(reversed(pending))  # pop() takes the next item in job order
    slots = [_Slot(config, recycle, context) for config in configs[: max(1, min(len(configs), len(pending)))]]
    for slot in slots:
        slot.start()
    try:
        while queue or any(s.item for s in slots):
            for slot in slots:  # give every idle, ready worker its next item
                if slot.info is not None and slot.item is None and queue:
                    slot.send(*queue.pop())
            live = [s for s in slots if s.process is not None]
            if not live:
                break
            waitables: dict[_Waitable, tuple[_Slot, BaseProcess, mp_connection.Connection]] = {}
            for s in live:
                process, connection = s.running()
                waitables[connection] = waitables[process.sentinel] = (s, process, connection)
            # wait() returns those of the objects it was given that are ready (typeshed: any waitable)
            for ready in cast(list[_Waitable], mp_connection.wait(list(waitables))):
                slot, process, connection = waitables[ready]
                if slot.process is not process:  # stopped (and maybe restarted) earlier in this round
                    continue
                if ready is connection or connection.poll():
                    try:
                        kind, payload = connection.recv()
                    except (EOFError, OSError):
                        kind, payload = "died", None
                else:
                    kind, payload = "died", None
                if kind == "ready":
                    slot.info = payload
                elif kind == "failed":
                    raise WorkerStartError(f"a worker could not start: {payload}")
                elif kind == "result":
                    item, key = slot.take()
                    sink(item, key, payload, slot.info)
                    if slot.sent >= recycle:  # it exits by itself: a fresh one takes over
                        slot.stop()
                        if queue:
                            slot.start()
                else:  # the process ended without a word
                    if slot.item is None and slot.info is None:
                        raise WorkerStartError(
                            f"a worker process exited with status {process.exitcode} before its GL context "
                            f"was made (its error is above); workers are started with spawn, which imports the "
                            f"main module again: a script must start the run under "
                            f'`if __name__ == "__main__":`, and code from stdin needs workers=0'
                        )
                    if slot.item is not None:
                        item, key = slot.take()
                        sink(item, key, Result(item.name, error=slot.died()), slot.info or {})
                    slot.stop(graceful=False)
                    if queue:
                        slot.start()
    finally:
        for slot in slots:
            slot.stop()
