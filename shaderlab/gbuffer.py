"""Helpers over a frame's G-buffer: linear depth in world units from the depth buffer,
and a point cloud from depth (world-space points of the covered pixels)."""

from __future__ import annotations

import numpy as np

from shaderlab import conventions
from shaderlab.scene import Camera, Frame, RenderOptions


def _clip_from_eye(camera: Camera, options: RenderOptions) -> np.ndarray:
    """The projection both renderers use: the depth convention's remap · the camera's."""
    remap = np.array(conventions.DEPTH_CONVENTIONS[options.depth_convention].remap, dtype=np.float64)
    return remap @ camera.projection


def _ndc_z(frame: Frame, options: RenderOptions) -> np.ndarray:
    """z_ndc per pixel from the stored window depth (the viewport's inverse), NaN where
    nothing was drawn."""
    scale, offset = conventions.DEPTH_CONVENTIONS[options.depth_convention].window_z
    d = frame.output("depth").astype(np.float64)
    return np.where(frame.covered, (d - offset) / scale, np.nan)


def _view_scale(camera: Camera) -> float:
    """Eye units per world unit (1 for look_at's rigid views; a uniformly scaled view's factor)."""
    return float(abs(np.linalg.det(camera.view[:3, :3])) ** (1 / 3))


def linear_depth(frame: Frame, camera: Camera, options: RenderOptions) -> np.ndarray:
    """(H, W) float64: the distance in world units from the camera plane to the visible
    surface along the view axis (−z in eye space), from the depth buffer, NaN where
    nothing was drawn; under either depth convention (RenderOptions.depth_convention).
    Solves z_ndc = (P₂₂ z + P₂₃)/(P₃₂ z + P₃₃) for the eye z, with P the projection
    after the convention's remap: perspective (near/far inside P) and orthographic alike.
    Its error is the depth buffer's: half a 24-bit unit of window depth, times dz/dd,
    which grows as z²/near for a perspective camera."""
    P = _clip_from_eye(camera, options)
    if np.any(P[2:, :2] != 0):
        raise ValueError(
            "linear_depth needs a projection whose depth does not depend on eye x and y "
            "(perspective or orthographic, as Camera.look_at makes)"
        )
    z_ndc = _ndc_z(frame, options)
    with np.errstate(divide="ignore", invalid="ignore"):
        z_eye = (P[2, 3] - z_ndc * P[3, 3]) / (z_ndc * P[3, 2] - P[2, 2])
    return -z_eye / _view_scale(camera)


def point_cloud(frame: Frame, camera: Camera, options: RenderOptions, colors: bool = False):
    """World-space points (N, 3) float64 of the covered pixels, in raster order of the
    image as read (row 0 at the top), unprojected from each pixel centre and its stored
    depth; with colors=True also (N, 4) uint8 RGBA from the frame's colour. The
    position output holds the same points as interpolated, not read back from 24 bits:
    tests/test_gbuffer.py bounds the difference by the depth buffer's resolution."""
    H, W = frame.shape
    z_ndc = _ndc_z(frame, options)
    rows, cols = np.nonzero(frame.covered)
    x = (cols + 0.5) * 2.0 / W - 1.0
    y = 1.0 - (rows + 0.5) * 2.0 / H  # row 0 is the top of the image
    ndc = np.column_stack([x, y, z_ndc[rows, cols], np.ones(len(rows))])
    world = ndc @ np.linalg.inv(_clip_from_eye(camera, options) @ camera.view).T
    points = world[:, :3] / world[:, 3:]
    if not colors:
        return points
    return points, frame.output("color")[rows, cols]
