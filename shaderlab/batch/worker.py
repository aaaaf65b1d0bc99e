"""The rendering end of a batch: one GL context, made in the process that renders with it.

A RenderWorker is what a local worker process (run.py) and a Dask actor (cluster.py) hold:
it sets llvmpipe's thread count, then makes its Renderer (the context, on the EGL device it
was given), keeps the last scene it was sent, renders tasks and encodes their files. The
bytes go back to the process that started the job, which alone writes the output
directory: workers need no shared file system and never race each other on a file.

EGL devices: `device` is an index into the list eglQueryDevicesEXT returns (glcontext, under
moderngl, opens devices[index] on the EGL device platform). That order is the EGL vendor
library's: on NVIDIA's it lists every GPU whatever CUDA_VISIBLE_DEVICES says, and it need
not follow CUDA's order (CUDA's own depends on CUDA_DEVICE_ORDER, fastest first by
default); Mesa lists its DRM devices and its software device. egl_devices() shows each
device with the CUDA ordinal NVIDIA's EGL_NV_device_cuda reports for it, and
egl_index_for_cuda(ordinal) finds the EGL index of a CUDA device.
"""

from __future__ import annotations

import os
import time
import traceback
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the scene model is imported where it is used: a worker process starts light
    from shaderlab.scene import Camera, RenderOptions, Scene


@dataclass(frozen=True)
class WorkerConfig:
    """How a worker makes its context: the GL backend (None: the first that works), the
    EGL device index (None: the backend's default), llvmpipe's thread count (None: leave
    LP_NUM_THREADS as the environment has it)."""

    backend: str | None = None
    device: int | None = None
    threads: int | None = None


@dataclass(frozen=True)
class Task:
    """One item as a worker receives it. `scene` is None when the worker already holds the
    scene `scene_key` (the last one it was sent), so a turntable's mesh travels once."""

    name: str
    scene_key: str
    scene: Scene | None
    camera: Camera | None
    options: RenderOptions
    outputs: tuple[str, ...]
    formats: tuple[str, ...]


@dataclass
class Result:
    """What a worker sends back: the files' bytes by name, or the error."""

    name: str
    files: dict = field(default_factory=dict)
    error: str | None = None
    seconds: float = 0.0


class SceneMissing(RuntimeError):
    """A task without its scene for a worker that does not hold it (a dispatch bug)."""


class RenderWorker:
    """One GL context and the last scene it was sent (see the module docstring)."""

    def __init__(self, config: WorkerConfig = WorkerConfig()):
        if config.threads is not None:
            # llvmpipe reads it once, when the process's first context is made (lp_screen)
            os.environ["LP_NUM_THREADS"] = str(int(config.threads))
        from shaderlab.gl.render import Renderer

        threads_before = _thread_count()
        self.config = config
        self.renderer = Renderer(backend=config.backend, device=config.device)
        self.context_threads = _thread_count() - threads_before  # the driver's own threads
        self.scene_key: str | None = None
        self.scene: Scene | None = None

    def describe(self) -> dict:
        """Who rendered: the driver, backend, device and profile (the output manifest keeps them)."""
        info = self.renderer.info
        return {
            "driver": info.renderer,
            "gl_version": info.version,
            "backend": info.backend,
            "device": info.device,
            "profile": self.renderer.profile.name,
            "lp_num_threads": os.environ.get("LP_NUM_THREADS"),
            "context_threads": self.context_threads,
            "pid": os.getpid(),
        }

    def render(self, task: Task) -> Result:
        from shaderlab.io.outputs import encode
        from shaderlab.scene import Scene

        start = time.perf_counter()
        if task.scene is not None:
            if self.scene is not None:  # done with it: its meshes may live on in the caller (workers=0)
                kept = {id(m) for m in task.scene.meshes}
                self.renderer.forget([m for m in self.scene.meshes if id(m) not in kept])
            self.scene_key, self.scene = task.scene_key, task.scene
        held = self.scene
        if held is None or task.scene_key != self.scene_key:
            raise SceneMissing(f"{task.name}: sent without its scene, which this worker does not hold")
        try:
            scene = held if task.camera is None else Scene(meshes=held.meshes, lights=held.lights, camera=task.camera)
            options = task.options.with_(profile=self.renderer.profile)
            frame = self.renderer.render(scene, _request(options, task.outputs))
            files = encode(frame, task.name, task.outputs, task.formats)
        except Exception as exc:  # reported as this item's failure; the worker goes on
            return Result(task.name, error=_describe_error(exc), seconds=time.perf_counter() - start)
        return Result(task.name, files=files, seconds=time.perf_counter() - start)

    def release(self):
        self.renderer.release()


def _request(options, outputs):
    """The options with exactly `outputs` asked for: the rest cost nothing (RenderOptions.outputs)."""
    return options.with_(outputs=tuple(outputs))


def _describe_error(exc: BaseException) -> str:
    message = str(exc).strip() or type(exc).__name__
    if isinstance(exc, (ValueError, OSError, MemoryError)) or type(exc).__name__ in ("ShaderError", "ProbeError"):
        return f"{type(exc).__name__}: {message}"
    return f"{type(exc).__name__}: {message}\n" + "".join(traceback.format_exception(exc)[-3:])


def _thread_count() -> int:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 0


def process_main(connection, config: WorkerConfig, recycle: int):
    """A local worker process (started with spawn): make the context here, say who we are,
    then render what arrives until `recycle` items are done or None arrives. Ctrl-C is the
    parent's to handle (it stops its workers): ignored here. When the parent is gone (its
    end of the pipe closed: EOF, a broken pipe, a reset connection), the worker just exits."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        try:
            worker = RenderWorker(config)
        except BaseException as exc:
            connection.send(("failed", _describe_error(exc)))
            return
        connection.send(("ready", worker.describe()))
        done = 0
        while done < recycle:
            task = connection.recv()
            if task is None:
                break
            connection.send(("result", worker.render(task)))
            done += 1
    except (EOFError, OSError):  # the parent is gone (killed): nobody wants the rest
        return
    worker.release()
