"""The GPU twin of reference/raytrace.py: Whitted ray tracing in a fragment program
(shaders/raytrace.glsl) over a full-screen triangle. The scene's triangles in world space,
their normals, the BVH (shaderlab.bvh, the same float64 build the reference walks) and
the meshes' materials go up as RGBA32F textures read with texelFetch, which GL 3.3 has:
softpipe compiles it, but its shader interpreter takes minutes a frame (an 8×6 frame of the
mirror and glass spheres at depth 1 ran over 100 s): the "ray tracing" probe (gl/probes.py)
times a tiny trace and marks the feature unavailable where it is too slow or wrong, and a
render is refused with its reason. A hit on a textured mesh reads the colour texture at the
hit's interpolated uv, on level 0 (as the reference's hit_texels: a ray carries no
footprint), in the shader with texelFetch: one texture per scene. What it does not trace
yet it refuses: a second texture, lines and points, the reversed depth convention, and the
model's components."""

from __future__ import annotations

import moderngl
import numpy as np

from shaderlab import transforms
from shaderlab.bvh import build_bvh, ray_offset, skips
from shaderlab.gl import passes
from shaderlab.registry import WRAP_MODES
from shaderlab.scene import Frame, RenderOptions, Scene

DATA_WIDTH = 1024
"""Texels per row of the data textures (GL 3.3 guarantees textures 1024 wide)."""
TRACED_ON_GPU = ("color", "depth", "triangle_id")
"""The outputs the GPU tracer writes: its own attachments (the components are the reference's)."""
DATA_UNITS = {"triangle_corners": 4, "triangle_normals": 5, "bvh_nodes": 6, "mesh_materials": 7, "triangle_uvs": 8}
HIT_TEXTURE_UNIT = 9
HIT_TEXTURE_FILTER = {"nearest": 1, "nearest_mipmap": 1, "bilinear": 2, "trilinear": 2, "bicubic": 3}
"""shaders/raytrace.glsl's HIT_TEXTURE define for each filter, on level 0: nearest (and
nearest-mipmap, whose level at λ = 0 is 0), bilinear (and trilinear: λ = 0 is level 0
alone), bicubic."""


def hit_texture(scene: Scene):
    """The one colour texture the scene's meshes use, or None."""
    textures = {id(m.material.texture): m.material.texture for m in scene.meshes if m.material.texture is not None}
    return next(iter(textures.values()), None)


def check_traceable(scene: Scene, options: RenderOptions):
    """Refuse, naming the fix, what the GPU tracer does not trace."""
    other = [n for n in options.outputs if n not in TRACED_ON_GPU]
    if other:
        raise ValueError(
            f"the GPU's ray tracer makes {', '.join(TRACED_ON_GPU)}, not {', '.join(other)}; "
            f"render those on the reference: shaderlab.reference.render, or --backend reference on the command line"
        )
    if options.depth_convention != "standard":
        raise ValueError("the GPU's ray tracer writes the standard depth convention only: depth_convention='standard'")
    for mesh in scene.meshes:
        if mesh.primitive != "triangles":
            raise ValueError(
                f"mesh {mesh.name!r} is drawn as {mesh.primitive}: the ray tracer intersects triangles only; "
                f"render it with illumination='local' (--illumination local)"
            )
    textured = [m for m in scene.meshes if m.material.texture is not None]
    second = next((m for m in textured if m.material.texture is not textured[0].material.texture), None)
    if second is not None:
        raise ValueError(
            f"meshes {textured[0].name!r} and {second.name!r} have different textures: the GPU's ray tracer "
            f"reads one texture per scene; render it on the reference: shaderlab.reference.render with "
            f"illumination='global', or --backend reference on the command line"
        )


