#version 330 core
// Program "phong": world position and normal interpolated perspective-correct,
// the normal renormalised (and perturbed by a normal map), lighting per pixel with the
// surface colour C·texel; with SHADOWS defined, shadow-mapped (include/shadow.glsl); with
// GLOBAL_TERMS, a reflective or transmissive material's environment terms (include/environment.glsl).
// Twin: reference.shading.shade_phong (the "phong" entry of registry.SHADING_MODES).
//
// Interface:
//   attribute  location 0  vec3 position;  location 1  vec3 normal;  location 2  vec2 uv;
//              location 3  vec4 tangent (xyz along increasing u, w = handedness)
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; the uniforms of include/lighting.glsl
//              and include/texture.glsl (and of include/shadow.glsl under SHADOWS)
//   the outputs of include/outputs.glsl (unlit.glsl lists them), each under its define; the
//   normal output is the one it lit with (renormalised, normal-mapped)

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec4 tangent;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_tangent;
#include "outputs.glsl"

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_normal = normalize(normal_matrix * normal);   // unit at the vertices, as the reference interpolates
    v_uv = uv;
    v_tangent = vec4(mat3(model) * tangent.xyz, tangent.w);
    pass_outputs();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
#if defined SHADOWS
#include "shadow.glsl"
#endif
#include "environment.glsl"
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_tangent;
#include "outputs.glsl"

// n' = normalize(m.x T + m.y B + m.z n), m = 2 texel - 1, B = w (n x T): tangent space to world.
// twin of texture.perturbed_normal
vec3 perturbed_normal(vec3 n, vec4 tangent, vec3 texel) {
    vec3 t = normalize(tangent.xyz);
    vec3 b = tangent.w * cross(n, t);
    vec3 m = 2.0 * texel - 1.0;
    return normalize(m.x * t + m.y * b + m.z * n);
}

void main() {
    vec3 n = normalize(v_normal);
#if defined NORMAL_MAP
    n = perturbed_normal(n, v_tangent, sample_normal_texture(v_uv).rgb);
#endif
    vec4 shaded = vec4(0.0);
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(v_uv);
    vec3 lit = phong_lighting(v_world, n, material_color.rgb * texel.rgb);
#if defined GLOBAL_TERMS
    lit = with_environment(v_world, n, lit);
#endif
    shaded = output_color(lit, material_color.a * texel.a);
#endif
    write_outputs(v_world, n, v_uv, shaded);
}

#endif
