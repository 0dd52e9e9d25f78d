// GPU data layouts shared by every shader. Each struct has a numpy twin in
// vkengine/render/layouts.py with the same size (asserted there); keep them in step.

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

struct Light {               // 80 bytes, eye space; sorted directional, point, spot
    vec4 position;           // directional: unit xyz towards the light; else the position
    vec4 direction;          // spot: unit direction, w = cos(cutoff); unused otherwise
    vec4 diffuse;            // rgb 0..1 (default white); a unused
    vec4 specular;           // rgb 0..1 (default white)
    vec4 ambient;            // rgb 0..1 (default black)
};

layout(std140, set = 0, binding = 0) uniform FrameUniforms {
    mat4 view;
    mat4 proj;
    vec4 global_ambient;
    float point_size;
    uint fpad0, fpad1, fpad2;    // the light counts are specialization constants
} frame;

// row_major: the CPU writes numpy's row-major world matrices as they are, without a transpose.
layout(std430, row_major, set = 0, binding = 1) readonly buffer DrawBuffer { DrawData draws[]; };
layout(std430, set = 0, binding = 2) readonly buffer MaterialBuffer { Material materials[]; };
// The lights are a uniform block, sized by a specialization constant to the scene's light
// count: lavapipe reads a storage buffer per fragment but a uniform block once per draw,
// which made per-fragment lighting of test_4_6 ~15 % faster.
layout(constant_id = 4) const uint LIGHT_CAPACITY = 1u;
layout(std140, set = 0, binding = 3) uniform LightBuffer { Light lights[LIGHT_CAPACITY]; };
