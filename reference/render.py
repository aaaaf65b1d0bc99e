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
    uvs (V, 2) (zeros for meshes without), tangents (V, 4) (xyz in world space, w the
    handedness), faces (T, 3) indices into them (scene triangle ids index the rows), and
    per-triangle material arrays."""

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    faces: np.ndarray
    material: dict

    @classmethod
    def of(cls, scene: Scene) -> "WorldGeometry":
        from .texture import mesh_tangents

        positions, normals, uvs, tangents, faces, offset = [], [], [], [], [], 0
        material = {k: [] for k in ("color", "alpha", "ka", "kd", "ks", "shininess")}
        for mesh in scene.meshes:
            positions.append(transforms.transform_points(mesh.model, mesh.positions))
            normals.append(shading.normalize(mesh.normals.astype(np.float64) @ transforms.normal_matrix(mesh.model).T))
            uvs.append(np.zeros((len(mesh.positions), 2)) if mesh.uvs is None else mesh.uvs.astype(np.float64))
            # tangents only matter under a normal map; skip the work for every other mesh
            t = (mesh_tangents(mesh).astype(np.float64) if mesh.material.normal_map
                 else np.zeros((len(mesh.positions), 4)))
            tangents.append(np.column_stack([transforms.transform_vectors(mesh.model, t[:, :3]), t[:, 3]]))
            faces.append(mesh.faces.astype(np.int64) + offset)
            offset += len(mesh.positions)
            m, n = mesh.material, len(mesh.faces)
            material["color"].append(np.tile(m.color[:3], (n, 1)))
            material["alpha"].append(np.full(n, m.color[3]))
            for k in ("ka", "kd", "ks", "shininess"):
                material[k].append(np.full(n, getattr(m, k)))
        return cls(*(np.concatenate(a) for a in (positions, normals, uvs, tangents, faces)),
                   {k: np.concatenate(v) for k, v in material.items()})


def pixel_barycentrics(r: Rasterized, t: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Perspective-correct barycentric weights (N, 3) of the centres of pixels (i, j) with
    respect to the scene triangle behind rasterized triangle t: screen-space weights of
    the (possibly clipped) triangle, extended outside it where the pixel is (helper
    pixels), made perspective-correct with its corners' clip w, then carried through the
    clipper's weights back to the source triangle's vertices."""
    tris, g = r.triangles, r.geometry
    none = np.zeros(len(t), bool)
    screen = raster.barycentrics(tris, raster.Fragments(t, i, j, none, none))
    clipped = tris.order[t]
    slots = tris.slots[t]
    w = np.take_along_axis(g.clipped[clipped, :, 3], slots, axis=1).astype(np.float64)
    corner_weights = np.take_along_axis(g.weights[clipped], slots[..., None], axis=1).astype(np.float64)
    return np.einsum("nc,ncv->nv", raster.perspective_correct(screen, w), corner_weights)


