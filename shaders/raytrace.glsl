#version 330 core
// Program "raytrace": Whitted ray tracing, the GPU twin of reference/raytrace.py, one
// fragment per pixel over a full-screen triangle. The scene's triangles, their normals and
// the BVH (shaderlab.bvh, built once in float64 for both twins) are float textures read with
// texelFetch, which GL 3.3 has (so softpipe runs it); every ray of a pixel's tree is traced
// in one fragment, depth first, from an explicit stack (GLSL has no recursion).
//
// Interface:
//   attribute  location 0  vec2 ndc          a triangle covering the viewport, in NDC
//   uniform    mat4  inverse_view_projection (projection · view)^-1, float32
//   uniform    vec2  viewport_size           the frame's width and height in pixels
//   uniform    sampler2D triangle_corners    unit 4: 3 texels per triangle in BVH order, a, b, c
//                                            (xyz), w of the first: its scene-wide id
//   uniform    sampler2D triangle_normals    unit 5: 3 texels per triangle, the corners' unit normals
//                                            (w of the first: its mesh's index)
//   uniform    sampler2D bvh_nodes           unit 6: 3 texels per node: (lo, left), (hi, skip),
//                                            (start, count); left = -1 at a leaf, skip the node
//                                            after its subtree (-1: none; shaderlab.bvh.skips)
//   uniform    sampler2D mesh_materials      unit 7: 3 texels per mesh: (C.rgb, ka),
//                                            (kd, ks, shininess, reflectivity), (transmission, ior,
//                                            1 if textured)
//   uniform    sampler2D triangle_uvs        unit 8: 2 texels per triangle, (u0, v0, u1, v1), (u2, v2)
//   uniform    sampler2D hit_texture         unit 9 (under HIT_TEXTURE): the scene's colour texture,
//   uniform    int hit_texture_wrap          its wrap mode (WrapMode.code)
//   uniform    float ray_offset              where secondary rays start (shaderlab.bvh.ray_offset)
//   uniform    mat4  view_projection         projection · view, for the first hit's window depth
//   the uniforms of include/lighting.glsl (the lights; srgb_output) and include/environment.glsl
//   location 0 vec4 frag_color; location 1 int frag_triangle_id; gl_FragDepth
//   uniform    vec4  background              RenderOptions.background, where the primary ray escapes
//                                            (unless SKYBOX: the environment there)
// Defines: MAX_DEPTH (RenderOptions.max_depth),
//   RAY_STACK_SIZE (2 MAX_DEPTH + 1: a depth-first ray tree holds one sibling per level), SKYBOX,
//   DATA_WIDTH (the data textures' width in texels), ENVIRONMENT (include/environment.glsl),
//   HIT_TEXTURE (the filter on level 0: 1 nearest, 2 bilinear, 3 bicubic; gl/raytrace.py).

#if defined VERTEX_SHADER

layout(location = 0) in vec2 ndc;

void main() {
    gl_Position = vec4(ndc, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

uniform mat4 inverse_view_projection;
uniform vec2 viewport_size;
uniform sampler2D triangle_corners;
uniform sampler2D triangle_normals;
uniform sampler2D bvh_nodes;
uniform sampler2D mesh_materials;
uniform sampler2D triangle_uvs;
uniform float ray_offset;
uniform mat4 view_projection;
uniform vec4 background;
#include "lighting.glsl"
#include "environment.glsl"
#include "texture.glsl"
#if defined HIT_TEXTURE
uniform sampler2D hit_texture;
uniform int hit_texture_wrap;
#endif
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

const float FAR = 3.0e38;

// Texel i of a data texture laid out DATA_WIDTH texels to a row.
// no twin: the reference indexes its arrays
vec4 fetch(sampler2D data, int i) {
    return texelFetch(data, ivec2(i % DATA_WIDTH, i / DATA_WIDTH), 0);
}

// Slab test: does origin + t d, 0 <= t < t_max, meet the box [lo, hi]? An axis the ray is
// parallel to limits nothing if the origin lies between its slabs, else misses.
// twin of raytrace.ray_box
bool ray_box(vec3 lo, vec3 hi, vec3 o, vec3 inverse, vec3 d, float t_max) {
    float near = -FAR, far = FAR;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            continue;
        }
        float t0 = (lo[a] - o[a]) * inverse[a], t1 = (hi[a] - o[a]) * inverse[a];
        near = max(near, min(t0, t1));
        far = min(far, max(t0, t1));
    }
    return near <= far && far >= 0.0 && near < t_max;
}

