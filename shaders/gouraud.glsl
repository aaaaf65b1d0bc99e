#version 330 core
// Program "gouraud": lighting at the vertices (vertex normals), colours interpolated
// perspective-correct across the triangle; a colour texture multiplies the interpolated
// colour per pixel (GL_MODULATE).
// Twin: reference.shading.shade_gouraud (the "gouraud" entry of registry.SHADING_MODES).
//
// Interface:
//   attribute  location 0  vec3 position;  location 1  vec3 normal;  location 2  vec2 uv
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; the uniforms of include/lighting.glsl
//              and include/texture.glsl
//   the outputs of include/outputs.glsl (unlit.glsl lists them), each under its define; the
//   normal output is the interpolated vertex normal it lit with, renormalised

#if defined VERTEX_SHADER

#include "lighting.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_color;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
#include "outputs.glsl"

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_normal = normalize(normal_matrix * normal);
    v_color = phong_lighting(v_world, v_normal, material_color.rgb);
    v_uv = uv;
    pass_outputs();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
in vec3 v_color;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
#include "outputs.glsl"

void main() {
    vec4 shaded = vec4(0.0);
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(v_uv);
    shaded = output_color(clamp(v_color, 0.0, 1.0) * texel.rgb, material_color.a * texel.a);
#endif
    write_outputs(v_world, normalize(v_normal), v_uv, shaded);
}

#endif
