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
//   output     location 0  vec4 frag_color;  location 1  int frag_triangle_id;  location 2  vec4
//              frag_position;  3  vec4 frag_normal;  4  vec2 frag_uv;  5  vec4 frag_barycentrics;
//              6  int frag_mesh_id (uniform int mesh_id), each written under its define, OUTPUT_COLOR,
//              OUTPUT_TRIANGLE_ID, OUTPUT_POSITION, ..., set for the outputs asked for (registry.OUTPUTS)
//   attribute  location 4  vec3 corner, under OUTPUT_BARYCENTRICS: the mesh drawn de-indexed
//              (gl/resources.ATTRIBUTES)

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
#if defined OUTPUT_POSITION
out vec3 v_world;
#endif
#if defined OUTPUT_NORMAL
out vec3 v_normal;
#endif
#if defined OUTPUT_BARYCENTRICS
layout(location = 4) in vec3 corner;
out vec3 v_corner;
#endif

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    vec3 world = (model * vec4(position, 1.0)).xyz;
    v_color = phong_lighting(world, normalize(normal_matrix * normal), material_color.rgb);
    v_uv = uv;
#if defined OUTPUT_POSITION
    v_world = world;
#endif
#if defined OUTPUT_NORMAL
    v_normal = normalize(normal_matrix * normal);
#endif
#if defined OUTPUT_BARYCENTRICS
    v_corner = corner;
#endif
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
uniform int triangle_offset;
in vec3 v_color;
in vec2 v_uv;
#if defined OUTPUT_POSITION
in vec3 v_world;
#endif
#if defined OUTPUT_NORMAL
in vec3 v_normal;    // the vertex normals it lit with, interpolated (the output renormalises)
#endif
#if defined OUTPUT_BARYCENTRICS
in vec3 v_corner;
#endif
#include "outputs.glsl"

void main() {
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(v_uv);
    frag_color = output_color(clamp(v_color, 0.0, 1.0) * texel.rgb, material_color.a * texel.a);
#endif
#if defined OUTPUT_TRIANGLE_ID
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
#endif
#if defined OUTPUT_POSITION
    frag_position = vec4(v_world, 1.0);
#endif
#if defined OUTPUT_NORMAL
    frag_normal = vec4(normalize(v_normal), 0.0);
#endif
#if defined OUTPUT_UV
    frag_uv = v_uv;
#endif
#if defined OUTPUT_BARYCENTRICS
    frag_barycentrics = vec4(v_corner, 0.0);
#endif
#if defined OUTPUT_MESH_ID
    frag_mesh_id = mesh_id;
#endif
}

#endif
