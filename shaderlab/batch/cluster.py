"""The same job on a Dask cluster: one actor per worker, each holding one GL context.

    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        summary = batch.run_dask(items, "out", client)

Dask places the actors (one on each worker process: a RenderActor is a worker.RenderWorker,
so its context is made on that worker, in the actor's thread, after LP_NUM_THREADS), moves
the tasks and their results, and reports a lost worker. This module only hands each actor
the next pending item when its last one comes back (one coroutine per actor on the
client's event loop, all drawing from one iterator), and writes what comes back through
the same OutputStore as a local run: the same resume rule, the same atomic files, the same
output manifest, and the same bytes.

A lost worker costs the item its actor was rendering (recorded failed, with Dask's error);
the other actors go on with the rest. When none is left, new actors are made on the
workers the cluster has then (a LocalCluster's nanny restarts a killed worker process), up
to `replacements` times; if the cluster has no worker for them, the items left are counted
`unrendered` in the summary and the manifest, never dropped without a word.

Dask's worker processes are started with its default `spawn` method
(distributed.worker.multiprocessing-method). On a machine with several GPUs, the actors on
one host are dealt `devices` in turn, by their rank among that host's workers.
"""

from __future__ import annotations

import collections
import time

from shaderlab.batch.job import check_names
from shaderlab.batch.run import OutputStore, SceneHolder, Summary, _progress, _sink, finish, prepare
from shaderlab.batch.worker import RenderWorker, Result, WorkerConfig


class RenderActor:
    """A Dask actor around one RenderWorker (one GL context)."""

    def __init__(self, config: WorkerConfig):
        self.worker = RenderWorker(config)

    def describe(self) -> dict:
        return self.worker.describe()

    def render(self, task) -> Result:
        return self.worker.render(task)

    def release(self):
        self.worker.release()


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _configs(client, backend, devices, threads) -> dict:
    """{worker address: WorkerConfig}: devices dealt per host by the worker's rank there;
    threads (default) each host's cores shared out among its workers."""
    workers = client.scheduler_info(n_workers=-1)["workers"]
    hosts = {address: info.get("host", address) for address, info in workers.items()}
    per_host = {h: sum(1 for v in hosts.values() if v == h) for h in hosts.values()}
    cores = client.run(_cores) if threads is None else {}
    ranks: dict[str, int] = {}  # host: the rank of its last worker seen
    configs: dict[str, WorkerConfig] = {}
    for address in sorted(workers):
        host = hosts[address]
        rank = ranks[host] = ranks.get(host, -1) + 1
        count = threads if threads is not None else max(1, cores.get(address, 1) // per_host[host])
        configs[address] = WorkerConfig(backend, devices[rank % len(devices)], count)
    return configs


DEFAULT_REPLACEMENTS = 3
"""How many times run_dask makes new actors after losing all of them (a driver that kills
its worker on every item must not loop for ever)."""
WORKER_WAIT = 60.0
"""Seconds run_dask waits for a worker to make an actor on (a restarted one takes a few)."""


def run_dask(
    items,
    directory,
    client,
    *,
    backend: str | None = None,
    devices=None,
    threads: int | None = None,
    progress: bool = False,
    redo: bool = False,
    progress_file=None,
    replacements: int = DEFAULT_REPLACEMENTS,
) -> Summary:
    """Render `items` into `directory` with one RenderActor on each of `client`'s workers
    (run.run's arguments, less workers and recycle: Dask owns the worker processes), making
    new actors up to `replacements` times when every actor was lost (module docstring)."""
    devices = list(devices) if devices else [None]
    start = time.perf_counter()
    items = check_names(items)  # before the directory is made
    with OutputStore(directory) as store:
        items, pending, skipped = prepare(items, store, redo)
        summary = Summary(total=len(items), skipped=skipped, kept=len(store.others(items)))
        bar = _progress(len(items), skipped, progress, progress_file)
        queue = collections.deque(pending)
        try:
            for attempt in range(replacements + 1):
                if not queue:
                    break
                actors = _actors(client, backend, devices, threads, first=attempt == 0)
                if not actors:  # no worker came back: what is left is reported unrendered
                    break
                try:
                    client.sync(_drive, actors, queue, store, summary, bar)
                finally:
                    for actor in actors:
                        try:
                            actor.release().result()
                        except Exception:  # a lost worker's actor cannot be reached; its context went with it
                            pass
                    del actors
        finally:
            finish(store, summary, bar, items, pending, start)
    return summary


def _actors(client, backend, devices, threads, first: bool) -> list:
    """One RenderActor on each of the cluster's workers; [] when, after a loss, no worker
    appears within WORKER_WAIT seconds or none can hold an actor."""
    if not first:
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except Exception:  # a TimeoutError (or the scheduler itself is gone)
            return []
    configs = _configs(client, backend, devices, threads)
    if not configs and first:
        raise RuntimeError("the Dask cluster has no workers")
    futures = [
        client.submit(RenderActor, config, actor=True, workers=[address], allow_other_workers=False, pure=False)
        for address, config in configs.items()
    ]
    if first:
        return [f.result() for f in futures]
    actors = []
    for future in futures:  # a worker listed a moment ago may be gone again
        try:
            actors.append(future.result(timeout=WORKER_WAIT))
        except Exception:
            future.cancel()
    return actors


async def _drive(actors, queue, store, summary, bar):
    """One coroutine per actor, each taking the next pending item off `queue` when its last
    returns; an actor whose worker is lost fails its item and stops."""
    import asyncio

    async def feed(actor):
        try:
            info = await actor.describe()
        except Exception:  # lost before its first item: the others (or the next round) take them
            return
        holder = SceneHolder()
        while queue:
            item, key, digest = queue.popleft()
            try:
                result = await actor.render(holder.task(item, digest))
            except Exception as exc:  # the actor's worker was lost: this item fails, the others go on
                result = Result(
                    item.name, error=f"the Dask worker was lost while rendering it: {type(exc).__name__}: {exc}"
                )
                _sink(store, summary, bar, item, key, result, info)
                return
            _sink(store, summary, bar, item, key, result, info)

    await asyncio.gather(*(feed(actor) for actor in actors))
