#version 330 core
uniform vec4 u_base_color;  // sRGB, 0..1
uniform bool u_use_vertex_color;
uniform bool u_round_points;

in vec4 v_color;
out vec4 frag_color;

void main() {
    if (u_round_points && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
    vec3 color = u_base_color.rgb;
    if (u_use_vertex_color) color *= v_color.rgb;
    frag_color = vec4(color, 1.0);
}
