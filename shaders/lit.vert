#version 450
// Lit meshes. Built twice: with GOURAUD the lighting is evaluated here per vertex (the
// fixed-function look of the course screenshots), otherwise per fragment (lit.frag), which
// gets the material as flat inputs so that it reads no buffer per fragment.
#extension GL_GOOGLE_include_directive : require
#include "layouts.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 out_eye;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec4 out_color;          // Gouraud: the lit colour
layout(location = 4) flat out vec4 out_base;       // Phong: unlit part, alpha
layout(location = 5) flat out vec3 out_diffuse;
layout(location = 6) flat out vec4 out_specular;   // rgb, shininess
layout(location = 7) flat out vec3 out_ambient;    // Phong: for the spot lights' ambient

// The inverse-transpose of m up to a positive factor: its cofactor matrix, with the sign
// of det(m) so that mirrored models keep outward normals. The renormalisation after it
// removes the factor (and makes scales leave brightness alone, as the course requires).
mat3 normal_matrix(mat3 m) {
    mat3 c = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    return dot(m[0], c[0]) < 0.0 ? -c : c;
}

void main() {
    DrawData d = draws[gl_InstanceIndex];
    vec4 eye = frame.view * (d.world * vec4(in_position, 1.0));
    vec3 n = normalize(mat3(frame.view) * (normal_matrix(mat3(d.world)) * in_normal));
    Material m = materials[d.material];
    out_eye = eye.xyz;
    out_normal = n;
    // Texture t = 0 is the image's bottom row, as the course's OpenGL engine loads it.
    out_uv = vec2(in_uv.x, 1.0 - in_uv.y);
    vec3 base = unlit_part(m);   // a loop over the lights: once, for both uses
#ifdef GOURAUD
    out_color = vec4(clamp(shade(eye.xyz, n, base, m.ambient.rgb, m.diffuse.rgb,
                                  m.specular.rgb, m.shininess), 0.0, 1.0), m.diffuse.a);
#else
    out_color = vec4(1.0);
#endif
    out_base = vec4(base, m.diffuse.a);
    out_diffuse = m.diffuse.rgb;
    out_specular = vec4(m.specular.rgb, m.shininess);
    out_ambient = m.ambient.rgb;
    gl_PointSize = frame.point_size;
    gl_Position = frame.proj * eye;
}
