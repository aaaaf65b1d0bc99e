#version 330 core
// Program "shadow_depth": the depth buffer of a shadow map, seen from a light. Depth only:
// the fragment stage writes nothing. Twin: reference.shadow.render_shadow_map.
//
// Interface:
//   attribute  location 0  vec3 position
//   uniform    mat4 mvp          the light's projection · view · model

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
uniform mat4 mvp;

void main() {
    gl_Position = mvp * vec4(position, 1.0);
}

#elif defined FRAGMENT_SHADER

void main() {
}

#endif
