#version 450
// Per frame, on the GPU: every instance's world matrix at the frame's time and frustum
// culling (vkengine/rendering/culling.py has the CPU side and the reasons).
//
// One invocation per instance; instances are stored in batch order and written to the same
// position of draws[], so each batch stays one instanced draw whose size is known when the
// command buffer is recorded. A culled instance gets a world matrix that sends its every
// vertex to one point behind the eye, which the clipper drops before any rasterisation.
//
// Matrices are column-vector convention; the buffers hold numpy's row-major arrays.

#extension GL_GOOGLE_include_directive : require
#define LAYOUTS_STRUCTS_ONLY
#include "layouts.glsl"

layout(local_size_x = 64) in;

const uint NONE = 0xffffffffu;
const uint ROTATE = 1u;
const uint CURVE = 2u;
const uint ALIGN = 4u;
const uint SPIN = 8u;
const float TWO_PI = 6.28318530717958647692;

layout(std430, row_major, set = 0, binding = 0) readonly buffer Instances {
    CullInstance instances[];
};
layout(std430, row_major, set = 0, binding = 1) readonly buffer Nodes { CullNode nodes[]; };
// Per segment a, b, c, d (3 floats each) of ((a u + b) u + c) u + d.
layout(std430, set = 0, binding = 2) readonly buffer Coefficients { float coef[]; };
layout(std430, set = 0, binding = 3) readonly buffer FrameInput {
    CullHeader header;
    float phases[];          // per timed rotate: turns in [0, 1); per curve: gt in [0, 1)
} frame_in;
layout(std430, row_major, set = 0, binding = 4) writeonly buffer Draws { DrawData draws[]; };
// Per batch, zeroed by the CPU before the frame: its visible instances, and the farthest
// point of its instances' bounding spheres from the eye (as float bits: non-negative
// floats order like their bits), for the statistics and the next frames' batch order.
// Far's second half: per batch the largest scale / depth of the nearest point of a visible
// instance's bounding sphere, for the level of detail (rendering/lod.py).
layout(std430, set = 0, binding = 5) buffer Visible { uint visible_count[]; };
layout(std430, set = 0, binding = 6) buffer Far { uint far_bits[]; };

mat3 rotation(vec3 a, float turns) {
    float angle = turns * TWO_PI;
    float c = cos(angle);
    float s = sin(angle);
    float k = 1.0 - c;
    // Columns of Rodrigues' matrix (scene.py _rotation_rows gives its rows).
    return mat3(a.x * a.x * k + c, a.x * a.y * k + a.z * s, a.x * a.z * k - a.y * s,
                a.x * a.y * k - a.z * s, a.y * a.y * k + c, a.y * a.z * k + a.x * s,
                a.x * a.z * k + a.y * s, a.y * a.z * k - a.x * s, a.z * a.z * k + c);
}

// The align frame of curves.align_rows: columns X (the tangent), Y, Z.
mat3 align_frame(vec3 d) {
    float len = length(d);
    vec3 x = len < 1e-12 ? vec3(1.0, 0.0, 0.0) : d / len;
    float zl = sqrt(x.x * x.x + x.z * x.z);
    vec3 z = zl < 1e-6 ? normalize(vec3(0.0, x.z, -x.y)) : vec3(-x.z, 0.0, x.x) / zl;
    return mat3(x, cross(z, x), z);
}

// pre @ A(t) of one animated node.
mat4 node_matrix(CullNode nd) {
    mat4 a = mat4(1.0);
    if ((nd.flags & ROTATE) != 0u) {
        a = mat4(rotation(nd.axis.xyz, frame_in.phases[uint(nd.axis.w)]));
    } else {
        float x = frame_in.phases[nd.curve] * float(nd.seg_count);
        uint seg = min(uint(x), nd.seg_count - 1u);
        float u = x - float(seg);
        uint o = (nd.seg_offset + seg) * 12u;
        vec3 ca = vec3(coef[o], coef[o + 1u], coef[o + 2u]);
        vec3 cb = vec3(coef[o + 3u], coef[o + 4u], coef[o + 5u]);
        vec3 cc = vec3(coef[o + 6u], coef[o + 7u], coef[o + 8u]);
        vec3 cd = vec3(coef[o + 9u], coef[o + 10u], coef[o + 11u]);
        mat3 r = mat3(1.0);
        if ((nd.flags & ALIGN) != 0u) {
            r = align_frame((3.0 * ca * u + 2.0 * cb) * u + cc);
        }
        if ((nd.flags & SPIN) != 0u) {
            r = r * rotation(nd.spin.xyz, frame_in.phases[uint(nd.spin.w)]);
        }
        a = mat4(r);
        a[3] = vec4(((ca * u + cb) * u + cc) * u + cd, 1.0);
    }
    return nd.pre * a;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= frame_in.header.instance_count) {
        return;
    }
    CullInstance inst = instances[i];
    mat4 world = inst.rel;
    uint k = inst.node;
    while (k != NONE) {
        CullNode nd = nodes[k];
        world = node_matrix(nd) * world;
        k = nd.parent;
    }
    vec3 centre = (world * vec4(inst.bound.xyz, 1.0)).xyz;
    vec3 sq = vec3(dot(world[0].xyz, world[0].xyz), dot(world[1].xyz, world[1].xyz),
                   dot(world[2].xyz, world[2].xyz));
    float scale = sqrt(max(max(sq.x, sq.y), sq.z));   // the largest axis length
    float radius = scale * inst.bound.w;
    vec4 first = frame_in.header.planes[0];
    float nearest = dot(first.xyz, centre) + first.w;
    for (int p = 1; p < 6; ++p) {
        vec4 plane = frame_in.header.planes[p];
        nearest = min(nearest, dot(plane.xyz, centre) + plane.w);
    }
    float far = distance(centre, frame_in.header.eye.xyz) + radius;
    atomicMax(far_bits[inst.batch], floatBitsToUint(max(far, 0.0)));
    if (nearest >= -radius) {
        atomicAdd(visible_count[inst.batch], 1u);
        // hidden = eye + the unit vector behind it: depth is along the view direction.
        vec3 back = frame_in.header.hidden.xyz - frame_in.header.eye.xyz;
        float depth = dot(frame_in.header.eye.xyz - centre, back) - radius;
        float size = depth > 1e-6 ? scale / depth : 3.0e38;
        atomicMax(far_bits[uint(far_bits.length()) / 2u + inst.batch], floatBitsToUint(size));
    } else {
        world = mat4(vec4(0.0), vec4(0.0), vec4(0.0), vec4(frame_in.header.hidden.xyz, 1.0));
    }
    draws[i].world = world;
    draws[i].material = inst.material;
}