// The nearest triangle (its index in BVH order, -1 for none) that o + t d meets with
// t_min < t < t_best, Moller and Trumbore's test in float32; t_best, u, v updated. The
// walk needs no stack: nodes are in depth-first order (a node's left child follows it),
// and each names where to go once its subtree is done or missed (shaderlab.bvh.skips), so
// the nodes are visited left first, in the reference's order.
// twin of raytrace.intersect
int intersect(vec3 o, vec3 d, float t_min, inout float t_best, out float bu, out float bv) {
    vec3 inverse = 1.0 / d;
    int best = -1;
    int node = 0;
    bu = 0.0;
    bv = 0.0;
    while (node >= 0) {
        vec4 lo = fetch(bvh_nodes, 3 * node), hi = fetch(bvh_nodes, 3 * node + 1);
        if (!ray_box(lo.xyz, hi.xyz, o, inverse, d, t_best)) {
            node = int(hi.w);
            continue;
        }
        if (lo.w >= 0.0) {   // an inner node: its left child next
            node += 1;
            continue;
        }
        vec4 leaf = fetch(bvh_nodes, 3 * node + 2);
        int end = int(leaf.x) + int(leaf.y);
        for (int j = int(leaf.x); j < end; ++j) {
            vec3 a = fetch(triangle_corners, 3 * j).xyz;
            vec3 e1 = fetch(triangle_corners, 3 * j + 1).xyz - a, e2 = fetch(triangle_corners, 3 * j + 2).xyz - a;
            vec3 p = cross(d, e2);
            float det = dot(e1, p);
            if (det == 0.0) continue;
            float inv = 1.0 / det;
            vec3 s = o - a;
            float u = dot(s, p) * inv;
            vec3 q = cross(s, e1);
            float v = dot(d, q) * inv;
            float t = dot(e2, q) * inv;
            if (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > t_min && t < t_best) {
                t_best = t;
                best = j;
                bu = u;
                bv = v;
            }
        }
        node = int(hi.w);
    }
    return best;
}

// The local model at a hit seen from `eye`, each light's diffuse and specular terms only
// where a shadow ray from p (past the offset, up to the light) meets nothing.
// twin of shading.phong_lighting
vec3 phong_lighting(vec3 p, vec3 n, vec3 eye, vec3 color, vec4 k) {
    vec3 v = normalize(eye - p);
    vec3 total = vec3(0.0);
    for (int i = 0; i < LIGHTS; ++i) {
        float attenuation;
        vec3 l = light_direction(i, p, attenuation);
        vec3 radiance = light_radiance[i] * attenuation;
        float n_dot_l = dot(n, l);
        float limit = LIGHT_KIND(i) == DIRECTIONAL_LIGHT ? FAR : length(light_vector[i] - p);
        float bu, bv;
        bool lit_here = intersect(p, l, ray_offset, limit, bu, bv) < 0;
        vec3 lit = diffuse_term(k.x, color, radiance, n_dot_l) + specular_term(k.y, k.z, radiance, n, l, v, n_dot_l);
        total += ambient_term(k.w, color, radiance) + (lit_here ? lit : vec3(0.0));
    }
    return total;
}

// The colour texture's texel at the hit (u, v) of triangle j, on level 0 (a ray carries no
// footprint); white where its mesh has no texture.
// twin of raytrace.hit_texels
vec4 hit_texels(int j, float u, float v, bool textured) {
#if defined HIT_TEXTURE
    if (textured) {
        vec4 t0 = fetch(triangle_uvs, 2 * j), t1 = fetch(triangle_uvs, 2 * j + 1);
        vec2 uv = (1.0 - u - v) * t0.xy + u * t0.zw + v * t1.xy;
#if HIT_TEXTURE == 1
        return sample_nearest(hit_texture, uv, 0, hit_texture_wrap);
#elif HIT_TEXTURE == 2
        return sample_bilinear(hit_texture, uv, 0, hit_texture_wrap);
#else
        return sample_bicubic(hit_texture, uv, hit_texture_wrap);
#endif
    }
#endif
    return vec4(1.0);
}

