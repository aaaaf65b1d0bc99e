"""Reference frames shared by the parity runs of one test session: the main run and each run
on another driver (tests/test_drivers.py) draw the same scenes, and the reference's frame
of a scene does not depend on the GL driver, only on the scene, the options (the profile
among them), the registered vocabularies and the reference's code. So the first process to
render one writes it to the session's folder ($SHADERLAB_TEST_REFERENCE_FRAMES, made by
tests/conftest.py), and the others read it back, bit for bit what they would have computed:
the `exact` frames are shared by every run, a driver profile's by the runs on that driver.

The key is a SHA-256 over the scene, the options, every record of the registries of
shaderlab.registry and shaderlab.conventions, and the source of the reference and the
model (functions keyed by their code, defaults and closures, so a stand-in record with a
lambda of other code is another key). A test that uses `monkeypatch` (fault injection into
the reference, a stand-in for one of its functions) never reads or writes the folder, nor
does a call whose inputs cannot be keyed; the folder is a temporary one of this session, so
no frame outlives the code that made it."""

from __future__ import annotations

import functools
import hashlib
import io
import marshal
import os
import pickle
import zlib
from pathlib import Path

FOLDER = "SHADERLAB_TEST_REFERENCE_FRAMES"
ROOT = Path(__file__).resolve().parents[2]


@functools.cache
def _code_digest() -> str:
    """The reference's and the model's source: a change to either is another key."""
    digest = hashlib.sha256()
    folders = [ROOT / "reference", ROOT / "shaderlab", ROOT / "shaderlab" / "io", ROOT / "shaderlab" / "curves"]
    folders.append(ROOT / "shaderlab" / "geometry")
    for folder in folders:
        for path in sorted(folder.glob("*.py")):
            digest.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


class _KeyPickler(pickle.Pickler):
    """pickle for keys only (never loaded back): a Python function is its name, code,
    defaults and closure, so lambdas and stand-ins key by what they compute."""

    def reducer_override(self, obj):
        code = getattr(obj, "__code__", None)
        if code is None:
            return NotImplemented
        cells = tuple(c.cell_contents for c in (getattr(obj, "__closure__", None) or ()))
        bound = getattr(obj, "__self__", None)  # a method keys by its object too
        state = (marshal.dumps(code), getattr(obj, "__defaults__", None), cells, bound)
        return str, (f"{obj.__module__}.{obj.__qualname__}",), state


def _registries() -> list:
    from shaderlab import conventions, registry
    from shaderlab.registry import Registry

    found = []
    for module in (registry, conventions):
        for name, value in sorted(vars(module).items()):
            if isinstance(value, Registry):
                found.append((module.__name__, name, list(zip(value.names(), value.values()))))
    return found


def key(scene, options) -> str | None:
    """The frame's key, or None when its inputs cannot be keyed."""
    buffer = io.BytesIO()
    try:
        _KeyPickler(buffer, protocol=5).dump((_code_digest(), scene, options, _registries()))
    except Exception:  # something unpicklable in the scene or a registry: rendered, not cached
        return None
    return hashlib.sha256(buffer.getvalue()).hexdigest()


def render(original, folder: Path, scene, options=None):
    """reference.render through the session's folder: the stored frame of the same key, or
    the frame `original` renders, stored whole (shaderlab.io.atomic) before it is returned."""
    from shaderlab.io.atomic import atomic_write

    frame_key = key(scene, options)
    if frame_key is None:
        return original(scene, options)
    path = folder / f"{frame_key}.pickle.z"
    try:
        return pickle.loads(zlib.decompress(path.read_bytes()))
    except FileNotFoundError:
        pass
    frame = original(scene, options)
    data = zlib.compress(pickle.dumps(frame, protocol=5), 1)  # mostly empty frames: a tenth of the bytes
    atomic_write(path, lambda f: f.write(data), durable=False, parents=True)
    return frame


def folder() -> Path | None:
    value = os.environ.get(FOLDER)
    return Path(value) if value else None
