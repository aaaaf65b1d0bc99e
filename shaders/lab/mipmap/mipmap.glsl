#version 330 core
// Shader lab, exercise "mipmap" (starter): the level of detail from derivatives, and trilinear blending
// (instructions: README.md beside this file). It replaces the program of shading mode "unlit";
// check it with `shaderlab lab check mipmap mipmap.glsl`.
// Twin: reference.texture.level_of_detail and reference.texture.filter_trilinear.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 2  vec2 uv
//   uniform    mat4 mvp; vec4 color (the material colour); int triangle_offset
//   uniform    float lab_lod                the grader's lambda (used only in its check, below)
//   uniform    sampler2D color_texture      the colour texture with its whole mip chain: level 0 is
//                                           W x H texels, level k is max(W >> k, 1) x max(H >> k, 1),
//                                           each the 2x2 box average of the one above
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Conventions: dFdx(q) and dFdy(q) are how much q changes from one pixel to the next, to the
// right and upwards (GL computes them per 2x2 block of pixels). textureLod(s, uv, k) with a
// whole number k samples level k alone, with bilinear filtering.

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
layout(location = 2) in vec2 uv;
uniform mat4 mvp;
out vec2 v_uv;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
    v_uv = uv;
}

#elif defined FRAGMENT_SHADER

uniform sampler2D color_texture;
uniform float lab_lod;   // the grader's own lambda, for its check of filter_trilinear alone
uniform vec4 color;
uniform int triangle_offset;
in vec2 v_uv;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// lambda = log2(rho): rho is the longer side of the pixel's footprint on the texture, in texels
// of level 0.
// twin of texture.level_of_detail
float level_of_detail(vec2 uv) {
    vec2 size = vec2(1.0);                              // TODO 1. level 0's size, in texels
    vec2 dx = vec2(0.0);                                // TODO 2. the footprint's sides, in texels
    vec2 dy = vec2(0.0);
    float rho2 = 1.0;                                   // TODO 3. the longer side, squared
    return 0.0;                                         // TODO 4. log2(rho), from rho squared
}

// The two levels around lambda, blended by its fractional part.
// twin of texture.filter_trilinear
vec4 filter_trilinear(vec2 uv, float lod) {
    ivec2 size = textureSize(color_texture, 0);
    float last = floor(log2(float(max(size.x, size.y))));   // the index of the 1x1 level
    float l = lod;                                         // TODO 5. no level below 0 or past the last
    float lower = 0.0;                                     // TODO 6. the finer level, and the coarser one
    float upper = 0.0;
    vec4 a = textureLod(color_texture, uv, lower);
    vec4 b = textureLod(color_texture, uv, upper);
    return a;                                              // TODO 7. blend by the fraction of the way to upper
}

void main() {
    float lod = level_of_detail(v_uv);
#if defined LAB_SHOW_LOD
    frag_color = vec4(vec3((clamp(lod, -4.0, 12.0) + 4.0) / 16.0), 1.0);   // given: the grader reads your lambda
#elif defined LAB_CHECK_FILTER
    frag_color = color * filter_trilinear(v_uv, lab_lod);          // given: the grader checks your filter alone
#else
    frag_color = color * filter_trilinear(v_uv, lod);
#endif
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
