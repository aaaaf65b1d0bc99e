// The shadow test. Twin of reference/shadow.py (each function names its twin). Every light's
// faces (one, or six for a point light) are tiles of one depth-texture atlas; a face's tile
// starts at texel shadow_tile[face].
//
// Defines: SHADOW_FILTER, registry.SHADOW_FILTERS' code: 0 hard, 1 pcf2x2 (comparison
// sampler, linear), 2 pcf (N x N); 3 is pcf2x2 weighted here, for drivers whose comparison
// sampler compares the filtered depth instead of filtering the comparisons (softpipe:
// gl/probes.py). For the project's own programs (gl/passes.shadow_defines) also the
// frame's layout, as include/lighting.glsl's LIGHT_KINDS: SHADOW_FACE_FIRST and
// SHADOW_FACE_COUNT, per light, and SHADOW_PCF_SIZE, N: the PCF loop unrolled, each light's
// matrix and tile read at a fixed index (the same bits; 20% of a shadowed 1024^2 frame on
// llvmpipe). Without them the uniforms below say the same at run time.
// Uniforms (set by gl/passes.py):
//   sampler2D / sampler2DShadow shadow_atlas
//   int   shadow_face_first[MAX_LIGHTS]     first face of light k, -1 when it has no map
//   int   shadow_face_count[MAX_LIGHTS]     1, or 6 for a point light
//   mat4  shadow_matrix[MAX_SHADOW_FACES]   projection . view of each face
//   ivec2 shadow_tile[MAX_SHADOW_FACES]     texel origin of each face in the atlas
//   int   shadow_resolution                 R: a face is R x R texels
//   int   shadow_pcf_size                   N for SHADOW_FILTER 2
//   float shadow_constant_bias, shadow_slope_bias   b = constant + slope * min(tan(theta), 10)

#define MAX_SHADOW_FACES 24

#if SHADOW_FILTER == 1
uniform sampler2DShadow shadow_atlas;
#else
uniform sampler2D shadow_atlas;
#endif
uniform int shadow_face_first[MAX_LIGHTS];
uniform int shadow_face_count[MAX_LIGHTS];
uniform mat4 shadow_matrix[MAX_SHADOW_FACES];
uniform ivec2 shadow_tile[MAX_SHADOW_FACES];
uniform int shadow_resolution;
uniform int shadow_pcf_size;
uniform float shadow_constant_bias;
uniform float shadow_slope_bias;

#if defined SHADOW_FACE_FIRST
const int shadow_faces_first[] = int[](SHADOW_FACE_FIRST);
const int shadow_faces_count[] = int[](SHADOW_FACE_COUNT);
#define FACE_FIRST(k) shadow_faces_first[k]
#define FACE_COUNT(k) shadow_faces_count[k]
#else
#define FACE_FIRST(k) shadow_face_first[k]
#define FACE_COUNT(k) shadow_face_count[k]
#endif
#if defined SHADOW_PCF_SIZE
#define PCF_SIZE SHADOW_PCF_SIZE
#else
#define PCF_SIZE shadow_pcf_size
#endif

// The cube face (0..5: +x, -x, +y, -y, +z, -z) direction d points through.
// twin of shadow.cube_face
int cube_face(vec3 d) {
    vec3 a = abs(d);
    int axis = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    return 2 * axis + (d[axis] < 0.0 ? 1 : 0);
}

// Constant plus slope-scaled bias: b = constant + slope * min(tan(theta), 10), theta between n and l.
// twin of shadow.shadow_bias
float shadow_bias(float n_dot_l) {
    float c = clamp(n_dot_l, 1e-3, 1.0);
    return shadow_constant_bias + shadow_slope_bias * min(sqrt(1.0 - c * c) / c, 10.0);
}

#if SHADOW_FILTER != 1
// 1.0 when the point is lit by texel (i, j) of the face (clamped to it): reference depth <= stored depth.
// twin of shadow.texel_lit
float texel_lit(int face, int i, int j, float reference_depth) {
    int last = shadow_resolution - 1;
    ivec2 texel = shadow_tile[face] + ivec2(clamp(i, 0, last), clamp(j, 0, last));
    return reference_depth <= texelFetch(shadow_atlas, texel, 0).r ? 1.0 : 0.0;
}
#endif

#if SHADOW_FILTER == 3
// The four texels around (x - 1/2, y - 1/2) (kept inside the face), each compared, the
// results weighted bilinearly: what a comparison sampler with linear filtering returns.
// twin of shadow.pcf2x2_visibility
float pcf2x2_visibility(int face, vec2 xy, float reference_depth) {
    float R = float(shadow_resolution);
    vec2 cell = clamp(xy, vec2(0.5), vec2(R - 0.5)) - 0.5;
    vec2 base = floor(cell);
    vec2 w = cell - base;
    int i = int(base.x), j = int(base.y);
    float bottom = mix(texel_lit(face, i, j, reference_depth), texel_lit(face, i + 1, j, reference_depth), w.x);
    float top = mix(texel_lit(face, i, j + 1, reference_depth), texel_lit(face, i + 1, j + 1, reference_depth), w.x);
    return mix(bottom, top, w.y);
}
#endif

// How much of light k reaches point p (normal n, unit vector l towards the light).
// twin of shadow.light_visibility
float light_visibility(int k, vec3 p, vec3 n, vec3 l) {
    int face = FACE_FIRST(k);
    if (face < 0) {
        return 1.0;
    }
    if (FACE_COUNT(k) == 6) {
        face += cube_face(p - light_vector[k]);
    }
    vec4 clip = shadow_matrix[face] * vec4(p, 1.0);
    if (clip.w <= 0.0) {
        return 1.0;
    }
    vec3 ndc = clip.xyz / clip.w;
    float R = float(shadow_resolution);
    vec2 xy = (ndc.xy + 1.0) / 2.0 * R;
    if (any(lessThan(xy, vec2(0.0))) || any(greaterThanEqual(xy, vec2(R)))) {
        return 1.0;
    }
    float reference_depth = ndc.z / 2.0 + 0.5 - shadow_bias(dot(n, l));
#if SHADOW_FILTER == 0
    return texel_lit(face, int(floor(xy.x)), int(floor(xy.y)), reference_depth);
#elif SHADOW_FILTER == 2
    int half_size = PCF_SIZE / 2;
    float lit = 0.0;
    for (int dj = -half_size; dj <= half_size; ++dj) {
        for (int di = -half_size; di <= half_size; ++di) {
            lit += texel_lit(face, int(floor(xy.x)) + di, int(floor(xy.y)) + dj, reference_depth);
        }
    }
    return lit / float(PCF_SIZE * PCF_SIZE);
#elif SHADOW_FILTER == 3
    return pcf2x2_visibility(face, xy, reference_depth);
#else
    vec2 inside = clamp(xy, vec2(0.5), vec2(R - 0.5));   // keep the 2x2 footprint in the face
    vec2 uv = (vec2(shadow_tile[face]) + inside) / vec2(textureSize(shadow_atlas, 0));
    return texture(shadow_atlas, vec3(uv, reference_depth));
#endif
}
