// The Phong local lighting model. Twin of reference/shading.py: each function below names
// its twin ("// twin of shading.NAME", the same name) and does the same arithmetic
// (float32 here); tests/test_structure.py checks that both sides define each name.
//
//   I = sum over lights of  k_a*C*I_a + k_d*C*I_d*max(n.l, 0) + k_s*I_s*max(r.v, 0)^p
//
// Uniforms (set by gl/passes.py):
//   int   light_count                       number of lights in use (<= MAX_LIGHTS)
//   int   light_kind[MAX_LIGHTS]            0 point, 1 directional, 2 spot
//   vec3  light_vector[MAX_LIGHTS]          position (point, spot) or direction travelled (directional)
//   vec3  light_radiance[MAX_LIGHTS]        colour * intensity: I_a = I_d = I_s
//   vec3  light_attenuation[MAX_LIGHTS]     constant, linear, quadratic (point and spot lights)
//   vec3  light_axis[MAX_LIGHTS]            unit direction of a spot light's cone
//   vec2  light_cone[MAX_LIGHTS]            cos(inner angle), cos(outer angle) of a spot light
//   vec3  eye_position                      world-space camera position
//   vec4  material_color                    C (linear RGBA); programs pass C (times a texel) in
//   float material_ka, material_kd, material_ks, material_shininess
//   int   blinn_phong                       1: specular from n.h instead of r.v
//   int   srgb_output                       1: encode the final colour with the sRGB curve
//
// Defines that compile the frame's lighting in (gl/passes.lighting_defines sets them for the
// project's own programs; a program compiled without them reads the uniforms above): with
// the loop's length and each light's kind known, the loop is unrolled and its branches
// resolved, and the specular model and colour space are fixed; the same arithmetic, bit for
// bit, in 20-25% less time per Phong frame on llvmpipe (benchmarks/peers.py).
//   LIGHT_COUNT, LIGHT_KINDS    the number of lights and their kinds in order, e.g. 2 and 1, 0
//   BLINN_PHONG, SRGB_OUTPUT    0 or 1, as the uniforms

#define MAX_LIGHTS 16
#define POINT_LIGHT 0
#define DIRECTIONAL_LIGHT 1
#define SPOT_LIGHT 2

uniform int light_count;
uniform int light_kind[MAX_LIGHTS];
uniform vec3 light_vector[MAX_LIGHTS];
uniform vec3 light_radiance[MAX_LIGHTS];
uniform vec3 light_attenuation[MAX_LIGHTS];
uniform vec3 light_axis[MAX_LIGHTS];
uniform vec2 light_cone[MAX_LIGHTS];
uniform vec3 eye_position;
uniform vec4 material_color;
uniform float material_ka;
uniform float material_kd;
uniform float material_ks;
uniform float material_shininess;
uniform int blinn_phong;
uniform int srgb_output;

#if defined LIGHT_COUNT
#define LIGHTS LIGHT_COUNT
#if LIGHT_COUNT > 0
const int light_kinds[LIGHT_COUNT] = int[](LIGHT_KINDS);
#define LIGHT_KIND(k) light_kinds[k]
#else
#define LIGHT_KIND(k) POINT_LIGHT   // no light to loop over
#endif
#else
#define LIGHTS light_count
#define LIGHT_KIND(k) light_kind[k]
#endif
#if defined BLINN_PHONG
#define USE_BLINN_PHONG (BLINN_PHONG == 1)
#else
#define USE_BLINN_PHONG (blinn_phong == 1)
#endif
#if defined SRGB_OUTPUT
#define USE_SRGB_OUTPUT (SRGB_OUTPUT == 1)
#else
#define USE_SRGB_OUTPUT (srgb_output == 1)
#endif

// 1 inside the inner cone, 0 outside the outer one, linear in cos(angle) between.
// twin of shading.spot_factor
float spot_factor(float cos_angle, float cos_inner, float cos_outer) {
    return clamp((cos_angle - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0);
}

// l, the unit vector towards light k, and the attenuation 1 / (c + l*d + q*d^2) at p
// (times a spot light's cone factor).
// twin of shading.light_direction
vec3 light_direction(int k, vec3 p, out float attenuation) {
    if (LIGHT_KIND(k) == DIRECTIONAL_LIGHT) {
        attenuation = 1.0;
        return normalize(-light_vector[k]);
    }
    vec3 to_light = light_vector[k] - p;
    float d = length(to_light);
    vec3 a = light_attenuation[k];
    vec3 l = to_light / d;
    attenuation = 1.0 / (a.x + a.y * d + a.z * d * d);
    if (LIGHT_KIND(k) == SPOT_LIGHT) {
        attenuation *= spot_factor(dot(-l, light_axis[k]), light_cone[k].x, light_cone[k].y);
    }
    return l;
}

#if defined SHADOWS
float light_visibility(int k, vec3 p, vec3 n, vec3 l);   // include/shadow.glsl
#endif

// I_ambient = k_a * C * I_a
// twin of shading.ambient_term
vec3 ambient_term(float ka, vec3 color, vec3 radiance) {
    return ka * color * radiance;
}

// I_diffuse = k_d * C * I_d * max(n.l, 0)
// twin of shading.diffuse_term
vec3 diffuse_term(float kd, vec3 color, vec3 radiance, float n_dot_l) {
    return kd * color * radiance * max(n_dot_l, 0.0);
}

// I_specular = k_s * I_s * max(r.v, 0)^p, r = 2(n.l)n - l (or n.h, h = normalize(l + v)); 0 if n.l <= 0
// twin of shading.specular_term
vec3 specular_term(float ks, float shininess, vec3 radiance, vec3 n, vec3 l, vec3 v, float n_dot_l) {
    if (n_dot_l <= 0.0) {
        return vec3(0.0);
    }
    float cosine = USE_BLINN_PHONG ? dot(n, normalize(l + v)) : dot(2.0 * n_dot_l * n - l, v);
    // pow(0, 0) is undefined in GLSL (llvmpipe gave 31/255); x^0 is 1 for every x, as in numpy
    float highlight = shininess == 0.0 ? 1.0 : pow(max(cosine, 0.0), shininess);
    return ks * highlight * radiance;
}

// The local illumination at world position p with unit normal n and surface colour C.
// With SHADOWS defined, each light's diffuse and specular terms are scaled by its
// shadow-map visibility; its ambient term stays.
// twin of shading.phong_lighting
vec3 phong_lighting(vec3 p, vec3 n, vec3 color) {
    vec3 v = normalize(eye_position - p);
    vec3 total = vec3(0.0);
    for (int k = 0; k < LIGHTS; ++k) {
        float attenuation;
        vec3 l = light_direction(k, p, attenuation);
        vec3 radiance = light_radiance[k] * attenuation;
        float n_dot_l = dot(n, l);
        vec3 lit = diffuse_term(material_kd, color, radiance, n_dot_l)
                 + specular_term(material_ks, material_shininess, radiance, n, l, v, n_dot_l);
#if defined SHADOWS
        lit *= light_visibility(k, p, n, l);
#endif
        total += ambient_term(material_ka, color, radiance) + lit;
    }
    return total;
}

// The sRGB transfer function on linear values in [0, 1].
// twin of shading.linear_to_srgb
vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));
}

// The colour written to the framebuffer: clamped, optionally sRGB-encoded (and alpha).
// twin of shading.output_color
vec4 output_color(vec3 lit, float alpha) {
    vec3 c = clamp(lit, 0.0, 1.0);
    return vec4(USE_SRGB_OUTPUT ? linear_to_srgb(c) : c, alpha);
}
