#version 330 core
// Text and its panel: one rectangle in framebuffer pixels, made from gl_VertexID (a strip
// of four vertices), so it needs no buffers.
uniform vec4 u_rect;      // x, y of its bottom-left corner, width, height: pixels
uniform vec2 u_viewport;  // the framebuffer's size in pixels (the viewport covers it)

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    vec2 pixel = u_rect.xy + corner * u_rect.zw;
    gl_Position = vec4(pixel / u_viewport * 2.0 - 1.0, 0.0, 1.0);
}
