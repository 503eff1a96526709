#version 330 core
// A premultiplied RGBA image laid pixel for pixel on the framebuffer (texelFetch: no
// filtering, so glyphs stay as crisp as Pillow drew them), faded by u_alpha. The renderer
// blends it with (ONE, ONE_MINUS_SRC_ALPHA), which also keeps the supersampled frame's
// alpha right for its resolve pass.
uniform sampler2D u_image;
uniform vec2 u_origin;  // the image's bottom-left corner, framebuffer pixels
uniform float u_alpha;

out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(floor(gl_FragCoord.xy - u_origin));
    texel = clamp(texel, ivec2(0), textureSize(u_image, 0) - 1);
    frag_color = texelFetch(u_image, texel, 0) * u_alpha;
}
