#version 450
// Unlit meshes (scenes without lights are drawn as white wireframe, like the course).
#extension GL_GOOGLE_include_directive : require
#include "layouts.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

void main() {
    DrawData d = draws[gl_InstanceIndex];
    gl_PointSize = frame.point_size;
    gl_Position = frame.proj * (frame.view * (d.world * vec4(in_position, 1.0)));
}
