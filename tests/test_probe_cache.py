"""The probe cache (gl/probe_cache.py): a driver is probed once, its record kept on disk
under a key of everything that decides it, trusted only when it is exactly that key's
well-formed record, and probed again on any change of the key. Most tests stand a counting
fake in for probes.run (no GL needed); the first runs the real probes cold, warm and after
a key change."""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path

import pytest

from shaderlab.gl import probe_cache, probes
from shaderlab.gl.context import ContextInfo
from shaderlab.gl.probes import PASSED, PROBES, UNAVAILABLE, Capabilities, ProbeResult

INFO = ContextInfo(
    backend="egl",
    device=None,
    vendor="Mesa",
    renderer="llvmpipe (LLVM 15.0.6, 256 bits)",
    version="4.5 (Core Profile) Mesa 22.3.6",
    subpixel_bits=8,
    max_texture_size=16384,
    max_samples=4,
    gl_version=450,
)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of the test's own, and no record remembered in the process."""
    monkeypatch.setenv(probe_cache.CACHE_DIR, str(tmp_path))
    monkeypatch.delenv(probe_cache.NO_CACHE, raising=False)
    monkeypatch.setattr(probe_cache, "_FOUND", {})
    return tmp_path / "probes"


def found_record(**changes) -> Capabilities:
    """What a driver's probes could find: msaa unavailable, one workaround on."""
    results = [
        ProbeResult(name, PROBES[name].path, UNAVAILABLE if name == "msaa" else PASSED, "1 sample")
        for name in PROBES.names()
    ]
    record = Capabilities(
        fill_rule="top-right",
        shader_linear=True,
        unavailable={"msaa": f"{PROBES['msaa'].path}: 1 sample"},
        results=results,
    )
    return dataclasses.replace(record, **changes)


class FakeRenderer:
    def __init__(self, info=INFO):
        self.info = info
        self.capabilities = Capabilities()


@pytest.fixture
def probed(monkeypatch):
    """probes.run replaced by a fake that counts its calls and finds found_record()."""
    calls = []

    def run(renderer):
        calls.append(renderer)
        renderer.capabilities = found_record()
        return renderer.capabilities

    monkeypatch.setattr(probes, "run", run)
    return calls


def forget(monkeypatch):
    """A new process: nothing remembered but the files."""
    monkeypatch.setattr(probe_cache, "_FOUND", {})


# --- The real probes: cold, warm, a key changed ------------------------------------------------


def test_a_driver_is_probed_cold_then_read_warm_and_probed_again_when_its_key_changes(renderer, cache, monkeypatch):
    from shaderlab import gl

    calls = []
    real_run = probes.run
    monkeypatch.setattr(probes, "run", lambda r: calls.append(1) or real_run(r))
    backend = renderer.info.backend

    with gl.Renderer(backend=backend) as cold:
        assert len(calls) == 1 and cold.capabilities.origin.startswith("probed now"), cold.capabilities.origin
    files = sorted(cache.glob("*.json"))
    assert len(files) == 1 and str(files[0]) in cold.capabilities.origin

    forget(monkeypatch)
    with gl.Renderer(backend=backend) as warm:
        assert len(calls) == 1, "a warm cache must not probe"
        assert warm.capabilities.origin == f"from the cache {files[0]}"
        assert warm.capabilities == cold.capabilities  # everything but the origin
        assert warm.profile == cold.profile and warm.programs.capabilities is warm.capabilities
        for r in (warm, renderer):  # the session's renderer may have run the deferred probes already
            for probe in PROBES.values():
                if probe.deferred:
                    r.unavailable(probe.feature)
        assert warm.capabilities == renderer.capabilities

    forget(monkeypatch)
    monkeypatch.setenv("MESA_SHADERLAB_TEST_KEY", "1")  # a variable steering Mesa: another driver key
    with gl.Renderer(backend=backend) as changed:
        assert len(calls) == 2, "a changed driver key must probe again"
        assert changed.capabilities.origin.startswith("probed now")
    assert len(list(cache.glob("*.json"))) == 2  # both keys warm: switching back costs nothing

    with gl.Renderer(backend=backend):  # the same process, the same key: remembered
        assert len(calls) == 2


# --- The key ----------------------------------------------------------------------------------


