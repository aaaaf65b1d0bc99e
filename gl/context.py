"""The only place a GL context is made: headless EGL (with a device choice), the platform's
native context (GLX on Linux, WGL on Windows, CGL on macOS, through moderngl's default), or
OSMesa.

    ctx, info = create_context(backend="egl" | "native" | "osmesa" | None, device=None)

`None` tries them in that order (BACKENDS' registration order) and records in
info.failures why each one before the winner failed. When nothing works, ContextError
names every backend tried, why it failed and what to install.
"""

from __future__ import annotations

import ctypes
import os
import platform
from collections.abc import Callable
from dataclasses import dataclass

import moderngl

from shaderlab.conventions import DEPTH_BITS
from shaderlab.registry import Registry

GL_VERSION_REQUIRED = 330


def _exit(ctx: moderngl.Context):
    ctx.__exit__(None, None, None)  # EGL's and OSMesa's exit release the context


@dataclass(frozen=True)
class Backend:
    """A way to make a GL context: create(device) -> moderngl.Context (current), what to
    install when it fails, and release(ctx), which leaves the new context not current."""

    name: str
    create: Callable
    install_hint: str
    devices: bool = False  # takes a device index
    release: Callable = _exit


BACKENDS: Registry[Backend] = Registry("GL backend")

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe", "software")


class ContextError(RuntimeError):
    """No usable OpenGL driver; the message lists each backend tried and how to fix it."""


class ForkedContextError(ContextError):
    """A GL call in a process forked from one that had made a GL context."""


_made_in: int | None = None
"""The process that made this process's first GL context (os.getpid() then). A child made
by os.fork() inherits it and so knows that its parent's driver state came along: the
driver's threads did not (fork copies only the forking thread), its locks may be held for
ever, and a render there, even in a fresh context, hangs inside the driver (Mesa llvmpipe,
measured: multiprocessing's default start method on Linux did exactly this)."""


def check_process(made_in: int | None = None) -> None:
    """Raise ForkedContextError at once when this process was forked after `made_in` (by
    default, the process that made the first GL context here) had made a context, instead
    of calling into a driver that would hang."""
    owner = _made_in if made_in is None else made_in
    if owner is not None and owner != os.getpid():
        raise ForkedContextError(
            f"this process (pid {os.getpid()}) was forked from pid {owner} after that process had made a GL "
            f"context: the driver's threads and locks do not survive a fork, and a render here would hang. "
            f"Start worker processes with the spawn start method: multiprocessing.get_context('spawn') "
            f"(or multiprocessing.set_start_method('spawn'), or concurrent.futures.ProcessPoolExecutor("
            f"mp_context=multiprocessing.get_context('spawn'))), or fork before the first context is made"
        )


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
    gl_version: int = 0  # e.g. 450 for OpenGL 4.5
    failures: tuple = ()  # "name: why" for each backend tried before this one, in order

    @property
    def software(self) -> bool:
        return any(s in self.renderer.lower() for s in SOFTWARE_RENDERERS)

    def describe(self) -> str:
        kind = "a software renderer (runs on the CPU)" if self.software else "a hardware driver"
        device = "" if self.device is None else f" (device {self.device})"
        return "\n".join(
            [
                f"backend:          {self.backend}{device}",
                f"vendor:           {self.vendor}",
                f"renderer:         {self.renderer}: {kind}",
                f"GL version:       {self.version}",
                f"subpixel bits:    {self.subpixel_bits}",
                f"max texture size: {self.max_texture_size}",
                f"max samples:      {self.max_samples}",
            ]
        )


# --- OSMesa through moderngl's loader interface -------------------------------------------------

OSMESA_RGBA = 0x1908  # GL_RGBA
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
        from ctypes.util import find_library  # here, not at the top: it imports subprocess and tempfile

        name = find_library("OSMesa")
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
        attribs = [
            OSMESA_FORMAT,
            OSMESA_RGBA,
            OSMESA_DEPTH_BITS,
            DEPTH_BITS,
            OSMESA_STENCIL_BITS,
            8,
            OSMESA_PROFILE,
            OSMESA_CORE_PROFILE,
            OSMESA_CONTEXT_MAJOR_VERSION,
            3,
            OSMESA_CONTEXT_MINOR_VERSION,
            3,
            0,
        ]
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
        self.lib.OSMesaMakeCurrent(None, None, GL_UNSIGNED_BYTE, 0, 0)  # release, as EGL's exit does

    def release(self):
        if self.handle:
            self.lib.OSMesaDestroyContext(self.handle)
            self.handle = None


def native_api() -> str:
    """The window-system API of moderngl's platform default (glcontext.default_backend):
    WGL on Windows, CGL on macOS, GLX (through Xlib) everywhere else."""
    system = platform.system().lower()
    return "WGL" if system.startswith("windows") else "CGL" if system.startswith("darwin") else "GLX"


