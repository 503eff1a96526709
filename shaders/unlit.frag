#version 330 core
uniform vec4 u_base_color;  // sRGB, 0..1
uniform bool u_use_vertex_color;
uniform bool u_round_points;

in vec4 v_color;
out vec4 frag_color;

void main() {
    if (u_round_points && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
    vec3 color = u_base_color.rgb;
    float alpha = u_base_color.a;
    if (u_use_vertex_color) {
        color *= v_color.rgb;
        alpha *= v_color.a;
    }
    if (alpha < 0.5 / 255.0) discard;
    // Premultiplied: opaque as before; translucent points are blended by the renderer.
    frag_color = vec4(color * alpha, alpha);
}
