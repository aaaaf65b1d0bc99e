"""The reference renderer: render(scene, options) -> Frame, the same face as gl.render.

The pipeline, stage by stage: vertex transform to clip space, clipping to the view
volume, window transform and snapping, rasterization with the fill rule, the z-buffer,
then colour for the visible fragment of each pixel only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import clip, conventions, raster, shading, transforms
from .scene import Frame, RenderOptions, Scene


def to_unorm8(color) -> np.ndarray:
    """Colours to 8-bit: round(clamp(c, 0, 1)·255) in float32, ties to even."""
    c = np.clip(np.asarray(color, dtype=np.float32), 0, 1)
    return np.rint(c * np.float32(255)).astype(np.uint8)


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
    profile = conventions.get_profile(options.profile)
    triangles, mesh_index = [], []
    for k, mesh in enumerate(scene.meshes):
        clip_v = transforms.clip_coordinates(mvp_matrix(scene, mesh), mesh.positions, profile.vertex_transform)
        triangles.append(clip_v[mesh.faces])
        mesh_index.append(np.full(len(mesh.faces), k))
    if not triangles:
        triangles, mesh_index = [np.zeros((0, 3, 4), np.float32)], [np.zeros(0, np.int64)]
    clipped, source, weights, made = clip.clip_triangles(np.concatenate(triangles))
    W, H = options.width, options.height
    if profile.viewport_transform == "llvmpipe":
        # Fused multiply-add only for vertices straight from a vertex shader.
        fused = ~made & (options.shading not in conventions.GEOMETRY_STAGE_SHADINGS)
        window = np.where(fused[..., None], raster.window_coordinates(clipped, W, H, "fused"),
                          raster.window_coordinates(clipped, W, H, "separate"))
    else:
        window = raster.window_coordinates(clipped, W, H, profile.viewport_transform)
    return Geometry(clipped, source, weights, window, np.concatenate(mesh_index))


@dataclass
class Rasterized:
    """Everything the pipeline knows after the z-buffer (arrays over pixels are
    row-major with row 0 at the bottom, as in GL window space)."""

    geometry: Geometry
    triangles: raster.Triangles
    fragments: raster.Fragments
    depth: np.ndarray
    zbuffer: raster.DepthBuffer
    ambiguous: np.ndarray

    def visible_triangle(self) -> np.ndarray:
        """Scene triangle id of the visible fragment of each pixel, −1 where none."""
        w = self.zbuffer.winner
        ids = np.full(len(w), -1, dtype=np.int64)
        hit = w >= 0
        ids[hit] = self.geometry.source[self.triangles.order[self.fragments.t[w[hit]]]]
        return ids


def rasterize_scene(scene: Scene, options: RenderOptions) -> Rasterized:
    geometry = vertex_stage(scene, options)
    tris = raster.setup_triangles(geometry.window, options.cull_back_faces)
    W, H = options.width, options.height
    frags = raster.rasterize(tris, W, H, options.traversal)
    depth = raster.fragment_depth(tris, frags, conventions.get_profile(options.profile).depth_interpolation)
    zbuffer = raster.depth_test(frags, depth, tris.order[frags.t], W, H)
    ambiguous = raster.ambiguity(frags, depth, zbuffer, W, H)
    return Rasterized(geometry, tris, frags, depth, zbuffer, ambiguous)


def _image(flat: np.ndarray, options: RenderOptions) -> np.ndarray:
    """Row-major y-up pixels -> an (H, W, ...) image with row 0 at the top."""
    return np.ascontiguousarray(flat.reshape((options.height, options.width) + flat.shape[1:])[::-1])


@dataclass
class WorldGeometry:
    """All meshes in world space, concatenated: positions and unit normals (V, 3) float64,
    faces (T, 3) indices into them (scene triangle ids index the rows), and per-triangle
    material arrays."""

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    material: dict

    @classmethod
    def of(cls, scene: Scene) -> "WorldGeometry":
        positions, normals, faces, offset = [], [], [], 0
        material = {k: [] for k in ("color", "alpha", "ka", "kd", "ks", "shininess")}
        for mesh in scene.meshes:
            positions.append(transforms.transform_points(mesh.model, mesh.positions))
            normals.append(shading.normalize(mesh.normals.astype(np.float64) @ transforms.normal_matrix(mesh.model).T))
            faces.append(mesh.faces.astype(np.int64) + offset)
            offset += len(mesh.positions)
            m, n = mesh.material, len(mesh.faces)
            material["color"].append(np.tile(m.color[:3], (n, 1)))
            material["alpha"].append(np.full(n, m.color[3]))
            for k in ("ka", "kd", "ks", "shininess"):
                material[k].append(np.full(n, getattr(m, k)))
        return cls(np.concatenate(positions), np.concatenate(normals), np.concatenate(faces),
                   {k: np.concatenate(v) for k, v in material.items()})


def source_barycentrics(r: Rasterized, winners: np.ndarray) -> np.ndarray:
    """Perspective-correct barycentric weights (N, 3) of the pixel centres of the given
    winning fragments with respect to their scene triangle's three vertices: screen-space
    weights of the (possibly clipped) triangle, made perspective-correct with its corners'
    clip w, then carried through the clipper's weights back to the source triangle."""
    tris, frags, g = r.triangles, r.fragments, r.geometry
    t = frags.t[winners]
    picked = raster.Fragments(t, frags.i[winners], frags.j[winners], frags.covered[winners], frags.near_edge[winners])
    screen = raster.barycentrics(tris, picked)
    clipped = tris.order[t]
    slots = tris.slots[t]
    w = np.take_along_axis(g.clipped[clipped, :, 3], slots, axis=1).astype(np.float64)
    corner_weights = np.take_along_axis(g.weights[clipped], slots[..., None], axis=1).astype(np.float64)
    b = raster.perspective_correct(screen, w)
    return np.einsum("nc,ncv->nv", b, corner_weights)


