"""GPU layouts declared once: the numpy dtypes (vkengine/rendering/layouts.py) against their
GLSL twins (shaders/layouts.glsl), as glslang lays them out, and the constant ids."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vkengine.gpu.pipeline import LINE_FORMAT
from vkengine.rendering import culling
from vkengine.rendering import layouts as L

pytestmark = pytest.mark.cpu

SHADERS = Path(__file__).resolve().parents[2] / "shaders"
# GL type enums in glslang's reflection -> (numpy kind, components)
GL_TYPES = {0x1406: ("f", 1), 0x8B50: ("f", 2), 0x8B51: ("f", 3), 0x8B52: ("f", 4),
            0x8B5C: ("f", 16), 0x1405: ("u", 1), 0x8DC6: ("u", 2), 0x8DC7: ("u", 3),
            0x8DC8: ("u", 4), 0x1404: ("i", 1)}
LINE = re.compile(r"^probe_(\w+)\[0\]\.(\w+?)(\[0\])?: offset (\d+), type ([0-9a-f]+), "
                  r"size (\d+),.*topLevelArrayStride (\d+)")


def glslang() -> str:
    exe = shutil.which("glslangValidator")
    assert exe, "glslangValidator not found: install the Debian package 'glslang-tools'"
    return exe


def reflect(source: str, tmp_path: Path) -> str:
    probe = tmp_path / "probe.comp"
    probe.write_text(source)
    done = subprocess.run([glslang(), "-V", "--target-env", "vulkan1.1", "-q",
                           "--reflect-all-block-variables", f"-I{SHADERS}", str(probe),
                           "-o", str(tmp_path / "probe.spv")], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def glsl_layouts(tmp_path: Path) -> dict[str, dict]:
    """Per struct of ``L.GLSL_TWINS``, as glslang lays it out in its block layout:
    {"stride": bytes, "members": {name: (offset, kind, components)}}."""
    blocks, uses = [], []
    for i, (name, (_dtype, layout)) in enumerate(L.GLSL_TWINS.items()):
        kind = "uniform" if layout == "std140" else "readonly buffer"
        size = "2" if layout == "std140" else ""
        blocks.append(f"layout({layout}, set = 1, binding = {i}) {kind} Probe{name} "
                      f"{{ {name} probe_{name}[{size}]; }};")
        uses.append(f"{name} v{i} = probe_{name}[0];")
    source = ("#version 450\n#extension GL_GOOGLE_include_directive : require\n"
              "#define LAYOUTS_STRUCTS_ONLY\n#include \"layouts.glsl\"\n"
              "layout(local_size_x = 1) in;\n" + "\n".join(blocks)
              + "\nvoid main() {\n" + "\n".join(uses) + "\n}\n")
    out: dict[str, dict] = {}
    for line in reflect(source, tmp_path).splitlines():
        m = LINE.match(line)
        if m is None:
            continue
        struct, member, _arr, offset, gl_type, count, stride = m.groups()
        kind, comps = GL_TYPES[int(gl_type, 16)]
        entry = out.setdefault(struct, {"stride": int(stride), "members": {}})
        entry["members"][member] = (int(offset), kind, comps * int(count))
    return out


def mismatches(dtype: np.dtype, glsl: dict) -> list[str]:
    """What differs between a dtype and a struct's reflected layout (empty: they agree).

    A dtype field ``pad`` of k elements matches the GLSL members ``pad0 .. pad{k-1}``."""
    found = []
    if glsl["stride"] != dtype.itemsize:
        found.append(f"size: GLSL {glsl['stride']}, numpy {dtype.itemsize}")
    members = dict(glsl["members"])
    for name in dtype.names:
        sub, offset = dtype.fields[name][:2]
        kind, comps = sub.base.kind, int(np.prod(sub.shape, dtype=int))
        if name in members:
            expected = {name: (offset, kind, comps)}
        else:   # scalar members name0, name1, ...
            expected = {f"{name}{i}": (offset + i * sub.base.itemsize, kind, 1)
                        for i in range(comps)}
        for member, want in expected.items():
            got = members.pop(member, None)
            if got != want:
                found.append(f"{member}: GLSL (offset, kind, components) {got}, numpy {want}")
    found += [f"{member}: in GLSL only" for member in members]
    return found


@pytest.fixture(scope="module")
def reflected(tmp_path_factory) -> dict[str, dict]:
    return glsl_layouts(tmp_path_factory.mktemp("probe"))


@pytest.mark.parametrize("name", list(L.GLSL_TWINS))
def test_every_glsl_struct_matches_its_dtype(reflected, name: str) -> None:
    dtype, _layout = L.GLSL_TWINS[name]
    assert name in reflected, f"struct {name} not found in shaders/layouts.glsl"
    assert mismatches(dtype, reflected[name]) == []


def test_a_reordered_field_is_caught(reflected) -> None:
    node = L.CULL_NODE
    names = list(node.names)
    i, j = names.index("parent"), names.index("flags")
    names[i], names[j] = names[j], names[i]
    swapped = np.dtype([(n, node.fields[n][0]) for n in names])
    assert swapped.itemsize == node.itemsize
    assert len(mismatches(swapped, reflected["CullNode"])) == 2
    light = L.LIGHT
    moved = np.dtype([(n, light.fields[n][0]) for n in ("direction", "position", "diffuse",
                                                         "specular", "ambient",
                                                         "attenuation")])
    assert len(mismatches(moved, reflected["Light"])) == 2


def test_the_graphics_blocks_use_the_structs(tmp_path: Path) -> None:
    # The real set-0 blocks as the graphics shaders see them: offsets of a whole struct.
    source = ("#version 450\n#extension GL_GOOGLE_include_directive : require\n"
              "#include \"layouts.glsl\"\nlayout(local_size_x = 1) in;\n"
              "void main() { FrameData f = frame; DrawData d = draws[0]; "
              "Material m = materials[0]; Light l = lights[0]; }\n")
    text = reflect(source, tmp_path)
    sizes = dict(re.findall(r"^(\w+): offset -1, type ffffffff, size (\d+)", text, re.M))
    assert int(sizes["FrameUniforms"]) == L.FRAME.itemsize
    assert int(sizes["DrawBuffer"]) == L.DRAW.itemsize
    assert int(sizes["MaterialBuffer"]) == L.MATERIAL.itemsize
    assert int(sizes["LightBuffer"]) == L.LIGHT.itemsize   # LIGHT_CAPACITY defaults to 1


def test_line_vertices_match_the_vertex_format_and_shader() -> None:
    fields = [L.LINE_VERTEX.fields[n] for n in L.LINE_VERTEX.names]
    assert LINE_FORMAT.sizes == tuple(int(np.prod(f[0].shape)) for f in fields)
    assert LINE_FORMAT.stride == L.LINE_VERTEX.itemsize
    offsets = np.cumsum((0, *LINE_FORMAT.sizes[:-1])) * 4
    assert [f[1] for f in fields] == offsets.tolist()
    assert all(f[0].base == np.float32 for f in fields)
    inputs = re.findall(r"layout\(location = (\d+)\) in vec(\d) (\w+);",
                        (SHADERS / "line.vert").read_text())
    assert [(int(loc), int(n)) for loc, n, _ in inputs] == [
        (i, s) for i, s in enumerate(LINE_FORMAT.sizes)]


CONSTANT = re.compile(r"layout\s*\(\s*constant_id\s*=\s*(\d+)\s*\)\s*const\s+\w+\s+(\w+)")


def test_specialization_constant_ids_match_their_names() -> None:
    declared: dict[str, set[int]] = {}
    for path in sorted(SHADERS.iterdir()):
        if path.suffix in (".glsl", ".vert", ".frag", ".comp"):
            for cid, name in CONSTANT.findall(path.read_text()):
                declared.setdefault(name, set()).add(int(cid))
    assert declared == {c.name: {int(c)} for c in L.SpecConstant}
    assert [int(c) for c in L.SpecConstant] == list(range(len(L.SpecConstant)))
    assert L.spec_constants(directional_count=1, point_count=2, spot_count=3, textured=0,
                            light_capacity=6, attenuated=1, specular=0) == (1, 2, 3, 0, 6, 1, 0)
    with pytest.raises(ValueError, match="TEXTURED"):
        L.spec_constants(directional_count=1, point_count=2, spot_count=3, light_capacity=6,
                         attenuated=0, specular=1)


def test_cull_shader_constants_match_culling_py() -> None:
    text = (SHADERS / "cull.comp").read_text()
    consts = {n: int(v, 0) for n, v in re.findall(r"const uint (\w+) = (0x[0-9a-f]+|\d+)u;",
                                                   text)}
    assert consts == {"NONE": culling.NONE, "ROTATE": culling.ROTATE,
                      "CURVE": culling.CURVE, "ALIGN": culling.ALIGN, "SPIN": culling.SPIN}
    assert f"local_size_x = {culling.WORKGROUP})" in text
    assert "struct" not in text   # every struct it uses comes from layouts.glsl
