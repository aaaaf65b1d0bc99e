"""A Whitted ray tracer: the global illumination model's reference, over the same scene
model as the rasterizer.

    I(ray) = I_direct + I_reflected + I_transmitted          at the first surface hit
    I_direct      = (1 − k_r − k_t)·(the Phong model, each light's diffuse and specular
                    terms only where a shadow ray reaches the light)
    I_reflected   = (k_r + k_t·F)·I(reflected ray)
    I_transmitted = k_t·(1 − F)·I(refracted ray)               (none under total internal reflection)

with the Material's weights and Schlick's F (reference/environment.py), down to
RenderOptions.max_depth bounces; a ray that escapes, or one at the last depth, sees the
environment (the cube map's level 0, or the background). Primary rays go through the pixel
centres the rasterizer samples (environment.view_direction), so the first hit is the
rasterizer's visible triangle wherever no edge passes near the centre.

Triangles are found through a bounding-volume hierarchy (shaderlab.bvh, which the GPU's
tracer reads too: median splits on the longest axis), every ray of a node tested at once (`intersect`), each triangle by
Möller and Trumbore's test, in float64.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderlab import conventions
from shaderlab.bvh import BVH, build_bvh, ray_offset
from shaderlab.comparison import traced_depth_bound
from shaderlab.derived import LightArrays
from shaderlab.reference import environment, shading
from shaderlab.reference.texture import sample
from shaderlab.reference.world import WorldGeometry
from shaderlab.scene import Frame, RenderOptions, Scene


def ray_box(lo, hi, origins, inverse, t_max) -> np.ndarray:
    """Slab test: which rays (origin + t·d, 0 <= t < t_max) meet the box [lo, hi]."""
    with np.errstate(invalid="ignore"):  # 0·∞ on a ray parallel to a slab's face: no limit there
        t0, t1 = (lo - origins) * inverse, (hi - origins) * inverse
    near = np.nan_to_num(np.minimum(t0, t1), nan=-np.inf).max(axis=1)
    far = np.nan_to_num(np.maximum(t0, t1), nan=np.inf).min(axis=1)
    return (near <= far) & (far >= 0) & (near < t_max)


def ray_triangles(origins, directions, corners, t_min):
    """Möller–Trumbore for each ray against each of a leaf's triangles: (t, u, v) (N, K),
    t = inf where the ray misses (edges count as inside) or t <= t_min; the hit point is
    (1 − u − v)·a + u·b + v·c."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    e1, e2 = (b - a)[None], (c - a)[None]
    d = directions[:, None]
    p = np.cross(d, e2)
    det = np.einsum("nkc,nkc->nk", np.broadcast_to(e1, p.shape), p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = origins[:, None] - a[None]
        u = np.einsum("nkc,nkc->nk", s, p) * inv
        q = np.cross(s, np.broadcast_to(e1, s.shape))
        v = np.einsum("nkc,nkc->nk", d, q) * inv
        t = np.einsum("nkc,nkc->nk", np.broadcast_to(e2, q.shape), q) * inv
        hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > t_min)  # NaN where det = 0: no hit
    return np.where(hit, t, np.inf), u, v


def intersect(bvh: BVH, origins: np.ndarray, directions: np.ndarray, t_min: float = 0.0, t_max=np.inf):
    """The nearest hit of each ray: (triangle (N,) or −1, t (N,), u, v), the node's rays
    tested together at every node, children visited only by the rays that meet their box
    nearer than the best hit so far."""
    n = len(origins)
    best_t = np.broadcast_to(np.asarray(t_max, float), (n,)).copy()
    best = np.full(n, -1)
    best_u, best_v = np.zeros(n), np.zeros(n)
    with np.errstate(divide="ignore"):
        inverse = 1.0 / directions
    stack = [(0, np.arange(n))]
    while stack:
        node, rays = stack.pop()
        rays = rays[ray_box(bvh.lo[node], bvh.hi[node], origins[rays], inverse[rays], best_t[rays])]
        if not len(rays):
            continue
        if bvh.left[node] >= 0:
            stack.append((bvh.right[node], rays))
            stack.append((bvh.left[node], rays))
            continue
        ids = bvh.order[bvh.start[node] : bvh.start[node] + bvh.count[node]]
        t, u, v = ray_triangles(origins[rays], directions[rays], bvh.triangles[ids], t_min)
        k = np.argmin(t, axis=1)
        tk = t[np.arange(len(rays)), k]
        closer = tk < best_t[rays]
        r = rays[closer]
        best_t[r], best[r] = tk[closer], ids[k[closer]]
        best_u[r], best_v[r] = u[closer, k[closer]], v[closer, k[closer]]
    return best, np.where(best >= 0, best_t, np.inf), best_u, best_v


# --- Shading the hits ----------------------------------------------------------------------------------


