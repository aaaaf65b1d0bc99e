#version 330 core
// Program "skybox": the environment drawn where nothing else is, along the ray through each
// pixel centre. Drawn first, over the whole viewport, with no depth test or depth write:
// the meshes then cover it, and where none does its depth stays the cleared one and its ids -1.
// Twin: reference.environment.skybox_colors (reference/render.py's color output).
//
// Interface:
//   attribute  location 0  vec2 ndc           a triangle covering the viewport, in NDC
//   uniform    mat4  inverse_view_projection   (projection · view)^-1, float32
//   uniform    vec2  viewport_size             the frame's width and height in pixels
//   uniform    int   srgb_output               1: encode with the sRGB curve, as lit colours are
//                                              (include/lighting.glsl's output_color; SRGB_OUTPUT)
//   the uniforms of include/environment.glsl (ENVIRONMENT >= 1)
//   location 0 vec4 frag_color

#if defined VERTEX_SHADER

layout(location = 0) in vec2 ndc;

void main() {
    gl_Position = vec4(ndc, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

uniform mat4 inverse_view_projection;
uniform vec2 viewport_size;
#include "lighting.glsl"
#include "environment.glsl"
layout(location = 0) out vec4 frag_color;

// The direction through window point xy: far-plane point minus near-plane point, unprojected.
// twin of environment.view_direction
vec3 view_direction(vec2 xy) {
    vec2 ndc = 2.0 * xy / viewport_size - 1.0;
    vec4 near = inverse_view_projection * vec4(ndc, -1.0, 1.0);
    vec4 far = inverse_view_projection * vec4(ndc, 1.0, 1.0);
    return far.xyz / far.w - near.xyz / near.w;
}

void main() {
    vec3 d = view_direction(gl_FragCoord.xy);
    float lod = 0.0;
#if ENVIRONMENT == 2
    lod = cube_lod(d, dFdx(d), dFdy(d), float(textureSize(environment_map, 0).x));
#endif
    vec4 c = textureLod(environment_map, d, ENVIRONMENT == 2 ? lod : 0.0);
    frag_color = output_color(c.rgb, c.a);   // clamped and encoded as a lit colour is
}

#endif
