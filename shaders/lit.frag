#version 450
#extension GL_GOOGLE_include_directive : require
#include "layouts.glsl"
#ifndef GOURAUD
#include "lighting.glsl"
#endif

layout(set = 1, binding = 0) uniform sampler2D albedo;

layout(location = 0) in vec3 in_eye;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) flat in uint in_material;
layout(location = 4) in vec4 in_colour;

layout(location = 0) out vec4 out_colour;

void main() {
#ifdef GOURAUD
    vec4 lit = in_colour;
#else
    Material m = materials[in_material];
    vec4 lit = vec4(clamp(shade(in_eye, normalize(in_normal), m), 0.0, 1.0), m.diffuse.a);
#endif
    // The texture modulates the whole lit colour, specular included (GL_MODULATE).
    out_colour = lit * texture(albedo, in_uv);
}
