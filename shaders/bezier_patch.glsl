#version 430 core
// Program "bezier_patch": bicubic Bézier patches tessellated on the GPU. Each patch (16
// control points) is tessellated at `level` in the quad domain; the evaluation shader
// computes the position, the unit normal and the (u, v) of every grid point and stores
// them, at the point's grid index, into three buffers that are then drawn as an ordinary
// mesh with the patch mesh's own triangles (gl/tessellation.py). Nothing is rasterized here.
// Twin: reference.curves.patches.tessellate (the same float32 operations, in order; every
// value is `precise`, so the compiler neither fuses nor reorders them).
//
// Interface:
//   attribute  location 0  vec3 control          the patches' control points, 16 per patch,
//                                               point (i, j) of a patch at 4·i + j (i along u)
//   uniform    int   level                       tessellation level (1..64)
//   uniform    float inverse_level               float32(1 / level), computed by the caller
//   buffer     binding 0  float positions[]      3 per vertex, vertex p·(level+1)² + j·(level+1) + i
//   buffer     binding 1  float normals[]        3 per vertex
//   buffer     binding 2  float uvs[]            2 per vertex

#if defined VERTEX_SHADER

layout(location = 0) in vec3 control;
out vec3 v_control;

void main() {
    v_control = control;
}

#elif defined TESS_CONTROL_SHADER

layout(vertices = 16) out;
uniform int level;
in vec3 v_control[];
out vec3 t_control[];

void main() {
    t_control[gl_InvocationID] = v_control[gl_InvocationID];
    if (gl_InvocationID == 0) {
        float n = float(level);
        gl_TessLevelOuter[0] = n;
        gl_TessLevelOuter[1] = n;
        gl_TessLevelOuter[2] = n;
        gl_TessLevelOuter[3] = n;
        gl_TessLevelInner[0] = n;
        gl_TessLevelInner[1] = n;
    }
}

#elif defined TESS_EVALUATION_SHADER

layout(quads, equal_spacing, ccw, point_mode) in;
uniform int level;
uniform float inverse_level;
in vec3 t_control[];
layout(std430, binding = 0) writeonly buffer Positions { float positions[]; };
layout(std430, binding = 1) writeonly buffer Normals { float normals[]; };
layout(std430, binding = 2) writeonly buffer Uvs { float uvs[]; };

const float DEGENERATE = 5.9604645e-08;   // 2^-24, as patches.DEGENERATE
const float NUDGE = 0.00390625;           // 2^-8, as patches.NUDGE

// twin of curves.patches.bernstein3
vec4 bernstein3(float t) {
    precise float s = 1.0 - t;
    precise vec4 b = vec4(s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t);
    return b;
}

// twin of curves.patches.bernstein3_derivative
vec4 bernstein3_derivative(float t) {
    precise float s = 1.0 - t;
    precise vec4 b = vec4(-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t);
    return b;
}

// sum over i of B_i(u) P_ij, for column j
// twin of curves.patches.patch_columns
vec3 patch_columns(vec4 bu, int j) {
    precise vec3 c = ((bu.x * t_control[j] + bu.y * t_control[4 + j]) + bu.z * t_control[8 + j])
                     + bu.w * t_control[12 + j];
    return c;
}

// sum over j of B_j(v) column_j
// twin of curves.patches.patch_point
vec3 patch_point(vec4 bu, vec4 bv) {
    precise vec3 p = ((bv.x * patch_columns(bu, 0) + bv.y * patch_columns(bu, 1)) + bv.z * patch_columns(bu, 2))
                     + bv.w * patch_columns(bu, 3);
    return p;
}

// twin of curves.patches.cross3
vec3 cross3(vec3 a, vec3 b) {
    precise vec3 c = vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
    return c;
}

// twin of curves.patches.dot3
float dot3(vec3 a, vec3 b) {
    precise float d = (a.x * b.x + a.y * b.y) + a.z * b.z;
    return d;
}

// S_u x S_v at (u, v)
// no twin: the reference computes cross3(*patch_derivatives(...)), the same operations
vec3 derivative_cross(float u, float v) {
    vec4 bu = bernstein3(u), bv = bernstein3(v);
    precise vec3 su = patch_point(bernstein3_derivative(u), bv);
    precise vec3 sv = patch_point(bu, bernstein3_derivative(v));
    return cross3(su, sv);
}

// twin of curves.patches.degenerate_normal
bool degenerate_normal(vec3 su, vec3 sv, vec3 n) {
    precise float su2 = dot3(su, su);
    precise float sv2 = dot3(sv, sv);
    precise float nn = dot3(n, n);
    return nn <= DEGENERATE * (su2 * sv2) || su2 <= DEGENERATE * sv2 || sv2 <= DEGENERATE * su2;
}

// twin of curves.patches.patch_normal
vec3 patch_normal(float u, float v) {
    vec4 bu = bernstein3(u), bv = bernstein3(v);
    precise vec3 su = patch_point(bernstein3_derivative(u), bv);
    precise vec3 sv = patch_point(bu, bernstein3_derivative(v));
    precise vec3 n = cross3(su, sv);
    if (degenerate_normal(su, sv, n)) {
        precise float nu = u + (0.5 - u) * NUDGE;
        precise float nv = v + (0.5 - v) * NUDGE;
        n = derivative_cross(nu, nv);
    }
    precise float nn = dot3(n, n);
    if (nn == 0.0)
        return vec3(0.0, 0.0, 1.0);
    precise vec3 unit = n / sqrt(nn);
    return unit;
}

void main() {
    // Mesa's gl_TessCoord is fixed point: recover the grid index (conventions.TESSELLATION_GRID).
    int i = int(round(gl_TessCoord.x * float(level)));
    int j = int(round(gl_TessCoord.y * float(level)));
    precise float u = float(i) * inverse_level;
    precise float v = float(j) * inverse_level;
    vec3 p = patch_point(bernstein3(u), bernstein3(v));
    vec3 n = patch_normal(u, v);
    int k = (gl_PrimitiveID * (level + 1) + j) * (level + 1) + i;
    positions[3 * k] = p.x;
    positions[3 * k + 1] = p.y;
    positions[3 * k + 2] = p.z;
    normals[3 * k] = n.x;
    normals[3 * k + 1] = n.y;
    normals[3 * k + 2] = n.z;
    uvs[2 * k] = u;
    uvs[2 * k + 1] = v;
    gl_Position = vec4(p, 1.0);
}

#elif defined FRAGMENT_SHADER

// Never runs: the pass draws with GL_RASTERIZER_DISCARD.
void main() {
}

#endif
