"""The only place a GL context is made: headless EGL (with a device choice) or OSMesa.

    ctx, info = create_context(backend="egl" | "osmesa" | None, device=None)

`None` tries EGL, then OSMesa. When nothing works, ContextError names every backend
tried, why it failed and what to install.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from dataclasses import dataclass
from typing import Callable

import moderngl

from ..reference.conventions import DEPTH_BITS
from ..reference.registry import Registry

GL_VERSION_REQUIRED = 330


@dataclass(frozen=True)
class Backend:
    """A way to make a headless GL context: create(device) -> moderngl.Context, and what
    to install when it fails."""

    name: str
    create: Callable
    install_hint: str
    devices: bool = False    # takes a device index


BACKENDS: Registry[Backend] = Registry("GL backend")

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe", "software")


class ContextError(RuntimeError):
    """No usable OpenGL driver; the message lists each backend tried and how to fix it."""


@dataclass(frozen=True)
class ContextInfo:
    backend: str
    device: int | None
    vendor: str
    renderer: str
    version: str
    subpixel_bits: int
    max_texture_size: int
    max_samples: int
    gl_version: int = 0     # e.g. 450 for OpenGL 4.5


    @property
    def software(self) -> bool:
        return any(s in self.renderer.lower() for s in SOFTWARE_RENDERERS)

    def describe(self) -> str:
        kind = "a software renderer (runs on the CPU)" if self.software else "a hardware driver"
        device = "" if self.device is None else f" (device {self.device})"
        return "\n".join([
            f"backend:          {self.backend}{device}",
            f"vendor:           {self.vendor}",
            f"renderer:         {self.renderer}: {kind}",
            f"GL version:       {self.version}",
            f"subpixel bits:    {self.subpixel_bits}",
            f"max texture size: {self.max_texture_size}",
            f"max samples:      {self.max_samples}",
        ])


# --- OSMesa through moderngl's loader interface -------------------------------------------------

OSMESA_RGBA = 0x1908            # GL_RGBA
GL_UNSIGNED_BYTE = 0x1401
OSMESA_FORMAT = 0x22
OSMESA_DEPTH_BITS = 0x30
OSMESA_STENCIL_BITS = 0x31
OSMESA_PROFILE = 0x33
OSMESA_CORE_PROFILE = 0x34
OSMESA_CONTEXT_MAJOR_VERSION = 0x36
OSMESA_CONTEXT_MINOR_VERSION = 0x37


class OSMesaLoader:
    """A core-profile OSMesa context over a 1×1 buffer (we always draw into FBOs), with
    the `load_opengl_function` / context-manager interface moderngl.init_context wants."""

    def __init__(self):
        name = ctypes.util.find_library("OSMesa")
        candidates = [name] if name else []
        candidates += ["libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"]
        errors = []
        for candidate in candidates:
            try:
                self.lib = ctypes.CDLL(candidate)
                break
            except OSError as exc:
                errors.append(str(exc))
        else:
            raise OSError("libOSMesa not found (" + "; ".join(errors) + ")")
        lib = self.lib
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        attribs = [OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, DEPTH_BITS, OSMESA_STENCIL_BITS, 8,
                   OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                   OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0]
        self.handle = lib.OSMesaCreateContextAttribs((ctypes.c_int * len(attribs))(*attribs), None)
        if not self.handle:
            raise OSError("OSMesaCreateContextAttribs failed to make an OpenGL 3.3 core context")
        self.buffer = (ctypes.c_ubyte * 4)()
        self.make_current()

    def make_current(self):
        if not self.lib.OSMesaMakeCurrent(self.handle, self.buffer, GL_UNSIGNED_BYTE, 1, 1):
            raise OSError("OSMesaMakeCurrent failed")

    def load_opengl_function(self, name: str) -> int:
        return self.lib.OSMesaGetProcAddress(name.encode()) or 0

    def __enter__(self):
        self.make_current()

    def __exit__(self, *args):
        self.lib.OSMesaMakeCurrent(None, None, GL_UNSIGNED_BYTE, 0, 0)   # release, as EGL's exit does

    def release(self):
        if self.handle:
            self.lib.OSMesaDestroyContext(self.handle)
            self.handle = None


def _create_egl(device: int | None) -> moderngl.Context:
    settings = {} if device is None else {"device_index": int(device)}
    return moderngl.create_context(standalone=True, backend="egl", require=GL_VERSION_REQUIRED, **settings)


def _create_osmesa(device: int | None) -> moderngl.Context:
    if device is not None:
        raise ValueError("OSMesa renders on the CPU and has no devices; pass device=None")
    loader = OSMesaLoader()
    moderngl.init_context(loader)
    ctx = moderngl.get_context()
    ctx._osmesa_loader = loader  # keep the context (and its buffer) alive with ctx
    if ctx.version_code < GL_VERSION_REQUIRED:
        raise OSError(f"OSMesa gave OpenGL {ctx.version_code}, shaderlab needs {GL_VERSION_REQUIRED}")
    return ctx


BACKENDS.register(Backend(
    "egl", _create_egl, devices=True,
    install_hint="install Mesa's EGL driver (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri), "
                 "or on an NVIDIA machine the driver's EGL library (libEGL_nvidia)"))
BACKENDS.register(Backend(
    "osmesa", _create_osmesa,
    install_hint="install OSMesa (Debian/Ubuntu: apt-get install libosmesa6; Fedora: mesa-libOSMesa)"))


def gl_function(ctx: moderngl.Context, name: str, argtypes, restype=None):
    """A GL entry point that moderngl does not wrap (e.g. glTexParameteri for
    GL_MIRRORED_REPEAT), looked up through the context's own backend; call it only while
    the context is current."""
    loader = getattr(ctx, "_osmesa_loader", None)
    if loader is not None:
        address = loader.load_opengl_function(name)
    else:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        address = egl.eglGetProcAddress(name.encode())
    if not address:
        raise ContextError(f"the GL driver has no {name}")
    return ctypes.CFUNCTYPE(restype, *argtypes)(address)


def describe(ctx: moderngl.Context, backend: str, device: int | None) -> ContextInfo:
    info = ctx.info
    return ContextInfo(
        backend=backend, device=device,
        vendor=str(info.get("GL_VENDOR", "?")), renderer=str(info.get("GL_RENDERER", "?")),
        version=str(info.get("GL_VERSION", "?")),
        subpixel_bits=int(info.get("GL_SUBPIXEL_BITS", 0)),
        max_texture_size=int(info.get("GL_MAX_TEXTURE_SIZE", 0)),
        max_samples=int(info.get("GL_MAX_SAMPLES", 0)),
        gl_version=int(ctx.version_code),
    )


def create_context(backend: str | None = None, device: int | None = None):
    """A new headless context and its ContextInfo. backend: "egl", "osmesa", or None
    for the first that works; device: the EGL device index (None: the default one).

    The context is returned not current: use it inside `with ctx:` (not nested), so that
    EGL and OSMesa contexts can live side by side in one process."""
    if backend is not None and backend not in BACKENDS:
        raise ValueError(f"unknown GL backend {backend!r}; choose one of {', '.join(BACKENDS)} "
                         f"(or None for the first that works)")
    if backend:
        tried = [BACKENDS[backend]]
    else:   # in registration order; only backends with devices can honour a device index
        tried = [b for b in BACKENDS.values() if b.devices or device is None]
    failures = []
    for candidate in tried:
        try:
            ctx = candidate.create(device)
        except Exception as exc:  # each backend fails in its own way; all are reported below
            failures.append(f"  {candidate.name}: {type(exc).__name__}: {str(exc).strip() or 'failed'}\n"
                            f"    fix: {candidate.install_hint}")
            continue
        name = candidate.name
        info = describe(ctx, name, device)
        ctx.__exit__(None, None, None)
        return ctx, info
    raise ContextError("no usable OpenGL driver; tried:\n" + "\n".join(failures) +
                       "\nThe reference renderer (reference.render, --backend reference) needs no GL at all.")
