"""Writers of other groups' .3d formats, for the tests: each writes a Mesh of this
project's generator the way one group's generator wrote its models (the layouts that
the survey of the course's public repositories found; see docs/generator.md), so that
the reader can be checked against the project's own model of the same shape.

Each writer takes the mesh as a triangle list (three consecutive corners a triangle, as
those groups wrote) or, for the indexed layouts, as vertices and indices."""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np

from generator import Mesh


def corners(mesh: Mesh) -> np.ndarray:
    """(3M, 8) x y z nx ny nz u v of each triangle's corners, in order."""
    return mesh.interleaved()[mesh.indices.reshape(-1)].astype(np.float64)


def _rows(rows: np.ndarray, spec: str, sep: str = " ", prefix: str = "") -> str:
    """Each row on a line, its numbers formatted as printf's ``spec`` would (".6f", "g",
    "d"), separated by ``sep``, after ``prefix``."""
    return "".join(prefix + sep.join(format(v, spec) for v in row) + "\n" for row in rows)


def _groups(rows: np.ndarray, inner: str, outer: str, widths: tuple[int, ...] = (3, 3, 2),
            wrap: str = "{}") -> str:
    out = []
    for row in rows:
        parts, at = [], 0
        for w in widths:
            parts.append(wrap.format(inner.join(f"{v:.6f}" for v in row[at:at + w])))
            at += w
        out.append(outer.join(parts))
    return "\n".join(out) + "\n"


def _text(body: Callable[[np.ndarray], str]) -> Callable[[Mesh], bytes]:
    return lambda mesh: body(corners(mesh)).encode()


def _indexed_header(mesh: Mesh) -> bytes:
    v = mesh.interleaved().astype(np.float64)
    n, m = mesh.vertex_count, mesh.triangle_count
    text = (f"{n} {m} 1.732051\n" + _rows(v[:, :3], ".6f") + _rows(mesh.indices, "d")
            + _rows(v[:, 3:6], ".6f") + _rows(v[:, 6:8], ".6f"))
    return text.encode()


def _indexed_counts(mesh: Mesh) -> bytes:
    v = mesh.interleaved().astype(np.float64)
    idx = mesh.indices.reshape(-1, 1) + 1
    return (f"{mesh.vertex_count}\n" + _rows(v[:, :3], ".6f") + f"{idx.size}\n"
            + _rows(idx, "d")).encode()


def _long_lines(mesh: Mesh) -> bytes:
    v = mesh.interleaved().astype(np.float64)
    lines = [_rows(block.reshape(1, -1), spec, ";").strip()
             for block, spec in ((v[:, :3], "g"), (mesh.indices, "d"), (v[:, 3:6], "g"),
                                 (v[:, 6:8], "g"))]
    return ("\n".join(lines) + "\n").encode()


def _sections(c: np.ndarray) -> str:
    n = len(c)
    return (f"{n}\n" + _rows(c[:, :3], ".6f") + f"{n}\n" + _rows(c[:, 3:6], ".6f")
            + f"{n}\n" + _rows(c[:, 6:8], ".6f"))


def _one_count(c: np.ndarray) -> str:
    # The coordinates as a stream of numbers, three a line (u v u / v u v ...): 2N of
    # them, N corners being a multiple of 3.
    uv = c[:, 6:8].reshape(-1, 3)
    return f"{len(c)}\n" + _rows(c[:, :3], ".6f", ",") + _rows(c[:, 3:6], ".6f", ",") + \
        _rows(uv, ".6f", ",")


def _unheaded(mesh: Mesh) -> bytes:
    v = mesh.interleaved().astype(np.float64)
    return (_rows(v[:, :3], ".6f") + _rows(mesh.indices.reshape(-1, 1), "d")
            + _rows(v[:, 3:6], ".6f") + _rows(v[:, 6:8], ".6f")).encode()


def _i_lines(width: int) -> Callable[[Mesh], bytes]:
    def write(mesh: Mesh) -> bytes:  # vertices, then "i12" a line, 0-based, no counts
        v = mesh.interleaved().astype(np.float64)[:, :width]
        return (_rows(v, ".6f") + _rows(mesh.indices.reshape(-1, 1), "d", prefix="i")).encode()
    return write


