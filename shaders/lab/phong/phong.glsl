#version 330 core
// Shader lab, exercise "phong" (starter): the Phong lighting model (instructions: README.md beside this file).
// It replaces the program of shading mode "phong"; check it with `shaderlab lab check phong phong.glsl`.
// Twin: reference.shading.shade_phong and reference.shading.phong_lighting.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 1  vec3 normal     model space
//   uniform    mat4 mvp, mat4 model, mat3 normal_matrix               model -> clip, world; normals -> world
//   uniform    int triangle_offset                                    scene-wide id of this draw's first triangle
//   uniforms   the lights, eye_position and the material: listed in the fragment stage below
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Everything is in WORLD space. Every direction vector is a unit vector pointing AWAY from
// the surface point p: n (the outward normal), l (towards the light), v (towards the eye).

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

#define MAX_LIGHTS 16
#define POINT_LIGHT 0
#define DIRECTIONAL_LIGHT 1
#define SPOT_LIGHT 2

uniform int light_count;                       // lights in use
uniform int light_kind[MAX_LIGHTS];            // POINT_LIGHT, DIRECTIONAL_LIGHT or SPOT_LIGHT
uniform vec3 light_vector[MAX_LIGHTS];         // position (point, spot), or the direction the light travels (directional)
uniform vec3 light_radiance[MAX_LIGHTS];       // colour * intensity: I_a = I_d = I_s
uniform vec3 light_attenuation[MAX_LIGHTS];    // constant, linear, quadratic
uniform vec3 light_axis[MAX_LIGHTS];           // a spot light's unit axis
uniform vec2 light_cone[MAX_LIGHTS];           // cos(inner angle), cos(outer angle) of a spot light
uniform vec3 eye_position;                     // the camera, world space
uniform vec4 material_color;                   // C, linear RGBA
uniform float material_ka;
uniform float material_kd;
uniform float material_ks;
uniform float material_shininess;              // p
uniform int blinn_phong;                       // 1: the specular term uses the half vector
uniform int triangle_offset;

in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// Given: l, the unit vector from p towards light k, and the attenuation at p.
// twin of shading.light_direction
vec3 light_direction(int k, vec3 p, out float attenuation) {
    if (light_kind[k] == DIRECTIONAL_LIGHT) {
        attenuation = 1.0;
        return normalize(-light_vector[k]);
    }
    vec3 to_light = light_vector[k] - p;
    float d = length(to_light);
    vec3 a = light_attenuation[k];
    attenuation = 1.0 / (a.x + a.y * d + a.z * d * d);
    vec3 l = to_light / d;
    if (light_kind[k] == SPOT_LIGHT) {
        float cosine = dot(-l, light_axis[k]);
        attenuation *= clamp((cosine - light_cone[k].y) / (light_cone[k].x - light_cone[k].y), 0.0, 1.0);
    }
    return l;
}

// TODO 1. I_ambient = k_a * C * I_a
// twin of shading.ambient_term
vec3 ambient_term(float ka, vec3 color, vec3 radiance) {
    return vec3(0.0);
}

// TODO 2. I_diffuse = k_d * C * I_d * max(n.l, 0)
// twin of shading.diffuse_term
vec3 diffuse_term(float kd, vec3 color, vec3 radiance, float n_dot_l) {
    return vec3(0.0);
}

// TODO 3. I_specular = k_s * I_s * max(r.v, 0)^p with r the mirror image of l about n
// (Blinn-Phong: max(n.h, 0)^p with h the unit half vector of l and v); none when n.l <= 0.
// twin of shading.specular_term
vec3 specular_term(float ks, float shininess, vec3 radiance, vec3 n, vec3 l, vec3 v, float n_dot_l) {
    return vec3(0.0);
}

// TODO 4. The sum over the lights at world position p with unit normal n and colour C.
// twin of shading.phong_lighting
vec3 phong_lighting(vec3 p, vec3 n, vec3 color) {
    vec3 v = vec3(0.0);   // TODO 4: the unit vector from p towards the eye
    vec3 total = vec3(0.0);
    for (int k = 0; k < light_count; ++k) {
        float attenuation;
        vec3 l = light_direction(k, p, attenuation);
        vec3 radiance = light_radiance[k] * attenuation;
        float n_dot_l = 0.0;   // TODO 4: n.l
        total += ambient_term(material_ka, color, radiance)
               + diffuse_term(material_kd, color, radiance, n_dot_l)
               + specular_term(material_ks, material_shininess, radiance, n, l, v, n_dot_l);
    }
    return total;
}

void main() {
    vec3 n = v_normal;   // TODO 5. the interpolated normal is no longer unit length
    vec3 lit = phong_lighting(v_world, n, material_color.rgb);
    frag_color = vec4(clamp(lit, 0.0, 1.0), material_color.a);
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