@dataclass
class TracedScene:
    """What the tracer reads of a scene: its triangles in world space (WorldGeometry), their
    BVH, the lights, the eye, the environment and the scale of secondary rays' offset."""

    world: WorldGeometry
    bvh: BVH
    lights: LightArrays
    scene: Scene
    offset: float

    @classmethod
    def of(cls, scene: Scene) -> TracedScene:
        for mesh in scene.meshes:
            if mesh.primitive != "triangles":
                raise ValueError(
                    f"mesh {mesh.name!r} is drawn as {mesh.primitive}: the ray tracer intersects triangles only; "
                    f"render it with illumination='local'"
                )
        world = WorldGeometry.of(scene)
        corners = world.positions[world.faces]
        return cls(world, build_bvh(corners), LightArrays.from_lights(scene.lights), scene, ray_offset(corners))


def trace(ts: TracedScene, origins, directions, depth: int, options: RenderOptions, first: bool = False):
    """Radiance (N, 3) along each ray, `depth` bounces left (the environment where it
    escapes); with `first` (primary rays) (radiance, components, triangle, t): also the
    Whitted sum's three terms [direct, reflected, transmitted], each (N, 3) and NaN where
    the ray escapes, and the hits. The local term's shadow rays, then the reflected and
    refracted rays of materials that have them, traced as one batch each."""
    triangle, t, u, v = intersect(ts.bvh, origins, directions, t_min=0.0 if first else ts.offset)
    out = environment.environment_radiance(
        ts.scene.environment, options.background, directions, None if not _mipmapped(ts) else np.zeros(len(origins))
    )
    hit = np.flatnonzero(triangle >= 0)
    parts = [np.zeros((0, 3))] * 3
    if len(hit):
        parts = shade_hits(ts, origins[hit], directions[hit], triangle[hit], t[hit], u[hit], v[hit], depth, options)
        out[hit] = parts[0] + parts[1] + parts[2]
    if not first:
        return out
    components = [np.full((len(origins), 3), np.nan) for _ in parts]
    for component, part in zip(components, parts):
        component[hit] = part
    return out, components, triangle, t


def _mipmapped(ts: TracedScene) -> bool:
    return ts.scene.environment is not None and ts.scene.environment.mipmapped


def shade_hits(ts: TracedScene, origins, directions, triangle, t, u, v, depth, options):
    """The Whitted sum's three terms (module docstring) at the hits, each (N, 3): the
    Phong model with shadow rays, weighted; the reflected and the transmitted rays'
    radiance, weighted (zeros where the material has none)."""
    world = ts.world
    faces = world.faces[triangle]
    b = np.column_stack([1 - u - v, u, v])
    position = origins + t[:, None] * directions
    normal = shading.normalize(np.einsum("nv,nvc->nc", b, world.normals[faces]))
    material = {k: a[triangle] for k, a in world.material.items()}
    material["color"] = material["color"] * hit_texels(ts, triangle, b)[:, :3]
    eye = origins  # the viewer of this hit is where its ray came from
    visibility = shadow_visibility(ts, position)
    local = shading.phong_lighting(
        position, normal, eye, material, ts.lights, options.specular == "blinn-phong", visibility
    )
    reflective = (material["reflectivity"] > 0) | (material["transmission"] > 0)
    reflected, transmitted = np.zeros_like(local), np.zeros_like(local)
    if not reflective.any():
        return local, reflected, transmitted
    direct = local.copy()
    k = np.flatnonzero(reflective)
    r, tr, fresnel, disc = environment.environment_directions(position[k], normal[k], eye[k], material["ior"][k])
    w_local, w_r, w_t = environment.environment_weights(
        material["reflectivity"][k], material["transmission"][k], fresnel
    )
    direct[k] = w_local[:, None] * local[k]
    reflected[k] = w_r[:, None] * bounce(ts, position[k], r, depth, options)
    through = (w_t > 0) & (disc >= 0)
    if through.any():
        kt = k[through]
        transmitted[kt] = w_t[through, None] * bounce(ts, position[kt], tr[through], depth, options)
    return direct, reflected, transmitted


def hit_texels(ts: TracedScene, triangle, b) -> np.ndarray:
    """The colour texture's texel (N, 4) at each hit (ones without one), at the hit's
    interpolated uv; mipmapped filters read level 0 (a ray carries no footprint here)."""
    out = np.ones((len(triangle), 4))
    mesh = np.searchsorted(ts.scene.primitive_offsets, triangle, side="right") - 1
    for k in np.unique(mesh):
        texture = ts.scene.meshes[k].material.texture
        if texture is None:
            continue
        sel = mesh == k
        uv = np.einsum("nv,nvc->nc", b[sel], ts.world.uvs[ts.world.faces[triangle[sel]]])
        out[sel] = sample(texture, uv[:, 0], uv[:, 1], np.zeros(sel.sum()) if texture.mipmapped else None)
    return out


def bounce(ts: TracedScene, origins, directions, depth, options):
    """The radiance of secondary rays: traced while bounces are left, else the environment."""
    directions = shading.normalize(directions)
    if depth <= 0:
        lod = None if not _mipmapped(ts) else np.zeros(len(origins))
        return environment.environment_radiance(ts.scene.environment, options.background, directions, lod)
    return trace(ts, origins, directions, depth - 1, options)


