#version 330 core
// Program "unlit": the material colour, depth and triangle ids. No lighting.
//
// Interface (a replacement file must keep it):
//   attribute  location 0  vec3 position     model-space vertex position
//   uniform    mat4  mvp                     projection · view · model (float32, column-major)
//   uniform    vec4  color                   the material colour, linear RGBA in [0, 1]
//   uniform    int   triangle_offset         scene-wide id of this draw's first triangle
//   output     location 0  vec4 frag_color       RGBA8 colour attachment
//   output     location 1  int  frag_triangle_id R32I attachment: triangle_offset + gl_PrimitiveID

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
uniform mat4 mvp;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
}

#elif defined FRAGMENT_SHADER

uniform vec4 color;
uniform int triangle_offset;
layout(location = 0) out vec4 frag_color;
layout(location = 1) out int frag_triangle_id;

void main() {
    frag_color = color;
    frag_triangle_id = triangle_offset + gl_PrimitiveID;
}

#endif
