#version 330 core
// Program "flat": one normal per triangle (the face normal of its world-space vertices),
// lighting evaluated once per triangle at its centroid, in the geometry shader, so that
// every pixel of the triangle gets the same colour whichever vertex would provoke.
// A colour texture multiplies the lit colour per pixel (GL_MODULATE).
// Twin: reference.shading.shade_flat (the "flat" entry of registry.SHADING_MODES).
//
// Interface:
//   attribute  location 0  vec3 position;  location 2  vec2 uv
//   uniform    mat4 mvp, mat4 model; the uniforms of include/lighting.glsl and include/texture.glsl
//   the outputs of include/outputs.glsl (unlit.glsl lists them), each under its define; the
//   geometry stage passes what the fragment stage's write_outputs reads: the world position,
//   the face normal, the uv and (under OUTPUT_BARYCENTRICS) the corner, as v_corner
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
out vec3 vertex_corner;     // v_corner is the geometry stage's output, which include/outputs.glsl reads
#endif

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_world = (model * vec4(position, 1.0)).xyz;
    v_uv = uv;
#if defined OUTPUT_BARYCENTRICS
    vertex_corner = corner;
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
out vec3 g_world;
flat out vec3 g_normal;
#if defined OUTPUT_BARYCENTRICS
in vec3 vertex_corner[];
out vec3 v_corner;
#endif

void main() {
    // the face normal, twin of shading.face_normals: the edges are scaled to at most 1 first, as the
    // cross product of edges of ~1e10 overflows float32 (its length squared, 1e40, is inf)
    vec3 e1 = v_world[1] - v_world[0];
    vec3 e2 = v_world[2] - v_world[0];
    vec3 m = max(abs(e1), abs(e2));
    float s = max(max(m.x, m.y), m.z);  // 0 only for a triangle of no extent, which is never drawn
    vec3 n = normalize(cross(e1 / s, e2 / s));
    vec3 center = (v_world[0] + v_world[1] + v_world[2]) / 3.0;
    vec3 lit = phong_lighting(center, n, material_color.rgb);
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        gl_PrimitiveID = gl_PrimitiveIDIn;
        g_lit = lit;
        g_uv = v_uv[i];
        g_world = v_world[i];
        g_normal = n;
#if defined OUTPUT_BARYCENTRICS
        v_corner = vertex_corner[i];
#endif
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#include "texture.glsl"
flat in vec3 g_lit;
in vec2 g_uv;
in vec3 g_world;
flat in vec3 g_normal;
#include "outputs.glsl"

void main() {
    vec4 shaded = vec4(0.0);
#if defined OUTPUT_COLOR
    vec4 texel = sample_color_texture(g_uv);
    shaded = output_color(clamp(g_lit, 0.0, 1.0) * texel.rgb, material_color.a * texel.a);
#endif
    write_outputs(g_world, g_normal, g_uv, shaded);
}

#endif
