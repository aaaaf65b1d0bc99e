"""The capability probes' findings on disk, so that a driver is probed once, not once per
process: every CLI call, lab check, test process and batch worker would otherwise pay the
probes (0.4–0.8 s on llvmpipe) before its first frame.

    capabilities = probe_cache.find(renderer)   # probes.run(renderer), once per driver
    key = probe_cache.key(renderer.info)        # everything that decides what the probes find
    found, note = probe_cache.load(key)         # a Capabilities, or None and why not
    path, note = probe_cache.store(key, capabilities)

One JSON file per key, named by the key's SHA-256, in the user's cache directory
(platformdirs; $SHADERLAB_CACHE_DIR replaces it). The key is every input that can change
an outcome: the driver as the context reports it (GL_VENDOR, GL_RENDERER, GL_VERSION with
its Mesa version, the limits), the driver's shared libraries as loaded (path, mtime, size:
a rebuilt Mesa or LLVM is a new key), the environment variables that steer Mesa and the
GL loaders, the backend and device, the versions of shaderlab, moderngl and numpy, and a
hash of the code and GLSL the probes run (gl/, the model modules their expectations come
from, shaders/, each registered shading mode's program). A file is trusted only when it
parses, has this SCHEMA, holds exactly this key (not another machine's or driver's copied
over) and a well-formed record; anything else is ignored, probed again and rewritten, all
or nothing (shaderlab.io.atomic). $SHADERLAB_NO_CACHE=1 neither reads nor writes the cache;
`shaderlab doctor --refresh` probes again and rewrites it.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.util
import json
import os
import re
import sys
import warnings
from pathlib import Path

from shaderlab.gl import probes
from shaderlab.gl.probes import DEFERRED, PROBES, UNAVAILABLE, Capabilities, ProbeResult
from shaderlab.gl.programs import SHADER_DIR, program_path

SCHEMA = 1
"""The layout of a cache file; a file of another schema is ignored (and rewritten)."""

DRIVER_ENVIRONMENT = re.compile(
    r"^(GALLIUM_|GALLIVM_|LP_|SOFTPIPE_|MESA_|LIBGL_|EGL_|__EGL_|__GLX_|__GL_|NIR_|ST_|DRI_|GLCONTEXT_|LIBGLVND_)"
)
"""Environment variables that change which driver runs or how (GALLIUM_DRIVER, LP_NATIVE_VECTOR_WIDTH,
LIBGL_ALWAYS_SOFTWARE, MESA_LOADER_DRIVER_OVERRIDE, __GLX_VENDOR_LIBRARY_NAME, NVIDIA's __GL_*,
...): each one set is part of the key, so a variable the key does not need costs a probe, never a
wrong record."""

_DRIVER = r"_dri\.so|libgallium|libLLVM|libnvidia-"
DRIVER_LIBRARIES = {
    "egl": re.compile(rf"{_DRIVER}|libEGL_"),
    "native": re.compile(rf"{_DRIVER}|libGLX_"),
    "osmesa": re.compile(r"libOSMesa|libgallium|libLLVM"),
}
"""Per backend, the shared objects (by file name) whose build decides what its driver does:
Mesa's DRI or gallium driver, LLVM (llvmpipe's code generator), the vendor library behind the
EGL or GLX dispatch (libEGL_mesa, libGLX_nvidia, ...), OSMesa. Only the backend's own: a
process that also made a context on another backend (and so loaded its libraries) must find
the same key."""

NO_CACHE = "SHADERLAB_NO_CACHE"
CACHE_DIR = "SHADERLAB_CACHE_DIR"


_FOUND: dict = {}
"""Capabilities per key digest, kept for the process: a second Renderer on the same driver
takes them, workarounds and all, as found."""


def find(renderer, refresh: bool = False) -> Capabilities:
    """The Capabilities of `renderer`'s driver (also set as renderer.capabilities), probed
    once per driver: taken from this process's earlier renderers, else from the cache file
    of its key, else found by probes.run and saved. ProbeError from probes.run (a required
    path broken) saves nothing. refresh: probe even if a record exists, and rewrite it
    (`shaderlab doctor --refresh`); $SHADERLAB_NO_CACHE=1: neither read nor write the cache.
    The record's origin says which it was."""
    key_ = key(renderer.info)
    memo = digest(key_)
    found = None if refresh else _FOUND.get(memo)
    if found is None:
        use_cache = not disabled()
        found, note = load(key_) if use_cache and not refresh else (None, "")
        if found is not None:
            found = dataclasses.replace(found, origin=note)
        else:
            found = probes.run(renderer)
            if use_cache:
                _, saved = store(key_, found)
                note = f"probed now ({'--refresh; ' if refresh else ''}{note + '; ' if note else ''}{saved})"
            else:
                note = f"probed now ({NO_CACHE} is set: the cache is neither read nor written)"
            found = dataclasses.replace(found, origin=note)
        _FOUND[memo] = found
    renderer.capabilities = found
    return found