def test_every_part_of_the_key_changes_it(monkeypatch):
    monkeypatch.setattr(probe_cache, "driver_libraries", lambda backend: [["/usr/lib/dri/swrast_dri.so", 1, 2]])
    for name in list(os.environ):
        if probe_cache.DRIVER_ENVIRONMENT.match(name):
            monkeypatch.delenv(name)
    base = probe_cache.digest(probe_cache.key(INFO))
    assert probe_cache.digest(probe_cache.key(INFO)) == base  # deterministic
    changed = {}
    for field in ("backend", "vendor", "renderer", "version", "subpixel_bits", "max_samples", "gl_version"):
        value = getattr(INFO, field)
        other = value + 1 if isinstance(value, int) else value + " (another)"
        changed[field] = probe_cache.key(dataclasses.replace(INFO, **{field: other}))
    changed["device"] = probe_cache.key(dataclasses.replace(INFO, device=1))
    for variable, value in (
        ("GALLIUM_DRIVER", "softpipe"),
        ("LP_NATIVE_VECTOR_WIDTH", "128"),
        ("LIBGL_ALWAYS_SOFTWARE", "1"),
        ("MESA_GL_VERSION_OVERRIDE", "3.3"),
        ("GALLIVM_PERF", "no_filter_hacks"),
        ("__GLX_VENDOR_LIBRARY_NAME", "nvidia"),
    ):
        with monkeypatch.context() as m:
            m.setenv(variable, value)
            changed[variable] = probe_cache.key(INFO)
    for name, libraries in (
        ("rebuilt library", [["/usr/lib/dri/swrast_dri.so", 3, 2]]),
        ("resized library", [["/usr/lib/dri/swrast_dri.so", 1, 4]]),
        ("another library", [["/opt/mesa/dri/swrast_dri.so", 1, 2]]),
    ):
        with monkeypatch.context() as m:
            m.setattr(probe_cache, "driver_libraries", lambda backend, libraries=libraries: libraries)
            changed[name] = probe_cache.key(INFO)
    with monkeypatch.context() as m:
        m.setattr(probe_cache, "_version", lambda: "99.0")
        changed["shaderlab version"] = probe_cache.key(INFO)
    with monkeypatch.context() as m:
        m.setattr(probe_cache, "_code_digest", lambda: "0" * 64)
        changed["code"] = probe_cache.key(INFO)
    from shaderlab.registry import SHADING_MODES

    with SHADING_MODES.replaced(dataclasses.replace(SHADING_MODES["phong"], program="gouraud")):
        changed["a mode's program"] = probe_cache.key(INFO)
    with PROBES.replaced(dataclasses.replace(PROBES["msaa"], check=lambda r: "broken")):
        changed["a probe's check"] = probe_cache.key(INFO)
    same = [name for name, key in changed.items() if probe_cache.digest(key) == base]
    assert same == []
    with monkeypatch.context() as m:  # what does not steer the driver is not in the key
        m.setenv("SHADERLAB_UNRELATED", "1")
        m.setattr(probe_cache, "driver_libraries", lambda backend: [["/usr/lib/dri/swrast_dri.so", 1, 2]])
        assert probe_cache.digest(probe_cache.key(dataclasses.replace(INFO, failures=("native: no X",)))) == base


def test_the_key_holds_the_driver_libraries_of_its_backend_only():
    names = {
        "egl": ["swrast_dri.so", "libEGL_mesa.so.0", "libLLVM-15.so.1", "libgallium-24.2.so"],
        "osmesa": ["libOSMesa.so.8", "libLLVM-15.so.1", "libgallium-24.2.so"],
        "native": ["swrast_dri.so", "libGLX_mesa.so.0", "libLLVM-15.so.1", "libgallium-24.2.so"],
    }
    every = {n for group in names.values() for n in group} | {"libpython3.11.so", "libX11.so.6", "libc.so.6"}
    for backend, expected in names.items():
        assert sorted(n for n in every if probe_cache.DRIVER_LIBRARIES[backend].search(n)) == sorted(expected)


def test_the_loaded_driver_libraries_are_found_after_a_context_exists(renderer):
    libraries = probe_cache.driver_libraries(renderer.info.backend)
    if not Path("/proc/self/maps").exists():
        pytest.skip("no /proc/self/maps here: the GL strings alone stand for the build")
    assert libraries, "the driver's shared objects were not found among the loaded ones"
    for path, mtime, size in libraries:
        assert os.path.basename(path) and isinstance(mtime, int) and size > 0


