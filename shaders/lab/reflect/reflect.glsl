#version 330 core
// Shader lab, exercise "reflect" (starter): the global model's mirror and refraction terms,
// looked up in the environment cube map (instructions: README.md beside this file). It replaces
// the program of shading mode "phong"; check it with `shaderlab lab check reflect reflect.glsl`.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 1  vec3 normal
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix; int triangle_offset
//   uniforms   of include/lighting.glsl (eye_position, phong_lighting) and include/environment.glsl
//              (environment_radiance(d, lod): the cube map along d; environment_weights(k_r, k_t, F))
//   uniform    float material_reflectivity, material_transmission, material_ior
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
// Twin: reference.environment (environment_directions, fresnel_weight) and reference.shading.shade_phong.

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
#undef GLOBAL_TERMS  // the environment's terms are yours to write: the include gives the cube map and its lookup
#include "environment.glsl"
uniform float material_reflectivity;
uniform float material_transmission;
uniform float material_ior;
uniform int triangle_offset;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// The mirror direction of the ray that arrives along -v.
// no twin: environment.reflect(-v, n) is the reference's
vec3 mirror_direction(vec3 v, vec3 n) {
    return vec3(0.0);                   // TODO 1. reflect(-v, n), written out
}

// The refracted direction (vec3(0) under total internal reflection), and k = 1 - eta^2 (1 - cos^2).
// no twin: environment.refraction_setup, then environment.refract
vec3 refracted_direction(vec3 v, vec3 normal, float ior, out float k, out float cos_i, out float eta) {
    vec3 n = normal;                    // TODO 2. from inside (n.v < 0) the normal flips...
    eta = 1.0;                          //         ... and eta, the ratio of the indices, is ior; from outside 1/ior
    cos_i = dot(n, v);
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    return -v;                          // TODO 3. Snell's law; vec3(0) under total internal reflection (k < 0)
}

// Schlick's Fresnel weight on the optically thinner side; 1 under total internal reflection.
// no twin: environment.fresnel_weight, under another name
float fresnel(float cos_i, float eta, float k, float ior) {
    return 0.0;                         // TODO 4. Schlick, the cosine on the thinner side; 1 under TIR
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(eye_position - v_world);
    float k, cos_i, eta;
    vec3 r = mirror_direction(v, n);
    vec3 t = refracted_direction(v, n, material_ior, k, cos_i, eta);
    float f = fresnel(cos_i, eta, k, material_ior);
#if defined LAB_SHOW_REFLECTED
    frag_color = vec4(r * 0.5 + 0.5, 1.0);            // given: the grader reads your r here
#elif defined LAB_SHOW_REFRACTED
    frag_color = vec4(t * 0.5 + 0.5, 1.0);            // given: ... your t here
#elif defined LAB_SHOW_FRESNEL
    frag_color = vec4(f, 0.0, 0.0, 1.0);              // given: ... and your F here
#else
    // given: the local light and the environment along r and t, weighted as the phong program weighs them
    vec3 w = environment_weights(material_reflectivity, material_transmission, f);
    vec3 lit = w.x * phong_lighting(v_world, n, material_color.rgb) + w.y * environment_radiance(r, 0.0);
    if (w.z > 0.0 && k >= 0.0) lit += w.z * environment_radiance(t, 0.0);
    frag_color = output_color(lit, material_color.a);
#endif
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
