#version 330 core
// Program "flat": one normal per triangle (the face normal of its world-space vertices),
// lighting evaluated once per triangle at its centroid, in the geometry shader, so that
// every pixel of the triangle gets the same colour whichever vertex would provoke.
// A colour texture multiplies the lit colour per pixel (GL_MODULATE).
// Twin: reference.shading.shade_flat (the "flat" entry of registry.SHADING_MODES).
//
// Interface:
//   attribute  location 0  vec3 position;  location 2  vec2 uv
//   uniform    mat4 mvp, mat4 model; int triangle_offset; the uniforms of include/lighting.glsl
//              and include/texture.glsl
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id;  location 2  vec4
//              frag_position;  3  vec4 frag_normal;  4  vec2 frag_uv;  5  vec4 frag_barycentrics;
//              6  int frag_mesh_id (uniform int mesh_id), each written under its define, OUTPUT_COLOR,
//              OUTPUT_TRIANGLE_ID, OUTPUT_POSITION, ..., set for the outputs asked for (registry.OUTPUTS)
//   attribute  location 4  vec3 corner, under OUTPUT_BARYCENTRICS: the mesh drawn de-indexed
//              (gl/resources.ATTRIBUTES)

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
uniform mat4 model;
out vec3 v_world;
out vec2 v_uv;
#if defined OUTPUT_BARYCENTRICS
layout(location = 4) in vec3 corner;
out vec3 v_corner;
#endif

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_uv = uv;
#if defined OUTPUT_BARYCENTRICS
    v_corner = corner;
#endif
}

#elif defined GEOMETRY_SHADER

#include "lighting.glsl"
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
in vec3 v_world[];
in vec2 v_uv[];
flat out vec3 g_lit;
out vec2 g_uv;
#if defined OUTPUT_POSITION
out vec3 g_world;
#endif
#if defined OUTPUT_NORMAL
flat out vec3 g_normal;
#endif
#if defined OUTPUT_BARYCENTRICS
in vec3 v_corner[];
out vec3 g_corner;
#endif

void main() {
    vec3 n = normalize(cross(v_world[1] - v_world[0], v_world[2] - v_world[0]));
    vec3 center = (v_world[0] + v_world[1] + v_world[2]) / 3.0;
    vec3 lit = phong_lighting(center, n, material_color.rgb);
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        gl_PrimitiveID = gl_PrimitiveIDIn;
        g_lit = lit;
        g_uv = v_uv[i];
#if defined OUTPUT_POSITION
        g_world = v_world[i];
#endif
#if defined OUTPUT_NORMAL
        g_normal = n;
#endif
#if defined OUTPUT_BARYCENTRICS
        g_corner = v_corner[i];
#endif
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
uniform int triangle_offset;
flat in vec3 g_lit;
in vec2 g_uv;
#if defined OUTPUT_POSITION
in vec3 g_world;
#endif
#if defined OUTPUT_NORMAL
flat in vec3 g_normal;
#endif
#if defined OUTPUT_BARYCENTRICS
in vec3 g_corner;
#endif
#include "outputs.glsl"

void main() {
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(g_uv);
    frag_color = output_color(clamp(g_lit, 0.0, 1.0) * texel.rgb, material_color.a * texel.a);
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
#if defined OUTPUT_POSITION
    frag_position = vec4(g_world, 1.0);
#endif
#if defined OUTPUT_NORMAL
    frag_normal = vec4(g_normal, 0.0);
#endif
#if defined OUTPUT_UV
    frag_uv = g_uv;
#endif
#if defined OUTPUT_BARYCENTRICS
    frag_barycentrics = vec4(g_corner, 0.0);
#endif
#if defined OUTPUT_MESH_ID
    frag_mesh_id = mesh_id;
#endif
}

#endif