# --- Loading, trusting, rewriting -------------------------------------------------------------


def test_a_cold_cache_probes_and_saves_then_a_new_process_reads_it(cache, probed, monkeypatch):
    first = probe_cache.find(FakeRenderer())
    assert len(probed) == 1 and first.origin.startswith("probed now (no cached record")
    forget(monkeypatch)
    renderer = FakeRenderer()
    second = probe_cache.find(renderer)
    assert len(probed) == 1 and second.origin.startswith("from the cache ")
    assert second == found_record() and renderer.capabilities is second


MUTANTS = {
    "not JSON": lambda text, data: text[: len(text) // 2],
    "another schema": lambda text, data: {**data, "schema": probe_cache.SCHEMA + 1},
    "another driver's record": lambda text, data: {
        **data,
        "key": {**data["key"], "context": {**data["key"]["context"], "renderer": "softpipe"}},
    },
    "no key": lambda text, data: {k: v for k, v in data.items() if k != "key"},
    "an unknown fill rule": lambda text, data: _capabilities(data, fill_rule="sideways"),
    "a workaround that is not a boolean": lambda text, data: _capabilities(data, shader_linear="yes"),
    "a probe missing": lambda text, data: _capabilities(data, results=data["capabilities"]["results"][1:]),
    "probes out of order": lambda text, data: _capabilities(data, results=data["capabilities"]["results"][::-1]),
    "an unknown outcome": lambda text, data: _capabilities(
        data, results=[{**r, "outcome": "fine"} for r in data["capabilities"]["results"]]
    ),
    "a result with another field": lambda text, data: _capabilities(
        data, results=[{**r, "extra": 1} for r in data["capabilities"]["results"]]
    ),
    "an unavailable feature its results do not say": lambda text, data: _capabilities(
        data, unavailable={**data["capabilities"]["unavailable"], "pcf2x2": "why"}
    ),
    "an unavailable feature dropped": lambda text, data: _capabilities(data, unavailable={}),
    "a field missing": lambda text, data: {
        **data,
        "capabilities": {k: v for k, v in data["capabilities"].items() if k != "geometry_passthrough"},
    },
    "a list, not a record": lambda text, data: [data],
    "a probe of the first run marked deferred": lambda text, data: _capabilities(
        data,
        results=[{**r, "outcome": "deferred"} if r["name"] == "clear" else r for r in data["capabilities"]["results"]],
    ),
}


def _capabilities(data, **changes):
    return {**data, "capabilities": {**data["capabilities"], **changes}}


@pytest.mark.parametrize("mutant", MUTANTS)
def test_a_corrupt_foreign_or_malformed_file_is_ignored_probed_again_and_rewritten(mutant, cache, probed, monkeypatch):
    probe_cache.find(FakeRenderer())
    (path,) = cache.glob("*.json")
    good = path.read_text()
    bad = MUTANTS[mutant](good, json.loads(good))
    path.write_text(bad if isinstance(bad, str) else json.dumps(bad))
    forget(monkeypatch)
    found = probe_cache.find(FakeRenderer())
    assert len(probed) == 2, f"{mutant}: trusted"
    assert found.origin.startswith(f"probed now ({path} was ignored"), found.origin
    assert path.read_text() == good  # rewritten whole
    assert sorted(p.name for p in cache.iterdir()) == [path.name]  # no partial file left beside it


def test_a_record_copied_from_another_key_is_not_trusted(cache, probed, monkeypatch):
    probe_cache.find(FakeRenderer())
    (path,) = cache.glob("*.json")
    softpipe = dataclasses.replace(INFO, renderer="softpipe")
    path.rename(probe_cache.path_for(probe_cache.key(softpipe)))  # a file under the other key's name
    forget(monkeypatch)
    probe_cache.find(FakeRenderer(softpipe))
    assert len(probed) == 2


def test_refresh_probes_again_and_rewrites(cache, probed, monkeypatch):
    probe_cache.find(FakeRenderer())
    (path,) = cache.glob("*.json")
    path.write_text(path.read_text().replace('"top-right"', '"top-left"'))  # a stale but well-formed record
    found = probe_cache.find(FakeRenderer(), refresh=True)  # even with the record remembered in the process
    assert len(probed) == 2 and found.origin.startswith("probed now (--refresh; saved to")
    assert json.loads(path.read_text())["capabilities"]["fill_rule"] == "top-right"


def test_no_cache_neither_reads_nor_writes(cache, probed, monkeypatch):
    probe_cache.find(FakeRenderer())
    (path,) = cache.glob("*.json")
    before = path.read_text()
    path.write_text(before.replace('"top-right"', '"top-left"'))
    stale = path.read_text()
    forget(monkeypatch)
    monkeypatch.setenv(probe_cache.NO_CACHE, "1")
    found = probe_cache.find(FakeRenderer())
    assert len(probed) == 2 and found.fill_rule == "top-right" and "SHADERLAB_NO_CACHE is set" in found.origin
    assert path.read_text() == stale
    forget(monkeypatch)
    monkeypatch.setenv(probe_cache.NO_CACHE, "0")  # "0" is off
    assert probe_cache.find(FakeRenderer()).fill_rule == "top-left" and len(probed) == 2


def test_an_unwritable_cache_warns_and_the_renderer_still_gets_its_record(tmp_path, probed, monkeypatch):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(probe_cache.CACHE_DIR, str(blocker))
    monkeypatch.setattr(probe_cache, "_FOUND", {})
    with pytest.warns(UserWarning, match=r"could not be written .*SHADERLAB_CACHE_DIR.*SHADERLAB_NO_CACHE"):
        found = probe_cache.find(FakeRenderer())
    assert found == found_record() and "could not be written" in found.origin


def test_a_required_path_broken_saves_nothing(cache, monkeypatch):
    def broken(renderer):
        raise probes.ProbeError("the path 'clear' is broken")

    monkeypatch.setattr(probes, "run", broken)
    with pytest.raises(probes.ProbeError):
        probe_cache.find(FakeRenderer())
    assert not cache.exists() or not list(cache.iterdir())


def test_the_suite_probes_into_a_folder_of_its_own():
    folder = probe_cache.directory()
    assert Path(tempfile.gettempdir()) in folder.parents, folder  # tests/conftest.py: not the user's cache


# --- shaderlab doctor ---------------------------------------------------------------------------


def test_doctor_says_whether_the_probes_came_from_the_cache(renderer, cache, monkeypatch, capsys):
    from shaderlab.cli.main import main

    backend = ["--gl-backend", renderer.info.backend]
    assert main(["doctor", *backend]) == 0
    assert "probes: probed now (no cached record" in capsys.readouterr().out
    forget(monkeypatch)
    assert main(["doctor", *backend]) == 0
    assert "probes: from the cache " in capsys.readouterr().out
    assert main(["doctor", "--refresh", *backend]) == 0
    assert "probes: probed now (--refresh; saved to " in capsys.readouterr().out


def test_the_deferred_ray_tracing_probe_runs_on_first_use_once_per_driver_and_is_saved(renderer, cache, monkeypatch):
    """The ray tracer's probe costs a child process (0.5 s on llvmpipe, its 10 s budget on
    softpipe): a renderer is handed out without it (outcome deferred), the first question
    about ray tracing runs it, a second renderer in the process takes its result, and the
    cache file holds it for the next process."""
    from shaderlab import gl
    from shaderlab.gl.probes import DEFERRED

    traced = []
    real = probes.run_trace_child
    monkeypatch.setattr(probes, "run_trace_child", lambda *a: traced.append(a) or real(*a))

    def outcome(r):
        return next(x.outcome for x in r.probes if x.name == "ray tracing")

    with gl.Renderer(backend=renderer.info.backend) as first:
        assert outcome(first) == DEFERRED and not traced
        assert first.unavailable("msaa") == renderer.unavailable("msaa") and not traced  # others ask nothing
        reason = first.unavailable("ray tracing")
        assert len(traced) == 1 and outcome(first) == (PASSED if reason is None else UNAVAILABLE)
        assert first.unavailable("ray tracing") == reason and len(traced) == 1
        with gl.Renderer(backend=renderer.info.backend) as second:
            assert second.unavailable("ray tracing") == reason and len(traced) == 1
    forget(monkeypatch)
    with gl.Renderer(backend=renderer.info.backend) as later:  # a new process: from the file
        assert later.capabilities.origin.startswith("from the cache") and outcome(later) != DEFERRED
        assert later.unavailable("ray tracing") == reason and len(traced) == 1
