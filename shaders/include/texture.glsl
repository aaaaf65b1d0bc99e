// Texture sampling. Twin of reference/texture.py (each function names its twin). Hardware
// samplers do nearest, bilinear, nearest-mipmap and trilinear filtering with the state
// gl/resources.py sets (registry.TEXTURE_FILTERS); bicubic (Catmull-Rom) is done here with
// texelFetch, since GL has none; so are bilinear and trilinear on drivers whose sampler
// fetches wrong texels (softpipe: gl/probes.py), trilinear at the sampler's own level of detail.
//
// Defines (chosen per material by gl/passes.py, so that untextured draws pay nothing):
//   COLOR_TEXTURE, NORMAL_MAP   1: the sampler's own filter, 2: bicubic here (level 0),
//                               3: trilinear here (needs GL_ARB_texture_query_lod),
//                               4: bilinear here (level 0)
//   HIT_TEXTURE                 the ray tracer's filter (raytrace.glsl), whose 2 (bilinear)
//                               needs sample_bilinear; sample_nearest and sample_bicubic are
//                               always compiled in (unused, the compiler drops them)
// Uniforms, for NAME in color (unit 0), normal (unit 1), when the define is set:
//   sampler2D NAME_texture
//   int       NAME_texture_wrap     0 repeat, 1 mirror, 2 clamp (for the bicubic taps)

#if defined COLOR_TEXTURE
uniform sampler2D color_texture;
uniform int color_texture_wrap;
#endif
#if defined NORMAL_MAP
uniform sampler2D normal_texture;
uniform int normal_texture_wrap;
#endif

// Texel index i into 0..n-1: repeat, mirrored repeat, or clamp to edge (WrapMode.code).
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

// Keys' cubic convolution weights (a = -1/2, Catmull-Rom) for taps at 1+t, t, 1-t, 2-t.
// twin of texture.cubic_weights
vec4 cubic_weights(float t) {
    const float a = -0.5;
    vec4 x = vec4(1.0 + t, t, 1.0 - t, 2.0 - t);
    vec4 near = (a + 2.0) * x * x * x - (a + 3.0) * x * x + 1.0;
    vec4 far = a * x * x * x - 5.0 * a * x * x + 8.0 * a * x - 4.0 * a;
    return vec4(far.x, near.y, near.z, far.w);
}

// Catmull-Rom on the 4x4 texels around (u*W - 1/2, v*H - 1/2) of level 0.
// twin of texture.sample_bicubic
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

// The texel whose square contains (u*W, v*H) on one level: i = floor(u*W), j = floor(v*H).
// twin of texture.sample_nearest
vec4 sample_nearest(sampler2D s, vec2 uv, int level, int wrap) {
    ivec2 size = textureSize(s, level);
    ivec2 ij = ivec2(floor(uv * vec2(size)));
    return texelFetch(s, ivec2(wrap_index(ij.x, size.x, wrap), wrap_index(ij.y, size.y, wrap)), level);
}

#if COLOR_TEXTURE >= 3 || NORMAL_MAP >= 3 || HIT_TEXTURE == 2
// The four texels around (u*W - 1/2, v*H - 1/2) of one level, two lerps along s, one along t.
// twin of texture.sample_bilinear
vec4 sample_bilinear(sampler2D s, vec2 uv, int level, int wrap) {
    ivec2 size = textureSize(s, level);
    vec2 xy = uv * vec2(size) - 0.5;
    vec2 base = floor(xy);
    vec2 w = xy - base;
    int i0 = wrap_index(int(base.x), size.x, wrap), i1 = wrap_index(int(base.x) + 1, size.x, wrap);
    int j0 = wrap_index(int(base.y), size.y, wrap), j1 = wrap_index(int(base.y) + 1, size.y, wrap);
    vec4 bottom = mix(texelFetch(s, ivec2(i0, j0), level), texelFetch(s, ivec2(i1, j0), level), w.x);
    vec4 top = mix(texelFetch(s, ivec2(i0, j1), level), texelFetch(s, ivec2(i1, j1), level), w.x);
    return mix(bottom, top, w.y);
}
#endif

#if COLOR_TEXTURE == 3 || NORMAL_MAP == 3

// GL_LINEAR_MIPMAP_LINEAR with the sampler's own clamped level of detail (textureQueryLOD):
// level 0 when it is <= 0, else levels floor(lod) and the next (the last one alone at the
// end of the chain), blended by fract(lod).
// twin of texture.filter_trilinear
vec4 filter_trilinear(sampler2D s, vec2 uv, int wrap) {
    float lod = textureQueryLOD(s, uv).x;
    ivec2 size = textureSize(s, 0);
    int last = 0;                       // the chain goes down to 1x1 (texture.mip_chain)
    while ((max(size.x, size.y) >> last) > 1) {
        ++last;
    }
    if (lod <= 0.0) {
        return sample_bilinear(s, uv, 0, wrap);
    }
    int level = int(lod);
    if (level >= last) {
        return sample_bilinear(s, uv, last, wrap);
    }
    return mix(sample_bilinear(s, uv, level, wrap), sample_bilinear(s, uv, level + 1, wrap), fract(lod));
}
#endif

// The material's colour texel at uv (white without a colour texture).
// no twin: the reference samples every pixel's texel at once (render.sample_textures)
vec4 sample_color_texture(vec2 uv) {
#if !defined COLOR_TEXTURE
    return vec4(1.0);
#elif COLOR_TEXTURE == 2
    return sample_bicubic(color_texture, uv, color_texture_wrap);
#elif COLOR_TEXTURE == 3
    return filter_trilinear(color_texture, uv, color_texture_wrap);
#elif COLOR_TEXTURE == 4
    return sample_bilinear(color_texture, uv, 0, color_texture_wrap);
#else
    return texture(color_texture, uv);
#endif
}

#if defined NORMAL_MAP
// The material's normal-map texel at uv.
// no twin: the reference samples every pixel's texel at once (render.sample_textures)
vec4 sample_normal_texture(vec2 uv) {
#if NORMAL_MAP == 2
    return sample_bicubic(normal_texture, uv, normal_texture_wrap);
#elif NORMAL_MAP == 3
    return filter_trilinear(normal_texture, uv, normal_texture_wrap);
#elif NORMAL_MAP == 4
    return sample_bilinear(normal_texture, uv, 0, normal_texture_wrap);
#else
    return texture(normal_texture, uv);
#endif
}
#endif
