"""The native backend (moderngl's platform default: GLX here, under the session's virtual X
server) beside EGL and OSMesa: the same frames and probes as the session's renderer, the
same bytes from `shaderlab demo`, the default order EGL, native, OSMesa, and a fast, clear
refusal wherever there is no X server to talk to. The parity suite over GLX runs in
tests/test_drivers.py (llvmpipe-glx, softpipe-glx)."""

from __future__ import annotations

import dataclasses
import os
import socket

import numpy as np
import pytest

from shaderlab import gl
from shaderlab.cli.main import main
from shaderlab.data import BUNNY
from shaderlab.gl import context as glcontext
from shaderlab.gl.probes import PROBES
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

from . import xvfb


def test_native_draws_what_the_session_renderer_draws(renderer, x_display, monkeypatch):
    """Same Mesa driver (llvmpipe, or softpipe under GALLIUM_DRIVER) through GLX: the same
    probe outcomes and bit-identical ids, depth and colour."""
    monkeypatch.setenv("DISPLAY", x_display)
    bunny = Mesh.load(BUNNY, material=Material(color=(0.8, 0.6, 0.4)))
    scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds))
    options = RenderOptions(width=96, height=80, shading="phong", profile=renderer.profile)
    with gl.Renderer(backend="native") as native:
        assert native.info.backend == "native" and native.info.failures == ()
        assert native.info.renderer == renderer.info.renderer and native.info.gl_version == renderer.info.gl_version
        for r in (native, renderer):  # the deferred ones too (ray tracing, in a child on each backend)
            for probe in PROBES.values():
                if probe.deferred:
                    r.unavailable(probe.feature)
        assert [(p.name, p.outcome) for p in native.probes] == [(p.name, p.outcome) for p in renderer.probes]
        assert native.profile.name == renderer.profile.name
        frame = native.render(scene, options)
    ours = renderer.render(scene, options)
    assert (frame.triangle_id >= 0).sum() > 1000
    assert np.array_equal(frame.triangle_id, ours.triangle_id)
    assert np.array_equal(frame.depth, ours.depth) and np.array_equal(frame.color, ours.color)


def test_demo_over_native_writes_the_same_bytes_as_over_egl(tmp_path, x_display, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", x_display)
    for backend in ("egl", "native"):
        assert main(["demo", "-o", str(tmp_path / f"{backend}.png"), "--size", "160x120", "--gl-backend", backend]) == 0
    assert (tmp_path / "native.png").read_bytes() == (tmp_path / "egl.png").read_bytes()
    assert "160x120 phong" in capsys.readouterr().out


def test_a_gl_backend_given_as_the_side_is_refused_with_the_option_that_takes_it(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "-o", str(tmp_path / "x.png"), "--backend", "native"])
    assert exit_.value.code == 2 and not (tmp_path / "x.png").exists()
    assert "--gl-backend native" in capsys.readouterr().err


def _free_display_number() -> int:
    """A local display number no X server holds (no socket, no lock file)."""
    for number in range(400, 500):
        if not (os.path.exists(f"/tmp/.X11-unix/X{number}") or os.path.exists(f"/tmp/.X{number}-lock")):
            return number
    pytest.skip("no free X display number between 400 and 500")


