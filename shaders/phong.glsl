#version 330 core
// Program "phong": world position and normal interpolated perspective-correct,
// the normal renormalised, lighting per pixel. Twin: reference.render (shading="phong").
//
// Interface:
//   attribute  location 0  vec3 position;  location 1  vec3 normal
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset;
//              the lighting uniforms of include/lighting.glsl
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_world;
out vec3 v_normal;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_normal = normal_matrix * normal;
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform int triangle_offset;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
    frag_color = output_color(phong_lighting(v_world, normalize(v_normal)));
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
