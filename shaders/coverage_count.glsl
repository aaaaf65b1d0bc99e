#version 330 core
// Program "coverage_count": every fragment adds 1 to a float attachment (drawn with
// additive blending and no depth test), so each pixel ends up holding how many
// fragments it received. Twin: reference.render.coverage_count.
//
// Interface:
//   attribute  location 0  vec3 position
//   uniform    mat4  mvp
//   output     location 0  float frag_count    R32F attachment, blended with ONE, ONE

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
uniform mat4 mvp;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
}

#elif defined FRAGMENT_SHADER

layout(location = 0) out float frag_count;

void main() {
    frag_count = 1.0;
}

#endif
