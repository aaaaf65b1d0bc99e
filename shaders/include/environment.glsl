// Environment mapping: the global model's mirror and refraction terms, looked up in a cube
// map. Twin of reference/environment.py (each function names its twin). The sampler picks
// the face and filters (seamless: GL_TEXTURE_CUBE_MAP_SEAMLESS, gl/resources.py); the
// level of detail is computed here as the reference computes it (cube_lod) and handed to
// textureLod, since the specification leaves a cube map's to the implementation.
//
// Defines (gl/passes.environment_defines):
//   ENVIRONMENT      0: no cube map, the terms see environment_background;
//                    1: the cube map, level 0 (nearest, bilinear); 2: mipmapped, at cube_lod
// Uniforms (when ENVIRONMENT is defined):
//   samplerCube environment_map              (ENVIRONMENT >= 1), texture unit 3
//   vec3        environment_background        the background's RGB (ENVIRONMENT == 0)
//   float       material_reflectivity, material_transmission, material_ior   (Material)

#if defined ENVIRONMENT
#if ENVIRONMENT >= 1
uniform samplerCube environment_map;
#else
uniform vec3 environment_background;
#endif

// The face of d's major axis: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z (x before y before z at ties).
// twin of environment.cube_face
int cube_face(vec3 d) {
    vec3 a = abs(d);
    int axis = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    return 2 * axis + (d[axis] < 0.0 ? 1 : 0);
}

// (sc, tc, ma) of v on face `face`: the specification's major-axis table (registry.CUBE_FACES).
// no twin: the reference indexes the table's arrays (environment.cube_lod's face_parts)
vec3 face_parts(vec3 v, int face) {
    if (face == 0) return vec3(-v.z, -v.y, v.x);
    if (face == 1) return vec3(v.z, -v.y, -v.x);
    if (face == 2) return vec3(v.x, v.z, v.y);
    if (face == 3) return vec3(v.x, -v.z, -v.y);
    if (face == 4) return vec3(v.x, -v.y, v.z);
    return vec3(-v.x, -v.y, -v.z);
}

// lambda = log2 rho, rho = S max(|(ds, dt)/dx|, |(ds, dt)/dy|) on d's face,
// ds = (dsc |ma| - sc d|ma|) / (2 ma^2).
// twin of environment.cube_lod
float cube_lod(vec3 d, vec3 ddx, vec3 ddy, float size) {
    int face = cube_face(d);
    vec3 p = face_parts(d, face);
    vec3 px = face_parts(ddx, face), py = face_parts(ddy, face);
    vec2 dx = (px.xy * p.z - p.xy * px.z) / (2.0 * p.z * p.z);
    vec2 dy = (py.xy * p.z - p.xy * py.z) / (2.0 * p.z * p.z);
    return 0.5 * log2(max(dot(dx, dx), dot(dy, dy))) + log2(size);
}

// F0 + (1 - F0)(1 - cos)^5, F0 = ((ior - 1)/(ior + 1))^2.
// twin of environment.schlick_fresnel
float schlick_fresnel(float cos_theta, float ior) {
    float f0 = (ior - 1.0) / (ior + 1.0);
    f0 *= f0;
    return f0 + (1.0 - f0) * pow(1.0 - clamp(cos_theta, 0.0, 1.0), 5.0);
}

// The normal facing the eye, eta and k = 1 - eta^2 (1 - cos^2): from inside (n.v < 0) n flips, eta = ior.
// twin of environment.refraction_setup
void refraction_setup(vec3 normal, vec3 v, float ior, out vec3 n, out float eta, out float k) {
    bool inside = dot(normal, v) < 0.0;
    n = inside ? -normal : normal;
    eta = inside ? ior : 1.0 / ior;
    float cos_i = dot(n, v);
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
}

// 1 under total internal reflection, else Schlick's on the thinner side (cos_i entering, sqrt(k) leaving).
// twin of environment.fresnel_weight
float fresnel_weight(float cos_i, float eta, float k, float ior) {
    float cos_thin = eta <= 1.0 ? cos_i : sqrt(max(k, 0.0));
    return k < 0.0 ? 1.0 : schlick_fresnel(cos_thin, ior);
}

// (w_local, w_reflected, w_transmitted) = (1 - k_r - k_t, k_r + k_t F, k_t (1 - F)).
// twin of environment.environment_weights
vec3 environment_weights(float reflectivity, float transmission, float fresnel) {
    return vec3(1.0 - reflectivity - transmission, reflectivity + transmission * fresnel, transmission * (1.0 - fresnel));
}

// The environment along d at level of detail lod (ignored unless mipmapped), or the background.
// twin of environment.environment_radiance
vec3 environment_radiance(vec3 d, float lod) {
#if ENVIRONMENT == 2
    return textureLod(environment_map, d, lod).rgb;
#elif ENVIRONMENT == 1
    return textureLod(environment_map, d, 0.0).rgb;
#else
    return environment_background;
#endif
}

#if defined FRAGMENT_SHADER && defined GLOBAL_TERMS
uniform float material_reflectivity;
uniform float material_transmission;
uniform float material_ior;

// w_local * local + the reflected and transmitted terms (Material), at the point `world`
// with unit normal n. Call it in uniform control flow: it takes derivatives.
// no twin: the reference computes the terms of every pixel at once (render.environment_terms)
vec3 with_environment(vec3 world, vec3 n, vec3 local) {
    vec3 v = normalize(eye_position - world);
    vec3 facing;
    float eta, k;
    refraction_setup(n, v, material_ior, facing, eta, k);
    vec3 r = reflect(-v, n);
    vec3 t = refract(-v, facing, eta);
    float lod_r = 0.0, lod_t = 0.0;
#if ENVIRONMENT == 2
    float size = float(textureSize(environment_map, 0).x);
    lod_r = cube_lod(r, dFdx(r), dFdy(r), size);
    lod_t = cube_lod(t, dFdx(t), dFdy(t), size);
#endif
    vec3 w = environment_weights(material_reflectivity, material_transmission,
                                 fresnel_weight(dot(facing, v), eta, k, material_ior));
    vec3 transmitted = (w.z > 0.0 && k >= 0.0) ? w.z * environment_radiance(t, lod_t) : vec3(0.0);
    return w.x * local + w.y * environment_radiance(r, lod_r) + transmitted;
}
#endif
#endif
