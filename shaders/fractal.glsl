#version 330 core
// Program "fractal": an escape-time fractal per pixel, Mandelbrot or Julia (FRACTAL_KIND 0
// or 1), in float or, with FLOAT64 defined, in double (dvec2).
// Twin: reference.fractals.render_fractal (escape_time, smooth_iteration, palette).
//
// The arithmetic is the reference's, operation for operation: each sum has two terms
// (Mesa reassociates longer ones, conventions.Profile.shader_arithmetic), z² + c is
// ((x + y)(x − y) + c_x, (2x)y + c_y).
//
// Interface:
//   attribute  location 0  vec2 position        a triangle covering the viewport
//   uniform    vec2/dvec2  center               the image centre in the complex plane
//   uniform    float/double pixel_step          distance between pixel centres
//   uniform    vec2  half_size                  (width / 2, height / 2) in pixels
//   uniform    vec2/dvec2  parameter            Julia's constant c
//   uniform    float/double escape_radius2      R²
//   uniform    int   max_iterations
//   uniform    int   smooth_coloring            1: smooth iteration count, 0: bands
//   uniform    float palette_period             iterations per turn of the palette
//   output     location 0  vec4 frag_color;  location 1  int frag_iterations

#if defined FLOAT64
#extension GL_ARB_gpu_shader_fp64 : require
#define real double
#define real2 dvec2
#else
#define real float
#define real2 vec2
#endif

#if defined VERTEX_SHADER

layout(location = 0) in vec2 position;

void main() {
    gl_Position = vec4(position, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

uniform real2 center;
uniform real pixel_step;
uniform vec2 half_size;
uniform real2 parameter;
uniform real escape_radius2;
uniform int max_iterations;
uniform int smooth_coloring;
uniform float palette_period;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_iterations;

// The iterations until |z|² > R² (max_iterations if never) and that |z|², for the pixel
// whose centre is at window position `frag`.
// twin of fractals.escape_time
int escape_time(vec2 frag, out float magnitude2) {
    real2 p = center + (real2(frag) - real2(half_size)) * pixel_step;
#if FRACTAL_KIND == 0
    real2 z = real2(0.0);
    real2 c = p;
#else
    real2 z = p;
    real2 c = parameter;
#endif
    magnitude2 = 0.0;
    for (int n = 0; n < max_iterations; ++n) {
        real m2 = z.x * z.x + z.y * z.y;
        if (m2 > escape_radius2) {
            magnitude2 = float(m2);
            return n;
        }
        z = real2((z.x + z.y) * (z.x - z.y) + c.x, (2.0 * z.x) * z.y + c.y);
    }
    return max_iterations;
}

// nu = n + 1 - log2(log2 |z|) = n + 1 - log2(log2(|z|²) / 2)
// twin of fractals.smooth_iteration
float smooth_iteration(int n, float magnitude2) {
    return float(n) + 1.0 - log2(0.5 * log2(magnitude2));
}

// 1/2 + 1/2 cos(2 pi (t + (0, 0.1, 0.2)))
// twin of fractals.palette
vec3 palette(float t) {
    vec3 phase = 6.2831855 * (vec3(t) + vec3(0.55, 0.65, 0.75));
    return 0.5 + 0.5 * cos(phase);
}

void main() {
    float magnitude2;
    int n = escape_time(gl_FragCoord.xy, magnitude2);
    vec3 rgb = vec3(0.0);
    if (n < max_iterations) {
        float value = smooth_coloring == 1 ? smooth_iteration(n, magnitude2) : float(n);
        rgb = palette(value / palette_period);
    }
    frag_color = vec4(rgb, 1.0);
    frag_iterations = n;
}

#endif