NATIVE_VERSIONS = (460, 450, 440, 430, 420, 410, 400)
"""Versions (× 100) asked for, highest first, when a native context gives exactly the 3.3
that was asked: a driver may return just the version requested (GLX and WGL pass it to
glXCreateContextAttribsARB / wglCreateContextAttribsARB). Mesa's GLX returns its highest
core version for a 3.3 request (4.5 on llvmpipe), CGL ignores the request (glcontext asks for
its GL4_Core profile: 4.1 on macOS). What the context then offers is for the probes to judge."""

DISPLAY_TIMEOUT_S = 3.0
"""How long the native backend waits for a remote X server's TCP port before giving up
(XOpenDisplay itself would wait for the system's connect timeout, minutes)."""


def _check_display():
    """GLX needs an X server, and glcontext falls back to :0.0 whenever XOpenDisplay fails
    on $DISPLAY, which may be another session's server. So: refuse when $DISPLAY is unset
    or names no server (its local socket, /tmp/.X11-unix/XN or the abstract one, refuses; a
    remote host's port 6000 + N does not answer within DISPLAY_TIMEOUT_S, where XOpenDisplay
    would wait minutes). A server without GLX fails fast in glXChooseFBConfig itself."""
    import socket  # only the native backend asks

    display = os.environ.get("DISPLAY", "")
    if not display:
        raise OSError(
            "GLX needs an X server and $DISPLAY is not set (a desktop session sets it; on a machine "
            "without a screen use egl or osmesa, or run under a virtual X server: xvfb-run)"
        )
    host, _, number = display.rpartition(":")
    if host.startswith("/"):  # a socket path (XQuartz's launchd display): Xlib's own business
        return
    try:
        number = int(number.split(".")[0])
    except ValueError:
        raise OSError(f"$DISPLAY={display!r} is not [host]:display[.screen]") from None
    if host in ("", "unix"):
        path = f"/tmp/.X11-unix/X{number}"
        for address in ("\0" + path, path):  # the abstract socket, then the file
            try:
                with socket.socket(socket.AF_UNIX) as s:
                    s.settimeout(DISPLAY_TIMEOUT_S)
                    s.connect(address)
                return
            except OSError:
                continue
        raise OSError(f"no X server answers at $DISPLAY={display!r} (nothing listens on {path})")
    try:
        socket.create_connection((host, 6000 + number), timeout=DISPLAY_TIMEOUT_S).close()
    except OSError as exc:
        raise OSError(
            f"the X server of $DISPLAY={display!r} does not answer on port {6000 + number} "
            f"within {DISPLAY_TIMEOUT_S:g} s ({exc})"
        ) from None


def _create_native(device: int | None) -> moderngl.Context:
    if device is not None:
        raise ValueError(
            f"the native backend ({native_api()}) takes the window system's GPU and has no device "
            f"index; pass device=None, or use egl to choose a device"
        )
    api = native_api()
    if api == "GLX":
        _check_display()
    try:
        ctx = moderngl.create_context(standalone=True, require=GL_VERSION_REQUIRED)
    except Exception as exc:  # glcontext raises a bare Exception naming the call that failed
        raise OSError(f"{api}: {str(exc).strip() or type(exc).__name__}") from None
    if ctx.version_code == GL_VERSION_REQUIRED:  # the driver may have more than it was asked for
        for version in NATIVE_VERSIONS:
            try:
                higher = moderngl.create_context(standalone=True, require=version)
            except Exception:  # not offered: try the next lower one
                continue
            ctx.release()
            return higher
    return ctx


def _release_native(ctx: moderngl.Context):
    """Make no context current in this thread, through the window system's own call.
    glcontext's GLX, WGL and CGL contexts restore on __exit__ whatever was current at their
    __enter__, so an exit without an enter (what EGL and OSMesa get) reads fields that were
    never set: on GLX a segfault, measured. Once released, every `with ctx:` saves "none
    current" and restores it, so EGL and OSMesa contexts can be entered after it, and another
    thread can enter it (WGL forbids a context current in two threads). The WGL and CGL calls
    are the documented ones (wglMakeCurrent(NULL, NULL), CGLSetCurrentContext(NULL)); only
    the GLX one runs on this project's CI."""
    api = native_api()
    if api == "WGL":
        ctypes.WinDLL("opengl32")  # type: ignore[attr-defined]  # Windows only.wglMakeCurrent(None, None)
    elif api == "CGL":
        ctypes.CDLL("/System/Library/Frameworks/OpenGL.framework/OpenGL").CGLSetCurrentContext(None)
    else:
        from ctypes.util import find_library

        libgl = ctypes.CDLL(find_library("GL") or "libGL.so.1")
        libgl.glXGetCurrentDisplay.restype = ctypes.c_void_p
        libgl.glXMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_void_p]
        display = libgl.glXGetCurrentDisplay()
        if display:
            libgl.glXMakeCurrent(display, 0, None)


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


