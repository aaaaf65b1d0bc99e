"""Render passes: what is drawn, in which state, into which target."""

from __future__ import annotations

import ctypes

import moderngl
import numpy as np

from shaderlab import transforms
from shaderlab.conventions import DEPTH_CONVENTIONS
from shaderlab.derived import (
    LightArrays,
    casts_shadow,
    check_global_terms,
    check_primitive_shading,
    eye_position,
    light_cameras,
    mvp_matrix,
)
from shaderlab.gl.context import gl_function
from shaderlab.gl.probes import Capabilities
from shaderlab.gl.resources import (
    GL_COLOR_ATTACHMENT0,
    GL_NONE,
    CountTarget,
    CubeMapCache,
    MeshCache,
    ShadowAtlas,
    ShadowAtlasCache,
    Target,
    TextureCache,
)
from shaderlab.registry import OUTPUTS, PRIMITIVES, SHADING_MODES, SHADOW_FILTERS, TEXTURE_FILTERS, WRAP_MODES
from shaderlab.scene import MAX_LIGHTS, Scene

COLOR_UNIT, NORMAL_UNIT, SHADOW_UNIT, ENVIRONMENT_UNIT = 0, 1, 2, 3
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
MAX_SHADOW_FACES = 24
DEPTH_FUNCS = {"less": "<", "greater": ">"}
GL_LOWER_LEFT = 0x8CA1
GL_CLIP_DEPTH = {"negative_one_to_one": 0x935E, "zero_to_one": 0x935F}


def _set_fixed_state(ctx: moderngl.Context, options, depth_test: bool):
    """Every piece of GL state the conventions depend on, set explicitly: the viewport,
    the provoking vertex, culling, and the depth convention's test and clip depth range
    (glClipControl, GL 4.5 or ARB_clip_control)."""
    convention = DEPTH_CONVENTIONS[options.depth_convention]
    ctx.viewport = (0, 0, options.width, options.height)
    ctx.provoking_vertex = moderngl.LAST_VERTEX_CONVENTION
    ctx.front_face = "ccw"
    ctx.cull_face = "back"
    flags = moderngl.CULL_FACE if options.cull_back_faces else moderngl.NOTHING
    if depth_test:
        flags |= moderngl.DEPTH_TEST
        ctx.depth_func = DEPTH_FUNCS[convention.func]
    ctx.enable_only(flags)  # PROGRAM_POINT_SIZE off: glPointSize sizes points
    ctx.polygon_offset = (0.0, 0.0)
    ctx.point_size = 1.0
    _clip_control(ctx, convention.gl_clip_depth)


def draw_mesh(ctx: moderngl.Context, vao: moderngl.VertexArray, mesh, depth_offset: bool = True):
    """Draw a mesh as its primitive kind (Mesh.primitive): points at Mesh.point_size
    (glPointSize), triangles with Mesh.depth_offset as glPolygonOffset (GL applies it to
    filled triangles only) where `depth_offset`."""
    ctx.point_size = mesh.point_size
    ctx.polygon_offset = mesh.depth_offset if depth_offset and mesh.primitive == "triangles" else (0.0, 0.0)
    vao.render(getattr(moderngl, PRIMITIVES[mesh.primitive].gl_mode))


def _clip_control(ctx: moderngl.Context, depth_mode: str):
    """glClipControl(GL_LOWER_LEFT, depth_mode), looked up once per context; the default
    mode needs no call on a context that lacks the entry point."""
    state = ctx.extra if isinstance(ctx.extra, dict) else {}
    if state.get("clip_depth", "negative_one_to_one") == depth_mode:
        return
    if "clip_control" not in state:
        if ctx.version_code < 450 and "GL_ARB_clip_control" not in ctx.extensions:
            raise ValueError(
                f"depth_convention needs glClipControl (OpenGL 4.5 or GL_ARB_clip_control), which "
                f"this driver ({ctx.info.get('GL_RENDERER', '?')}) lacks"
            )
        import ctypes

        state["clip_control"] = gl_function(ctx, "glClipControl", [ctypes.c_uint, ctypes.c_uint])
    state["clip_control"](GL_LOWER_LEFT, GL_CLIP_DEPTH[depth_mode])
    state["clip_depth"] = depth_mode
    ctx.extra = state


def _write_mvp(program: moderngl.Program, matrix: np.ndarray):
    _set(program, "mvp", np.ascontiguousarray(matrix.T, dtype=np.float32))  # GLSL wants column-major


