"""What both twins derive from a Scene the same way, before either draws: the matrix each
mesh is drawn with, the mode it is shaded with, the meshes a shadow map holds, the lights as
arrays, each light's shadow cameras, a texture's mip levels and a mesh's tangents, and the
supersampled frame's resolve. gl uploads these; the reference computes with them."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from shaderlab import conventions, transforms
from shaderlab.registry import OUTPUTS, SHADING_MODES
from shaderlab.scene import Camera, DirectionalLight, Frame, PointLight, RenderOptions, Scene, SpotLight, Texture


def eye_position(scene: Scene) -> np.ndarray:
    """The camera's position in world space: the translation of the inverse view matrix."""
    return np.linalg.inv(scene.camera.view)[:3, 3]


def mvp_matrix(scene: Scene, mesh, options: RenderOptions | None = None) -> np.ndarray:
    """remap · projection · view · model, composed in float64 and rounded once to float32:
    the matrix both renderers receive. remap is the depth convention's (the identity for
    the standard one; reversed depth maps near to 1 and far to 0)."""
    convention = conventions.DEPTH_CONVENTIONS[options.depth_convention if options else conventions.DEPTH_CONVENTION]
    return (np.array(convention.remap, np.float64) @ scene.camera.projection @ scene.camera.view @ mesh.model).astype(
        np.float32
    )


def mesh_shading(mesh, options: RenderOptions) -> str:
    """The shading mode a mesh is drawn with: its own (Mesh.shading), else the frame's."""
    return mesh.shading or options.shading


def check_primitive_shading(scene: Scene, options: RenderOptions):
    """Refuse, on both sides, lines or points drawn with a program that has a geometry
    stage: it takes triangles (the flat mode lights whole faces)."""
    for mesh in scene.meshes:
        mode = mesh_shading(mesh, options)
        if mesh.primitive != "triangles" and SHADING_MODES[mode].geometry_stage:
            fit = [m.name for m in SHADING_MODES.values() if not m.geometry_stage]
            raise ValueError(
                f"mesh {mesh.name!r} is drawn as {mesh.primitive}, which the {mode!r} shading mode "
                f"cannot draw (its program lights whole triangles, in a geometry stage); give the mesh "
                f"shading= one of {', '.join(fit)}, or render with one of those"
            )


def check_global_terms(scene: Scene, options: RenderOptions):
    """Refuse a reflective or transmissive material (Material.global_terms) on a mesh shaded
    by a mode that does not light per pixel: its terms follow the normal at every pixel."""
    for mesh in scene.meshes:
        mode = mesh_shading(mesh, options)
        if mesh.material.global_terms and not SHADING_MODES[mode].shadows:
            per_pixel = [m.name for m in SHADING_MODES.values() if m.shadows]
            raise ValueError(
                f"mesh {mesh.name!r}: its material reflects or transmits (reflectivity "
                f"{mesh.material.reflectivity:g}, transmission {mesh.material.transmission:g}), which needs "
                f"a shading mode that lights per pixel ({', '.join(per_pixel)}), not {mode!r}"
            )


def casts_shadow(mesh) -> bool:
    """Shadow maps hold the meshes drawn as triangles, on both sides: lines and points
    cast no shadow."""
    return mesh.primitive == "triangles"


def shadow_casters(meshes) -> tuple:
    """The meshes a shadow map holds (casts_shadow), without their polygon offset
    (Mesh.depth_offset is for the frame, where a wireframe lies on them)."""
    return tuple(
        m if m.depth_offset == (0.0, 0.0) else m.with_(depth_offset=(0.0, 0.0)) for m in meshes if casts_shadow(m)
    )


POINT, DIRECTIONAL, SPOT = 0, 1, 2
"""LightArrays.kind codes, the GLSL lighting's light kinds (include/lighting.glsl)."""


