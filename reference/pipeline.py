"""The stages every rendering pass shares, on the reference side: the vertex stage (to clip
space), clipping to the view volume, the window transform, rasterization with the fill
rule, and the z-buffer. The image pass (render.py) shades what comes out of them; the
shadow pass (shadow.py) keeps only the depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import clip, conventions, raster, transforms
from .compare import derived_depth_bound
from .registry import SHADING_MODES
from .scene import RenderOptions, Scene


def eye_position(scene: Scene) -> np.ndarray:
    """The camera's position in world space: the translation of the inverse view matrix."""
    return np.linalg.inv(scene.camera.view)[:3, 3]


def mvp_matrix(scene: Scene, mesh, options: RenderOptions | None = None) -> np.ndarray:
    """remap · projection · view · model, composed in float64 and rounded once to float32:
    the matrix both renderers receive. remap is the depth convention's (the identity for
    the standard one; reversed depth maps near to 1 and far to 0)."""
    convention = conventions.DEPTH_CONVENTIONS[options.depth_convention if options else conventions.DEPTH_CONVENTION]
    return (np.array(convention.remap, np.float64) @ scene.camera.projection @ scene.camera.view
            @ mesh.model).astype(np.float32)


@dataclass
class Geometry:
    """The scene's triangles after the vertex stage and clipping.

    clipped (T', 3, 4): clip-space triangles that survive clipping, in draw order;
    source (T',): each one's scene-wide triangle id; weights (T', 3, 3): each corner as
    weights of the source triangle's vertices; window (T', 3, 3) window coordinates;
    exact (T', 3): corners every conformant arithmetic puts on the same subpixel
    (`raster.exact_corners`).
    """

    clipped: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    window: np.ndarray
    mesh_of_triangle: np.ndarray
    exact: np.ndarray


VIEWPORT_METHODS = ("exact", "fused", "separate")


def vertex_stage(scene: Scene, options: RenderOptions) -> Geometry:
    """Every mesh's vertices to clip space, its triangles clipped to the view volume, and
    window coordinates. The per-vertex work is done once per vertex, not once per corner:
    a triangle whose three vertices are inside every plane passes untouched (trivial
    accept), and only the rest go through the clipper."""
    profile = conventions.get_profile(options.profile)
    planes = conventions.DEPTH_CONVENTIONS[options.depth_convention].clip_planes
    other_transform = next(m for m in conventions.RULES["vertex_transform"] if m != profile.vertex_transform)
    vertices, alternates, faces, mesh_index, offset = [], [], [], [], 0
    for k, mesh in enumerate(scene.meshes):
        mvp = mvp_matrix(scene, mesh, options)
        vertices.append(transforms.clip_coordinates(mvp, mesh.positions, profile.vertex_transform))
        alternates.append(transforms.clip_coordinates(mvp, mesh.positions, other_transform))
        faces.append(np.asarray(mesh.faces, dtype=np.int64) + offset)
        mesh_index.append(np.full(len(mesh.faces), k))
        offset += len(mesh.positions)
    if not faces:
        vertices = alternates = [np.zeros((0, 4), np.float32)]
        faces, mesh_index = [np.zeros((0, 3), np.int64)], [np.zeros(0, np.int64)]
    vertices, faces = np.concatenate(vertices).astype(np.float32), np.concatenate(faces)
    alternates = np.concatenate(alternates).astype(np.float32)

    whole = (clip.outcodes(vertices, planes) == 0)[faces].all(axis=1)
    accepted, others = np.flatnonzero(whole), np.flatnonzero(~whole)
    cut = clip.clip_triangles(vertices[faces[others]], planes)
    source = np.concatenate([accepted, others[cut.source]])
    order = np.argsort(source, kind="stable")                      # draw order: by source triangle
    clipped = np.concatenate([vertices[faces[accepted]], cut.triangles])[order]
    weights = np.concatenate([np.broadcast_to(np.eye(3, dtype=np.float32), (len(accepted), 3, 3)), cut.weights])[order]
    made = np.concatenate([np.zeros((len(accepted), 3), bool), cut.made])[order]

    W, H = options.width, options.height

    def window_of(c, method):
        return raster.window_coordinates(c, W, H, method, options.depth_convention)

    if profile.viewport_transform == "llvmpipe":
        # Fused multiply-add only for vertices straight from a vertex shader.
        direct = "separate" if SHADING_MODES[options.shading].geometry_stage else "fused"
        window = np.concatenate([window_of(vertices, direct)[faces[accepted]],
                                 np.where(cut.made[..., None], window_of(cut.triangles, "separate"),
                                          window_of(cut.triangles, direct))])[order]
    else:
        window = np.concatenate([window_of(vertices, profile.viewport_transform)[faces[accepted]],
                                 window_of(cut.triangles, profile.viewport_transform)])[order]
    # Which vertices every arithmetic puts on the same grid point (per vertex, then per corner).
    mine = window_of(vertices, "exact" if profile.viewport_transform == "exact" else "separate")
    alternatives = [window_of(c, m) for c in (vertices, alternates) for m in VIEWPORT_METHODS]
    exact_vertex = raster.exact_corners(mine, alternatives, np.zeros(len(vertices), bool), profile.subpixel_bits)
    corner_vertex = np.concatenate([faces[accepted], np.take_along_axis(faces[others[cut.source]],
                                                                        np.argmax(cut.weights, axis=2), axis=1)])[order]
    exact = exact_vertex[corner_vertex] & ~made
    return Geometry(clipped, source[order], weights, window, np.concatenate(mesh_index), exact)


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

    def visible_depth_bound(self) -> np.ndarray | None:
        """The derived depth bound of the visible fragment of each pixel (0 where none),
        None under a profile that models the driver's depth (depth_bound "one_unit")."""
        if self.zbuffer.bound is None:
            return None
        return np.where(self.visible >= 0, self.zbuffer.bound, 0)

    def visible_triangle(self) -> np.ndarray:
        """Scene triangle id of the visible fragment of each pixel, −1 where none."""
        ids = np.full(len(self.visible), -1, dtype=np.int64)
        hit = self.visible >= 0
        ids[hit] = self.geometry.source[self.triangles.order[self.visible[hit]]]
        return ids


