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

import ctypes
import ctypes.util
import os
import time
import traceback
from dataclasses import dataclass, field

EGL_EXTENSIONS = 0x3055
EGL_CUDA_DEVICE_NV = 0x323A
EGL_DRM_DEVICE_FILE_EXT = 0x3233
EGL_DRM_RENDER_NODE_FILE_EXT = 0x3377


@dataclass(frozen=True)
class EGLDevice:
    """One entry of eglQueryDevicesEXT's list: its index (what Renderer(device=...) takes),
    its extensions, its DRM node where it has one, its CUDA ordinal on NVIDIA's driver."""

    index: int
    extensions: tuple
    drm_node: str | None = None
    cuda_device: int | None = None

    @property
    def software(self) -> bool:
        return "EGL_MESA_device_software" in self.extensions


def egl_devices() -> list:
    """The EGL devices this process sees, in the order device indices count them."""
    egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]

    def entry(name, restype, *argtypes):
        address = egl.eglGetProcAddress(name)
        if not address:
            raise OSError(f"this EGL library has no {name.decode()} (EGL_EXT_device_enumeration)")
        return ctypes.CFUNCTYPE(restype, *argtypes)(address)

    query_devices = entry(
        b"eglQueryDevicesEXT",
        ctypes.c_uint,
        ctypes.c_int,
        ctypes.POINTER(ctypes.c_void_p),
        ctypes.POINTER(ctypes.c_int),
    )
    query_string = entry(b"eglQueryDeviceStringEXT", ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int)
    query_attrib = entry(
        b"eglQueryDeviceAttribEXT", ctypes.c_uint, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_ssize_t)
    )
    count = ctypes.c_int(0)
    if not query_devices(0, None, ctypes.byref(count)):
        raise OSError("eglQueryDevicesEXT failed")
    handles = (ctypes.c_void_p * max(count.value, 1))()
    query_devices(count.value, handles, ctypes.byref(count))
    devices = []
    for index in range(count.value):
        extensions = tuple((query_string(handles[index], EGL_EXTENSIONS) or b"").decode().split())
        drm = None
        for ext, name in (
            ("EGL_EXT_device_drm_render_node", EGL_DRM_RENDER_NODE_FILE_EXT),
            ("EGL_EXT_device_drm", EGL_DRM_DEVICE_FILE_EXT),
        ):
            if drm is None and ext in extensions:
                value = query_string(handles[index], name)
                drm = value.decode() if value else None
        cuda = None
        if "EGL_NV_device_cuda" in extensions:
            ordinal = ctypes.c_ssize_t(-1)
            if query_attrib(handles[index], EGL_CUDA_DEVICE_NV, ctypes.byref(ordinal)):
                cuda = int(ordinal.value)
        devices.append(EGLDevice(index, extensions, drm, cuda))
    return devices


def egl_index_for_cuda(ordinal: int, devices=None) -> int:
    """The EGL device index of CUDA device `ordinal` (as this process's CUDA counts them),
    from EGL_NV_device_cuda; a ValueError where no EGL device reports it."""
    devices = egl_devices() if devices is None else devices
    for d in devices:
        if d.cuda_device == ordinal:
            return d.index
    reported = [d.cuda_device for d in devices if d.cuda_device is not None]
    raise ValueError(
        f"no EGL device is CUDA device {ordinal}: "
        + (
            f"EGL reports CUDA devices {reported}"
            if reported
            else f"none of the {len(devices)} EGL devices has EGL_NV_device_cuda (NVIDIA's driver)"
        )
    )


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
    scene: object
    camera: object
    options: object
    outputs: tuple
    formats: tuple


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
        self.scene_key, self.scene = None, None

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
        elif task.scene_key != self.scene_key:
            raise SceneMissing(f"{task.name}: sent without its scene, which this worker does not hold")
        try:
            scene = (
                self.scene
                if task.camera is None
                else Scene(meshes=self.scene.meshes, lights=self.scene.lights, camera=task.camera)
            )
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
    then render what arrives until `recycle` items are done or None arrives."""
    try:
        worker = RenderWorker(config)
    except BaseException as exc:
        connection.send(("failed", _describe_error(exc)))
        return
    connection.send(("ready", worker.describe()))
    done = 0
    try:
        while done < recycle:
            task = connection.recv()
            if task is None:
                break
            connection.send(("result", worker.render(task)))
            done += 1
    except (EOFError, BrokenPipeError):  # the parent is gone (killed): nobody wants the rest
        return
    worker.release()