BACKENDS.register(
    Backend(
        "egl",
        _create_egl,
        devices=True,
        install_hint="install Mesa's EGL driver (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri), "
        "or on an NVIDIA machine the driver's EGL library (libEGL_nvidia)",
    )
)
NATIVE_INSTALL_HINTS = {
    "GLX": "an X server (a desktop session; without a screen, Xvfb: apt-get install xvfb, then xvfb-run) with "
    "Mesa's GLX driver (Debian/Ubuntu: apt-get install libgl1 libglx-mesa0 libgl1-mesa-dri) or the GPU "
    "vendor's",
    "WGL": "the GPU vendor's OpenGL driver (moderngl's WGL context comes from opengl32.dll; $GLCONTEXT_WIN_LIBGL "
    "names another opengl32.dll, such as a Mesa build with llvmpipe)",
    "CGL": "nothing to install (CGL is part of macOS; its core profile stops at OpenGL 4.1)",
}

BACKENDS.register(
    Backend("native", _create_native, release=_release_native, install_hint=NATIVE_INSTALL_HINTS[native_api()])
)
BACKENDS.register(
    Backend(
        "osmesa",
        _create_osmesa,
        install_hint="install OSMesa (Debian/Ubuntu: apt-get install libosmesa6; Fedora: mesa-libOSMesa)",
    )
)


def gl_function(ctx: moderngl.Context, name: str, argtypes, restype=None):
    """A GL entry point that moderngl does not wrap (e.g. glTexParameteri for
    GL_MIRRORED_REPEAT), looked up through the loader the context was made with
    (eglGetProcAddress, glXGetProcAddress, wglGetProcAddress, CGL's dlsym, or OSMesa's);
    call it only while the context is current."""
    loader = getattr(ctx.mglo, "_context", None)  # moderngl keeps the loader there (5.8 to 5.13)
    if loader is None:
        raise ContextError(f"cannot look up {name}: this moderngl keeps no loader on its context")
    address = loader.load_opengl_function(name)
    if not address:
        raise ContextError(f"the GL driver has no {name}")
    return ctypes.CFUNCTYPE(restype, *argtypes)(address)


def describe(ctx: moderngl.Context, backend: str, device: int | None, failures: tuple = ()) -> ContextInfo:
    info = ctx.info
    return ContextInfo(
        backend=backend,
        device=device,
        vendor=str(info.get("GL_VENDOR", "?")),
        renderer=str(info.get("GL_RENDERER", "?")),
        version=str(info.get("GL_VERSION", "?")),
        subpixel_bits=int(info.get("GL_SUBPIXEL_BITS", 0)),
        max_texture_size=int(info.get("GL_MAX_TEXTURE_SIZE", 0)),
        max_samples=int(info.get("GL_MAX_SAMPLES", 0)),
        gl_version=int(ctx.version_code),
        failures=failures,
    )


def create_context(backend: str | None = None, device: int | None = None):
    """A new context and its ContextInfo. backend: "egl", "native", "osmesa", or None for
    the first that works (info.failures says why the ones before it did not); device: the
    EGL device index (None: the default one).

    The context is returned not current: use it inside `with ctx:` (not nested), so that
    EGL, native and OSMesa contexts can live side by side in one process."""
    global _made_in
    if backend is not None and backend not in BACKENDS:
        raise ValueError(
            f"unknown GL backend {backend!r}; choose one of {', '.join(BACKENDS)} (or None for the first that works)"
        )
    check_process()
    if backend:
        tried = [BACKENDS[backend]]
    else:  # in registration order; only backends with devices can honour a device index
        tried = [b for b in BACKENDS.values() if b.devices or device is None]
    failures = []
    for candidate in tried:
        try:
            ctx = candidate.create(device)
        except Exception as exc:  # each backend fails in its own way; all are reported below
            failures.append((candidate, _reason(exc)))
            continue
        info = describe(ctx, candidate.name, device, failures=tuple(f"{b.name}: {reason}" for b, reason in failures))
        candidate.release(ctx)
        if _made_in is None:
            _made_in = os.getpid()
        return ctx, info
    raise ContextError(
        "no usable OpenGL driver; tried:\n"
        + "\n".join(f"  {b.name}: {reason}\n    fix: {b.install_hint}" for b, reason in failures)
        + "\nThe reference renderer (reference.render, --backend reference) needs no GL at all."
    )


def _reason(exc: Exception) -> str:
    return f"{type(exc).__name__}: {str(exc).strip() or 'failed'}"


def survey(device: int | None = None) -> list:
    """Every backend in the default order, each tried on its own: (Backend, ContextInfo or
    None, why it failed or ""). For `shaderlab doctor`; each context is released at once."""
    rows: list[tuple[Backend, ContextInfo | None, str]] = []
    for candidate in BACKENDS.values():
        if device is not None and not candidate.devices:
            rows.append((candidate, None, f"takes no device index (--device {device})"))
            continue
        try:
            ctx = candidate.create(device)
        except Exception as exc:  # reported, like create_context's failures
            rows.append((candidate, None, _reason(exc)))
            continue
        info = describe(ctx, candidate.name, device)
        candidate.release(ctx)
        ctx.release()
        rows.append((candidate, info, ""))
    return rows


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
    from ctypes.util import find_library

    egl = ctypes.CDLL(find_library("EGL") or "libEGL.so.1")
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
