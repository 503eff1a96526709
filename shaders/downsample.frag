#version 330 core
// Supersampling resolve (2x2): a bilinear fetch at the corner the four source pixels under
// an output pixel share weighs each by exactly 1/4, so one fetch gives their mean.
// The model was drawn over a transparent clear, so the mean's alpha is the share of the
// pixel it covers; the rest shows the background gradient (background.frag's, computed
// here once per output pixel instead of four times: the same colour, since it is linear).
uniform sampler2D u_source;
uniform vec3 u_top;
uniform vec3 u_bottom;

in float v_height;
out vec4 frag_color;

void main() {
    vec4 drawn = texture(u_source, gl_FragCoord.xy * 2.0 / vec2(textureSize(u_source, 0)));
    vec3 background = mix(u_bottom, u_top, clamp(v_height, 0.0, 1.0));
    frag_color = vec4(drawn.rgb + (1.0 - drawn.a) * background, 1.0);
}