def _set(program: moderngl.Program, name: str, value):
    """Set a uniform if the program uses it (the compiler removes unused ones, and shortens
    an array that is only indexed by constants: as many elements as it kept are written)."""
    uniform = program.get(name, None)  # (`name in program` would walk every member)
    if uniform is None:
        return
    if isinstance(value, np.ndarray):
        uniform.write(np.ascontiguousarray(value).reshape(-1)[: uniform.dimension * uniform.array_length])
    else:
        uniform.value = value


def _padded(a: np.ndarray, dtype) -> np.ndarray:
    out = np.zeros((MAX_LIGHTS,) + a.shape[1:], dtype)
    out[: len(a)] = a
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


SHADER_LINEAR = {"trilinear": 3, "bilinear": 4}
"""The define values of the filters a shader does itself where the sampler is wrong."""
SHADER_TRILINEAR_EXTENSION = {"GL_ARB_texture_query_lod": "require"}
"""The extension the shader's own trilinear filter needs (textureQueryLOD)."""


def texture_defines(material, capabilities: Capabilities | None = None) -> dict:
    """The program variant a material needs: COLOR_TEXTURE / NORMAL_MAP = 1 (the sampler's
    filter), 2 (filtered in the shader: bicubic), or 3 and 4 (trilinear and bilinear filtered
    in the shader, where a probe found the driver's sampler wrong: capabilities.shader_linear);
    absent without one. capabilities: the renderer's (gl/probes.py), by default none
    switched on.
    Defines, not uniforms: a shader branch on a uniform still costs llvmpipe the texture
    fetch (it halved the frame rate of untextured scenes)."""
    shader_linear = capabilities is not None and capabilities.shader_linear
    defines: dict[str, int | str] = {}
    for name, texture in (("COLOR_TEXTURE", material.texture), ("NORMAL_MAP", material.normal_map)):
        if texture is not None:
            if TEXTURE_FILTERS[texture.filter].shader_filtered:
                defines[name] = 2
            elif shader_linear and texture.filter in SHADER_LINEAR:
                defines[name] = SHADER_LINEAR[texture.filter]
                if texture.filter == "trilinear":
                    defines.update(SHADER_TRILINEAR_EXTENSION)
            else:
                defines[name] = 1
    return defines


def output_defines(outputs) -> dict:
    """The defines under which our programs compute and write the outputs asked for
    (registry.Output.define): what nobody asked for is not computed."""
    return {OUTPUTS[name].define: 1 for name in outputs if OUTPUTS[name].define}


def lighting_defines(scene, options, mode: str | None = None) -> dict:
    """The frame's lights, specular model and colour space compiled into the program of a
    lit mode (`mode`, by default options.shading; include/lighting.glsl documents them);
    {} for unlit modes, which have none. The uniforms stay set as well, for replacement
    programs, which get no such defines."""
    if not SHADING_MODES[mode or options.shading].lit:
        return {}
    kinds = LightArrays.from_lights(scene.lights).kind
    defines: dict[str, int | str] = {
        "LIGHT_COUNT": len(kinds),
        "BLINN_PHONG": int(options.specular == "blinn-phong"),
        "SRGB_OUTPUT": int(options.color_space == "srgb"),
    }
    if len(kinds):
        defines["LIGHT_KINDS"] = ", ".join(str(int(k)) for k in kinds)
    return defines


def set_textures(program: moderngl.Program, textures: TextureCache, mesh):
    """Bind the material's colour texture and normal map (units 0 and 1)."""
    for name, texture, unit in (
        ("color", mesh.material.texture, COLOR_UNIT),
        ("normal", mesh.material.normal_map, NORMAL_UNIT),
    ):
        if texture is not None:
            textures.get(texture).use(unit)
            _set(program, f"{name}_texture", unit)
            _set(program, f"{name}_texture_wrap", WRAP_MODES[texture.wrap].code)


def environment_defines(scene, material=None) -> dict:
    """The program variant of a reflective or transmissive material (GLOBAL_TERMS), or of
    the skybox (material None), with the scene's environment (include/environment.glsl):
    ENVIRONMENT 0 without a cube map (the terms see the background), 1 its level 0,
    2 mipmapped, at the level of detail computed in the shader. {} for other materials."""
    if material is not None and not material.global_terms:
        return {}
    cube = scene.environment
    defines = {"ENVIRONMENT": 0 if cube is None else 2 if cube.mipmapped else 1}
    if material is not None:
        defines["GLOBAL_TERMS"] = 1
    return defines


