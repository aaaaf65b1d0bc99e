#version 330 core
// Shader lab, exercise "normalmap": normal mapping in tangent space (instructions: README.md
// beside this file). It replaces the program of shading mode "phong" for materials with a normal
// map; check it with `shaderlab lab check normalmap normalmap.glsl`.
// Twin: reference.texture.perturbed_normal and reference.shading.shade_phong.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 1  vec3 normal, location 2  vec2 uv,
//              location 3  vec4 tangent: xyz along increasing u, in model space; w = +1 or -1, the handedness
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset
//   uniforms   of include/lighting.glsl and include/texture.glsl (sample_normal_texture(uv) reads the
//              normal map: RGB = (m + 1) / 2 for the tangent-space normal m)
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Tangent space: T along increasing u, B along increasing v, n the surface normal. A normal-map
// texel stores m = (m.x, m.y, m.z) in that frame, so that the world normal is m.x T + m.y B + m.z n.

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

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_normal = normalize(normal_matrix * normal);
    v_uv = uv;
    v_tangent = vec4(mat3(model) * tangent.xyz, tangent.w);   // TODO 1. the tangent turns with the surface
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
uniform int triangle_offset;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_tangent;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// The tangent frame as a matrix whose columns are T, B and n: it takes tangent-space vectors to world space.
// no twin: texture.perturbed_normal builds this frame inline
mat3 tangent_frame(vec3 n, vec4 tangent) {
    vec3 t = normalize(tangent.xyz);
    vec3 b = tangent.w * cross(n, t);   // TODO 2. the bitangent: n x T, times the handedness w
    return mat3(t, b, n);
}

// The shading normal: the texel's tangent-space normal, taken to world space.
// twin of texture.perturbed_normal
vec3 perturbed_normal(vec3 n, vec4 tangent, vec3 texel) {
    mat3 tbn = tangent_frame(n, tangent);
    vec3 m = 2.0 * texel - 1.0;         // TODO 3. the stored normal, from [0, 1] back to [-1, 1]
    return normalize(tbn * m);          // TODO 4. m.x T + m.y B + m.z n, made unit length
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 shading_normal = perturbed_normal(n, v_tangent, sample_normal_texture(v_uv).rgb);
    vec4 texel = sample_color_texture(v_uv);
#if defined LAB_SHOW_BITANGENT
    frag_color = vec4(tangent_frame(n, v_tangent)[1] * 0.5 + 0.5, 1.0);   // given: the grader reads your B here
#elif defined LAB_SHOW_NORMAL
    frag_color = vec4(shading_normal * 0.5 + 0.5, 1.0);                   // given: ... and your normal here
#else
    frag_color = output_color(phong_lighting(v_world, shading_normal, material_color.rgb * texel.rgb),
                              material_color.a * texel.a);
#endif
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