def rasterize_scene(scene: Scene, options: RenderOptions) -> Rasterized:
    """Vertex stage, clipping, setup, then fragments in batches through depth
    interpolation and the z-buffer, so that memory follows the pixels, not the overdraw."""
    profile = conventions.get_profile(options.profile)
    geometry = vertex_stage(scene, options)
    tris = raster.setup_triangles(geometry.window, options.cull_back_faces, profile, geometry.exact)
    W, H = options.width, options.height
    derived = profile.depth_bound == "derived"
    zbuffer = raster.DepthBuffer.cleared(W, H, options.depth_convention, bounds=derived)
    rivals = []
    covered = np.zeros(W * H, bool)
    for frags in raster.fragment_batches(tris, W, H, options.traversal, profile.edge_band, profile.coverage):
        covered[(frags.j * W + frags.i)[frags.covered]] = True
        depth = raster.fragment_depth(tris, frags, profile.depth_interpolation, profile.depth_rounding)
        bound = None
        if derived:
            bound = derived_depth_bound(tris.window[frags.t], raster.barycentrics(tris, frags),
                                        frags.i + conventions.PIXEL_CENTER, frags.j + conventions.PIXEL_CENTER,
                                        profile.subpixel_bits)
        order = tris.order[frags.t]
        zbuffer.test(frags, depth, order, W, bound)
        rivals.append(raster.Rivals.of(frags, depth, order, zbuffer, W, bound))
    ambiguous = raster.ambiguity(raster.Rivals.concatenate(rivals), zbuffer, W, H)
    drawn = zbuffer.order
    visible = np.full(W * H, -1, dtype=np.int64)
    visible[drawn >= 0] = np.searchsorted(tris.order, drawn[drawn >= 0])   # order is increasing
    return Rasterized(geometry, tris, zbuffer, visible, ambiguous, covered)


def to_image(flat: np.ndarray, options: RenderOptions) -> np.ndarray:
    """Row-major y-up pixels -> an (H, W, ...) image with row 0 at the top."""
    return np.ascontiguousarray(flat.reshape((options.height, options.width) + flat.shape[1:])[::-1])
