#version 450
// Axes, Catmull-Rom paths and normals: world-space line vertices with a colour each.
#extension GL_GOOGLE_include_directive : require
#include "layouts.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_color;
layout(location = 0) out vec3 out_color;

void main() {
    out_color = in_color;
    gl_Position = frame.proj * (frame.view * vec4(in_position, 1.0));
}