def set_environment(ctx: moderngl.Context, program: moderngl.Program, cubes: CubeMapCache, scene, options):
    """Bind the scene's cube map (unit 3), seamless, and set the environment's uniforms."""
    if scene.environment is not None:
        ctx.enable_direct(GL_TEXTURE_CUBE_MAP_SEAMLESS)
        cubes.get(scene.environment).use(ENVIRONMENT_UNIT)
        _set(program, "environment_map", ENVIRONMENT_UNIT)
    _set(program, "environment_background", tuple(float(c) for c in options.background[:3]))


def skybox_pass(ctx: moderngl.Context, program: moderngl.Program, cubes: CubeMapCache, target: Target, scene, options):
    """The environment over the whole viewport (shaders/skybox.glsl), before the meshes: no
    depth test or write, and colour the only draw buffer (the program writes nothing else,
    and an unwritten output's attachment would be undefined)."""
    if "color" not in target.attachments:
        return
    _set_fixed_state(ctx, options, depth_test=False)
    buffers = [GL_NONE] * len(target.draw_buffers)
    buffers[0] = GL_COLOR_ATTACHMENT0 + target.attachments["color"][1]
    target.gl.draw_buffers(len(buffers), (ctypes.c_uint * len(buffers))(*buffers))
    set_lighting(program, scene, options)
    set_environment(ctx, program, cubes, scene, options)
    inverse = np.linalg.inv(scene.camera.projection @ scene.camera.view)
    _set(program, "inverse_view_projection", np.ascontiguousarray(inverse.T, np.float32))
    _set(program, "viewport_size", (float(options.width), float(options.height)))
    vertices = ctx.buffer(np.array([[-1, -1], [3, -1], [-1, 3]], np.float32))
    vao = ctx.vertex_array(program, [(vertices, "2f", "ndc")])
    vao.render(moderngl.TRIANGLES)
    vao.release()
    vertices.release()
    target.use()  # every output's draw buffer again
    _set_fixed_state(ctx, options, depth_test=True)


def set_material(program: moderngl.Program, mesh):
    m = mesh.material
    _set(program, "color", m.color)
    _set(program, "material_color", m.color)
    for name in ("ka", "kd", "ks", "shininess", "reflectivity", "transmission", "ior"):
        _set(program, f"material_{name}", getattr(m, name))
    _set(program, "model", np.ascontiguousarray(mesh.model.T, np.float32))
    _set(program, "normal_matrix", np.ascontiguousarray(transforms.normal_matrix(mesh.model).T, np.float32))


SHADER_PCF2X2 = 3
"""The SHADOW_FILTER code of pcf2x2 weighted in the shader (include/shadow.glsl)."""


def shadow_filter_code(options, capabilities: Capabilities | None = None) -> int:
    """The SHADOW_FILTER define: the filter's own code, or SHADER_PCF2X2 where a probe found
    the driver's comparison sampler wrong (capabilities.shader_pcf2x2; by default not)."""
    kind = SHADOW_FILTERS[options.shadow_filter]
    shader_pcf2x2 = capabilities is not None and capabilities.shader_pcf2x2
    return SHADER_PCF2X2 if kind.comparison_sampler and shader_pcf2x2 else kind.code


def forward_pass(
    ctx: moderngl.Context,
    program_for,
    meshes: MeshCache,
    textures: TextureCache,
    target: Target,
    scene,
    options,
    shadows: tuple | None = None,
    mesh_ids=None,
    environment=None,
):
    """Clear, then draw every mesh in scene order, as its primitive kind, with the depth
    convention's test, writing the target's outputs (colour; primitive ids, triangle_offset
    + gl_PrimitiveID). program_for(mesh) gives the program variant for a mesh's material,
    shading mode, primitive kind and the outputs asked for; `shadows`: the (atlas, faces,
    matrices) of shadow_pass and the SHADOW_FILTER code; mesh_ids: each mesh's index in the
    scene as the user gave it (the mesh_id output; by default their order here);
    environment: (the CubeMapCache, the skybox program), for the skybox drawn first and the
    cube map of reflective and transmissive materials."""
    check_primitive_shading(scene, options)
    check_global_terms(scene, options)
    target.use()
    _set_fixed_state(ctx, options, depth_test=True)
    target.clear(options.background, depth=DEPTH_CONVENTIONS[options.depth_convention].clear)
    if environment is not None and scene.environment is not None and options.skybox:
        cubes, skybox = environment
        skybox_pass(ctx, skybox, cubes, target, scene, options)
    prepared = set()  # programs whose per-frame uniforms are set
    mesh_ids = range(len(scene.meshes)) if mesh_ids is None else mesh_ids
    for mesh, offset, mesh_id in zip(scene.meshes, scene.primitive_offsets, mesh_ids):
        program = program_for(mesh)
        if program.glo not in prepared:
            prepared.add(program.glo)
            set_lighting(program, scene, options)
            if shadows is not None:
                atlas, faces, matrices, code = shadows
                set_shadows(program, atlas, faces, matrices, code, options)
        _write_mvp(program, mvp_matrix(scene, mesh, options))
        set_material(program, mesh)
        set_textures(program, textures, mesh)
        if mesh.material.global_terms and environment is not None:
            set_environment(ctx, program, environment[0], scene, options)
        _set(program, "triangle_offset", int(offset))
        _set(program, "mesh_id", int(mesh_id))
        draw_mesh(ctx, meshes.vao(program, mesh), mesh)


