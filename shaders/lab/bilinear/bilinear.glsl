#version 330 core
// Shader lab, exercise "bilinear" (starter): texture mapping with bilinear filtering by hand, from
// texelFetch (instructions: README.md beside this file). It replaces the program of shading
// mode "unlit"; check it with `shaderlab lab check bilinear bilinear.glsl`.
// Twin: reference.texture.sample_nearest and sample_bilinear (with weights="float").
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position, location 2  vec2 uv
//   uniform    mat4 mvp; vec4 color (the material colour); int triangle_offset
//   uniform    sampler2D color_texture       the colour texture, bound with NEAREST filtering:
//                                            texture() would not filter it for you
//   uniform    int color_texture_wrap        0 repeat, 1 mirrored repeat, 2 clamp to edge
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Conventions (OpenGL's): texture coordinate (0, 0) is the bottom-left corner of the image and
// (1, 1) its top-right; texel (i, j), counted from the bottom-left, covers [i, i+1] x [j, j+1]
// in texel units (uv * size) and has its CENTRE at (i + 0.5, j + 0.5). texelFetch(s, ivec2(i, j), 0)
// reads texel (i, j) exactly, with no filtering and no wrapping: i must be in 0..width-1.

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
uniform int color_texture_wrap;
uniform vec4 color;
uniform int triangle_offset;
in vec2 v_uv;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

// Given: texel index i (any integer) into 0..n-1 by the wrap mode.
// twin of texture.wrap_index
int wrap_index(int i, int n, int mode) {
    if (mode == 2) {
        return clamp(i, 0, n - 1);
    }
    int period = mode == 0 ? n : 2 * n;
    int m = abs(i) % period;   // GLSL's % is undefined for negative operands (llvmpipe: unsigned)
    if (i < 0 && m != 0) {
        m = period - m;
    }
    return m < n ? m : 2 * n - 1 - m;
}

// The texel whose square contains uv.
// twin of texture.sample_nearest
vec4 sample_nearest(sampler2D s, vec2 uv, int wrap) {
    ivec2 size = textureSize(s, 0);
    ivec2 ij = ivec2(0, 0);                     // TODO 1. the texel (i, j) covering uv
    return texelFetch(s, ivec2(wrap_index(ij.x, size.x, wrap), wrap_index(ij.y, size.y, wrap)), 0);
}

// The four texels around uv, weighted by how near their centres are.
// twin of texture.sample_bilinear
vec4 sample_bilinear(sampler2D s, vec2 uv, int wrap) {
    ivec2 size = textureSize(s, 0);
    vec2 xy = uv * vec2(size);         // TODO 2. where uv falls, in texel units measured between texel CENTRES
    vec2 base = vec2(0.0);             // TODO 3. the lower-left texel of the four
    vec2 f = vec2(0.0);                // TODO 4. the weights of its right and upper neighbours
    int i0 = wrap_index(int(base.x), size.x, wrap);
    int i1 = wrap_index(int(base.x) + 1, size.x, wrap);
    int j0 = wrap_index(int(base.y), size.y, wrap);
    int j1 = wrap_index(int(base.y) + 1, size.y, wrap);
    // TODO 5. blend texels (i0, j0) and (i1, j0) along x by f.x, likewise (i0, j1) and (i1, j1),
    // then the two results along y by f.y
    return texelFetch(s, ivec2(i0, j0), 0);
}

void main() {
#if defined LAB_NEAREST
    vec4 texel = sample_nearest(color_texture, v_uv, color_texture_wrap);    // given: the grader checks TODO 1 alone
#else
    vec4 texel = sample_bilinear(color_texture, v_uv, color_texture_wrap);
#endif
    frag_color = color * texel;
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
