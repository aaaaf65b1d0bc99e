"""Render passes: what is drawn, in which state, into which target."""

from __future__ import annotations

import moderngl
import numpy as np

from ..reference import transforms
from ..reference.pipeline import eye_position, mvp_matrix
from ..reference.registry import SHADOW_FILTERS, TEXTURE_FILTERS, WRAP_MODES
from ..reference.scene import MAX_LIGHTS, Scene
from ..reference.shading import LightArrays
from ..reference.shadow import light_cameras

from .resources import CountTarget, MeshCache, ShadowAtlas, ShadowAtlasCache, Target, TextureCache

COLOR_UNIT, NORMAL_UNIT, SHADOW_UNIT = 0, 1, 2
MAX_SHADOW_FACES = 24


def _set_fixed_state(ctx: moderngl.Context, options, depth_test: bool):
    """Every piece of GL state the conventions depend on, set explicitly."""
    ctx.viewport = (0, 0, options.width, options.height)
    ctx.provoking_vertex = moderngl.LAST_VERTEX_CONVENTION
    ctx.front_face = "ccw"
    ctx.cull_face = "back"
    flags = moderngl.CULL_FACE if options.cull_back_faces else moderngl.NOTHING
    if depth_test:
        flags |= moderngl.DEPTH_TEST
        ctx.depth_func = "<"
    ctx.enable_only(flags)


def _write_mvp(program: moderngl.Program, matrix: np.ndarray):
    _set(program, "mvp", np.ascontiguousarray(matrix.T, dtype=np.float32))  # GLSL wants column-major


def _set(program: moderngl.Program, name: str, value):
    """Set a uniform if the program uses it (the compiler removes unused ones, and shortens
    an array that is only indexed by constants: as many elements as it kept are written)."""
    if name in program:
        if isinstance(value, np.ndarray):
            uniform = program[name]
            program[name].write(np.ascontiguousarray(value).reshape(-1)[:uniform.dimension * uniform.array_length])
        else:
            program[name].value = value


def _padded(a: np.ndarray, dtype) -> np.ndarray:
    out = np.zeros((MAX_LIGHTS,) + a.shape[1:], dtype)
    out[:len(a)] = a
    return out


def set_lighting(program: moderngl.Program, scene, options):
    """The per-frame uniforms of include/lighting.glsl."""
    lights = LightArrays.from_lights(scene.lights)
    _set(program, "light_count", len(lights.kind))
    _set(program, "light_kind", _padded(lights.kind, np.int32))
    _set(program, "light_vector", _padded(lights.vector, np.float32))
    _set(program, "light_radiance", _padded(lights.radiance, np.float32))
    _set(program, "light_attenuation", _padded(lights.attenuation, np.float32))
    _set(program, "light_axis", _padded(lights.axis, np.float32))
    _set(program, "light_cone", _padded(lights.cone, np.float32))
    _set(program, "eye_position", tuple(float(v) for v in eye_position(scene)))
    _set(program, "blinn_phong", int(options.specular == "blinn-phong"))
    _set(program, "srgb_output", int(options.color_space == "srgb"))


def texture_defines(material) -> dict:
    """The program variant a material needs: COLOR_TEXTURE / NORMAL_MAP = 1 (the sampler's
    filter) or 2 (filtered in the shader: bicubic); absent without one. Defines, not uniforms: a
    shader branch on a uniform still costs llvmpipe the texture fetch (it halved the frame
    rate of untextured scenes)."""
    defines = {}
    for name, texture in (("COLOR_TEXTURE", material.texture), ("NORMAL_MAP", material.normal_map)):
        if texture is not None:
            defines[name] = 2 if TEXTURE_FILTERS[texture.filter].shader_filtered else 1
    return defines


def set_textures(program: moderngl.Program, textures: TextureCache, mesh):
    """Bind the material's colour texture and normal map (units 0 and 1)."""
    for name, texture, unit in (("color", mesh.material.texture, COLOR_UNIT),
                                ("normal", mesh.material.normal_map, NORMAL_UNIT)):
        if texture is not None:
            textures.get(texture).use(unit)
            _set(program, f"{name}_texture", unit)
            _set(program, f"{name}_texture_wrap", WRAP_MODES[texture.wrap].code)


def set_material(program: moderngl.Program, mesh):
    m = mesh.material
    _set(program, "color", m.color)
    _set(program, "material_color", m.color)
    for name in ("ka", "kd", "ks", "shininess"):
        _set(program, f"material_{name}", getattr(m, name))
    _set(program, "model", np.ascontiguousarray(mesh.model.T, np.float32))
    _set(program, "normal_matrix", np.ascontiguousarray(transforms.normal_matrix(mesh.model).T, np.float32))


