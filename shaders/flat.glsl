#version 330 core
// Program "flat": one normal per triangle (the face normal of its world-space vertices),
// lighting evaluated once per triangle at its centroid, in the geometry shader, so that
// every pixel of the triangle gets the same colour whichever vertex would provoke.
// Twin: reference.render (shading="flat").
//
// Interface:
//   attribute  location 0  vec3 position
//   uniform    mat4 mvp, mat4 model; int triangle_offset; the lighting uniforms of include/lighting.glsl
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
uniform mat4 mvp;
uniform mat4 model;
out vec3 v_world;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
}

#elif defined GEOMETRY_SHADER

#include "lighting.glsl"
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
in vec3 v_world[];
flat out vec4 g_color;

void main() {
    vec3 n = normalize(cross(v_world[1] - v_world[0], v_world[2] - v_world[0]));
    vec3 center = (v_world[0] + v_world[1] + v_world[2]) / 3.0;
    vec4 color = output_color(phong_lighting(center, n));
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        gl_PrimitiveID = gl_PrimitiveIDIn;
        g_color = color;
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

uniform int triangle_offset;
flat in vec4 g_color;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
    frag_color = g_color;
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
