// Texture sampling. Twin of reference/texture.py. Hardware samplers do nearest, bilinear,
// nearest-mipmap and trilinear filtering with the state gl/resources.py sets; bicubic
// (Catmull-Rom) is done here with texelFetch, since GL has none.
//
// Uniforms (set by gl/passes.py), for NAME in color, normal:
//   sampler2D NAME_texture          unit 0 (color) and 1 (normal)
//   int       has_NAME_texture      1 when the material has one
//   int       NAME_texture_bicubic  1: filter in the shader (level 0)
//   int       NAME_texture_wrap     0 repeat, 1 mirror, 2 clamp (for the bicubic taps)

uniform sampler2D color_texture;
uniform int has_color_texture;
uniform int color_texture_bicubic;
uniform int color_texture_wrap;
uniform sampler2D normal_texture;
uniform int has_normal_texture;
uniform int normal_texture_bicubic;
uniform int normal_texture_wrap;

// Texel index i into 0..n-1: repeat, mirrored repeat, or clamp to edge.
int wrap_index(int i, int n, int mode) {
    if (mode == 0) {
        return ((i % n) + n) % n;
    }
    if (mode == 1) {
        int m = ((i % (2 * n)) + 2 * n) % (2 * n);
        return m < n ? m : 2 * n - 1 - m;
    }
    return clamp(i, 0, n - 1);
}

// Keys' cubic convolution weights (a = -1/2, Catmull-Rom) for taps at 1+t, t, 1-t, 2-t.
vec4 cubic_weights(float t) {
    const float a = -0.5;
    vec4 x = vec4(1.0 + t, t, 1.0 - t, 2.0 - t);
    vec4 near = (a + 2.0) * x * x * x - (a + 3.0) * x * x + 1.0;
    vec4 far = a * x * x * x - 5.0 * a * x * x + 8.0 * a * x - 4.0 * a;
    return vec4(far.x, near.y, near.z, far.w);
}

// Catmull-Rom on the 4x4 texels around (u*W - 1/2, v*H - 1/2) of level 0.
vec4 sample_bicubic(sampler2D s, vec2 uv, int wrap) {
    ivec2 size = textureSize(s, 0);
    vec2 xy = uv * vec2(size) - 0.5;
    vec2 base = floor(xy);
    vec4 wx = cubic_weights(xy.x - base.x);
    vec4 wy = cubic_weights(xy.y - base.y);
    vec4 result = vec4(0.0);
    for (int m = 0; m < 4; ++m) {
        vec4 row = vec4(0.0);
        int j = wrap_index(int(base.y) + m - 1, size.y, wrap);
        for (int k = 0; k < 4; ++k) {
            int i = wrap_index(int(base.x) + k - 1, size.x, wrap);
            row += wx[k] * texelFetch(s, ivec2(i, j), 0);
        }
        result += wy[m] * row;
    }
    return result;
}

vec4 sample_color_texture(vec2 uv) {
    if (has_color_texture == 0) {
        return vec4(1.0);
    }
    return color_texture_bicubic == 1 ? sample_bicubic(color_texture, uv, color_texture_wrap)
                                      : texture(color_texture, uv);
}

vec4 sample_normal_texture(vec2 uv) {
    return normal_texture_bicubic == 1 ? sample_bicubic(normal_texture, uv, normal_texture_wrap)
                                       : texture(normal_texture, uv);
}
