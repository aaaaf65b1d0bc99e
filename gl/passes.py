"""Render passes: what is drawn, in which state, into which target."""

from __future__ import annotations

import moderngl
import numpy as np

from reference import transforms
from reference.render import eye_position, mvp_matrix
from reference.scene import MAX_LIGHTS
from reference.shading import LightArrays

from .resources import CountTarget, MeshCache, Target, TextureCache

WRAP_CODES = {"repeat": 0, "mirror": 1, "clamp": 2}
COLOR_UNIT, NORMAL_UNIT = 0, 1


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
    program["mvp"].write(np.ascontiguousarray(matrix.T, dtype=np.float32))  # GLSL wants column-major


def _set(program: moderngl.Program, name: str, value):
    """Set a uniform if the program uses it (the compiler removes unused ones)."""
    if name in program:
        if isinstance(value, np.ndarray):
            program[name].write(np.ascontiguousarray(value))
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


def set_textures(program: moderngl.Program, textures: TextureCache, mesh):
    """Bind the material's colour texture and normal map (units 0 and 1) and say which
    are present; bicubic filtering happens in the shader, with texelFetch."""
    for name, texture, unit in (("color", mesh.material.texture, COLOR_UNIT),
                                ("normal", mesh.material.normal_map, NORMAL_UNIT)):
        _set(program, f"has_{name}_texture", int(texture is not None))
        if texture is None:
            continue
        textures.get(texture).use(unit)
        _set(program, f"{name}_texture", unit)
        _set(program, f"{name}_texture_bicubic", int(texture.filter == "bicubic"))
        _set(program, f"{name}_texture_wrap", WRAP_CODES[texture.wrap])


def set_material(program: moderngl.Program, mesh):
    m = mesh.material
    _set(program, "color", m.color)
    _set(program, "material_color", m.color)
    for name in ("ka", "kd", "ks", "shininess"):
        _set(program, f"material_{name}", getattr(m, name))
    _set(program, "model", np.ascontiguousarray(mesh.model.T, np.float32))
    _set(program, "normal_matrix", np.ascontiguousarray(transforms.normal_matrix(mesh.model).T, np.float32))


def forward_pass(ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, textures: TextureCache,
                 target: Target, scene, options):
    """Clear, then draw every mesh in scene order with GL_LESS depth testing, writing
    colour and triangle ids (triangle_offset + gl_PrimitiveID)."""
    target.fbo.use()
    _set_fixed_state(ctx, options, depth_test=True)
    target.fbo.clear(*options.background, depth=1.0)
    if target.ids is not None:
        target.ids.write(target.no_ids)
    set_lighting(program, scene, options)
    for mesh, offset in zip(scene.meshes, scene.triangle_offsets):
        _write_mvp(program, mvp_matrix(scene, mesh))
        set_material(program, mesh)
        set_textures(program, textures, mesh)
        program["triangle_offset"].value = int(offset)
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