def _count_one_line(width: int) -> Callable[[np.ndarray], str]:
    return lambda c: f"{len(c)}\n" + _rows(c[:, :width].reshape(1, -1), "g").rstrip() + " \n"


def _attribute_lines(c: np.ndarray) -> str:  # no header: position, normal, uv lines
    return "".join(_rows(r[None, a:b], "g") for r in c for a, b in ((0, 3), (3, 6), (6, 8)))


def _sections_no_uvs(c: np.ndarray) -> str:
    n = len(c)
    return f"{n}\n" + _rows(c[:, :3], "g") + f"{n}\n" + _rows(c[:, 3:6], "g") + "0\n"


def _flags(c: np.ndarray) -> str:
    out = [f"1;1;1\n{len(c)}\n"]
    for row in c:
        out += [_rows(row[None, a:b], "g", ";") for a, b in ((0, 3), (3, 6), (6, 8))]
    return "".join(out)


def _prefixed_pnt(c: np.ndarray) -> str:
    return "".join(_rows(r[None, :3], ".6f", prefix="p ") + _rows(r[None, 3:6], ".6f",
                   prefix="n ") + _rows(r[None, 6:8], ".6f", prefix="t ") for r in c)


def _xml_points(c: np.ndarray) -> str:
    pts = "".join(f'  <point x="{r[0]:.6f}" y="{r[1]:.6f}" z="{r[2]:.6f}"/>\n' for r in c)
    return f'<model type="sphere" size="{len(c)}">\n{pts}</model>\n'


def _xml_vertices(c: np.ndarray) -> str:
    v = "".join(f'<vertex x="{r[0]:.6f}" y="{r[1]:.6f}" z="{r[2]:.6f}" nx="{r[3]:.6f}" '
                f'ny="{r[4]:.6f}" nz="{r[5]:.6f}" u="{r[6]:.6f}" v="{r[7]:.6f}"/>\n' for r in c)
    return f'<?xml version="1.0"?>\n<mesh vertices="{len(c)}">\n{v}</mesh>\n'


def _xml_text(c: np.ndarray) -> str:
    out = ["<beziersurface>\n"]
    for k in range(0, len(c), 3):
        out.append("  <triangle>\n" + "".join(
            f"    <vertex>X={r[0]:.6f} Y={r[1]:.6f} Z={r[2]:.6f}</vertex>\n" for r in c[k:k + 3])
            + "  </triangle>\n")
    return "".join(out) + "</beziersurface>\n"