def settle(renderer, feature: str) -> Capabilities:
    """`renderer`'s Capabilities with the deferred probe of `feature` run (probes.settle),
    once per driver like the others: taken from this process's earlier renderers where one
    has run it, else run now and saved to the cache file (unless $SHADERLAB_NO_CACHE)."""
    key_ = key(renderer.info)
    memo = digest(key_)
    known = _FOUND.get(memo)
    if known is not None and not probes.pending(known, feature):
        found = known
    else:
        found = probes.settle(renderer, feature)
        if not disabled():
            store(key_, found)
    _FOUND[memo] = found
    renderer.capabilities = found
    return found


def disabled() -> bool:
    """$SHADERLAB_NO_CACHE is set (to anything but "" or "0"): probe fresh, save nothing."""
    return os.environ.get(NO_CACHE, "") not in ("", "0")


def directory() -> Path:
    """Where the cache files live: $SHADERLAB_CACHE_DIR, else the user's cache directory
    (platformdirs: ~/.cache/shaderlab/probes on Linux)."""
    if os.environ.get(CACHE_DIR):
        return Path(os.environ[CACHE_DIR]) / "probes"
    import platformdirs  # only where the cache is used: a few milliseconds of import

    return Path(platformdirs.user_cache_dir("shaderlab", appauthor=False)) / "probes"


def driver_libraries(backend: str) -> list:
    """[path, mtime_ns, size] of each loaded shared object DRIVER_LIBRARIES[backend] names, read from
    /proc/self/maps after the context exists (where there is no /proc, the GL strings alone,
    which carry Mesa's version, stand for the build)."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split(maxsplit=5)[5].strip() for line in maps if line.count(" ") >= 5 and "/" in line}
    except OSError:
        return []
    found: list[list] = []
    names = DRIVER_LIBRARIES.get(backend) or re.compile(_DRIVER)
    for path in sorted(p for p in paths if ".so" in p and names.search(os.path.basename(p))):
        try:
            st = os.stat(path)
        except OSError:  # replaced on disk since it was loaded ("(deleted)"): a key of its own
            found.append([path, None, None])
            continue
        found.append([path, st.st_mtime_ns, st.st_size])
    return found


def driver_environment() -> dict:
    return {name: value for name, value in sorted(os.environ.items()) if DRIVER_ENVIRONMENT.match(name)}


def _source(module: str) -> Path:
    """The file of `module`, found without importing it (a warm start imports no comparison)."""
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise ImportError(f"cannot find the source of {module}")
    return Path(spec.origin)


@functools.cache
def _code_digest() -> str:
    """SHA-256 over the code the probes run and judge by: every module of gl/ (the probes,
    the programs, passes and resources they draw through), the model modules the
    expectations are computed with, and every GLSL file of shaders/ but the lab's starters.
    Once per process: these files do not change under a running program."""
    gl_dir = Path(__file__).parent
    model = ("conventions", "transforms", "comparison", "derived", "registry", "scene")
    files = sorted(gl_dir.glob("*.py")) + [_source(f"shaderlab.{m}") for m in model]
    files += sorted(SHADER_DIR.glob("*.glsl")) + sorted((SHADER_DIR / "include").glob("*.glsl"))
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _registered() -> dict:
    """What the probes iterate over that code may register or replace at run time: each
    probe with its check, the outputs, the texture filters, and each shading mode with its
    program's source."""
    from shaderlab.registry import OUTPUTS, SHADING_MODES, TEXTURE_FILTERS

    modes = {}
    for name, mode in zip(SHADING_MODES.names(), SHADING_MODES.values()):
        try:
            modes[name] = hashlib.sha256(program_path(mode.program).read_bytes()).hexdigest()
        except Exception as exc:  # a missing program fails its probe; the failure is the record
            modes[name] = f"unreadable: {type(exc).__name__}"
    return {
        "probes": [f"{p.name}: {p.check.__module__}.{p.check.__qualname__}" for p in PROBES.values()],
        "outputs": list(OUTPUTS.names()),
        "texture filters": list(TEXTURE_FILTERS.names()),
        "shading modes": modes,
    }


def _version() -> str:
    # the package is imported before any of its modules; importing it by name here would
    # be a circle through its face (shaderlab.render is this renderer's)
    return sys.modules["shaderlab"].__version__


