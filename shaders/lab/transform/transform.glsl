#version 330 core
// Shader lab, exercise "transform" (starter): model, view and projection (instructions: README.md beside this file).
// It replaces the program of shading mode "unlit"; check it with `shaderlab lab check transform transform.glsl`.
// Twin: reference.transforms.look_at, reference.transforms.perspective, reference.pipeline.mvp_matrix.
//
// Interface (set by shaderlab; keep it as it is):
//   attribute  location 0  vec3 position                 model space
//   uniform    mat4 model                                model -> world
//   uniform    vec3 camera_eye, camera_target, camera_up  world space: where the camera is, what it looks at, which way is up
//   uniform    float camera_fov_y                        vertical field of view, in DEGREES
//   uniform    float camera_aspect                       width / height of the image
//   uniform    float camera_near, camera_far             distances from the eye to the near and far planes (> 0)
//   uniform    mat4 lab_view, lab_projection             the grader's own matrices (used only in its checks, below)
//   uniform    vec4 color; int triangle_offset
//   output     location 0  vec4 frag_color, location 1  int frag_triangle_id
//
// Conventions (OpenGL's): column vectors, p' = M * p. GLSL's mat4(a, b, c, d, ...) takes the
// matrix COLUMN by column, and m[i] is column i. Eye space is right-handed: the camera sits at
// the origin looking down -z, x to the right, y up. Clip space: after the divide by w, the view
// volume is the cube [-1, 1]^3, with z = -1 on the near plane and +1 on the far plane.

#if defined VERTEX_SHADER

layout(location = 0) in vec3 position;
uniform mat4 model;
uniform vec3 camera_eye;
uniform vec3 camera_target;
uniform vec3 camera_up;
uniform float camera_fov_y;
uniform float camera_aspect;
uniform float camera_near;
uniform float camera_far;
uniform mat4 lab_view;
uniform mat4 lab_projection;

// TODO 1. The view matrix (world -> eye). Its rotation's ROWS are the camera's right axis u,
// its up axis v and its backward axis w = normalize(eye - target); then -eye is translated:
// the last column is (-u.eye, -v.eye, -w.eye, 1).
// twin of transforms.look_at
mat4 look_at(vec3 eye, vec3 target, vec3 up) {
    mat4 view = mat4(1.0);   // TODO 1
    return view;
}

// TODO 2. The perspective projection (eye -> clip) of gluPerspective: with f = 1 / tan(fov_y / 2),
// x_clip = f / aspect * x, y_clip = f * y, z_clip = (far + near) / (near - far) * z + 2 far near / (near - far),
// w_clip = -z.
// twin of transforms.perspective
mat4 perspective(float fov_y, float aspect, float near, float far) {
    mat4 projection = mat4(1.0);   // TODO 2
    return projection;
}

void main() {
    mat4 view = look_at(camera_eye, camera_target, camera_up);
    mat4 projection = perspective(camera_fov_y, camera_aspect, camera_near, camera_far);
#if defined LAB_CHECK_LOOK_AT
    gl_Position = lab_projection * view * model * vec4(position, 1.0);       // given: the grader checks your view matrix
#elif defined LAB_CHECK_PERSPECTIVE
    gl_Position = projection * lab_view * model * vec4(position, 1.0);       // given: the grader checks your projection
#else
    gl_Position = vec4(position, 1.0);   // TODO 3. model, then view, then projection
#endif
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
