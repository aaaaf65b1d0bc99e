"""A small downstream project for the plugin's tests: pytester makes it in a temporary
folder and runs pytest on it in a subprocess, as a user's CI would (the plugin is enabled
there by shaderlab's pytest11 entry point, nothing else)."""

from __future__ import annotations

import json
import os
import re
import shlex
from pathlib import Path

import flip_evaluator  # noqa: F401  imported before any pytester test: pytester drops the modules a
import numpy as np
import pytest
import skimage.metrics  # noqa: F401  test imports, and numpy.fft's extension cannot load twice

from shaderlab.io.atomic import write_png
from shaderlab.testing.imagediff import read_png

IMAGES = '''
"""Images the downstream tests compare; the outer test makes the same ones."""
import os

import numpy as np


def gradient(h=32, w=48):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 5, y * 7, (x + y) * 2], axis=2).astype(np.uint8)


def variant(k):
    """A gradient with an 8×8 block whose colour depends on k."""
    image = gradient()
    image[4:12, 4:12] = (40 * k, 0, 255 - 40 * k)
    return image


def bumped(d, pixels=None):
    """A gradient with the red channel raised by d, everywhere or on the first `pixels`."""
    image = gradient()
    flat = image.reshape(-1, 3)
    flat[:pixels, 0] += np.uint8(d)
    return image


def shift():
    """Set by the outer test to change what a test renders between two runs."""
    return int(os.environ.get("DOWNSTREAM_SHIFT", "0"))
'''


class Downstream:
    """The project: `write(name=source)` adds test modules, `baseline(...)` stores a
    baseline where the plugin looks for it, `run(...)` runs pytest on it."""

    def __init__(self, pytester, monkeypatch):
        self.pytester, self.monkeypatch = pytester, monkeypatch
        self.path = Path(pytester.path)
        pytester.makepyprojecttoml("[project]\nname = 'downstream'\n")
        pytester.makepyfile(images=IMAGES)
        monkeypatch.delenv("DOWNSTREAM_SHIFT", raising=False)
        # under CI=true (as .ci/run runs) pytest prints its short summary untruncated, which
        # repeats each failure's message once more than the tests count
        monkeypatch.delenv("CI", raising=False)

    def write(self, **modules):
        self.pytester.makepyfile(**modules)

    def pyproject(self, text: str):
        (self.path / "pyproject.toml").write_text("[project]\nname = 'downstream'\n\n" + text)

    def baseline_dir(self, key: str, module: str, test: str) -> Path:
        return self.path / "baselines" / key / module / test

    def baseline(self, key: str, module: str, test: str, image: np.ndarray, name: str = "image.png") -> Path:
        return write_png(self.baseline_dir(key, module, test) / name, image, parents=True)

    def run(self, *args, env: dict | None = None):
        with self.monkeypatch.context() as m:
            for name, value in (env or {}).items():
                if value is None:
                    m.delenv(name, raising=False)
                else:
                    m.setenv(name, str(value))
            return self.pytester.runpytest_subprocess("-p", "no:cacheprovider", *args, timeout=120)

    def run_command(self, command: str):
        """Run a command the plugin printed (VAR=value ... python -m pytest ARGS)."""
        words = shlex.split(command)
        env = {}
        while "=" in words[0] and not words[0].startswith("-"):
            name, _, value = words.pop(0).partition("=")
            env[name] = value
        assert words[:3] == ["python", "-m", "pytest"], command
        return self.run(*words[3:], env=env)

    def summary(self, report: str = "report") -> dict:
        return json.loads((self.path / report / "summary.json").read_text())


@pytest.fixture
def downstream(pytester, monkeypatch):
    return Downstream(pytester, monkeypatch)


@pytest.fixture(scope="session")
def key() -> str:
    """This machine's environment key, as the downstream runs (which inherit our
    environment: $SHADERLAB_BACKEND, $GALLIUM_DRIVER) compute it."""
    from shaderlab.gl.context import create_context
    from shaderlab.testing.baselines import EnvironmentKey

    ctx, info = create_context(os.environ.get("SHADERLAB_BACKEND") or None)
    ctx.release()
    return EnvironmentKey.of(info).slug


@pytest.fixture(scope="session")
def gpu_draws() -> bool:
    """Whether this driver draws the project's scenes at all: on softpipe the GPU side draws
    nothing yet (issue 11), so comparisons with the reference fail there at coverage."""
    from shaderlab import gl
    from shaderlab.scene import Camera, Mesh, RenderOptions, Scene

    triangle = Mesh(positions=[[-0.9, -0.9, 0], [0.9, -0.9, 0], [0, 0.9, 0]], faces=[[0, 1, 2]])
    with gl.Renderer(backend=os.environ.get("SHADERLAB_BACKEND") or None) as renderer:
        frame = renderer.render(
            Scene(meshes=(triangle,), camera=Camera(view=np.eye(4), projection=np.eye(4))),
            RenderOptions(width=8, height=8),
        )
    return bool((frame.triangle_id >= 0).any())


def needs_a_drawing_gpu(gpu_draws: bool) -> None:
    if not gpu_draws:  # the probes refuse a driver whose programs draw nothing: this is a bug
        pytest.fail("this driver drew nothing of a triangle that fills the view, yet its probes passed")


def command_prefix() -> str:
    """What the printed commands start with here: the variables that chose the driver."""
    from shaderlab.testing.plugin import KEY_ENVIRONMENT

    return "".join(f"{name}={shlex.quote(os.environ[name])} " for name in KEY_ENVIRONMENT if os.environ.get(name))


def output(result) -> str:
    return "\n".join(result.outlines + result.errlines)


def key_of(result) -> str:
    """The environment key from the pytest header."""
    m = re.search(r"^shaderlab: environment key (\S+) \(", output(result), re.M)
    assert m, output(result)
    return m.group(1)


def printed_command(result, label: str) -> str:
    """The command after `label` in the output (the first occurrence)."""
    m = re.search(rf"{re.escape(label)}\s*(.+)$", output(result), re.M)
    assert m, output(result)
    return m.group(1).strip()


def gradient(h=32, w=48):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 5, y * 7, (x + y) * 2], axis=2).astype(np.uint8)


def variant(k):
    image = gradient()
    image[4:12, 4:12] = (40 * k, 0, 255 - 40 * k)
    return image


__all__ = [
    "Downstream",
    "command_prefix",
    "gradient",
    "needs_a_drawing_gpu",
    "key_of",
    "output",
    "printed_command",
    "read_png",
    "variant",
    "write_png",
]