def shade(scene: Scene, options: RenderOptions, r: Rasterized, ids: np.ndarray) -> np.ndarray:
    """Colour (P, 4) float in [0, 1] for the visible pixels (ids >= 0): deferred, so the
    cost follows the pixels, not the overdraw."""
    hit = ids >= 0
    tri = ids[hit]
    if options.shading == "unlit":
        colors = np.array([m.material.color for m in scene.meshes]).reshape(-1, 4)
        return colors[r.geometry.mesh_of_triangle[tri]]
    world = WorldGeometry.of(scene)
    lights = shading.LightArrays.from_lights(scene.lights)
    eye = eye_position(scene)
    blinn = options.specular == "blinn-phong"
    mat = world.material
    if options.shading == "flat":
        # One evaluation per visible triangle: face normal, at the centroid.
        visible, inverse = np.unique(tri, return_inverse=True)
        faces = world.faces[visible]
        m = {k: v[visible] for k, v in mat.items()}
        lit = shading.phong_lighting(shading.face_centroids(world.positions, faces),
                                     shading.face_normals(world.positions, faces), eye, m, lights, blinn)[inverse]
    elif options.shading == "gouraud":
        # Lighting at the vertices of the visible triangles, colours interpolated.
        faces = world.faces[tri]
        m = {k: np.repeat(v[tri], 3, axis=0) for k, v in mat.items()}
        vertex_colors = shading.phong_lighting(world.positions[faces.ravel()], world.normals[faces.ravel()],
                                               eye, m, lights, blinn).reshape(-1, 3, 3)
        b = source_barycentrics(r, r.zbuffer.winner[hit])
        lit = np.einsum("nv,nvc->nc", b, vertex_colors)
    else:
        # Phong: interpolate position and normal, renormalise, light every pixel.
        faces = world.faces[tri]
        b = source_barycentrics(r, r.zbuffer.winner[hit])
        position = np.einsum("nv,nvc->nc", b, world.positions[faces])
        normal = np.einsum("nv,nvc->nc", b, world.normals[faces])
        m = {k: v[tri] for k, v in mat.items()}
        lit = shading.phong_lighting(position, normal, eye, m, lights, blinn)
    lit = np.clip(lit, 0.0, 1.0)
    if options.color_space == "srgb":
        lit = shading.linear_to_srgb(lit)
    return np.column_stack([lit, mat["alpha"][tri]])


def render(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """Render `scene` with the reference rasterizer."""
    options = options or RenderOptions()
    r = rasterize_scene(scene, options)
    ids = r.visible_triangle()
    color = np.tile(to_unorm8(options.background), (len(ids), 1))
    color[ids >= 0] = to_unorm8(shade(scene, options, r, ids))
    depth = (r.zbuffer.depth / conventions.DEPTH_MAX).astype(np.float32)
    return Frame(color=_image(color, options), depth=_image(depth, options),
                 triangle_id=_image(ids.astype(np.int32), options), ambiguous=_image(r.ambiguous, options))


def coverage_count(scene: Scene, options: RenderOptions | None = None) -> np.ndarray:
    """How many fragments each pixel receives with no depth test: (H, W) int32, row 0 at
    the top. A closed or shared-edge mesh, drawn with the fill rule, covers each pixel
    of its interior exactly once per layer."""
    options = options or RenderOptions()
    geometry = vertex_stage(scene, options)
    tris = raster.setup_triangles(geometry.window, options.cull_back_faces)
    frags = raster.rasterize(tris, options.width, options.height, options.traversal, band=0)
    counts = np.bincount(frags.j * options.width + frags.i, minlength=options.width * options.height)
    return _image(counts.astype(np.int32), options)
