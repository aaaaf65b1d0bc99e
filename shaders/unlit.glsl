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
//   each output computed and written under its define, OUTPUT_COLOR and OUTPUT_TRIANGLE_ID, which
//   the renderer sets for the outputs asked for (registry.OUTPUTS; a replacement program may write
//   both regardless: an output with no attachment behind it goes nowhere)

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
out vec2 v_uv;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_uv = uv;
}

#elif defined FRAGMENT_SHADER

#include "texture.glsl"
uniform vec4 color;
uniform int triangle_offset;
in vec2 v_uv;
#if defined OUTPUT_COLOR
layout(location = 0) out vec4 frag_color;
#endif
#if defined OUTPUT_TRIANGLE_ID
layout(location = 1) out int frag_triangle_id;
#endif

void main() {
#if defined OUTPUT_COLOR
    frag_color = color * sample_color_texture(v_uv);
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
}

#endif
