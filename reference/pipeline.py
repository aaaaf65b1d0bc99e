"""The stages every rendering pass shares, on the reference side: the vertex stage (to clip
space), clipping to the view volume, the window transform, rasterization with the fill
rule, and the z-buffer. The image pass (render.py) shades what comes out of them; the
shadow pass (shadow.py) keeps only the depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import clip, conventions, raster, transforms
from .registry import SHADING_MODES
from .scene import RenderOptions, Scene


def eye_position(scene: Scene) -> np.ndarray:
    """The camera's position in world space: the translation of the inverse view matrix."""
    return np.linalg.inv(scene.camera.view)[:3, 3]


def mvp_matrix(scene: Scene, mesh) -> np.ndarray:
    """projection · view · model, composed in float64 and rounded once to float32: the
    matrix both renderers receive."""
    return (scene.camera.projection @ scene.camera.view @ mesh.model).astype(np.float32)


@dataclass
class Geometry:
    """The scene's triangles after the vertex stage and clipping.

    clipped (T', 3, 4): clip-space triangles that survive clipping, in draw order;
    source (T',): each one's scene-wide triangle id; weights (T', 3, 3): each corner as
    weights of the source triangle's vertices; window (T', 3, 3) window coordinates.
    """

    clipped: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    window: np.ndarray
    mesh_of_triangle: np.ndarray


def vertex_stage(scene: Scene, options: RenderOptions) -> Geometry:
    """Every mesh's vertices to clip space, its triangles clipped to the view volume, and
    window coordinates. The per-vertex work is done once per vertex, not once per corner:
    a triangle whose three vertices are inside every plane passes untouched (trivial
    accept), and only the rest go through the clipper."""
    profile = conventions.get_profile(options.profile)
    vertices, faces, mesh_index, offset = [], [], [], 0
    for k, mesh in enumerate(scene.meshes):
        vertices.append(transforms.clip_coordinates(mvp_matrix(scene, mesh), mesh.positions, profile.vertex_transform))
        faces.append(np.asarray(mesh.faces, dtype=np.int64) + offset)
        mesh_index.append(np.full(len(mesh.faces), k))
        offset += len(mesh.positions)
    if not faces:
        vertices, faces, mesh_index = [np.zeros((0, 4), np.float32)], [np.zeros((0, 3), np.int64)], [np.zeros(0, np.int64)]
    vertices, faces = np.concatenate(vertices).astype(np.float32), np.concatenate(faces)

    whole = (clip.outcodes(vertices) == 0)[faces].all(axis=1)
    accepted, others = np.flatnonzero(whole), np.flatnonzero(~whole)
    cut = clip.clip_triangles(vertices[faces[others]])
    source = np.concatenate([accepted, others[cut.source]])
    order = np.argsort(source, kind="stable")                      # draw order: by source triangle
    clipped = np.concatenate([vertices[faces[accepted]], cut.triangles])[order]
    weights = np.concatenate([np.broadcast_to(np.eye(3, dtype=np.float32), (len(accepted), 3, 3)), cut.weights])[order]
    made = np.concatenate([np.zeros((len(accepted), 3), bool), cut.made])[order]

    W, H = options.width, options.height
    if profile.viewport_transform == "llvmpipe":
        # Fused multiply-add only for vertices straight from a vertex shader.
        direct = "separate" if SHADING_MODES[options.shading].geometry_stage else "fused"
        window = np.concatenate([raster.window_coordinates(vertices, W, H, direct)[faces[accepted]],
                                 np.where(cut.made[..., None],
                                          raster.window_coordinates(cut.triangles, W, H, "separate"),
                                          raster.window_coordinates(cut.triangles, W, H, direct))])[order]
    else:
        window = np.concatenate([raster.window_coordinates(vertices, W, H, profile.viewport_transform)[faces[accepted]],
                                 raster.window_coordinates(cut.triangles, W, H, profile.viewport_transform)])[order]
    return Geometry(clipped, source[order], weights, window, np.concatenate(mesh_index))


@dataclass
class Rasterized:
    """Everything the pipeline knows after the z-buffer (arrays over pixels are
    row-major with row 0 at the bottom, as in GL window space): the z-buffer, the
    rasterized triangle visible at each pixel (an index into `triangles`, −1 where
    none) and the ambiguity mask."""

    geometry: Geometry
    triangles: raster.Triangles
    zbuffer: raster.DepthBuffer
    visible: np.ndarray
    ambiguous: np.ndarray
    covered: np.ndarray | None = None    # pixels some fragment covered, stored or not

    def visible_triangle(self) -> np.ndarray:
        """Scene triangle id of the visible fragment of each pixel, −1 where none."""
        ids = np.full(len(self.visible), -1, dtype=np.int64)
        hit = self.visible >= 0
        ids[hit] = self.geometry.source[self.triangles.order[self.visible[hit]]]
        return ids


def rasterize_scene(scene: Scene, options: RenderOptions) -> Rasterized:
    """Vertex stage, clipping, setup, then fragments in batches through depth
    interpolation and the z-buffer, so that memory follows the pixels, not the overdraw."""
    geometry = vertex_stage(scene, options)
    tris = raster.setup_triangles(geometry.window, options.cull_back_faces)
    W, H = options.width, options.height
    method = conventions.get_profile(options.profile).depth_interpolation
    zbuffer = raster.DepthBuffer.cleared(W, H)
    rivals = []
    covered = np.zeros(W * H, bool)
    for frags in raster.fragment_batches(tris, W, H, options.traversal):
        covered[(frags.j * W + frags.i)[frags.covered]] = True
        depth = raster.fragment_depth(tris, frags, method)
        order = tris.order[frags.t]
        zbuffer.test(frags, depth, order, W)
        rivals.append(raster.Rivals.of(frags, depth, order, zbuffer, W))
    ambiguous = raster.ambiguity(raster.Rivals.concatenate(rivals), zbuffer, W, H)
    drawn = zbuffer.order
    visible = np.full(W * H, -1, dtype=np.int64)
    visible[drawn >= 0] = np.searchsorted(tris.order, drawn[drawn >= 0])   # order is increasing
    return Rasterized(geometry, tris, zbuffer, visible, ambiguous, covered)


def to_image(flat: np.ndarray, options: RenderOptions) -> np.ndarray:
    """Row-major y-up pixels -> an (H, W, ...) image with row 0 at the top."""
    return np.ascontiguousarray(flat.reshape((options.height, options.width) + flat.shape[1:])[::-1])
