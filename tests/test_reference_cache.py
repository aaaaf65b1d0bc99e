"""The reference frames the parity runs share (tests/parity/reference_cache.py): a stored frame
is the one a fresh render gives, bit for bit; anything that could change the frame changes
the key; the same inputs give the same key in another process (so the runs on the other
drivers find the frames); and what cannot be keyed, or a test that patches, is rendered."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from shaderlab import conventions, reference
from shaderlab.registry import SHADING_MODES
from shaderlab.scene import Camera, Mesh, PointLight, RenderOptions, Scene

from .parity import reference_cache

ROOT = reference_cache.ROOT


def scene(z: float = 0.0) -> Scene:
    p = np.array([[-0.8, -0.7, z], [0.9, -0.5, 0.2], [0.1, 0.8, -0.3], [-0.6, 0.6, 0.4]])
    mesh = Mesh(positions=p, faces=np.array([[0, 1, 2], [0, 2, 3]]))
    return Scene(meshes=(mesh,), lights=(PointLight(position=(1, 2, 3)),), camera=Camera(np.eye(4), np.eye(4)))


OPTIONS = RenderOptions(width=24, height=20, shading="phong", outputs=("color", "depth", "triangle_id", "normal"))


def test_a_stored_frame_is_the_rendered_one_bit_for_bit(tmp_path):
    calls = []

    def counted(s, o=None):
        calls.append(1)
        return reference.render(s, o)

    first = reference_cache.render(counted, tmp_path, scene(), OPTIONS)
    again = reference_cache.render(counted, tmp_path, scene(), OPTIONS)
    assert len(calls) == 1 and len(list(tmp_path.iterdir())) == 1
    fresh = reference.render(scene(), OPTIONS)
    for f in dataclasses.fields(fresh):
        a, b, c = (getattr(frame, f.name) for frame in (first, again, fresh))
        if isinstance(c, np.ndarray):
            assert a.dtype == b.dtype == c.dtype and np.array_equal(a, c, equal_nan=True), f.name
            assert np.array_equal(b, c, equal_nan=True), f.name
        else:
            assert a == b == c, f.name
    assert again is not first  # a copy: a test that changes its frame changes nobody else's


def test_everything_that_changes_the_frame_changes_the_key():
    base = reference_cache.key(scene(), OPTIONS)
    assert base == reference_cache.key(scene(), OPTIONS)  # equal inputs built anew: the same key
    others = {
        "a vertex moved": reference_cache.key(scene(z=1e-7), OPTIONS),
        "another size": reference_cache.key(scene(), OPTIONS.with_(width=25)),
        "another profile": reference_cache.key(scene(), OPTIONS.with_(profile="softpipe")),
        "another output": reference_cache.key(scene(), OPTIONS.with_(outputs=("color",))),
        "another light": reference_cache.key(
            dataclasses.replace(scene(), lights=(PointLight(position=(1, 2, 3.5)),)), OPTIONS
        ),
    }
    phong = SHADING_MODES["phong"]
    with SHADING_MODES.replaced(dataclasses.replace(phong, shade=lambda s: s.normal * 0.5 + 0.5)):
        others["a mode's function stood in"] = reference_cache.key(scene(), OPTIONS)
    with SHADING_MODES.replaced(dataclasses.replace(phong, color_bound=phong.color_bound + 1)):
        others["a mode's record changed"] = reference_cache.key(scene(), OPTIONS)
    rule = conventions.FILL_RULES[conventions.FILL_RULE]
    owns = rule.owns
    flipped = dataclasses.replace(rule, owns=lambda dx, dy: np.where(dy == 0, dx < 0, owns(dx, dy)))
    with conventions.FILL_RULES.replaced(flipped):  # test_faults' fault, as a record
        others["a fill rule's lambda"] = reference_cache.key(scene(), OPTIONS)

    def scaled(k):
        return lambda s: s.normal * k

    for name, a, b in (  # stand-ins of the same name that differ in their code, or in what they close over
        ("code", eval("lambda s: s.normal"), eval("lambda s: s.normal * 2")),
        ("closure", scaled(1), scaled(2)),
    ):
        assert a.__qualname__ == b.__qualname__
        for i, shade in enumerate((a, b)):
            with SHADING_MODES.replaced(dataclasses.replace(phong, shade=shade)):
                others[f"{name} {i}"] = reference_cache.key(scene(), OPTIONS)
    assert [name for name, k in others.items() if k == base] == []
    assert len(set(others.values())) == len(others)


def test_another_process_finds_the_same_key():
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); from tests.test_reference_cache import scene, OPTIONS; "
        "from tests.parity.reference_cache import key; print(key(scene(), OPTIONS))"
    )
    keys = {
        subprocess.run(
            [sys.executable, "-c", code, str(ROOT)],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "PYTHONHASHSEED": seed},
        ).stdout.strip()
        for seed in ("1", "2")
    }
    # one key, whatever the hash seed (this process may hold records other tests registered)
    assert len(keys) == 1 and len(keys.pop()) == 64


def test_inputs_that_cannot_be_keyed_are_rendered(tmp_path):
    unpicklable = threading.Lock()  # in the stand-in's closure: no key can be made of it
    with SHADING_MODES.replaced(dataclasses.replace(SHADING_MODES["phong"], shade=lambda s: unpicklable)):
        assert reference_cache.key(scene(), OPTIONS) is None
        calls = []
        reference_cache.render(lambda s, o: calls.append(1), tmp_path, scene(), OPTIONS)
        reference_cache.render(lambda s, o: calls.append(1), tmp_path, scene(), OPTIONS)
    assert len(calls) == 2 and not list(tmp_path.iterdir())


@pytest.mark.parametrize("patched", [False, True])
def test_the_parity_fixture_shares_frames_only_for_tests_that_patch_nothing(pytester, monkeypatch, tmp_path, patched):
    """tests/parity/conftest.py's fixture, in a session of its own: reference.render goes
    through the folder unless the test uses monkeypatch (it may be faulting the reference)."""
    monkeypatch.setenv(reference_cache.FOLDER, str(tmp_path / "frames"))
    pytester.makeconftest(f"import sys\nsys.path.insert(0, {str(ROOT)!r})\nfrom tests.parity.conftest import *\n")
    pytester.makepyfile(
        test_it=f"""
        from shaderlab import reference
        from shaderlab.reference.render import render

        def test_it({"monkeypatch" if patched else ""}):
            assert (reference.render is render) == {patched}
        """
    )
    pytester.runpytest_inprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
    from shaderlab.reference.render import render

    assert reference.render is render  # put back after the test