def key(info) -> dict:
    """Everything that decides what the probes find on the context `info` (a
    context.ContextInfo) describes: a change of any entry is a new key, probed afresh."""
    import moderngl
    import numpy

    context = dataclasses.asdict(info)
    context.pop("failures")  # why other backends failed first says nothing about this one
    return {
        "schema": SCHEMA,
        "context": context,
        "libraries": driver_libraries(info.backend),
        "environment": driver_environment(),
        "versions": {"shaderlab": _version(), "moderngl": moderngl.__version__, "numpy": numpy.__version__},
        "code": _code_digest(),
        "registered": _registered(),
    }


def digest(key: dict) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()


def path_for(key: dict) -> Path:
    return directory() / f"{digest(key)[:32]}.json"


def load(key: dict) -> tuple:
    """(Capabilities, note) from the file of `key`, or (None, why not): no file yet, or one
    that is unreadable, of another schema, of another key or malformed (the caller probes
    and rewrites it)."""
    path = path_for(key)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, f"no cached record in {path.parent}"
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{path} is unreadable ({type(exc).__name__}) and was replaced"
    try:
        data = json.loads(text)
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            raise ValueError(f"not a schema-{SCHEMA} probe record")
        if data.get("key") != key:
            raise ValueError("it holds another driver's or build's record")
        found = from_json(data.get("capabilities"))
    except ValueError as exc:  # json.JSONDecodeError is a ValueError
        return None, f"{path} was ignored ({str(exc).splitlines()[0]}) and replaced"
    return found, f"from the cache {path}"


def store(key: dict, capabilities) -> tuple:
    """Write `capabilities` as the record of `key`, all or nothing; (path, note), or (None,
    why not) with a warning when the cache directory cannot be written (rendering goes on)."""
    from shaderlab.io.atomic import atomic_write

    path = path_for(key)
    text = json.dumps({"schema": SCHEMA, "key": key, "capabilities": to_json(capabilities)}, indent=1)
    try:
        # not fsynced: a file torn by a power loss fails to parse and is probed again
        atomic_write(path, lambda f: f.write(text.encode()), durable=False, parents=True)
    except OSError as exc:
        note = (
            f"the probe cache {path} could not be written ({exc.strerror or exc}): every process probes again; "
            f"set {CACHE_DIR} to a writable folder, or {NO_CACHE}=1"
        )
        warnings.warn(note, stacklevel=3)
        return None, note
    return path, f"saved to {path}"


def to_json(capabilities) -> dict:
    fields = {f.name: getattr(capabilities, f.name) for f in dataclasses.fields(capabilities) if f.compare}
    fields["unavailable"] = dict(fields["unavailable"])
    fields["results"] = [dataclasses.asdict(r) for r in fields["results"]]
    return fields


def from_json(data) -> object:
    """The Capabilities a cache file holds, checked field by field (types, the fill rule, a
    result per probe in PROBES order with a known outcome, unavailable features matching
    the results); ValueError naming what is wrong."""
    from shaderlab import conventions

    if not isinstance(data, dict):
        raise ValueError("no capabilities record")
    expected = {f.name: f for f in dataclasses.fields(Capabilities) if f.compare}
    if set(data) != set(expected):
        raise ValueError(f"its capabilities have the fields {sorted(data)}, not {sorted(expected)}")
    for name in ("shader_linear", "shader_pcf2x2", "geometry_passthrough"):
        if not isinstance(data[name], bool):
            raise ValueError(f"capabilities.{name} is not a boolean")
    if data["fill_rule"] not in conventions.FILL_RULES:
        raise ValueError(f"capabilities.fill_rule {data['fill_rule']!r} is not a known fill rule")
    results = data["results"]
    if not isinstance(results, list) or not all(isinstance(r, dict) for r in results):
        raise ValueError("capabilities.results is not a list of records")
    try:
        results = [ProbeResult(**r) for r in results]
    except TypeError as exc:
        raise ValueError(f"a probe result is malformed: {exc}") from None
    if [r.name for r in results] != list(PROBES.names()):
        raise ValueError("its probe results are not one per probe, in order")
    if any(
        not all(isinstance(v, str) for v in dataclasses.astuple(r)) or r.outcome not in probes.OUTCOMES for r in results
    ):
        raise ValueError("a probe result has a field that is not text or an unknown outcome")
    if any(r.outcome == DEFERRED and not PROBES[r.name].deferred for r in results):
        raise ValueError("a probe that runs before a renderer is handed out is marked deferred")
    unavailable = data["unavailable"]
    marked = {PROBES[r.name].feature for r in results if r.outcome == UNAVAILABLE}
    if not isinstance(unavailable, dict) or set(unavailable) != marked:
        raise ValueError("its unavailable features do not match its probe results")
    if not all(isinstance(v, str) for v in unavailable.values()):
        raise ValueError("an unavailable feature's reason is not text")
    return Capabilities(**{**data, "results": tuple(results)})
