"""Render passes: what is drawn, in which state, into which target."""

from __future__ import annotations

import moderngl
import numpy as np

from reference.render import mvp_matrix

from .resources import CountTarget, MeshCache, Target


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


def forward_pass(ctx: moderngl.Context, program: moderngl.Program, meshes: MeshCache, target: Target,
                 scene, options):
    """Clear, then draw every mesh in scene order with GL_LESS depth testing, writing
    colour and triangle ids (triangle_offset + gl_PrimitiveID)."""
    target.fbo.use()
    _set_fixed_state(ctx, options, depth_test=True)
    target.fbo.clear(*options.background, depth=1.0)
    target.ids.write(target.no_ids)
    for mesh, offset in zip(scene.meshes, scene.triangle_offsets):
        _write_mvp(program, mvp_matrix(scene, mesh))
        program["color"].value = mesh.material.color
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
