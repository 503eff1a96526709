#version 330 core
// Supersampling resolve: each output pixel is the mean of a factor x factor block.
uniform sampler2D u_source;
uniform int u_factor;

out vec4 frag_color;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 sum = vec4(0.0);
    for (int y = 0; y < u_factor; ++y) {
        for (int x = 0; x < u_factor; ++x) {
            sum += texelFetch(u_source, base + ivec2(x, y), 0);
        }
    }
    frag_color = sum / float(u_factor * u_factor);
}
