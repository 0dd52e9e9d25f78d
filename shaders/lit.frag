#version 450
#extension GL_GOOGLE_include_directive : require
#include "layouts.glsl"
#include "lighting.glsl"

layout(set = 1, binding = 0) uniform sampler2D albedo;
// False for untextured materials: sampling costs lavapipe more than the lighting does.
layout(constant_id = 3) const bool TEXTURED = true;

layout(location = 0) in vec3 in_eye;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_color;
layout(location = 4) flat in vec4 in_base;
layout(location = 5) flat in vec3 in_diffuse;
layout(location = 6) flat in vec4 in_specular;
layout(location = 7) flat in vec3 in_ambient;

layout(location = 0) out vec4 out_color;

void main() {
#ifdef GOURAUD
    vec4 lit = in_color;
#else
    vec3 rgb = shade(in_eye, normalize(in_normal), in_base.rgb, in_ambient, in_diffuse,
                     in_specular.rgb, in_specular.a);
    vec4 lit = vec4(clamp(rgb, 0.0, 1.0), in_base.a);
#endif
    // The texture modulates the whole lit colour, specular included (GL_MODULATE).
    out_color = TEXTURED ? lit * texture(albedo, in_uv) : lit;
}
