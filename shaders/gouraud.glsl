#version 330 core
// Program "gouraud": lighting at the vertices (vertex normals), colours interpolated
// perspective-correct across the triangle; a colour texture multiplies the interpolated
// colour per pixel (GL_MODULATE).
// Twin: reference.shading.shade_gouraud (the "gouraud" entry of registry.SHADING_MODES).
//
// Interface:
//   attribute  location 0  vec3 position;  location 1  vec3 normal;  location 2  vec2 uv
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset;
//              the uniforms of include/lighting.glsl and include/texture.glsl
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id, each written under
//              its define, OUTPUT_COLOR, OUTPUT_TRIANGLE_ID, set for the outputs asked for (registry.OUTPUTS)

#if defined VERTEX_SHADER

#include "lighting.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_color;
out vec2 v_uv;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    vec3 world = (model * vec4(position, 1.0)).xyz;
    v_color = phong_lighting(world, normalize(normal_matrix * normal), material_color.rgb);
    v_uv = uv;
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
uniform int triangle_offset;
in vec3 v_color;
in vec2 v_uv;
#if defined OUTPUT_COLOR
layout(location = 0) out vec4 frag_color;
#endif
#if defined OUTPUT_TRIANGLE_ID
layout(location = 1) out int frag_triangle_id;
#endif

void main() {
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(v_uv);
    frag_color = output_color(clamp(v_color, 0.0, 1.0) * texel.rgb, material_color.a * texel.a);
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
}

#endif
