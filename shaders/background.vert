#version 330 core
// One triangle that covers the screen, made from gl_VertexID: no buffers needed.
out float v_height;

void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vec2 clip = corner * 2.0 - 1.0;
    v_height = corner.y;
    gl_Position = vec4(clip, 0.0, 1.0);
}
