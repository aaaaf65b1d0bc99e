// The fragment outputs of every shading program, each under its define (registry.OUTPUTS:
// the location is the draw buffer of its attachment; one not asked for is not declared,
// so nothing is computed or written for it). One place for the interface: a new output is
// declared here, and written by each program under the same define.
#if defined OUTPUT_COLOR
layout(location = 0) out vec4 frag_color;
#endif
#if defined OUTPUT_TRIANGLE_ID
layout(location = 1) out int frag_triangle_id;
#endif
#if defined OUTPUT_POSITION
layout(location = 2) out vec4 frag_position;
#endif
#if defined OUTPUT_NORMAL
layout(location = 3) out vec4 frag_normal;
#endif
#if defined OUTPUT_UV
layout(location = 4) out vec2 frag_uv;
#endif
#if defined OUTPUT_BARYCENTRICS
layout(location = 5) out vec4 frag_barycentrics;
#endif
#if defined OUTPUT_MESH_ID
uniform int mesh_id;
layout(location = 6) out int frag_mesh_id;
#endif
