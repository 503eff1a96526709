#version 330 core
// Surfaces: positions are scene-local, the view is rigid (rotation + translation),
// so mat3(u_view) carries normals into eye space without an inverse-transpose.
uniform mat4 u_view;
uniform mat4 u_proj;

in vec3 in_position;
in vec3 in_normal;   // packed as unsigned bytes: 0..1 maps to -1..1
in vec4 in_color;
in vec2 in_uv;

out vec3 v_eye_pos;
out vec3 v_normal;
out vec4 v_color;
out vec2 v_uv;

void main() {
    vec4 eye = u_view * vec4(in_position, 1.0);
    v_eye_pos = eye.xyz;
    v_normal = mat3(u_view) * (in_normal * 2.0 - 1.0);
    v_color = in_color;
    v_uv = in_uv;
    gl_Position = u_proj * eye;
}
