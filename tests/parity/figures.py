"""The curve and fractal figures of the README, as scenes: the Koch snowflake, Lindenmayer's
plant and the Heighway dragon as line strips, the Barnsley fern as points, three splines
through the same points (and their control polygon), and a diamond-square terrain as a
shaded mesh. The parity tests draw them on both sides; benchmarks/curves.py draws the
README's picture from them on the GPU."""

from __future__ import annotations

import numpy as np

from shaderlab import curves, fractals, shapes
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, RenderOptions, Scene

WHITE = (1.0, 1.0, 1.0, 1.0)
SPLINE_POINTS = np.array([[0, 0], [1, 2], [3, 2.5], [4, 0.5], [6, 1], [7, 3]], float)


def _ink(grey: float) -> Material:
    return Material(color=(grey, grey, grey))


def _flat(meshes, size: int):
    parts = [m.positions for m in meshes]
    return Scene(meshes=tuple(meshes), camera=shapes.plane_camera(parts)), RenderOptions(
        width=size, height=size, background=WHITE
    )


def figure(name: str, size: int = 240, fern_points: int = 60_000):
    """(Scene, RenderOptions) of one figure, unlit on white (the terrain: Phong-lit)."""
    if name == "koch":
        return _flat([shapes.polyline(fractals.koch_snowflake(4), material=_ink(0.16), name="koch")], size)
    if name == "plant":
        return _flat(
            [shapes.polylines(fractals.lsystem("plant", iterations=5), material=_ink(0.16), name="plant")], size
        )
    if name == "dragon":
        return _flat(
            [shapes.polylines(fractals.lsystem("dragon", iterations=11), material=_ink(0.16), name="dragon")], size
        )
    if name == "fern":
        return _flat(
            [shapes.point_cloud(fractals.barnsley_fern(fern_points, seed=1), material=_ink(0.16), name="fern")], size
        )
    if name == "splines":
        knots = curves.open_uniform_knots(len(SPLINE_POINTS), 3)
        lines = [
            (curves.polyline("catmull_rom", SPLINE_POINTS, 200), 0.0),  # darkest first: it wins ties
            (curves.polyline("bspline", SPLINE_POINTS, 200, knots=knots), 0.35),
            (curves.polyline("bezier", SPLINE_POINTS, 200), 0.59),
            (SPLINE_POINTS, 0.78),
        ]
        return _flat([shapes.polyline(p, material=_ink(g), name=f"spline {k}") for k, (p, g) in enumerate(lines)], size)
    if name == "terrain":
        positions, faces = fractals.terrain(levels=6, roughness=0.55, seed=4, size=2.0, height=0.5)
        ground = Mesh(
            positions=positions, faces=faces, material=Material(color=(0.45, 0.58, 0.36), ks=0.1), name="terrain"
        )
        scene = Scene(
            meshes=(ground,),
            lights=(DirectionalLight(direction=(-0.5, -1.0, -0.4)),),
            camera=Camera.look_at(eye=(1.6, 1.4, 2.0), target=(0, 0, 0), fov_y=40, near=0.5, far=8),
        )
        return scene, RenderOptions(width=size, height=size, shading="phong", background=(0.62, 0.74, 0.88, 1.0))
    raise ValueError(f"no figure {name!r}")


PICTURE = ("koch", "plant", "dragon", "fern", "splines")
"""The README's strip, left to right."""
