#version 450
// One atlas texel per screen pixel block (quads are pixel-aligned at an integer scale),
// fetched without filtering so the 5x7 glyphs stay crisp; alpha = ink coverage.
layout(set = 0, binding = 0) uniform sampler2D atlas;
layout(location = 0) in vec2 in_texel;
layout(location = 1) in vec4 in_color;
layout(location = 0) out vec4 out_color;

void main() {
    float ink = texelFetch(atlas, ivec2(floor(in_texel)), 0).a;
    out_color = vec4(in_color.rgb, in_color.a * ink);
}