def forward_pass(ctx: moderngl.Context, program_for, meshes: MeshCache, textures: TextureCache,
                 target: Target, scene, options, shadows=None):
    """Clear, then draw every mesh in scene order with GL_LESS depth testing, writing
    colour and triangle ids (triangle_offset + gl_PrimitiveID). program_for(mesh) gives
    the program variant for a mesh's material; `shadows`: the (atlas, faces, matrices) of
    shadow_pass."""
    target.fbo.use()
    _set_fixed_state(ctx, options, depth_test=True)
    target.fbo.clear(*options.background, depth=1.0)
    if target.ids is not None:
        target.ids.write(target.no_ids)
    prepared = set()   # programs whose per-frame uniforms are set
    for mesh, offset in zip(scene.meshes, scene.triangle_offsets):
        program = program_for(mesh)
        if program.glo not in prepared:
            prepared.add(program.glo)
            set_lighting(program, scene, options)
            if shadows is not None:
                set_shadows(program, *shadows, options)
        _write_mvp(program, mvp_matrix(scene, mesh))
        set_material(program, mesh)
        set_textures(program, textures, mesh)
        _set(program, "triangle_offset", int(offset))
        meshes.vao(program, mesh).render(moderngl.TRIANGLES)


def coverage_pass(ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, target: CountTarget,
                  scene, options):
    """Every fragment of every mesh, no depth test, summed with additive blending."""
    target.fbo.use()
    _set_fixed_state(ctx, options, depth_test=False)
    ctx.enable(moderngl.BLEND)
    ctx.blend_func = moderngl.ONE, moderngl.ONE
    ctx.blend_equation = moderngl.FUNC_ADD
    target.fbo.clear(0.0, 0.0, 0.0, 0.0)
    for mesh in scene.meshes:
        _write_mvp(program, mvp_matrix(scene, mesh))
        meshes.vao(program, mesh).render(moderngl.TRIANGLES)
    ctx.disable(moderngl.BLEND)


def shadow_pass(ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, atlases: ShadowAtlasCache,
                scene, options):
    """Render every light's shadow-map faces (reference.shadow.light_cameras) into one
    atlas. Returns (atlas, per-light (first face, face count), per-face matrices)."""
    cameras = [light_cameras(light, scene) for light in scene.lights]
    total = sum(len(c) for c in cameras)
    if total > MAX_SHADOW_FACES:
        raise ValueError(f"{total} shadow-map faces (a point light has 6); at most {MAX_SHADOW_FACES}")
    atlas = atlases.get(options.shadow_resolution, total)
    R = options.shadow_resolution
    atlas.atlas_fbo.use()
    ctx.viewport = (0, 0) + atlas.texture.size
    atlas.atlas_fbo.clear(depth=1.0)
    faces, matrices = [], []
    for light_cameras_ in cameras:
        faces.append((len(matrices), len(light_cameras_)))
        for camera in light_cameras_:
            atlas.face_fbo.use()
            _set_fixed_state(ctx, options.with_(width=R, height=R, cull_back_faces=False), depth_test=True)
            atlas.face_fbo.clear(depth=1.0)
            face_scene = Scene(meshes=scene.meshes, camera=camera)
            for mesh in scene.meshes:
                _write_mvp(program, mvp_matrix(face_scene, mesh))
                meshes.vao(program, mesh).render(moderngl.TRIANGLES)
            atlases.blit_face(atlas, len(matrices))
            matrices.append((camera.projection @ camera.view).astype(np.float32))
    return atlas, faces, matrices


def set_shadows(program: moderngl.Program, atlas: ShadowAtlas, faces, matrices, options):
    """Bind the atlas and set the uniforms of include/shadow.glsl."""
    comparison = SHADOW_FILTERS[options.shadow_filter].comparison_sampler
    atlas.texture.compare_func = "<=" if comparison else ""
    atlas.texture.filter = (moderngl.LINEAR, moderngl.LINEAR) if comparison else (moderngl.NEAREST, moderngl.NEAREST)
    atlas.texture.repeat_x = atlas.texture.repeat_y = False
    atlas.texture.use(SHADOW_UNIT)
    _set(program, "shadow_atlas", SHADOW_UNIT)
    first = np.full(MAX_LIGHTS, -1, np.int32)
    count = np.zeros(MAX_LIGHTS, np.int32)
    for k, (f, n) in enumerate(faces):
        first[k], count[k] = f, n
    _set(program, "shadow_face_first", first)
    _set(program, "shadow_face_count", count)
    m = np.zeros((MAX_SHADOW_FACES, 4, 4), np.float32)
    tiles = np.zeros((MAX_SHADOW_FACES, 2), np.int32)
    for k, matrix in enumerate(matrices):
        m[k] = matrix.T   # column-major
        tiles[k] = atlas.tile(k)
    _set(program, "shadow_matrix", m)
    _set(program, "shadow_tile", tiles)
    _set(program, "shadow_resolution", options.shadow_resolution)
    _set(program, "shadow_pcf_size", options.shadow_pcf_size)
    _set(program, "shadow_constant_bias", float(options.shadow_bias))
    _set(program, "shadow_slope_bias", float(options.shadow_slope_bias))