def interpolate(b: np.ndarray, vertex_values: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Σ_k b_k·value(vertex k) for each pixel's triangle (faces (N, 3))."""
    return np.einsum("nv,nvc->nc", b, vertex_values[faces])


def texture_lookups(scene: Scene, options: RenderOptions, r: Rasterized, world: WorldGeometry, tri, winners, b,
                    attribute: str):
    """Where each visible pixel samples its material's texture (`attribute` "texture" or
    "normal_map"): (mesh index (N,), uv (N, 2), λ (N,)), with −1, NaN, NaN where there is
    no such texture and λ NaN for unmipmapped filters. λ comes from coarse derivatives
    per 2×2 quad, taken at the quad's lower-left pixel with the triangle's plane extended
    to the helper pixels: du/dx = u(x0+1, y0) − u(x0, y0), du/dy = u(x0, y0+1) − u(x0, y0)."""
    from .texture import level_of_detail

    profile = conventions.get_profile(options.profile)
    frags = r.fragments
    mesh_of = r.geometry.mesh_of_triangle[tri]
    which = np.full(len(tri), -1)
    uv = np.full((len(tri), 2), np.nan)
    lod = np.full(len(tri), np.nan)
    for k, mesh in enumerate(scene.meshes):
        texture = getattr(mesh.material, attribute)
        sel = np.flatnonzero(mesh_of == k)
        if texture is None or not len(sel):
            continue
        which[sel] = k
        faces = world.faces[tri[sel]]
        uv[sel] = interpolate(b[sel], world.uvs, faces)
        if texture.mipmapped:
            t = frags.t[winners[sel]]
            x0, y0 = frags.i[winners[sel]] & ~1, frags.j[winners[sel]] & ~1
            at = [interpolate(pixel_barycentrics(r, t, x0 + dx, y0 + dy), world.uvs, faces)
                  for dx, dy in ((0, 0), (1, 0), (0, 1))]
            ddx, ddy = at[1] - at[0], at[2] - at[0]
            lod[sel] = level_of_detail(texture, ddx[:, 0], ddx[:, 1], ddy[:, 0], ddy[:, 1], profile.texture_lod)
    return which, uv, lod


def sample_textures(scene: Scene, options: RenderOptions, r: Rasterized, world: WorldGeometry, tri, winners, b,
                    attribute: str):
    """RGBA texels (N, 4) of each visible pixel's colour texture or normal map (ones where
    its material has none), filtered as its Texture says."""
    from .texture import sample

    weights = conventions.get_profile(options.profile).filter_weights
    which, uv, lod = texture_lookups(scene, options, r, world, tri, winners, b, attribute)
    out = np.ones((len(tri), 4))
    for k in np.unique(which[which >= 0]):
        sel = which == k
        texture = getattr(scene.meshes[k].material, attribute)
        out[sel] = sample(texture, uv[sel, 0], uv[sel, 1], lod[sel] if texture.mipmapped else None, weights)
    return out


def _visible_pixels(scene: Scene, options: RenderOptions):
    """Rasterize and find, for every pixel with a visible surface, its scene triangle, the
    winning fragment and the perspective-correct barycentrics of its centre."""
    r = rasterize_scene(scene, options)
    ids = r.visible_triangle()
    hit = ids >= 0
    winners = r.zbuffer.winner[hit]
    b = pixel_barycentrics(r, r.fragments.t[winners], r.fragments.i[winners], r.fragments.j[winners])
    return r, ids, hit, winners, b


def _per_pixel(values: np.ndarray, hit: np.ndarray, options: RenderOptions) -> np.ndarray:
    """Values of the visible pixels laid out as an image, NaN elsewhere."""
    out = np.full((len(hit),) + values.shape[1:], np.nan)
    out[hit] = values
    return _image(out, options)


def surface_points(scene: Scene, options: RenderOptions | None = None):
    """Per pixel (row 0 at the top): the world position (H, W, 3) and unit interpolated
    normal (H, W, 3) of the visible surface, NaN where nothing was drawn: what Phong
    shading (and the shadow test) sees at each pixel."""
    options = options or RenderOptions()
    r, ids, hit, winners, b = _visible_pixels(scene, options)
    world = WorldGeometry.of(scene)
    faces = world.faces[ids[hit]]
    return (_per_pixel(interpolate(b, world.positions, faces), hit, options),
            _per_pixel(shading.normalize(interpolate(b, world.normals, faces)), hit, options))


def texture_coordinates(scene: Scene, options: RenderOptions | None = None, attribute: str = "texture"):
    """Per pixel (row 0 at the top): the texture coordinates (H, W, 2) and level of detail
    (H, W) at which the visible surface samples its colour texture (or normal map), NaN
    where it has none: for debugging mappings, and for telling texel and mip-level
    boundaries (where float rounding may legitimately pick a neighbour) in tests."""
    options = options or RenderOptions()
    r, ids, hit, winners, b = _visible_pixels(scene, options)
    _, uv, lod = texture_lookups(scene, options, r, WorldGeometry.of(scene), ids[hit], winners, b, attribute)
    return _per_pixel(uv, hit, options), _per_pixel(lod, hit, options)


def light_visibility(scene: Scene, options: RenderOptions, lights, position, normal) -> np.ndarray:
    """(N, L): how much of each light reaches each point, from its shadow map."""
    from . import shadow

    out = np.ones((len(position), len(scene.lights)))
    for k, light in enumerate(scene.lights):
        smap = shadow.render_shadow_map(scene, light, options)
        l, _ = shading.light_direction(lights, k, position)
        out[:, k] = shadow.shadow_visibility(smap, light, position, normal, l, options)
    return out


def shade(scene: Scene, options: RenderOptions, r: Rasterized, ids: np.ndarray) -> np.ndarray:
    """Colour (P, 4) float in [0, 1] for the visible pixels (ids >= 0): deferred, so the
    cost follows the pixels, not the overdraw."""
    hit = ids >= 0
    tri = ids[hit]
    winners = r.zbuffer.winner[hit]
    world = WorldGeometry.of(scene)
    textured = any(m.material.texture or m.material.normal_map for m in scene.meshes)
    b = pixel_barycentrics(r, r.fragments.t[winners], r.fragments.i[winners], r.fragments.j[winners]) \
        if textured or options.shading in ("gouraud", "phong") else None
    texel = sample_textures(scene, options, r, world, tri, winners, b, "texture") if textured else np.ones((len(tri), 4))
    mat = world.material
    alpha = mat["alpha"][tri] * texel[:, 3]
    if options.shading == "unlit":
        return np.column_stack([mat["color"][tri] * texel[:, :3], alpha])
    lights = shading.LightArrays.from_lights(scene.lights)
    eye = eye_position(scene)
    blinn = options.specular == "blinn-phong"
    faces = world.faces[tri]
    if options.shading == "flat":
        # One evaluation per visible triangle: face normal, at the centroid.
        visible, inverse = np.unique(tri, return_inverse=True)
        m = {k: v[visible] for k, v in mat.items()}
        lit = shading.phong_lighting(shading.face_centroids(world.positions, world.faces[visible]),
                                     shading.face_normals(world.positions, world.faces[visible]),
                                     eye, m, lights, blinn)[inverse]
        lit = np.clip(lit, 0.0, 1.0) * texel[:, :3]          # GL_MODULATE
    elif options.shading == "gouraud":
        # Lighting at the vertices of the visible triangles, colours interpolated.
        m = {k: np.repeat(v[tri], 3, axis=0) for k, v in mat.items()}
        vertex_colors = shading.phong_lighting(world.positions[faces.ravel()], world.normals[faces.ravel()],
                                               eye, m, lights, blinn).reshape(-1, 3, 3)
        lit = np.clip(np.einsum("nv,nvc->nc", b, vertex_colors), 0.0, 1.0) * texel[:, :3]
    else:
        # Phong: interpolate position and normal, renormalise (perturb), light every pixel.
        position = interpolate(b, world.positions, faces)
        normal = shading.normalize(interpolate(b, world.normals, faces))
        if any(mesh.material.normal_map for mesh in scene.meshes):
            from .texture import perturbed_normal

            mapped = np.array([mesh.material.normal_map is not None for mesh in scene.meshes])[
                r.geometry.mesh_of_triangle[tri]]
            normal_texel = sample_textures(scene, options, r, world, tri, winners, b, "normal_map")
            tangent = interpolate(b, world.tangents, faces)
            normal[mapped] = perturbed_normal(normal[mapped], tangent[mapped], normal_texel[mapped])
        m = {k: v[tri] for k, v in mat.items()}
        m["color"] = m["color"] * texel[:, :3]
        visibility = light_visibility(scene, options, lights, position, normal) if options.shadows else None
        lit = shading.phong_lighting(position, normal, eye, m, lights, blinn, visibility)
    lit = np.clip(lit, 0.0, 1.0)
    if options.color_space == "srgb":
        lit = shading.linear_to_srgb(lit)
    return np.column_stack([lit, alpha])


def resolve_ssaa(frame: Frame, k: int) -> Frame:
    """Average k×k blocks of samples into pixels: colour is the mean of the block's 8-bit
    samples rounded to nearest (ties to even); depth and triangle_id are those of the
    block's sample (k//2, k//2) counted from its top-left, the one nearest the pixel centre
    (just below and right of it for even k); a pixel is ambiguous if any of its samples
    is. Both renderers resolve with this function."""
    if k == 1:
        return frame
    h, w = frame.triangle_id.shape[0] // k, frame.triangle_id.shape[1] // k

    def blocks(a):
        return a.reshape((h, k, w, k) + a.shape[2:])

    color = np.rint(blocks(frame.color.astype(np.float64)).mean(axis=(1, 3))).astype(np.uint8)
    pick = (slice(None), k // 2, slice(None), k // 2)
    ambiguous = None if frame.ambiguous is None else blocks(frame.ambiguous).any(axis=(1, 3))
    return Frame(color=color, depth=np.ascontiguousarray(blocks(frame.depth)[pick]),
                 triangle_id=np.ascontiguousarray(blocks(frame.triangle_id)[pick]), ambiguous=ambiguous)


def render(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """Render `scene` with the reference rasterizer."""
    options = options or RenderOptions()
    if options.msaa:
        raise ValueError("MSAA is the GPU's own multisampling and has no reference; use ssaa=k (supersampling), "
                         "which both renderers do identically")
    if options.ssaa > 1:
        return resolve_ssaa(render(scene, options.sample_grid), options.ssaa)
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
