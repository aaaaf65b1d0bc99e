"""The parity tests' reference frames go through the session's shared folder
(reference_cache.py), so that the runs on the other drivers read the frames this one made."""

from __future__ import annotations

import pytest

from shaderlab import reference

from . import reference_cache


@pytest.fixture(autouse=True)
def shared_reference_frames(request):
    """reference.render through the session's folder, for every parity test that patches
    nothing (a test that uses monkeypatch may be injecting a fault into the reference)."""
    folder = reference_cache.folder()
    if folder is None or "monkeypatch" in request.fixturenames:
        yield
        return
    original = reference.render
    reference.render = lambda scene, options=None: reference_cache.render(original, folder, scene, options)
    try:
        yield
    finally:
        reference.render = original