def _rows(texels: np.ndarray) -> np.ndarray:
    """(N, 4) texels as a (rows, DATA_WIDTH, 4) float32 image, zero-padded."""
    rows = max(1, -(-len(texels) // DATA_WIDTH))
    out = np.zeros((rows * DATA_WIDTH, 4), np.float32)
    out[: len(texels)] = texels
    return out.reshape(rows, DATA_WIDTH, 4)


def scene_data(scene: Scene) -> tuple[dict, float]:
    """The data textures' contents (name -> (rows, DATA_WIDTH, 4) float32) and the secondary
    rays' offset: corners and normals in world space (float64, as the
    reference transforms them, rounded once), in BVH order."""
    positions, normals, faces, mesh_of, uvs, offset = [], [], [], [], [], 0
    for k, mesh in enumerate(scene.meshes):
        positions.append(transforms.transform_points(mesh.model, mesh.positions))
        uvs.append(np.zeros((len(mesh.positions), 2)) if mesh.uvs is None else mesh.uvs.astype(np.float64))
        n = mesh.normals.astype(np.float64) @ transforms.normal_matrix(mesh.model).T
        normals.append(n / np.linalg.norm(n, axis=1, keepdims=True))
        faces.append(np.asarray(mesh.faces, np.int64) + offset)
        mesh_of.append(np.full(len(mesh.faces), k))
        offset += len(mesh.positions)
    p, n, uv = (np.concatenate(a) for a in (positions, normals, uvs))
    f, m = np.concatenate(faces), np.concatenate(mesh_of)
    corners = p[f]
    bvh = build_bvh(corners)
    order = bvh.order
    corner_texels = np.concatenate([corners[order], np.zeros((len(order), 3, 1))], axis=2)
    corner_texels[:, 0, 3] = order  # the scene-wide id (exact in float32 below 2^24)
    normal_texels = np.concatenate([n[f][order], np.zeros((len(order), 3, 1))], axis=2)
    normal_texels[:, 0, 3] = m[order]
    uv_texels = np.zeros((len(order), 2, 4))  # (u0, v0, u1, v1), (u2, v2, 0, 0)
    uv_texels.reshape(len(order), 8)[:, :6] = uv[f][order].reshape(len(order), 6)
    leaf = bvh.left < 0
    nodes = np.zeros((len(bvh.lo), 3, 4))
    nodes[:, 0, :3], nodes[:, 0, 3] = bvh.lo, bvh.left
    nodes[:, 1, :3], nodes[:, 1, 3] = bvh.hi, skips(bvh)
    nodes[:, 2, 0], nodes[:, 2, 1] = np.where(leaf, bvh.start, 0), np.where(leaf, bvh.count, 0)
    materials = np.zeros((len(scene.meshes), 3, 4))
    for k, mesh in enumerate(scene.meshes):
        mat = mesh.material
        materials[k] = [
            [*mat.color[:3], mat.ka],
            [mat.kd, mat.ks, mat.shininess, mat.reflectivity],
            [mat.transmission, mat.ior, float(mat.texture is not None), 0],
        ]
    data = {
        "triangle_corners": _rows(corner_texels.reshape(-1, 4)),
        "triangle_normals": _rows(normal_texels.reshape(-1, 4)),
        "bvh_nodes": _rows(nodes.reshape(-1, 4)),
        "mesh_materials": _rows(materials.reshape(-1, 4)),
        "triangle_uvs": _rows(uv_texels.reshape(-1, 4)),
    }
    return data, ray_offset(corners)


def defines(scene: Scene, options: RenderOptions, texture=None) -> dict:
    """The tracer's program variant (shaders/raytrace.glsl's defines); `texture`: the
    scene's hit_texture."""
    out = {
        "MAX_DEPTH": options.max_depth,
        "RAY_STACK_SIZE": 2 * options.max_depth + 1,
        "DATA_WIDTH": DATA_WIDTH,
        "ENVIRONMENT": 0 if scene.environment is None else 2 if scene.environment.mipmapped else 1,
    }
    if scene.environment is not None and options.skybox:
        out["SKYBOX"] = 1
    if texture is not None:
        out["HIT_TEXTURE"] = HIT_TEXTURE_FILTER[texture.filter]
    return out


def render_traced(renderer, scene: Scene, options: RenderOptions) -> Frame:
    """The frame of `scene` traced on the renderer's context (module docstring): the
    outputs asked for, read back as the rasterized frame's are."""
    check_traceable(scene, options)
    renderer.require("ray tracing")  # the probe's reason where it is too slow or wrong (gl/probes.py)
    if len(scene.primitive_offsets) and scene.triangle_count >= 2**24:
        raise ValueError("the GPU's ray tracer holds triangle ids in float32: at most 2^24 triangles")
    ctx = renderer.ctx
    data, offset = scene_data(scene)
    texture = hit_texture(scene)
    program = renderer.program("raytrace", defines(scene, options, texture))
    textures = []
    try:
        for name, image in data.items():
            data_texture = ctx.texture((DATA_WIDTH, image.shape[0]), 4, image.tobytes(), dtype="f4")
            data_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            data_texture.use(DATA_UNITS[name])
            passes._set(program, name, DATA_UNITS[name])
            textures.append(data_texture)
        if texture is not None:
            renderer.textures.get(texture).use(HIT_TEXTURE_UNIT)
            passes._set(program, "hit_texture", HIT_TEXTURE_UNIT)
            passes._set(program, "hit_texture_wrap", WRAP_MODES[texture.wrap].code)
        target = renderer.targets.frame(options.width, options.height, options.outputs)
        target.use()
        passes._set_fixed_state(ctx, options, depth_test=True)
        ctx.depth_func = "1"  # every fragment writes its gl_FragDepth: one per pixel, nothing to test
        target.clear(options.background, depth=1.0)
        passes.set_lighting(program, scene, options)
        passes.set_environment(ctx, program, renderer.cube_maps, scene, options)
        view_projection = scene.camera.projection @ scene.camera.view
        passes._set(program, "view_projection", np.ascontiguousarray(view_projection.T, np.float32))
        passes._set(
            program, "inverse_view_projection", np.ascontiguousarray(np.linalg.inv(view_projection).T, np.float32)
        )
        passes._set(program, "viewport_size", (float(options.width), float(options.height)))
        passes._set(program, "ray_offset", float(offset))
        passes._set(program, "background", tuple(float(c) for c in options.background))
        vertices = ctx.buffer(np.array([[-1, -1], [3, -1], [-1, 3]], np.float32))
        vao = ctx.vertex_array(program, [(vertices, "2f", "ndc")])
        vao.render(moderngl.TRIANGLES)
        vao.release()
        vertices.release()
        return Frame(**target.read(options.outputs, options.width, options.height), depth_clear=1.0)
    finally:
        for texture in textures:
            texture.release()
