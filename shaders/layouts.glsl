// GPU data layouts shared by every shader. Each struct has a numpy twin in
// vkengine/rendering/layouts.py (GLSL_TWINS); tests/rendering/test_layouts.py checks every field's
// offset and size against it, and the constant ids against layouts.SpecConstant.
// A shader that declares its own bindings (cull.comp) defines LAYOUTS_STRUCTS_ONLY first.

struct DrawData {            // one per model instance, 80 bytes
    mat4 world;              // model -> world (normals: see normal_matrix in lit.vert)
    uint material;           // index into materials[]
    uint pad0, pad1, pad2;
};

struct Material {            // 80 bytes
    vec4 diffuse;            // rgb 0..1, a = alpha
    vec4 ambient;
    vec4 specular;
    vec4 emissive;
    float shininess;         // 0..128
    float pad0, pad1, pad2;
};

struct Light {               // 96 bytes, eye space; sorted directional, point, spot
    vec4 position;           // directional: unit xyz towards the light; else the position
    vec4 direction;          // spot: unit direction, w = cos(cutoff); directional: xyz
                             // the half vector with (0, 0, 1); unused otherwise
    vec4 diffuse;            // rgb 0..1 (default white); a unused
    vec4 specular;           // rgb 0..1 (default white)
    vec4 ambient;            // rgb 0..1 (default black)
    vec4 attenuation;        // GL_CONSTANT/LINEAR/QUADRATIC_ATTENUATION (1, 0, 0),
                             // w = GL_SPOT_EXPONENT (0); read only when ATTENUATED
};

struct FrameData {           // 160 bytes, std140; the light counts are constants
    mat4 view;
    mat4 proj;
    vec4 global_ambient;
    float point_size;
    uint pad0, pad1, pad2;
};

// The compute pass (cull.comp; vkengine/rendering/culling.py has the reasons).
struct CullInstance {        // 96 bytes
    mat4 rel;                // after the node (the world matrix itself when static)
    vec4 bound;              // model-space bounding sphere: centre, radius
    uint node;               // animated node above it, NONE when static
    uint material;
    uint batch;
    uint pad;
};

struct CullNode {            // 128 bytes
    mat4 pre;                // constant ops between the parent node and this op
    vec4 axis;               // timed rotate: unit axis, w = index into phases[]
    vec4 spin;               // timed rotate fused after a curve: unit axis, w = phase
    uint parent;             // NONE at the top
    uint flags;              // ROTATE, CURVE, ALIGN, SPIN
    uint curve;              // phase index of the curve's parameter
    uint seg_offset;         // first segment of the curve in coef[]
    uint seg_count;
    uint pad0, pad1, pad2;
};

struct CullHeader {          // 144 bytes, before the frame's phases
    vec4 planes[6];          // world-space frustum planes, inside: dot(xyz, p) + w >= 0
    vec4 eye;                // world-space eye position
    vec4 hidden;             // a point behind the eye, where culled instances go
    uint instance_count;
    uint pad0, pad1, pad2;
};

#ifndef LAYOUTS_STRUCTS_ONLY
layout(std140, set = 0, binding = 0) uniform FrameUniforms { FrameData frame; };

// row_major: the CPU writes numpy's row-major world matrices as they are, without a transpose.
layout(std430, row_major, set = 0, binding = 1) readonly buffer DrawBuffer { DrawData draws[]; };
layout(std430, set = 0, binding = 2) readonly buffer MaterialBuffer { Material materials[]; };
// The lights are a uniform block, sized by a specialization constant to the scene's light
// count: lavapipe reads a storage buffer per fragment but a uniform block once per draw,
// which made per-fragment lighting of test_4_6 ~15 % faster.
layout(constant_id = 4) const uint LIGHT_CAPACITY = 1u;
layout(std140, set = 0, binding = 3) uniform LightBuffer { Light lights[LIGHT_CAPACITY]; };
#endif
