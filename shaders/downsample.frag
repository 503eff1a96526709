#version 330 core
// Supersampling resolve (2x2): a bilinear fetch at the corner the four source pixels under
// an output pixel share weighs each by exactly 1/4, so one fetch gives their mean.
uniform sampler2D u_source;

out vec4 frag_color;

void main() {
    frag_color = texture(u_source, gl_FragCoord.xy * 2.0 / vec2(textureSize(u_source, 0)));
}