def _binary(k: int, dtype: str, per: int = 1) -> Callable[[Mesh], bytes]:
    def write(mesh: Mesh) -> bytes:
        c = corners(mesh)[:, :k]
        return struct.pack("<i", len(c) // per) + c.astype(dtype).tobytes()
    return write


def _float_sections(mesh: Mesh) -> bytes:
    # A count of floats (3 a corner), then all positions, all normals, all coordinates.
    c = corners(mesh).astype("<f4")
    return struct.pack("<i", 3 * len(c)) + b"".join(
        np.ascontiguousarray(c[:, a:b]).tobytes() for a, b in ((0, 3), (3, 6), (6, 8)))


def _obj(mesh: Mesh) -> bytes:
    v = mesh.interleaved().astype(np.float64)
    faces = np.repeat(mesh.indices.astype(np.int64) + 1, 3, axis=1).reshape(-1, 3, 3)
    text = (_rows(v[:, :3], ".6f", prefix="v ") + _rows(v[:, 3:6], ".6f", prefix="vn ")
            + _rows(v[:, 6:8], ".6f", prefix="vt ")
            + "".join("f " + " ".join("/".join(map(str, c)) for c in f) + "\n" for f in faces))
    return text.encode()


#: name: (writer, what the file has: "p" positions, "n" normals, "t" texture coordinates).
WRITERS: dict[str, tuple[Callable[[Mesh], bytes], str]] = {
    "count_xyz": (_text(lambda c: f"{len(c)}\n" + _rows(c[:, :3], ".6f")), "p"),
    "hash_count_xyz": (_text(lambda c: f"# {len(c)}\n" + _rows(c[:, :3], ".6f")), "p"),
    "float_count_xyz": (_text(lambda c: f"{len(c)}.000000\n" + _rows(c[:, :3], ".6f")), "p"),
    "count_flag_xyz": (_text(lambda c: f"{len(c)} 1\n" + _rows(c[:, :3], ".6f")), "p"),
    "triangle_count_xyz": (_text(lambda c: f"{len(c) // 3}\n" + _rows(c[:, :3], ".6f")), "p"),
    "no_count_xyz": (_text(lambda c: _rows(c[:, :3], ".6f")), "p"),
    "commas_xyz": (_text(lambda c: f"{len(c)}\n" + _rows(c[:, :3], ".6f", ",")), "p"),
    "comma_space_xyz": (_text(lambda c: _rows(c[:, :3], ".6f", ", ")), "p"),
    "semicolons_xyz": (_text(lambda c: f"{len(c)}\n" + _rows(c[:, :3], "g", ";")), "p"),
    "name_count_xyz": (_text(lambda c: f"sphere\n{len(c)}\n" + _rows(c[:, :3], ".6f")), "p"),
    "count_8": (_text(lambda c: f"{len(c)}\n" + _rows(c, ".6f")), "pnt"),
    "count_8_commas": (_text(lambda c: f"{len(c)}\n" + _rows(c, ".6f", ",")), "pnt"),
    "count_xyzuv": (_text(lambda c: f"{len(c)}\n" + _rows(c[:, [0, 1, 2, 6, 7]], ".6f")),
                    "pt"),
    "count_xyz_normal": (_text(lambda c: f"{len(c)}\n" + _rows(c[:, :6], ".6f")), "pn"),
    "groups_semicolons": (_text(lambda c: f"{len(c)}\n" + _groups(c, ",", " ; ")), "pnt"),
    "groups_commas": (_text(lambda c: _groups(c, " ", ", ")), "pnt"),
    "parentheses": (_text(lambda c: _groups(c, ", ", " ", wrap="({})")), "pnt"),
    "triangle_a_line": (_text(lambda c: _groups(c[:, :3].reshape(-1, 9), ";", ",",
                                                (3, 3, 3))), "p"),
    "header_triangle_a_line": (_text(lambda c: f"{len(c)} {len(c) // 3} 0.707107\n" + _groups(
        c[:, :3].reshape(-1, 9), ";", ",", (3, 3, 3))), "p"),
    "one_count_sections": (_text(_one_count), "pnt"),
    "unheaded_indices": (_unheaded, "pnt"),
    "prefixed_v": (_text(lambda c: _rows(c[:, :3], ".6f", prefix="v ")), "p"),
    "prefixed_pnt": (_text(_prefixed_pnt), "pnt"),
    "flags_lines": (_text(_flags), "pnt"),
    "sections": (_text(_sections), "pnt"),
    "sections_empty_uvs": (_text(_sections_no_uvs), "pn"),
    "attribute_lines": (_text(_attribute_lines), "pnt"),
    "count_one_line_xyz": (_text(_count_one_line(3)), "p"),
    "count_one_line_8": (_text(_count_one_line(8)), "pnt"),
    "i_lines_xyz": (_i_lines(3), "p"),
    "i_lines_8": (_i_lines(8), "pnt"),
    "indexed_header": (_indexed_header, "pnt"),
    "indexed_counts_1_based": (_indexed_counts, "p"),
    "long_lines": (_long_lines, "pnt"),
    "obj_text": (_obj, "pnt"),
    "xml_points": (_text(_xml_points), "p"),
    "xml_vertices": (_text(_xml_vertices), "pnt"),
    "xml_text": (_text(_xml_text), "p"),
    "binary_f32_3": (_binary(3, "<f4"), "p"),
    "binary_f32_8": (_binary(8, "<f4"), "pnt"),
    "binary_f64_3": (_binary(3, "<f8"), "p"),
    "binary_f64_8": (_binary(8, "<f8"), "pnt"),
    "binary_triangles_f32_3": (_binary(3, "<f4", per=3), "p"),
    "binary_float_sections": (_float_sections, "pnt"),
}


def write(path: Path, fmt: str, mesh: Mesh) -> Path:
    path.write_bytes(WRITERS[fmt][0](mesh))
    return path
