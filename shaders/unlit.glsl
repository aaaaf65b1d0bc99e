#version 330 core
// Program "unlit": the material colour (times its texture, if any), depth and triangle
// ids. No lighting. Twin: reference.shading.shade_unlit (the "unlit" entry of registry.SHADING_MODES).
//
// Interface (a replacement file must keep it):
//   attribute  location 0  vec3 position     model-space vertex position
//   attribute  location 1  vec3 normal       model-space vertex normal (read for the normal output)
//   attribute  location 2  vec2 uv           texture coordinates (zeros when the mesh has none)
//   uniform    mat4  mvp                     projection · view · model (float32, column-major)
//   uniform    mat4  model, mat3 normal_matrix   model to world, for the position and normal outputs
//   uniform    vec4  color                   the material colour, linear RGBA in [0, 1]
//   uniforms of include/texture.glsl         the colour texture
//   the outputs of include/outputs.glsl      every output of registry.OUTPUTS, each under its define
//              (OUTPUT_COLOR, OUTPUT_TRIANGLE_ID, ...; the renderer sets those asked for): location 0
//              vec4 frag_color (RGBA8), location 1 int frag_triangle_id (R32I: uniform int
//              triangle_offset + gl_PrimitiveID), locations 2-6 the G-buffer (position, normal, uv,
//              barycentrics, mesh id); written by pass_outputs() and write_outputs(world, normal, uv,
//              colour). A replacement program may declare and write frag_color and frag_triangle_id
//              itself, regardless of the defines: an output with no attachment behind it goes nowhere.
//
// The position and normal are computed whatever the defines: where no output reads them the
// linker drops them (and with them `model`, `normal_matrix` and the `normal` attribute).

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
#include "outputs.glsl"

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_normal = normalize(normal_matrix * normal);
    v_uv = uv;
    pass_outputs();
}

#elif defined FRAGMENT_SHADER

#include "texture.glsl"
uniform vec4 color;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
#include "outputs.glsl"

void main() {
    vec4 shaded = vec4(0.0);
#if defined OUTPUT_COLOR
    shaded = color * sample_color_texture(v_uv);
#endif
    write_outputs(v_world, normalize(v_normal), v_uv, shaded);
}

#endif
