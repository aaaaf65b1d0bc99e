// The outputs of every shading program (registry.OUTPUTS), declared and written in one
// place, each under its define: one not asked for is not declared, so nothing is computed
// or written for it. A shading program includes this file in two stages, before main:
//
//   vertex stage:   main calls pass_outputs(), which hands the fragment stage what the
//                   outputs read beyond the mode's own inputs (the `corner` attribute of
//                   the barycentrics output);
//   fragment stage: main calls write_outputs(world, normal, uv, color) once, with what
//                   differs per mode: the world position, the unit normal the mode shaded
//                   with, the texture coordinates and the colour (computed under
//                   OUTPUT_COLOR; anything where it is not defined: it is not written).
//
// A program with a geometry stage passes the corner through it itself, as v_corner
// (flat.glsl). A new output is declared and written here, under its define, and every
// mode, ours and those registered at run time, writes it.

#if defined VERTEX_SHADER

#if defined OUTPUT_BARYCENTRICS
layout(location = 4) in vec3 corner;    // unit vector k at the k-th vertex of a primitive (gl/resources.ATTRIBUTES)
out vec3 v_corner;
#endif

// no twin: it moves an attribute from one stage to the next (the reference interpolates
// the barycentrics itself: render.pixel_barycentrics)
void pass_outputs() {
#if defined OUTPUT_BARYCENTRICS
    v_corner = corner;
#endif
}

#elif defined FRAGMENT_SHADER

#if defined OUTPUT_COLOR
layout(location = 0) out vec4 frag_color;
#endif
#if defined OUTPUT_TRIANGLE_ID
uniform int triangle_offset;    // scene-wide id of this draw's first primitive
layout(location = 1) out int frag_triangle_id;
#endif
#if defined OUTPUT_POSITION
layout(location = 2) out vec4 frag_position;
#endif
#if defined OUTPUT_NORMAL
layout(location = 3) out vec4 frag_normal;
#endif
#if defined OUTPUT_UV
layout(location = 4) out vec2 frag_uv;
#endif
#if defined OUTPUT_BARYCENTRICS
in vec3 v_corner;
layout(location = 5) out vec4 frag_barycentrics;
#endif
#if defined OUTPUT_MESH_ID
uniform int mesh_id;
layout(location = 6) out int frag_mesh_id;
#endif

// no twin: each output's reference is its own function of the visible Surface
// (registry.OUTPUTS' `reference`, reference/render.py), which reads the same inputs
void write_outputs(vec3 world, vec3 normal, vec2 uv, vec4 color) {
#if defined OUTPUT_COLOR
    frag_color = color;
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
#if defined OUTPUT_POSITION
    frag_position = vec4(world, 1.0);
#endif
#if defined OUTPUT_NORMAL
    frag_normal = vec4(normal, 0.0);
#endif
#if defined OUTPUT_UV
    frag_uv = uv;
#endif
#if defined OUTPUT_BARYCENTRICS
    frag_barycentrics = vec4(v_corner, 0.0);
#endif
#if defined OUTPUT_MESH_ID
    frag_mesh_id = mesh_id;
#endif
}

#endif
