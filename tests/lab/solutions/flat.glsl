#version 330 core
// Shader lab, exercise "flat": flat shading in a geometry shader (instructions: README.md beside
// this file). It replaces the program of shading mode "flat"; check it with
// `shaderlab lab check flat flat.glsl`.
// Twin: reference.shading.shade_flat (face_normals, face_centroids, phong_lighting).
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position                          model space
//   uniform    mat4 mvp, mat4 model; int triangle_offset; the lights, eye and material of include/lighting.glsl
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// The geometry shader receives each triangle's three vertices, in the order the mesh lists them:
// counter-clockwise seen from the side its normal points to (the outside). It lights the triangle
// once and emits it unchanged, so every pixel of it gets the same colour.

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
flat out vec3 g_lit;

void main() {
    vec3 n = normalize(cross(v_world[1] - v_world[0], v_world[2] - v_world[0]));   // TODO 1. the unit face normal
    vec3 centre = (v_world[0] + v_world[1] + v_world[2]) / 3.0;                      // TODO 2. the centroid
    vec3 lit = phong_lighting(centre, n, material_color.rgb);                        // TODO 3. light it once
#if defined LAB_SHOW_NORMAL
    lit = n * 0.5 + 0.5;          // given: the grader reads your face normal here
#elif defined LAB_SHOW_CENTRE
    lit = centre * 0.25 + 0.5;    // given: ... and your centroid (in world units / 4) here
#endif
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        gl_PrimitiveID = gl_PrimitiveIDIn;   // given: the triangle's id, for frag_triangle_id
        g_lit = lit;
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform int triangle_offset;
flat in vec3 g_lit;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
    frag_color = output_color(g_lit, material_color.a);
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
