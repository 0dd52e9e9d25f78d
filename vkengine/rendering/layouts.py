"""Every GPU data layout as a numpy dtype, and the specialization constant ids: declared once.

The GLSL twins are in shaders/layouts.glsl (``GLSL_TWINS`` names them, with the block
layout each is used in); tests/rendering/test_layouts.py compiles a probe and checks every field's
offset, type and size against these dtypes, so a field reordered on one side only fails a
test instead of drawing a wrong picture. A padding field ``pad`` of k elements is the GLSL
members ``pad0 .. pad{k-1}``.

numpy matrices are row-major with column vectors (``M @ v``). The per-draw world matrices
are written as they are (the GLSL block is declared ``row_major``); the frame's view and
projection are written transposed, for GLSL's default column-major ``mat4``.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

DRAW = np.dtype([("world", "<f4", (4, 4)), ("material", "<u4"), ("pad", "<u4", (3,))])
MATERIAL = np.dtype([("diffuse", "<f4", (4,)), ("ambient", "<f4", (4,)),
                     ("specular", "<f4", (4,)), ("emissive", "<f4", (4,)),
                     ("shininess", "<f4"), ("pad", "<f4", (3,))])
LIGHT = np.dtype([("position", "<f4", (4,)), ("direction", "<f4", (4,)),
                  ("diffuse", "<f4", (4,)), ("specular", "<f4", (4,)),
                  ("ambient", "<f4", (4,)), ("attenuation", "<f4", (4,))])
FRAME = np.dtype([("view", "<f4", (4, 4)), ("proj", "<f4", (4, 4)),
                  ("global_ambient", "<f4", (4,)), ("point_size", "<f4"),
                  ("pad", "<u4", (3,))])
LINE_VERTEX = np.dtype([("position", "<f4", (3,)), ("color", "<f4", (3,))])

# The GPU animation and culling pass (rendering/culling.py, shaders/cull.comp).
CULL_INSTANCE = np.dtype([("rel", "<f4", (4, 4)), ("bound", "<f4", (4,)), ("node", "<u4"),
                          ("material", "<u4"), ("batch", "<u4"), ("pad", "<u4")])
CULL_NODE = np.dtype([("pre", "<f4", (4, 4)), ("axis", "<f4", (4,)), ("spin", "<f4", (4,)),
                      ("parent", "<u4"), ("flags", "<u4"), ("curve", "<u4"),
                      ("seg_offset", "<u4"), ("seg_count", "<u4"), ("pad", "<u4", (3,))])
CULL_HEADER = np.dtype([("planes", "<f4", (6, 4)), ("eye", "<f4", (4,)),
                        ("hidden", "<f4", (4,)), ("instance_count", "<u4"),
                        ("pad", "<u4", (3,))])

GLSL_TWINS: dict[str, tuple[np.dtype, str]] = {
    "DrawData": (DRAW, "std430"),
    "Material": (MATERIAL, "std430"),
    "Light": (LIGHT, "std140"),
    "FrameData": (FRAME, "std140"),
    "CullInstance": (CULL_INSTANCE, "std430"),
    "CullNode": (CULL_NODE, "std430"),
    "CullHeader": (CULL_HEADER, "std430"),
}
"""GLSL struct in shaders/layouts.glsl -> (its dtype, the block layout it is used in)."""


class SpecConstant(IntEnum):
    """Specialization constant ids of the lit shaders (``layout(constant_id = ...)``)."""

    DIRECTIONAL_COUNT = 0
    POINT_COUNT = 1
    SPOT_COUNT = 2
    TEXTURED = 3
    LIGHT_CAPACITY = 4
    ATTENUATED = 5
    SPECULAR = 6


def spec_constants(**values: int) -> tuple[int, ...]:
    """The constants by name (``light_capacity=3``...), as the tuple indexed by id that
    ``PipelineDesc.constants`` takes; every constant must be given."""
    by_id = {SpecConstant[name.upper()]: int(v) for name, v in values.items()}
    missing = set(SpecConstant) - set(by_id)
    if missing:
        raise ValueError(f"specialization constants missing: {sorted(m.name for m in missing)}")
    return tuple(by_id[c] for c in sorted(SpecConstant))

assert DRAW.itemsize == 80
assert MATERIAL.itemsize == 80
assert LIGHT.itemsize == 96
assert FRAME.itemsize == 160
assert LINE_VERTEX.itemsize == 24
assert CULL_INSTANCE.itemsize == 96 and CULL_NODE.itemsize == 128
assert CULL_HEADER.itemsize == 144