def coverage_pass(
    ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, target: CountTarget, scene, options
):
    """Every fragment of every mesh, no depth test, summed with additive blending."""
    target.fbo.use()
    _set_fixed_state(ctx, options, depth_test=False)
    ctx.enable(moderngl.BLEND)
    ctx.blend_func = moderngl.ONE, moderngl.ONE
    ctx.blend_equation = moderngl.FUNC_ADD
    target.fbo.clear(0.0, 0.0, 0.0, 0.0)
    for mesh in scene.meshes:
        _write_mvp(program, mvp_matrix(scene, mesh, options))
        draw_mesh(ctx, meshes.vao(program, mesh), mesh, depth_offset=False)
    ctx.disable(moderngl.BLEND)


def shadow_pass(
    ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, atlases: ShadowAtlasCache, scene, options
):
    """Render every light's shadow-map faces (reference.shadow.light_cameras) into one
    atlas. Returns (atlas, per-light (first face, face count), per-face matrices)."""
    cameras = [light_cameras(light, scene) for light in scene.lights]
    total = sum(len(c) for c in cameras)
    if total > MAX_SHADOW_FACES:
        raise ValueError(f"{total} shadow-map faces (a point light has 6); at most {MAX_SHADOW_FACES}")
    atlas = atlases.get(options.shadow_resolution, total)
    R = options.shadow_resolution
    faces: list[tuple[int, int]] = []
    matrices: list[np.ndarray] = []  # every face's tile is overwritten whole: the atlas needs no clear
    for light_cameras_ in cameras:
        faces.append((len(matrices), len(light_cameras_)))
        for camera in light_cameras_:
            atlas.face_fbo.use()
            _set_fixed_state(
                ctx,
                options.with_(width=R, height=R, cull_back_faces=False, depth_convention="standard"),
                depth_test=True,
            )
            atlas.face_fbo.clear(depth=1.0)
            face_scene = Scene(meshes=scene.meshes, camera=camera)
            for mesh in scene.meshes:
                if casts_shadow(mesh):  # triangles, without their polygon offset (_set_fixed_state)
                    _write_mvp(program, mvp_matrix(face_scene, mesh))
                    meshes.vao(program, mesh).render(moderngl.TRIANGLES)
            if not atlas.direct:
                atlases.blit_face(atlas, len(matrices))
            matrices.append((camera.projection @ camera.view).astype(np.float32))
    return atlas, faces, matrices


def shadow_defines(faces, options) -> dict:
    """The frame's shadow layout compiled into our lit programs (include/shadow.glsl):
    each light's first face and face count (shadow_pass's `faces`), and the PCF size."""
    defines = {
        "SHADOW_FACE_FIRST": ", ".join(str(first) for first, _ in faces),
        "SHADOW_FACE_COUNT": ", ".join(str(count) for _, count in faces),
    }
    if options.shadow_filter == "pcf":
        defines["SHADOW_PCF_SIZE"] = options.shadow_pcf_size
    return defines


def set_shadows(program: moderngl.Program, atlas: ShadowAtlas, faces, matrices, code: int, options):
    """Bind the atlas (as a comparison sampler for SHADOW_FILTER `code` 1) and set the
    uniforms of include/shadow.glsl."""
    comparison = code == SHADOW_FILTERS["pcf2x2"].code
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
        m[k] = matrix.T  # column-major
        tiles[k] = atlas.tile(k)
    _set(program, "shadow_matrix", m)
    _set(program, "shadow_tile", tiles)
    _set(program, "shadow_resolution", options.shadow_resolution)
    _set(program, "shadow_pcf_size", options.shadow_pcf_size)
    _set(program, "shadow_constant_bias", float(options.shadow_bias))
    _set(program, "shadow_slope_bias", float(options.shadow_slope_bias))
