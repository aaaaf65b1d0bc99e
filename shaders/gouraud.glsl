#version 330 core
// Program "gouraud": lighting at the vertices (vertex normals), colours interpolated
// perspective-correct across the triangle. Twin: reference.render (shading="gouraud").
//
// Interface:
//   attribute  location 0  vec3 position;  location 1  vec3 normal
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset;
//              the lighting uniforms of include/lighting.glsl
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id

#if defined VERTEX_SHADER

#include "lighting.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_color;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    vec3 world = (model * vec4(position, 1.0)).xyz;
    v_color = phong_lighting(world, normalize(normal_matrix * normal));
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform int triangle_offset;
in vec3 v_color;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
    frag_color = output_color(v_color);
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
