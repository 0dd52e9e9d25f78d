#version 450
// The window's text overlay (vkengine/rendering/overlay.py): screen-space quads, already
// in clip coordinates, each with atlas texel coordinates and a colour.
layout(location = 0) in vec2 in_position;
layout(location = 1) in vec2 in_texel;
layout(location = 2) in vec4 in_color;
layout(location = 0) out vec2 out_texel;
layout(location = 1) out vec4 out_color;

void main() {
    out_texel = in_texel;
    out_color = in_color;
    gl_Position = vec4(in_position, 0.0, 1.0);
}
