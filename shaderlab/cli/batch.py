"""`shaderlab batch MANIFEST -o DIR`: render a manifest's items, resuming what is done.

Exit status: 0 when every item is done, 1 when some failed (each is listed with its error)
or were not rendered at all (every worker lost; named), 2 for a bad manifest, flag or
directory (one line, `shaderlab: error: ...`). A directory keeps other jobs' records beside
this one's (run.py).
"""

from __future__ import annotations

import sys

from shaderlab.extras import MissingExtra, require


def _indices(text: str) -> list:
    import argparse

    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"give device indices separated by commas, e.g. 0,1; got {text!r}") from None
    if not values or min(values) < 0:
        raise argparse.ArgumentTypeError(f"device indices are integers >= 0, got {text!r}")
    return values


def add_parser(sub, full: bool = True):
    """Add `batch` to the shaderlab command's subparsers. full=False: its name and help
    only, for another command's call, which need not import the batch machinery."""
    q = sub.add_parser(
        "batch",
        help="render a batch manifest (TOML) into a directory; a rerun resumes",
        description="Render every item of a batch manifest into DIR: each item's files, written "
        "atomically, and DIR/manifest.json with their hashes, the driver and profile. "
        "A rerun skips the items already done.",
    )
    if not full:
        return
    from shaderlab.batch.run import DEFAULT_RECYCLE
    from shaderlab.gl.context import BACKENDS

    q.add_argument("manifest", help="a TOML batch manifest ([[item]], [[turntable]], [[grid]] tables)")
    q.add_argument("-o", "--output", required=True, metavar="DIR", help="the output directory")
    q.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="worker processes, one GL context each (0: render in this process; default %(default)s)",
    )
    q.add_argument(
        "--recycle",
        type=int,
        default=DEFAULT_RECYCLE,
        metavar="N",
        help="replace each worker process after N items (default %(default)s)",
    )
    q.add_argument(
        "--threads",
        type=int,
        default=None,
        metavar="N",
        help="llvmpipe threads per worker, LP_NUM_THREADS (default: the cores shared out among the workers)",
    )
    q.add_argument("--gl-backend", choices=BACKENDS.names(), default=None, help="headless GL backend")
    devices = q.add_mutually_exclusive_group()
    devices.add_argument(
        "--devices", type=_indices, default=None, metavar="I,J", help="EGL device indices, dealt to the workers in turn"
    )
    devices.add_argument(
        "--cuda-devices",
        type=_indices,
        default=None,
        metavar="I,J",
        help="the same by CUDA device ordinal (NVIDIA's EGL_NV_device_cuda maps them)",
    )
    q.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster: a scheduler address, or 'local' for a LocalCluster of --workers processes",
    )
    q.add_argument("--redo", action="store_true", help="render every item, done or not")
    q.add_argument("--no-progress", action="store_true", help="no progress bar")
    q.set_defaults(run=cmd_batch)


def cmd_batch(args) -> int:
    from shaderlab.batch.job import load_manifest
    from shaderlab.batch.run import run
    from shaderlab.gl.context import egl_index_for_cuda

    items = load_manifest(args.manifest)
    devices = args.devices
    if args.cuda_devices:
        devices = [egl_index_for_cuda(c) for c in args.cuda_devices]
    common = dict(
        backend=args.gl_backend, devices=devices, threads=args.threads, progress=not args.no_progress, redo=args.redo
    )
    if args.dask:
        summary = _run_dask(items, args, common)
    else:
        summary = run(items, args.output, workers=args.workers, recycle=args.recycle, **common)
    print(summary.line())
    if len(summary.drivers) > 1:
        print(
            f"note: these outputs come from {len(summary.drivers)} drivers ({', '.join(summary.drivers)}); "
            f"--redo renders them all on this one",
            file=sys.stderr,
        )
    for name, error in summary.failed:
        print(f"shaderlab: {name} failed: {error}", file=sys.stderr)
    if summary.unrendered:
        shown = ", ".join(summary.unrendered[:5]) + (", ..." if len(summary.unrendered) > 5 else "")
        print(
            f"shaderlab: {len(summary.unrendered)} items were NOT rendered (their workers were lost and none "
            f"could take their place): {shown}; run the same command again to render them",
            file=sys.stderr,
        )
    return 0 if summary.ok else 1


def _run_dask(items, args, common):
    try:
        distributed = require("distributed", "cluster")
    except MissingExtra as exc:
        raise ValueError(f"--dask: {exc}") from None
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    from shaderlab.batch.cluster import run_dask

    if args.dask == "local":
        if args.workers < 1:
            raise ValueError("--dask local needs --workers 1 or more")
        import dask

        with (
            dask.config.set({"distributed.worker.multiprocessing-method": "spawn"}),  # whatever a user's config says
            LocalCluster(
                n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            return run_dask(items, args.output, client, **common)
    with Client(args.dask) as client:
        return run_dask(items, args.output, client, **common)
