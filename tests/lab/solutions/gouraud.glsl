#version 330 core
// Shader lab, exercise "gouraud": Gouraud versus Phong shading (instructions: README.md beside this file).
// It replaces the programs of shading modes "gouraud" and "phong": the grader compiles it with
// PER_VERTEX defined for Gouraud shading and without it for Phong shading. Check it with
// `shaderlab lab check gouraud gouraud.glsl`.
// Twin: reference.shading.shade_gouraud and reference.shading.shade_phong.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 1  vec3 normal     model space
//   uniform    mat4 mvp                       model -> clip
//   uniform    mat4 model                     model -> world, for positions
//   uniform    mat3 normal_matrix             model -> world for normals: the inverse transpose of mat3(model)
//   uniform    int triangle_offset; the lights, eye and material of include/lighting.glsl
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// include/lighting.glsl gives phong_lighting(p, n, C): the Phong model at WORLD position p with
// the UNIT world normal n and colour C (exercise "phong" builds it), and output_color(lit, alpha).

#if defined VERTEX_SHADER

#include "lighting.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 mvp;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_color;    // Gouraud: the colour lit at this vertex
out vec3 v_world;    // Phong: the world position and normal, for lighting per pixel
out vec3 v_normal;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    vec3 world = (model * vec4(position, 1.0)).xyz;   // TODO 1. the vertex in world space
    vec3 n = normalize(normal_matrix * normal);       // TODO 2. the unit normal in world space
#if defined PER_VERTEX
    v_color = phong_lighting(world, n, material_color.rgb);   // TODO 3. light the vertex
#else
    v_world = world;
    v_normal = n;
#endif
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform int triangle_offset;
in vec3 v_color;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
#if defined PER_VERTEX
    vec3 lit = clamp(v_color, 0.0, 1.0);
#else
    vec3 lit = phong_lighting(v_world, normalize(v_normal), material_color.rgb);   // TODO 4. light the pixel
#endif
    frag_color = output_color(lit, material_color.a);
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
