"""Small batch jobs for the tests: the bunny at 32×32, a few views."""

from __future__ import annotations

import pytest

from shaderlab import batch
from shaderlab.data import BUNNY
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

ALL_OUTPUTS = ("color", "depth", "triangle_id")


@pytest.fixture(scope="session")
def bunny_scene():
    mesh = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6)))
    return Scene(meshes=(mesh,), lights=(PointLight(position=(0.3, 0.4, 0.5)),), camera=Camera.framing(mesh.bounds))


def small_job(scene, views: int = 6, formats=("png", "npz"), size: int = 32, **options):
    return batch.turntable(
        "bunny",
        scene,
        views=views,
        options=RenderOptions(width=size, height=size, shading="phong", **options),
        outputs=ALL_OUTPUTS,
        formats=formats,
    )


def read_all(directory) -> dict:
    """{file name: bytes} of an output directory's item files (not its manifest)."""
    from pathlib import Path

    return {
        path.name: path.read_bytes()
        for path in sorted(Path(directory).iterdir())
        if path.name.startswith("bunny") or path.name.startswith("item")
    }
