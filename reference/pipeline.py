"""The stages every rendering pass shares, on the reference side: the vertex stage (to clip
space), clipping to the view volume, the window transform, rasterization with the fill
rule, and the z-buffer. The image pass (render.py) shades what comes out of them; the
shadow pass (shadow.py) keeps only the depth.

Meshes drawn as lines or points (Mesh.primitive) go through the same stages, with the
rasterization rules of primitives.py; every primitive of every kind takes its place in
one draw order (meshes in scene order, each one's primitives in order), as GL draws them.

Every stage reads the pass's state (state.RasterState: the options and each rule of their
conventions profile as its implementation), which rasterize_scene resolves once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shaderlab import conventions
from shaderlab.derived import check_primitive_shading, mesh_shading, mvp_matrix
from shaderlab.reference import clip, primitives, raster
from shaderlab.reference.state import RasterState
from shaderlab.registry import SHADING_MODES
from shaderlab.scene import RenderOptions, Scene


@dataclass
class Geometry:
    """The scene's triangles after the vertex stage and clipping.

    clipped (T', 3, 4): clip-space triangles that survive clipping, in draw order;
    source (T',): each one's scene-wide primitive id; weights (T', 3, 3): each corner as
    weights of the source triangle's vertices; window (T', 3, 3) window coordinates;
    mesh_of_triangle (scene.primitive_count,): the mesh of each scene-wide primitive id,
    of every kind; exact (T', 3): corners every conformant arithmetic puts on the same
    subpixel (`raster.exact_corners`).
    """

    clipped: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    window: np.ndarray
    mesh_of_triangle: np.ndarray
    exact: np.ndarray


def scene_ids(scene: Scene, kind: str):
    """For the meshes drawn as `kind`: (mesh index, scene-wide id of its first primitive)."""
    return [
        (k, int(offset))
        for k, (mesh, offset) in enumerate(zip(scene.meshes, scene.primitive_offsets))
        if mesh.primitive == kind
    ]


def vertex_stage(scene: Scene, state: RasterState) -> Geometry:
    """Every triangle mesh's vertices to clip space, its triangles clipped to the view
    volume, and window coordinates. The per-vertex work is done once per vertex, not once
    per corner: a triangle whose three vertices are inside every plane passes untouched
    (trivial accept), and only the rest go through the clipper."""
    options, planes = state.options, state.clip_planes
    # per mesh, then concatenated; each list starts with an empty part, so no mesh is no triangle
    vertex_parts: list[np.ndarray] = [np.zeros((0, 4), np.float32)]
    alternate_parts: list[list[np.ndarray]] = [[np.zeros((0, 4), np.float32)] * len(state.other_vertex_transforms)]
    face_parts, id_parts = [np.zeros((0, 3), np.int64)], [np.zeros(0, np.int64)]
    stage_parts, offset = [np.zeros(0, bool)], 0
    for k, first in scene_ids(scene, "triangles"):
        mesh = scene.meshes[k]
        mvp = mvp_matrix(scene, mesh, options)
        vertex_parts.append(state.vertex_transform(mvp, mesh.positions))
        alternate_parts.append([other(mvp, mesh.positions) for other in state.other_vertex_transforms])
        face_parts.append(np.asarray(mesh.faces, dtype=np.int64) + offset)
        id_parts.append(first + np.arange(len(mesh.faces)))
        stage_parts.append(np.full(len(mesh.positions), SHADING_MODES[mesh_shading(mesh, options)].geometry_stage))
        offset += len(mesh.positions)
    vertices = np.concatenate(vertex_parts).astype(np.float32)
    faces, ids = np.concatenate(face_parts), np.concatenate(id_parts)
    alternates = [np.concatenate(a).astype(np.float32) for a in zip(*alternate_parts)]
    stage = np.concatenate(stage_parts)

    whole = (clip.outcodes(vertices, planes) == 0)[faces].all(axis=1)
    accepted, others = np.flatnonzero(whole), np.flatnonzero(~whole)
    cut = clip.clip_triangles(vertices[faces[others]], planes)
    source = np.concatenate([accepted, others[cut.source]])
    order = np.argsort(source, kind="stable")  # draw order: by source triangle
    clipped = np.concatenate([vertices[faces[accepted]], cut.triangles])[order]
    weights = np.concatenate([np.broadcast_to(np.eye(3, dtype=np.float32), (len(accepted), 3, 3)), cut.weights])[order]

    # the vertices clipping made, or a geometry stage emitted (Profile.viewport_transform)
    made = cut.made | stage[faces[others[cut.source], 0]][:, None]
    with np.errstate(divide="ignore", invalid="ignore"):  # vertices at w = 0 are outside: never used as they are
        whole_window = state.window(vertices, stage)
    window = np.concatenate([whole_window[faces[accepted]], state.window(cut.triangles, made)])
    mesh_of = np.repeat(np.arange(len(scene.meshes)), [m.primitive_count for m in scene.meshes])

    # Which vertices every arithmetic puts on the same grid point (per vertex, then per corner):
    # window coordinates under every vertex transform and every viewport arithmetic.
    alternatives = [
        raster.window_coordinates(c, state.width, state.height, method, options.depth_convention)
        for c in [vertices] + alternates
        for method in raster.WINDOW_ARITHMETIC
    ]
    exact_vertex = raster.exact_corners(
        alternatives[0], alternatives, np.zeros(len(vertices), bool), state.subpixel_bits
    )
    corner_vertex = np.concatenate(
        [faces[accepted], np.take_along_axis(faces[others[cut.source]], np.argmax(cut.weights, axis=2), axis=1)]
    )
    exact = (exact_vertex[corner_vertex] & ~np.concatenate([np.zeros((len(accepted), 3), bool), cut.made]))[order]
    return Geometry(clipped, ids[source[order]], weights, window[order], mesh_of, exact)


@dataclass
class Lines:
    """The scene's line segments after the vertex stage and clipping, in draw order:
    clipped (S, 2, 4) clip coordinates, source (S,) scene-wide primitive ids, weights
    (S, 2, 2) each end as weights of its source segment's two vertices, window (S, 2, 3)
    (the state's line rule says how they are drawn and how attributes vary along them)."""

    clipped: np.ndarray
    source: np.ndarray
    weights: np.ndarray
    window: np.ndarray


@dataclass
class Points:
    """The scene's points inside the view volume, in draw order: clip (P, 4), source (P,)
    scene-wide primitive ids, window (P, 3), size (P,) in pixels."""

    clip: np.ndarray
    source: np.ndarray
    window: np.ndarray
    size: np.ndarray


def line_stage(scene: Scene, state: RasterState) -> Lines:
    """The segments of every mesh drawn as lines, to clip space, clipped (primitives.
    clip_segments) and to window coordinates."""
    ends, ids = [np.zeros((0, 2, 4), np.float32)], [np.zeros(0, np.int64)]
    for k, first in scene_ids(scene, "lines"):
        mesh = scene.meshes[k]
        v = state.vertex_transform(mvp_matrix(scene, mesh, state.options), mesh.positions)
        ends.append(v[mesh.lines])
        ids.append(first + np.arange(len(mesh.lines)))
    cut = primitives.clip_segments(np.concatenate(ends), state.clip_planes)
    return Lines(cut.segments, np.concatenate(ids)[cut.source], cut.weights, state.window(cut.segments, cut.made))


def point_stage(scene: Scene, state: RasterState) -> Points:
    """The vertices of every mesh drawn as points, to clip space and window coordinates,
    those outside the view volume dropped (primitives.points_inside)."""
    clips, id_parts, size_parts = [np.zeros((0, 4), np.float32)], [np.zeros(0, np.int64)], [np.zeros(0)]
    for k, first in scene_ids(scene, "points"):
        mesh = scene.meshes[k]
        clips.append(state.vertex_transform(mvp_matrix(scene, mesh, state.options), mesh.positions))
        id_parts.append(first + np.arange(len(mesh.positions)))
        size_parts.append(np.full(len(mesh.positions), mesh.point_size))
    clip_coords = np.concatenate(clips).astype(np.float32)
    ids, sizes = np.concatenate(id_parts), np.concatenate(size_parts)
    keep = primitives.points_inside(clip_coords, state.clip_planes)
    window = state.window(clip_coords[keep], np.zeros(int(keep.sum()), bool))
    return Points(clip_coords[keep], ids[keep], window, sizes[keep])


@dataclass
class Rasterized:
    """Everything the pipeline knows after the z-buffer (arrays over pixels are
    row-major with row 0 at the bottom, as in GL window space): the z-buffer, the
    rasterized primitive visible at each pixel and the ambiguity mask.

    visible (W·H,) int32: a handle per pixel, −1 where none: 0..T−1 index `triangles`, then
    T..T+S−1 the segments of `lines`, then the points of `points` (see `kind_of`).
    state: the pass's RasterState, which the Surface shading these pixels reads on."""

    state: RasterState
    geometry: Geometry
    triangles: raster.Triangles
    zbuffer: raster.DepthBuffer
    visible: np.ndarray
    ambiguous: np.ndarray
    covered: np.ndarray | None = None  # pixels some fragment covered, stored or not
    lines: Lines | None = None
    points: Points | None = None

    @property
    def line_base(self) -> int:
        return len(self.triangles)

    @property
    def point_base(self) -> int:
        return len(self.triangles) + (len(self.lines.source) if self.lines is not None else 0)

    def kind_of(self, handle: np.ndarray) -> np.ndarray:
        """0 for triangle handles, 1 for lines, 2 for points."""
        return (handle >= self.line_base).astype(np.int64) + (handle >= self.point_base)

    def visible_depth_bound(self) -> np.ndarray | None:
        """The derived depth bound of the visible fragment of each pixel (0 where none),
        None under a profile that models the driver's depth (depth_bound "one_unit")."""
        if self.zbuffer.bound is None:
            return None
        return np.where(self.visible >= 0, self.zbuffer.bound, 0)

    def source_of(self, handle: np.ndarray) -> np.ndarray:
        """Scene-wide primitive ids (triangle, segment or point) of rasterized handles (each >= 0)."""
        kind = self.kind_of(handle)
        out = np.empty(len(handle), np.int64)
        t = kind == 0
        out[t] = self.geometry.source[self.triangles.order[handle[t]]]
        if self.lines is not None:
            out[kind == 1] = self.lines.source[handle[kind == 1] - self.line_base]
        if self.points is not None:
            out[kind == 2] = self.points.source[handle[kind == 2] - self.point_base]
        return out

    def visible_triangle(self) -> np.ndarray:
        """Scene-wide primitive id of the visible fragment of each pixel, −1 where none."""
        ids = np.full(len(self.visible), -1, dtype=np.int64)
        hit = self.visible >= 0
        ids[hit] = self.source_of(self.visible[hit])
        return ids


def offset_window(geometry: Geometry, scene: Scene, state: RasterState) -> np.ndarray:
    """The triangles' window coordinates, with the polygon offset added to their vertices'
    z where the profile's rule does that (softpipe's, primitives.offset_vertices)."""
    add = state.polygon_offset.vertices
    if add is None or all(m.depth_offset == (0.0, 0.0) for m in scene.meshes):
        return geometry.window
    factor_units = np.array([m.depth_offset for m in scene.meshes], np.float64)
    mesh = geometry.mesh_of_triangle[geometry.source]
    return add(geometry.window, factor_units[mesh, 0], factor_units[mesh, 1])


def polygon_offsets(tris: raster.Triangles, geometry: Geometry, scene: Scene, state: RasterState):
    """Each rasterized triangle's polygon offset to add to its fragments (its mesh's
    Mesh.depth_offset, by the profile's rule), or None when no mesh has one or the rule
    offsets the vertices instead (`offset_window`)."""
    add = state.polygon_offset.fragments
    if add is None or all(m.depth_offset == (0.0, 0.0) for m in scene.meshes):
        return None
    factor_units = np.array([m.depth_offset for m in scene.meshes], np.float64)
    mesh = geometry.mesh_of_triangle[geometry.source[tris.order]]
    offset = add(tris, factor_units[mesh, 0], factor_units[mesh, 1])
    return np.where((factor_units[mesh] != 0).any(axis=1), offset, 0).astype(offset.dtype)


def draw_order(*sources: np.ndarray) -> list:
    """Each list's place in the one draw order (by scene-wide id, stable: the pieces of a
    clipped primitive in their order): the ranks the z-buffer keeps, one array per list."""
    ids = np.concatenate(sources)
    rank = np.empty(len(ids), np.int64)
    rank[np.argsort(ids, kind="stable")] = np.arange(len(ids))
    return np.split(rank, np.cumsum([len(s) for s in sources])[:-1])


def primitive_fragments(scene: Scene, state: RasterState, band: float = conventions.EDGE_AMBIGUITY_SUBPIXELS):
    """Lines and points after their vertex stages: (lines, points, batches), batches
    yielding (kind, fragments, stored depth) with fragments.t indexing lines or points."""
    lines, points = line_stage(scene, state), point_stage(scene, state)
    W, H = state.width, state.height

    def batches():
        # batches of about raster.BATCH candidate pixels, however long the lines or large the points
        extent = np.abs(lines.window[:, 1, :2] - lines.window[:, 0, :2]).max(axis=1) if len(lines.source) else []
        for part in _cut(3 * (np.minimum(extent, max(W, H)) + 3)):
            window = lines.window[part]
            frags = state.lines.rasterize(window, W, H, band)
            depth = state.lines.depth(window, frags)
            frags.t = frags.t + part.start
            yield 1, frags, depth
        for part in _cut((np.ceil(points.size) + 3) ** 2):
            window = points.window[part]
            frags = state.points.rasterize(window, points.size[part], W, H, band)
            depth = state.points.depth_units(window[frags.t, 2])
            frags.t = frags.t + part.start
            yield 2, frags, depth

    return lines, points, batches()


def _cut(costs) -> list:
    """Consecutive slices of items whose costs sum to about raster.BATCH each."""
    total = np.cumsum(np.asarray(costs, np.float64))
    if not len(total):
        return []
    ends = np.searchsorted(total, np.arange(raster.BATCH, total[-1], raster.BATCH), side="right")
    bounds = np.unique(np.concatenate([[0], ends, [len(total)]]))
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def rasterize_scene(scene: Scene, options: RenderOptions | RasterState) -> Rasterized:
    """Vertex stage, clipping, setup, then fragments in batches through depth
    interpolation and the z-buffer, so that memory follows the pixels, not the overdraw.
    Triangles, lines and points share the z-buffer in one draw order. The pass's state is
    resolved here, once (`options` may be one already: a shadow map's faces share theirs)."""
    state = RasterState.of(options)
    options = state.options
    check_primitive_shading(scene, options)
    geometry = vertex_stage(scene, state)
    tris = state.setup(offset_window(geometry, scene, state), options.cull_back_faces, geometry.exact)
    lines, points, line_point_batches = primitive_fragments(scene, state)
    tri_rank, line_rank, point_rank = draw_order(geometry.source, lines.source, points.source)
    W, H, bits, bounds = state.width, state.height, state.subpixel_bits, state.depth_bounds
    zbuffer = raster.DepthBuffer.cleared(W, H, options.depth_convention, bounds=bounds.per_fragment)
    rivals = []
    covered = np.zeros(W * H, bool)

    def test(frags, depth, order, bound):
        covered[(frags.j * W + frags.i)[frags.covered]] = True
        zbuffer.test(frags, depth, order, W, bound)
        rivals.append(raster.Rivals.of(frags, depth, order, zbuffer, W, bound))

    offset = polygon_offsets(tris, geometry, scene, state)
    for frags in state.coverage.batches(tris, W, H, options.traversal, state.edge_band):
        z = state.depth_interpolation(tris, frags)
        depth = raster.depth_units_by(z, state.depth_rounding, None if offset is None else offset[frags.t])
        test(frags, depth, tri_rank[tris.order[frags.t]], bounds.triangles(tris, frags, bits))
    for kind, frags, depth in line_point_batches:
        if kind == 1:
            test(frags, depth, line_rank[frags.t], bounds.lines(lines.window, frags, bits))
        else:
            test(frags, depth, point_rank[frags.t], bounds.points(points.window, frags, bits))
    candidates = raster.Rivals.concatenate(rivals)
    rivals.clear()  # the batches' parts, now joined: not kept twice through ambiguity
    ambiguous = raster.ambiguity(candidates, zbuffer, W, H)
    del candidates
    # the handle of each draw order + 1, the keys' low bits: −1 for 0, where nothing was drawn
    handle_of_key = np.full(1 + len(tri_rank) + len(line_rank) + len(point_rank), -1, np.int32)
    handle_of_key[1 + tri_rank[tris.order]] = np.arange(len(tris))
    handle_of_key[1 + line_rank] = len(tris) + np.arange(len(line_rank))
    handle_of_key[1 + point_rank] = len(tris) + len(line_rank) + np.arange(len(point_rank))
    low = np.bitwise_and(zbuffer.key, raster.ORDER_MASK, out=np.empty(W * H, np.uint32), casting="unsafe")
    visible = handle_of_key[low]
    return Rasterized(state, geometry, tris, zbuffer, visible, ambiguous, covered, lines, points)


def to_image(flat: np.ndarray, options: RenderOptions) -> np.ndarray:
    """Row-major y-up pixels -> an (H, W, ...) image with row 0 at the top."""
    return np.ascontiguousarray(flat.reshape((options.height, options.width) + flat.shape[1:])[::-1])