@dataclass
class LightArrays:
    """The scene's lights as arrays, in the layout the GLSL uniforms use."""

    kind: np.ndarray  # (L,) POINT, DIRECTIONAL or SPOT
    vector: np.ndarray  # (L, 3) position (point, spot) or direction travelled (directional)
    radiance: np.ndarray  # (L, 3) colour · intensity: I_a = I_d = I_s
    attenuation: np.ndarray  # (L, 3) constant, linear, quadratic (point and spot lights)
    axis: np.ndarray  # (L, 3) unit direction of a spot light's cone
    cone: np.ndarray  # (L, 2) cos(inner angle), cos(outer angle) of a spot light

    @classmethod
    def from_lights(cls, lights) -> LightArrays:
        kind, vector, radiance, attenuation, axis, cone = [], [], [], [], [], []
        for light in lights:
            if isinstance(light, (PointLight, SpotLight)):
                kind.append(SPOT if isinstance(light, SpotLight) else POINT)
                vector.append(light.position)
                attenuation.append(light.attenuation)
            elif isinstance(light, DirectionalLight):
                kind.append(DIRECTIONAL)
                vector.append(light.direction)
                attenuation.append((1.0, 0.0, 0.0))
            else:
                raise TypeError(f"not a light: {light!r}")
            if isinstance(light, SpotLight):
                axis.append(np.asarray(light.direction) / np.linalg.norm(light.direction))
                cone.append((np.cos(np.radians(light.inner_angle)), np.cos(np.radians(light.outer_angle))))
            else:
                axis.append((0.0, 0.0, -1.0))
                cone.append((-2.0, -3.0))  # no cone: every direction is inside
            radiance.append(np.asarray(light.color) * light.intensity)
        shape = (len(kind), 3)
        return cls(
            np.array(kind, int),
            np.array(vector, float).reshape(shape),
            np.array(radiance, float).reshape(shape),
            np.array(attenuation, float).reshape(shape),
            np.array(axis, float).reshape(shape),
            np.array(cone, float).reshape(len(kind), 2),
        )


CUBE_FACES = (  # (forward, up) of the six faces of a point light, GL's cube-map orientation
    ((1, 0, 0), (0, -1, 0)),
    ((-1, 0, 0), (0, -1, 0)),
    ((0, 1, 0), (0, 0, 1)),
    ((0, -1, 0), (0, 0, -1)),
    ((0, 0, 1), (0, -1, 0)),
    ((0, 0, -1), (0, -1, 0)),
)


def bounding_sphere(scene: Scene):
    lo, hi = scene.bounds
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)


def _up_for(forward) -> tuple:
    f = np.asarray(forward, float) / np.linalg.norm(forward)
    return (0.0, 0.0, 1.0) if abs(f[1]) > 0.99 else (0.0, 1.0, 0.0)


NEAR_FRACTION = 0.05
"""A perspective map's near plane is at least this fraction of the scene's bounding radius
from the light: depth precision is spent between near and far, so a near plane at the
light itself would leave none (occluders nearer than it cast no shadow)."""


def _near_far(eye, centre, radius):
    distance = float(np.linalg.norm(np.asarray(centre) - np.asarray(eye)))
    return max(NEAR_FRACTION * radius, distance - radius * 1.01), distance + radius * 1.01


def light_cameras(light, scene: Scene) -> list:
    """The camera(s) of a light's shadow map: one, or six for a point light."""
    centre, radius = bounding_sphere(scene)
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction) / np.linalg.norm(light.direction)
        eye = centre - 2 * radius * d
        view = transforms.look_at(eye, centre, _up_for(d))
        return [
            Camera(
                view=view,
                projection=transforms.orthographic(-radius, radius, -radius, radius, radius * 0.99, radius * 3.01),
            )
        ]
    near, far = _near_far(light.position, centre, radius)
    if isinstance(light, SpotLight):
        d = np.asarray(light.direction) / np.linalg.norm(light.direction)
        view = transforms.look_at(light.position, np.asarray(light.position) + d, _up_for(d))
        return [Camera(view=view, projection=transforms.perspective(2 * light.outer_angle + 2.0, 1.0, near, far))]
    if isinstance(light, PointLight):
        p = np.asarray(light.position)
        return [
            Camera(
                view=transforms.look_at(p, p + np.asarray(f), up),
                projection=transforms.perspective(90.0, 1.0, near, far),
            )
            for f, up in CUBE_FACES
        ]
    raise TypeError(f"not a light: {light!r}")


