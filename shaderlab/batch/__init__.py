"""Batch rendering: many scenes and views, in worker processes or on a Dask cluster.

    from shaderlab import batch
    items = batch.turntable("bunny", scene, views=500, options=RenderOptions(width=128, height=128),
                            outputs=("color", "depth", "triangle_id"))
    summary = batch.run(items, "out", workers=2)       # or batch.load_manifest("job.toml")
    summary = batch.run_dask(items, "out", client)     # the same files, from Dask actors

job.py: items, turntables, camera grids, TOML manifests; outputs.py: what can be asked for
and how it is saved; run.py: the output directory (resume, atomic files, the output
manifest) and local workers; worker.py: the GL context in the rendering process, EGL
devices; cluster.py: Dask actors. `shaderlab batch MANIFEST -o DIR` is cli.py.
"""

from shaderlab.batch.job import (
    Item,
    ManifestError,
    camera_grid,
    item_key,
    load_manifest,
    orbit_camera,
    scene_key,
    turntable,
)
from shaderlab.batch.run import OutputStore, Summary, WorkerStartError, run
from shaderlab.batch.worker import RenderWorker, WorkerConfig
from shaderlab.gl.context import EGLDevice, egl_devices, egl_index_for_cuda
from shaderlab.io.outputs import FORMATS, OUTPUTS, read_png16


def run_dask(*args, **kwargs):
    """batch.cluster.run_dask (imports distributed only when called)."""
    from shaderlab.batch.cluster import run_dask as run_on_dask

    return run_on_dask(*args, **kwargs)


__all__ = [
    "Item",
    "ManifestError",
    "camera_grid",
    "item_key",
    "load_manifest",
    "orbit_camera",
    "scene_key",
    "turntable",
    "FORMATS",
    "OUTPUTS",
    "read_png16",
    "OutputStore",
    "Summary",
    "WorkerStartError",
    "run",
    "run_dask",
    "EGLDevice",
    "RenderWorker",
    "WorkerConfig",
    "egl_devices",
    "egl_index_for_cuda",
]
