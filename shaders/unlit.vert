#version 330 core
// Points, lines and the wireframe overlay: colour only, points sized in framebuffer pixels.
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_point_size;
#ifdef SECTION
uniform vec4 u_section;  // as mesh.vert's: the model's points and lines are cut too
#endif

in vec3 in_position;
in vec4 in_color;

out vec4 v_color;

void main() {
    v_color = in_color;
    gl_Position = u_proj * (u_view * vec4(in_position, 1.0));  // as mesh.vert: same edges
    gl_PointSize = u_point_size;
#ifdef SECTION
    gl_ClipDistance[0] = dot(u_section, vec4(in_position, 1.0));
#endif
}
