#version 330 core
// Surfaces, and points with normals: positions are scene-local, the view is rigid
// (rotation + translation), so mat3(u_view) carries normals into eye space without an
// inverse-transpose.
uniform mat4 u_view;
uniform mat4 u_proj;
#ifdef POINTS
uniform float u_point_size;  // framebuffer pixels
#endif
#ifdef SECTION
uniform vec4 u_section;  // the section plane, scene-local: kept where dot(plane, p) >= 0
#endif

// Compiled once per kind of surface (renderer.py adds the #defines, see mesh.frag): what a
// surface lacks is left out.
in vec3 in_position;
in vec3 in_normal;   // packed as unsigned bytes: 0..1 maps to -1..1
out vec3 v_eye_pos;
out vec3 v_normal;
#ifdef VERTEX_COLOR
in vec4 in_color;
out vec4 v_color;
#endif
#ifdef TEXTURE
in vec2 in_uv;
out vec2 v_uv;
#endif

void main() {
    vec4 eye = u_view * vec4(in_position, 1.0);
    v_eye_pos = eye.xyz;
    v_normal = mat3(u_view) * (in_normal * 2.0 - 1.0);
#ifdef VERTEX_COLOR
    v_color = in_color;
#endif
#ifdef TEXTURE
    v_uv = in_uv;
#endif
    gl_Position = u_proj * eye;
#ifdef SECTION
    gl_ClipDistance[0] = dot(u_section, vec4(in_position, 1.0));
#endif
#ifdef POINTS
    gl_PointSize = u_point_size;
#endif
}
