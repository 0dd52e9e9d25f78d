"""GPU data layouts as numpy dtypes; the GLSL twins are in shaders/layouts.glsl.

numpy matrices are row-major with column vectors (``M @ v``). The per-draw world matrices
are written as they are (the GLSL block is declared ``row_major``); the frame's view and
projection are written transposed, for GLSL's default column-major ``mat4``.
"""

from __future__ import annotations

import numpy as np

DRAW = np.dtype([("world", "<f4", (4, 4)), ("material", "<u4"), ("pad", "<u4", (3,))])
MATERIAL = np.dtype([("diffuse", "<f4", (4,)), ("ambient", "<f4", (4,)),
                     ("specular", "<f4", (4,)), ("emissive", "<f4", (4,)),
                     ("shininess", "<f4"), ("pad", "<f4", (3,))])
LIGHT = np.dtype([("position", "<f4", (4,)), ("direction", "<f4", (4,)),
                  ("diffuse", "<f4", (4,)), ("specular", "<f4", (4,)),
                  ("ambient", "<f4", (4,))])
FRAME = np.dtype([("view", "<f4", (4, 4)), ("proj", "<f4", (4, 4)),
                  ("global_ambient", "<f4", (4,)), ("point_size", "<f4"),
                  ("pad", "<u4", (3,))])
LINE_VERTEX = np.dtype([("position", "<f4", (3,)), ("colour", "<f4", (3,))])

assert DRAW.itemsize == 80
assert MATERIAL.itemsize == 80
assert LIGHT.itemsize == 80
assert FRAME.itemsize == 160
assert LINE_VERTEX.itemsize == 24