def _closed_tcp_display() -> str:
    """host:N whose port 6000 + N nothing listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"127.0.0.1:{port - 6000}"


@pytest.mark.parametrize(
    "display, message",
    [
        ("", r"GLX needs an X server and \$DISPLAY is not set"),
        ("free", r"no X server answers at \$DISPLAY=':\d+' \(nothing listens on /tmp/.X11-unix/X\d+\)"),
        ("closed-tcp", r"the X server of \$DISPLAY='127.0.0.1:\d+' does not answer on port \d+ within 3 s"),
        ("127.0.0.1:x", r"\$DISPLAY='127.0.0.1:x' is not \[host\]:display\[\.screen\]"),
    ],
)
def test_native_without_an_x_server_fails_clearly(display, message, monkeypatch):
    if display == "free":
        display = f":{_free_display_number()}"
    elif display == "closed-tcp":
        display = _closed_tcp_display()
    if display:
        monkeypatch.setenv("DISPLAY", display)
    else:
        monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(gl.ContextError, match="native: OSError: " + message) as e:
        glcontext.create_context("native")
    assert "fix: " in str(e.value) and "xvfb" in str(e.value).lower()


def test_native_on_an_x_server_without_glx_fails_clearly(monkeypatch):
    if not xvfb.installed():
        pytest.skip(xvfb.NOT_INSTALLED)
    with xvfb.virtual_display("-extension", "GLX") as display:
        monkeypatch.setenv("DISPLAY", display)
        with pytest.raises(gl.ContextError, match=r"native: OSError: GLX: \(standalone\) glXChooseFBConfig failed"):
            glcontext.create_context("native")


def test_native_takes_no_device_index(x_display, monkeypatch):
    monkeypatch.setenv("DISPLAY", x_display)
    with pytest.raises(gl.ContextError, match="native: ValueError: the native backend .GLX. .* no device index"):
        glcontext.create_context("native", device=0)


def _failing(name: str, error: str):
    def create(device):
        raise OSError(error)

    return dataclasses.replace(glcontext.BACKENDS[name], create=create)


def test_default_order_is_egl_then_native_then_osmesa(x_display, monkeypatch):
    assert list(glcontext.BACKENDS) == ["egl", "native", "osmesa"]
    monkeypatch.setenv("DISPLAY", x_display)
    with glcontext.BACKENDS.replaced(_failing("egl", "libEGL.so.1: cannot open shared object file")):
        ctx, info = glcontext.create_context()
        ctx.release()
    assert info.backend == "native"
    assert info.failures == ("egl: OSError: libEGL.so.1: cannot open shared object file",)
    monkeypatch.delenv("DISPLAY")
    with glcontext.BACKENDS.replaced(_failing("egl", "no EGL")):
        ctx, info = glcontext.create_context()
        ctx.release()
    assert info.backend == "osmesa" and [f.split(":")[0] for f in info.failures] == ["egl", "native"]
    assert "DISPLAY is not set" in info.failures[1]


def test_no_backend_error_names_all_three_in_order(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with (
        glcontext.BACKENDS.replaced(_failing("egl", "no EGL")),
        glcontext.BACKENDS.replaced(_failing("osmesa", "no OSMesa")),
        pytest.raises(gl.ContextError) as e,
    ):
        gl.Renderer()
    lines = str(e.value).splitlines()
    tried = [line.strip() for line in lines if line.startswith("  ") and not line.startswith("    ")]
    assert tried == ["egl: OSError: no EGL", tried[1], "osmesa: OSError: no OSMesa"]
    assert tried[1].startswith("native: OSError: GLX needs an X server")
    assert sum(line.startswith("    fix: ") for line in lines) == 3


def test_doctor_lists_every_backend_with_the_reason_for_each_failure(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out.splitlines()
    start = out.index("backends, in the default order:")
    rows = out[start + 1 : start + 5]
    assert rows[0].startswith("  egl     works: ") and rows[3].startswith("  osmesa  works: ")
    assert rows[1].startswith("  native  failed: OSError: GLX needs an X server and $DISPLAY is not set")
    assert rows[2].startswith("          fix: ") and "xvfb" in rows[2]
    assert "backend:          egl" in out  # the default order's first that works
    assert any(line.startswith("patches tessellated on: ") for line in out)


def test_doctor_for_native_under_the_virtual_x_server(x_display, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", x_display)
    assert main(["doctor", "--gl-backend", "native"]) == 0
    out = capsys.readouterr().out
    assert "  native  works: " in out and "backend:          native" in out and "probes:" in out


def test_native_context_is_returned_not_current(x_display, monkeypatch):
    """As EGL's and OSMesa's: so that any backend's context can be entered after it, in any
    thread. glcontext's own __exit__ cannot release a context never entered (_release_native)."""
    import ctypes
    import ctypes.util

    libgl = ctypes.CDLL(ctypes.util.find_library("GL") or "libGL.so.1")
    libgl.glXGetCurrentContext.restype = ctypes.c_void_p
    monkeypatch.setenv("DISPLAY", x_display)
    ctx, _ = glcontext.create_context("native")
    try:
        assert libgl.glXGetCurrentContext() is None
        with ctx:
            assert libgl.glXGetCurrentContext() is not None
        assert libgl.glXGetCurrentContext() is None
    finally:
        ctx.release()