def mip_chain(texels: np.ndarray) -> list:
    """The mip pyramid of (H, W, 4) uint8 texels down to 1×1. Each level is the 2×2 box
    average of the one above, rounded to nearest: (a + b + c + d + 2) // 4. Sizes halve
    rounding down, as GL's do (a 300×200 level is followed by 150×100, 75×50, 37×25, ...):
    with an odd size the last row or column of the level above is left out of the
    average, so every level is an exact 2×2 box filter of texels that exist."""
    levels = [np.asarray(texels, dtype=np.uint8)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        above = levels[-1].astype(np.uint16)
        h, w = max(above.shape[0] // 2, 1), max(above.shape[1] // 2, 1)
        rows = [0, 0] if above.shape[0] == 1 else [0, 1]  # a 1-texel side is averaged with itself
        cols = [0, 0] if above.shape[1] == 1 else [0, 1]
        total = np.zeros_like(above[:h, :w])  # uint16: four texels and the rounding fit
        for r in rows:
            for c in cols:
                total += above[r::2][:h][:, c::2][:, :w]
        levels.append(((total + 2) // 4).astype(np.uint8))
    return levels


def storage_overhead(levels) -> float:
    """Texels of all levels below the base, as a fraction of the base: → 1/3 for squares."""
    base = levels[0].shape[0] * levels[0].shape[1]
    return sum(l.shape[0] * l.shape[1] for l in levels[1:]) / base


_CACHE: dict = {}
"""Derived data per Texture or Mesh (mip chains, tangents), dropped when the object dies."""


def _cached(kind: str, owner, compute):
    key = (kind, id(owner))
    if key not in _CACHE:
        _CACHE[key] = compute()
        weakref.finalize(owner, _CACHE.pop, key, None)
    return _CACHE[key]


def texture_levels(texture: Texture) -> list:
    """The mip chain of a Texture (level 0 only for unmipmapped filters), cached per Texture."""
    return _cached(
        "levels", texture, lambda: mip_chain(texture.texels) if texture.mipmapped else [np.asarray(texture.texels)]
    )


def cube_levels(cube) -> list:
    """The mip chain of a CubeMap, each level (6, s, s, 4): every face's own mip_chain
    (faces are filtered separately, as the 2-D levels are), level 0 only for unmipmapped
    filters; cached per CubeMap."""

    def compute():
        if not cube.mipmapped:
            return [np.asarray(cube.faces)]
        chains = [mip_chain(face) for face in cube.faces]
        return [np.stack([chain[k] for chain in chains]) for k in range(len(chains[0]))]

    return _cached("cube levels", cube, compute)


def vertex_tangents(positions, normals, uvs, faces) -> np.ndarray:
    """Per-vertex tangents (N, 4) for tangent-space normal maps: the direction of
    increasing u on each face, T = (e1·Δv2 − e2·Δv1) / (Δu1·Δv2 − Δu2·Δv1), summed over
    the faces of a vertex, made orthogonal to the normal (Gram-Schmidt) and normalised;
    w = ±1 is the handedness, so that the bitangent is B = w·(n × T)."""
    p = np.asarray(positions, np.float64)
    n = np.asarray(normals, np.float64)
    uv = np.asarray(uvs, np.float64)
    f = np.asarray(faces)
    e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
    d1, d2 = uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    r = np.divide(1.0, det, out=np.zeros_like(det), where=np.abs(det) > 1e-20)[:, None]
    t_face = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
    b_face = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
    t, b = np.zeros_like(p), np.zeros_like(p)
    for k in range(3):
        np.add.at(t, f[:, k], t_face)
        np.add.at(b, f[:, k], b_face)
    t -= n * np.einsum("ij,ij->i", n, t)[:, None]
    length = np.linalg.norm(t, axis=1, keepdims=True)
    fallback = np.cross(n, np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    t = np.where(
        length > 1e-12, t / np.maximum(length, 1e-300), fallback / np.linalg.norm(fallback, axis=1, keepdims=True)
    )
    w = np.where(np.einsum("ij,ij->i", np.cross(n, t), b) < 0, -1.0, 1.0)
    return np.column_stack([t, w])


def mesh_tangents(mesh) -> np.ndarray:
    """Tangents of a Mesh (float32 (N, 4)), cached per Mesh; zeros if it has no uvs."""

    def compute():
        if mesh.uvs is None:
            return np.zeros((len(mesh.positions), 4), np.float32)
        return vertex_tangents(mesh.positions, mesh.normals, mesh.uvs, mesh.faces).astype(np.float32)

    return _cached("tangents", mesh, compute)


def resolve_ssaa(frame: Frame, k: int) -> Frame:
    """Average k×k blocks of samples into pixels, each output as its Output.ssaa says:
    colour ("mean") is the mean of the block's 8-bit samples rounded to nearest (ties to
    even); depth and triangle_id ("centre") are those of the block's sample (k//2, k//2)
    counted from its top-left, the one nearest the pixel centre (just below and right of
    it for even k); a pixel is ambiguous (or lost) if any of its samples is. Outputs the
    frame does not hold stay None. Both renderers resolve with this function."""
    if k == 1:
        return frame
    h, w = (n // k for n in frame.shape)

    def blocks(a):
        return a.reshape((h, k, w, k) + a.shape[2:])

    def centre(a):
        return None if a is None else np.ascontiguousarray(blocks(a)[:, k // 2, :, k // 2])

    def resolved(name):
        a = getattr(frame, name)
        if a is not None and OUTPUTS[name].ssaa == "mean":
            return np.rint(blocks(a.astype(np.float64)).mean(axis=(1, 3))).astype(a.dtype)
        return centre(a)

    def any_sample(a):
        return None if a is None else blocks(a).any(axis=(1, 3))

    return Frame(
        **{name: resolved(name) for name in OUTPUTS},
        ambiguous=any_sample(frame.ambiguous),
        lost=any_sample(frame.lost),
        depth_bound=centre(frame.depth_bound),
        depth_clear=frame.depth_clear,
    )