// The ray through window point xy: from its near-plane point towards its far-plane point.
// twin of raytrace.primary_rays
void primary_rays(vec2 xy, out vec3 origin, out vec3 direction) {
    vec2 ndc = 2.0 * xy / viewport_size - 1.0;
    vec4 near = inverse_view_projection * vec4(ndc, -1.0, 1.0);
    vec4 far = inverse_view_projection * vec4(ndc, 1.0, 1.0);
    origin = near.xyz / near.w;
    direction = normalize(far.xyz / far.w - origin);
}

void main() {
    vec3 origin[RAY_STACK_SIZE], direction[RAY_STACK_SIZE], weight[RAY_STACK_SIZE];
    int depth[RAY_STACK_SIZE];
    int top = 1;
    primary_rays(gl_FragCoord.xy, origin[0], direction[0]);
    weight[0] = vec3(1.0);
    depth[0] = MAX_DEPTH;
    vec3 radiance = vec3(0.0);
    frag_triangle_id = -1;
    gl_FragDepth = 1.0;
    bool first = true;
    while (top > 0) {
        top -= 1;
        vec3 o = origin[top], d = direction[top], w = weight[top];
        int left = depth[top];
        float t = FAR, u, v;
        int j = intersect(o, d, first ? 0.0 : ray_offset, t, u, v);
        if (j < 0) {
            radiance += w * environment_radiance(d, 0.0);
            first = false;
            continue;
        }
        vec4 a = fetch(triangle_corners, 3 * j);
        vec4 na = fetch(triangle_normals, 3 * j);
        vec3 p = o + t * d;
        if (first) {
            frag_triangle_id = int(a.w);
            vec4 clip = view_projection * vec4(p, 1.0);
            gl_FragDepth = (clip.z / clip.w + 1.0) * 0.5;
            first = false;
        }
        vec3 n = normalize((1.0 - u - v) * na.xyz + u * fetch(triangle_normals, 3 * j + 1).xyz
                           + v * fetch(triangle_normals, 3 * j + 2).xyz);
        int mesh = int(na.w);
        vec4 m0 = fetch(mesh_materials, 3 * mesh), m1 = fetch(mesh_materials, 3 * mesh + 1);
        vec4 m2 = fetch(mesh_materials, 3 * mesh + 2);
        vec3 color = m0.rgb * hit_texels(j, u, v, m2.z > 0.0).rgb;
        vec3 local = phong_lighting(p, n, o, color, vec4(m1.x, m1.y, m1.z, m0.w));
        if (m1.w <= 0.0 && m2.x <= 0.0) {
            radiance += w * local;
            continue;
        }
        vec3 view = normalize(o - p);
        vec3 facing;
        float eta, k;
        refraction_setup(n, view, m2.y, facing, eta, k);
        vec3 r = normalize(reflect(-view, n));
        vec3 tr = refract(-view, facing, eta);
        vec3 ws = environment_weights(m1.w, m2.x, fresnel_weight(dot(facing, view), eta, k, m2.y));
        radiance += w * ws.x * local;
        bool through = ws.z > 0.0 && k >= 0.0;
        if (left <= 0) {   // no bounce left: the environment along each direction
            radiance += w * ws.y * environment_radiance(r, 0.0);
            if (through) radiance += w * ws.z * environment_radiance(normalize(tr), 0.0);
            continue;
        }
        origin[top] = p; direction[top] = r; weight[top] = w * ws.y; depth[top] = left - 1; top += 1;
        if (through) {
            origin[top] = p; direction[top] = normalize(tr); weight[top] = w * ws.z; depth[top] = left - 1; top += 1;
        }
    }
    frag_color = vec4(output_color(radiance, 1.0).rgb, 1.0);
    if (frag_triangle_id < 0) {   // what the reference writes there: the background, or the sky in its colour
#if defined SKYBOX
        frag_color.a = background.a;
#else
        frag_color = background;
#endif
    }
}

#endif
