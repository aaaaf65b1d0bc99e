#version 330 core
// Program "unlit": the material colour (times its texture, if any), depth and triangle
// ids. No lighting. Twin: reference.shading.shade_unlit (the "unlit" entry of registry.SHADING_MODES).
//
// Interface (a replacement file must keep it):
//   attribute  location 0  vec3 position     model-space vertex position
//   attribute  location 2  vec2 uv           texture coordinates (zeros when the mesh has none)
//   uniform    mat4  mvp                     projection · view · model (float32, column-major)
//   uniform    vec4  color                   the material colour, linear RGBA in [0, 1]
//   uniform    int   triangle_offset         scene-wide id of this draw's first triangle
//   uniforms of include/texture.glsl         the colour texture
//   output     location 0  vec4 frag_color       RGBA8 colour attachment
//   output     location 1  int  frag_triangle_id R32I attachment: triangle_offset + gl_PrimitiveID
//   output     locations 2-6: position, normal, uv, barycentrics, mesh id (the G-buffer outputs:
//              registry.OUTPUTS; phong.glsl lists them), each under its define; for the normal,
//              attribute location 1 vec3 normal and uniform mat3 normal_matrix; for the position,
//              uniform mat4 model; for the barycentrics, attribute location 4 vec3 corner
//   each output computed and written under its define, OUTPUT_COLOR and OUTPUT_TRIANGLE_ID, which
//   the renderer sets for the outputs asked for (registry.OUTPUTS; a replacement program may write
//   both regardless: an output with no attachment behind it goes nowhere)

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
out vec2 v_uv;
#if defined OUTPUT_POSITION
uniform mat4 model;
out vec3 v_world;
#endif
#if defined OUTPUT_NORMAL
layout(location = 1) in vec3 normal;
uniform mat3 normal_matrix;
out vec3 v_normal;
#endif
#if defined OUTPUT_BARYCENTRICS
layout(location = 4) in vec3 corner;
out vec3 v_corner;
#endif

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_uv = uv;
#if defined OUTPUT_POSITION
    v_world = (model * vec4(position, 1.0)).xyz;
#endif
#if defined OUTPUT_NORMAL
    v_normal = normalize(normal_matrix * normal);
#endif
#if defined OUTPUT_BARYCENTRICS
    v_corner = corner;
#endif
}

#elif defined FRAGMENT_SHADER

#include "texture.glsl"
uniform vec4 color;
uniform int triangle_offset;
in vec2 v_uv;
#if defined OUTPUT_POSITION
in vec3 v_world;
#endif
#if defined OUTPUT_NORMAL
in vec3 v_normal;
#endif
#if defined OUTPUT_BARYCENTRICS
in vec3 v_corner;
#endif
#include "outputs.glsl"

void main() {
#if defined OUTPUT_COLOR
    frag_color = color * sample_color_texture(v_uv);
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
#if defined OUTPUT_POSITION
    frag_position = vec4(v_world, 1.0);
#endif
#if defined OUTPUT_NORMAL
    frag_normal = vec4(normalize(v_normal), 0.0);
#endif
#if defined OUTPUT_UV
    frag_uv = v_uv;
#endif
#if defined OUTPUT_BARYCENTRICS
    frag_barycentrics = vec4(v_corner, 0.0);
#endif
#if defined OUTPUT_MESH_ID
    frag_mesh_id = mesh_id;
#endif
}

#endif