def shadow_visibility(ts: TracedScene, position) -> np.ndarray:
    """(N, L): 1 where nothing lies between a point and light k (a shadow ray from the point,
    past the offset; for a directional light, out to infinity), else 0."""
    out = np.ones((len(position), len(ts.lights.kind)))
    for k in range(len(ts.lights.kind)):
        l, _ = shading.light_direction(ts.lights, k, position)
        if ts.lights.kind[k] == 1:  # DIRECTIONAL: unbounded
            limit = np.full(len(position), np.inf)
        else:
            limit = np.linalg.norm(ts.lights.vector[k] - position, axis=1)
        blocked, _, _, _ = intersect(ts.bvh, position, np.ascontiguousarray(l), t_min=ts.offset, t_max=limit)
        out[:, k] = blocked < 0
    return out


# --- Frames -----------------------------------------------------------------------------------------------


def primary_rays(scene: Scene, options: RenderOptions):
    """Origins and unit directions (W·H, 3) of the rays through every pixel centre, raster
    order (row 0 at the bottom): from the near plane along far − near (environment.view_direction)."""
    j, i = np.divmod(np.arange(options.width * options.height), options.width)
    x, y = i + 0.5, j + 0.5
    inverse = np.linalg.inv(scene.camera.projection @ scene.camera.view)
    ndc = np.column_stack([2 * x / options.width - 1, 2 * y / options.height - 1, -np.ones(len(x)), np.ones(len(x))])
    near = ndc @ inverse.T
    near = near[:, :3] / near[:, 3:]
    return near, shading.normalize(environment.view_direction(scene, options, x, y))


def render_global(scene: Scene, options: RenderOptions | None = None) -> Frame:
    """The scene ray traced (the module docstring's model) at RenderOptions.max_depth:
    color, depth (the first hit's window depth, rounded to the 24-bit buffer),
    triangle_id (the first hit's scene-wide id) and the components direct, reflected and
    transmitted (linear radiance, summing to what color encodes), each only if asked for."""
    options = options or RenderOptions(illumination="global")  # its outputs and sampling checked there
    ts = TracedScene.of(scene)
    origins, directions = primary_rays(scene, options)
    radiance, components, triangle, t = trace(ts, origins, directions, options.max_depth, options, first=True)
    fields: dict[str, Any] = {}  # Frame(**fields): the outputs asked for
    if "color" in options.outputs:
        rgb = shading.output_color(radiance, options.color_space)
        color = np.column_stack([conventions.to_unorm8(rgb), np.full(len(rgb), 255, np.uint8)]).astype(np.uint8)
        color[triangle < 0] = conventions.to_unorm8(options.background)
        if scene.environment is not None and options.skybox:
            color[triangle < 0, :3] = conventions.to_unorm8(rgb[triangle < 0])
        fields["color"] = color
    if "triangle_id" in options.outputs:
        fields["triangle_id"] = triangle.astype(np.int32)
    if "depth" in options.outputs:
        hit = triangle >= 0
        fields["depth"] = window_depth(scene, origins + t[:, None] * directions, hit)
        # what a float32 tracer may differ by, for compare (comparison.traced_depth_bound)
        corners = ts.world.positions[ts.world.faces[np.where(hit, triangle, 0)]]
        view_projection = scene.camera.projection @ scene.camera.view
        bound = traced_depth_bound(view_projection, origins, directions, np.where(hit, t, 0.0), corners)
        fields["depth_bound"] = np.where(hit, bound, 0).astype(np.int32)
    for name, component in zip(("direct", "reflected", "transmitted"), components):
        if name in options.outputs:
            fields[name] = component.astype(np.float32)
    h, w = options.height, options.width
    fields = {k: v.reshape((h, w) + v.shape[1:])[::-1].copy() for k, v in fields.items()}
    return Frame(**fields)


def window_depth(scene: Scene, points: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """Window depth (N,) float32 of world points as the 24-bit buffer stores it, 1.0 where
    nothing was hit."""
    clip = (
        np.column_stack([np.where(hit[:, None], points, 0.0), np.ones(len(points))])
        @ (scene.camera.projection @ scene.camera.view).T
    )
    z = (clip[:, 2] / clip[:, 3] + 1) / 2
    units = np.rint(np.clip(z, 0, 1) * conventions.DEPTH_MAX)
    return np.where(hit, units / conventions.DEPTH_MAX, 1.0).astype(np.float32)


def secondary_hits(scene: Scene, origins, directions):
    """The first triangle (scene-wide id, −1 for none) each ray hits, leaving its origin as
    a secondary ray does (t > the offset): for the oracle comparisons."""
    ts = TracedScene.of(scene)
    return intersect(ts.bvh, origins, shading.normalize(directions), t_min=ts.offset)[0]
