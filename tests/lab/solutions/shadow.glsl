#version 330 core
// Shader lab, exercise "shadow": shadow mapping, the depth comparison with a bias, then N x N
// percentage-closer filtering (instructions: README.md beside this file). It replaces the
// program of shading mode "phong" with shadows on; check it with `shaderlab lab check shadow shadow.glsl`.
// Twin: reference.shadow.light_visibility (shadow filter "pcf").
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 1  vec3 normal
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset
//   uniforms   of include/lighting.glsl (the lights, the eye, the material), and the shadow maps:
//   sampler2D  shadow_atlas                      every light's shadow map, as tiles of one depth texture;
//                                                texelFetch(shadow_atlas, texel, 0).r is a stored depth in [0, 1]
//   int        shadow_face_first[MAX_LIGHTS]     light k's face (tile) index, -1 when it has no map
//   int        shadow_face_count[MAX_LIGHTS]     1, or 6 for a point light (a cube of faces)
//   mat4       shadow_matrix[MAX_SHADOW_FACES]   each face's projection * view: world -> the light's clip space
//   ivec2      shadow_tile[MAX_SHADOW_FACES]     the texel where each face's tile starts in the atlas
//   int        shadow_resolution                 R: a face is R x R texels
//   int        shadow_pcf_size                   N, odd: PCF compares N x N texels
//   float      shadow_constant_bias, shadow_slope_bias
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Conventions: a face is rendered like the image, from the light: world -> clip by shadow_matrix,
// divide by w, x and y from [-1, 1] to [0, R] texels (texel (i, j) covers [i, i+1) x [j, j+1), row 0 at the
// bottom), z from [-1, 1] to the window depth [0, 1] it stores. A point is lit by a texel when its own window
// depth, minus the bias, is at most the stored one.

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
    v_normal = normalize(normal_matrix * normal);
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
#define MAX_SHADOW_FACES 24

uniform sampler2D shadow_atlas;
uniform int shadow_face_first[MAX_LIGHTS];
uniform int shadow_face_count[MAX_LIGHTS];
uniform mat4 shadow_matrix[MAX_SHADOW_FACES];
uniform ivec2 shadow_tile[MAX_SHADOW_FACES];
uniform int shadow_resolution;
uniform int shadow_pcf_size;
uniform float shadow_constant_bias;
uniform float shadow_slope_bias;
uniform int triangle_offset;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// Given: the cube face (0..5: +x, -x, +y, -y, +z, -z) direction d points through.
// twin of shadow.cube_face
int cube_face(vec3 d) {
    vec3 a = abs(d);
    int axis = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    return 2 * axis + (d[axis] < 0.0 ? 1 : 0);
}

// Given: the bias b = constant + slope * min(tan(theta), 10), theta between n and l: steeper surfaces need more.
// twin of shadow.shadow_bias
float shadow_bias(float n_dot_l) {
    float c = clamp(n_dot_l, 1e-3, 1.0);
    return shadow_constant_bias + shadow_slope_bias * min(sqrt(1.0 - c * c) / c, 10.0);
}

// Given: the face of light k's map that p falls in (its first face, or the cube face p is seen through
// from a point light), or -1 when the light has no map.
// no twin: shadow.light_visibility picks the face inline
int shadow_face(int k, vec3 p) {
    int face = shadow_face_first[k];
    if (face >= 0 && shadow_face_count[k] == 6) {
        face += cube_face(p - light_vector[k]);
    }
    return face;
}

// Where p falls in a face: (x, y) in texels of the face, z its window depth as seen from the light,
// and w = 1; vec4(0.0) when p is behind the light or outside the face.
// twin of shadow.shadow_lookup
vec4 shadow_lookup(int face, vec3 p) {
    vec4 clip = shadow_matrix[face] * vec4(p, 1.0);   // TODO 1. into the light's clip space
    if (clip.w <= 0.0) return vec4(0.0);
    vec3 ndc = clip.xyz / clip.w;                     // TODO 2. normalised device coordinates
    float R = float(shadow_resolution);
    vec2 xy = (ndc.xy + 1.0) / 2.0 * R;               // TODO 3. texel coordinates, and window depth
    if (any(lessThan(xy, vec2(0.0))) || any(greaterThanEqual(xy, vec2(R)))) return vec4(0.0);
    return vec4(xy, ndc.z / 2.0 + 0.5, 1.0);
}

// TODO 4. 1.0 when texel (i, j) of the face (clamped into it) lets the light through to a point at
// reference_depth, else 0.0.
// twin of shadow.texel_lit
float texel_lit(int face, int i, int j, float reference_depth) {
    int last = shadow_resolution - 1;
    ivec2 texel = shadow_tile[face] + ivec2(clamp(i, 0, last), clamp(j, 0, last));
    return reference_depth <= texelFetch(shadow_atlas, texel, 0).r ? 1.0 : 0.0;
}

// How much of light k reaches point p (unit normal n, unit vector l towards the light): 0 to 1.
// twin of shadow.light_visibility
float light_visibility(int k, vec3 p, vec3 n, vec3 l) {
    int face = shadow_face(k, p);
    if (face < 0) return 1.0;
    vec4 look = shadow_lookup(face, p);
    if (look.w == 0.0) return 1.0;                                   // not in the map: lit
    float reference_depth = look.z - shadow_bias(dot(n, l));         // TODO 5. the point's depth, less the bias
    int half_size = shadow_pcf_size / 2;                             // TODO 6. N x N comparisons around it
    float lit = 0.0;
    for (int dj = -half_size; dj <= half_size; ++dj) {
        for (int di = -half_size; di <= half_size; ++di) {
            lit += texel_lit(face, int(floor(look.x)) + di, int(floor(look.y)) + dj, reference_depth);
        }
    }
    return lit / float(shadow_pcf_size * shadow_pcf_size);
}

void main() {
    vec3 n = normalize(v_normal);
#if defined LAB_SHOW_SHADOW_LOOKUP
    vec4 look = shadow_face(0, v_world) < 0 ? vec4(0.0) : shadow_lookup(shadow_face(0, v_world), v_world);
    frag_color = look / vec4(vec2(shadow_resolution), 1.0, 1.0);    // given: the grader reads where p falls in light 0's map
#elif defined LAB_SHOW_SHADOW
    float attenuation;
    vec3 l = light_direction(0, v_world, attenuation);
    frag_color = vec4(vec3(light_visibility(0, v_world, n, l)), 1.0);   // given: the grader reads light 0's shadow mask
#else
    frag_color = output_color(phong_lighting(v_world, n, material_color.rgb), material_color.a);
#endif
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
