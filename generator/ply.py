"""The .3d model format: PLY 1.0 with x y z nx ny nz s t floats and triangle faces.

Layout written (binary_little_endian by default, ascii on request)::

    ply
    format binary_little_endian 1.0
    comment generator sphere 1 10 10 sphere.3d
    element vertex N
    property float x ... property float t      (x y z nx ny nz s t, in that order)
    element face M
    property list uchar uint vertex_indices
    end_header

followed by N records of 8 float32 and M records of (uchar 3, 3 x uint32).
The reader accepts any PLY 1.0 file with a vertex element holding scalar x, y,
z (normals nx ny nz and texture s t / u v / texture_u texture_v optional: normals
computed, texture coordinates zero when absent) and a face element holding a list
vertex_indices, in either encoding. One vertex and one triangle face element are
decoded by the fast path; other layouts (polygons, extra elements and properties)
binary by ``_read_binary_general``, ascii through trimesh once its face lists are
checked as exact integers. The file's size is checked against the header before
anything is read. Every failure is ModelError("path: ...").
"""

from __future__ import annotations

import math
import os
import struct
from typing import Any

import numpy as np

from ._atomic import atomic_writer
from .errors import ModelError, quote
from .formats import checked_mesh, not_ply_message, read_foreign
from .inputs import open_input
from .mesh import Mesh

VERTEX_PROPERTIES = ("x", "y", "z", "nx", "ny", "nz", "s", "t")

#: PLY scalar type names -> numpy type codes (endianness added per file).
_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip

#: Packed (unaligned) binary face record: 1 uchar count + 3 uint32 = 13 bytes.
FACE_DTYPE = np.dtype([("n", "u1"), ("i", "<u4", (3,))])

#: Header reading: chunk size and the most we look through for end_header.
_HEAD_CHUNK = 65536
_MAX_HEADER = 1 << 20

_UV_NAMES = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))


def _header(mesh: Mesh, comment: str, ascii: bool) -> bytes:
    lines = ["ply", f"format {'ascii' if ascii else 'binary_little_endian'} 1.0"]
    if comment:
        # A newline would end the comment and corrupt the header.
        lines.append("comment " + " ".join(comment.split()))
    lines.append(f"element vertex {mesh.vertex_count}")
    lines += [f"property float {p}" for p in VERTEX_PROPERTIES]
    lines.append(f"element face {mesh.triangle_count}")
    lines.append("property list uchar uint vertex_indices")
    lines.append("end_header")
    return ("\n".join(lines) + "\n").encode("ascii", "replace")


def _write_rows(f: object, fmt: str, rows: np.ndarray, chunk: int = 65536) -> None:
    """Write rows with a printf format per row, a chunk at a time (bounded memory)."""
    for start in range(0, rows.shape[0], chunk):
        block = rows[start : start + chunk]
        f.write(((fmt * block.shape[0]) % tuple(block.ravel().tolist())).encode("ascii"))  # type: ignore[attr-defined]


def write_ply(
    path: str | os.PathLike[str], mesh: Mesh, comment: str = "", ascii: bool = False
) -> None:
    """Write ``mesh`` as a PLY/.3d file, atomically (a failure leaves ``path`` untouched).

    ``comment`` becomes one ``comment`` header line (the generator passes
    ``"generator <command line>"``). ``ascii`` selects the text encoding;
    floats are written with 9 significant digits, which round-trips float32.
    """
    header = _header(mesh, comment, ascii)
    with atomic_writer(path) as f:
        f.write(header)
        if ascii:
            _write_rows(f, "%.9g " * 7 + "%.9g\n", mesh.interleaved())
            _write_rows(f, "3 %d %d %d\n", mesh.indices)
        else:
            # One contiguous write per element: the vertex block is already the
            # file's record layout; faces go through the packed 13-byte dtype.
            f.write(mesh.interleaved().astype("<f4", copy=False).data)
            faces = np.empty(mesh.triangle_count, dtype=FACE_DTYPE)
            faces["n"] = 3
            faces["i"] = mesh.indices
            f.write(faces.data)


class _Header:
    """The parsed header: format, element list and where the body starts."""

    def __init__(self, fmt: str, elements: list[tuple[str, int, list[tuple[str, ...]]]], body: int):
        self.fmt = fmt
        self.elements = elements
        self.body = body


def _parse_header(name: str, data: bytes) -> _Header:
    if not data.startswith(b"ply"):
        raise ModelError(f"{name}: not a PLY/.3d file (bad magic, expected 'ply')")
    end = data.find(b"end_header")
    if end < 0:
        raise ModelError(f"{name}: header has no end_header line (truncated or not PLY)")
    nl = data.find(b"\n", end)
    if nl < 0:
        raise ModelError(f"{name}: truncated after end_header")
    try:
        text = data[:end].decode("ascii")
    except UnicodeDecodeError:
        raise ModelError(f"{name}: header is not ASCII text") from None
    if data[end:nl].strip() != b"end_header":
        raise ModelError(f"{name}: malformed end_header line")
    lines = text.replace("\r\n", "\n").split("\n")
    if lines[0].strip() != "ply":
        raise ModelError(f"{name}: not a PLY/.3d file (bad magic, expected 'ply')")
    fmt = ""
    elements: list[tuple[str, int, list[tuple[str, ...]]]] = []
    for no, raw in enumerate(lines[1:], 2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        key = words[0]
        if key == "format":
            if fmt or len(words) != 3 or words[2] != "1.0":
                raise ModelError(f"{name}: header line {no}: bad format line {raw.strip()!r}")
            if words[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise ModelError(f"{name}: header line {no}: unknown format {words[1]!r}")
            fmt = words[1]
        elif key == "element":
            if not fmt:
                raise ModelError(f"{name}: header line {no}: element before the format line")
            if len(words) != 3 or not words[2].isdigit():
                raise ModelError(f"{name}: header line {no}: bad element line {raw.strip()!r}")
            elements.append((words[1], _int(words[2]), []))
        elif key == "property":
            if not elements:
                raise ModelError(f"{name}: header line {no}: property before any element")
            props = elements[-1][2]
            if len(words) == 3 and words[1] in _PLY_TYPES:
                props.append(("scalar", _PLY_TYPES[words[1]], words[2]))
            elif (
                len(words) == 5
                and words[1] == "list"
                and words[2] in _PLY_TYPES
                and words[3] in _PLY_TYPES
            ):
                props.append(("list", _PLY_TYPES[words[2]], _PLY_TYPES[words[3]], words[4]))
            else:
                raise ModelError(f"{name}: header line {no}: bad property line {raw.strip()!r}")
        else:
            raise ModelError(f"{name}: header line {no}: unexpected {raw.strip()!r}")
    if not fmt:
        raise ModelError(f"{name}: header has no format line")
    return _Header(fmt, elements, nl + 1)


#: Largest count each integer list-count type can hold (bounds a list's length).
_COUNT_MAX = {"u1": 255, "i1": 127, "u2": 65535, "i2": 32767, "u4": 2**32 - 1, "i4": 2**31 - 1}

#: Generous bound on an ascii value's text (a %.17g double is 24 bytes).
_ASCII_VALUE_MAX = 64


# Python refuses to convert integer text longer than this (sys.get_int_max_str_digits);
# longer numbers are far beyond any count or index, so only their size matters.
_INT_DIGITS_MAX = 30


def _int(word: str | bytes) -> int:
    """``int(word)`` for a (signed) decimal integer of any length: one too long to convert
    is replaced by a number of the same sign and number of digits (its order of magnitude,
    which is all that range checks and ``_num`` look at)."""
    digits = len(word.lstrip(b"+-")) if isinstance(word, bytes) else len(word.lstrip("+-"))
    if digits <= _INT_DIGITS_MAX:
        return int(word)
    int(word[:_INT_DIGITS_MAX + 1])  # a ValueError for text that is not a number
    negative = word[:1] in (b"-", "-")
    magnitude: int = 10 ** (digits - 1)
    return -magnitude if negative else magnitude


def _num(value: int) -> str:
    """A count for a message: exact when readable, else its order of magnitude, so a
    header with a thousand-digit count still gives a short line."""
    # log10, not len(str()): Python will not turn an integer of 4,300+ digits into text.
    return f"{value:,}" if value < 10**15 else f"about 10^{math.floor(math.log10(value))}"


def _check_size(name: str, header: _Header, body: int) -> None:
    """Compare the bytes after the header (``body``) with what the header describes.

    Runs on the file's size before any data is read or allocated: a header claiming
    more records than the file holds, or a file far larger than its records can
    take, is refused here (a 40 GB file is never read to find that out). Lists make
    the size a range: at least their count field, at most the count type's maximum.
    """
    lo = hi = 0
    for _, count, props in header.elements:
        rlo = rhi = 0
        for prop in props:
            if prop[0] == "list" and prop[1][0] == "f":
                raise ModelError(f"{name}: a list's count type must be an integer type")
            if header.fmt == "ascii":
                values = 1 if prop[0] == "scalar" else 1 + _COUNT_MAX[prop[1]]
                rlo += 2  # a digit and a separator, at the least
                rhi += values * _ASCII_VALUE_MAX
            elif prop[0] == "scalar":
                size = np.dtype(prop[1]).itemsize
                rlo += size
                rhi += size
            else:
                size = np.dtype(prop[1]).itemsize
                rlo += size
                rhi += size + _COUNT_MAX[prop[1]] * np.dtype(prop[2]).itemsize
        lo += count * rlo
        hi += count * rhi
    counts = " and ".join(f"{_num(c)} {e}" for e, c, _ in header.elements) + " records"
    if header.fmt == "ascii":
        lo, hi = max(lo - 1, 0), hi + 4096  # the last newline; blank lines at the end
    if body < lo:
        raise ModelError(
            f"{name}: truncated: its header's {counts} need at least {_num(lo)} bytes of "
            f"data, the file has {body:,}"
        )
    if body > hi:
        raise ModelError(
            f"{name}: {_num(body - hi)} unexpected bytes: its header's {counts} take at "
            f"most {_num(hi)} bytes of data, the file has {body:,} (not read)"
        )


class _General(Exception):
    """The file is PLY the fast reader does not decode: hand it to the general reader."""


class _Layout:
    """The fast reader's subset of PLY: a vertex element of scalars then a face element
    of one integer index list. ``own``: exactly the layout the generator writes, whose
    faces must be triangles (another count there means a corrupt file)."""

    def __init__(self, n: int, vprops: list[tuple[str, str]], m: int, count_t: str,
                 index_t: str) -> None:
        self.n, self.vprops, self.m, self.count_t, self.index_t = n, vprops, m, count_t, index_t
        self.own = ([p for p, _ in vprops] == list(VERTEX_PROPERTIES)
                    and all(t == "f4" for _, t in vprops) and count_t == "u1" and index_t == "u4")


def _layout(name: str, header: _Header) -> _Layout | None:
    """Check the element structure; None if valid-looking PLY outside the fast subset."""
    names = [e[0] for e in header.elements]
    if "vertex" not in names or "face" not in names:
        raise ModelError(
            f"{name}: expected elements 'vertex' then 'face', found {', '.join(names) or 'none'}"
        )
    vprops = header.elements[names.index("vertex")][2]
    vnames = [p[-1] for p in vprops]
    if len(set(vnames)) != len(vnames):
        raise ModelError(f"{name}: vertex element repeats a property")
    missing = [c for c in ("x", "y", "z") if c not in vnames]
    if missing:
        raise ModelError(f"{name}: vertex element lacks property {missing[0]}")
    if any(p[0] == "list" and p[-1] in ("x", "y", "z") for p in vprops):
        raise ModelError(f"{name}: vertex property x, y or z is a list")
    fprops = header.elements[names.index("face")][2]
    lists = [p for p in fprops if p[0] == "list" and p[3] in ("vertex_indices", "vertex_index")]
    if not lists:
        raise ModelError(f"{name}: face element has no list property vertex_indices")
    if lists[0][2][0] == "f":
        raise ModelError(f"{name}: face indices must be integers")
    if names != ["vertex", "face"] or any(p[0] != "scalar" for p in vprops) or len(fprops) != 1:
        return None
    (_, n, _), (_, m, _) = header.elements
    return _Layout(n, [(p[2], p[1]) for p in vprops], m, fprops[0][1], fprops[0][2])


def _to_mesh(name: str, columns: dict[str, np.ndarray], idx: np.ndarray) -> Mesh:
    """Assemble and validate the Mesh from named vertex columns and (M, 3) indices;
    normals absent from the file are computed, absent texture coordinates are zero."""

    def stack(*keys: str) -> np.ndarray:
        return np.stack([columns[k] for k in keys], axis=1)

    pos = stack("x", "y", "z")
    nrm = stack("nx", "ny", "nz") if all(k in columns for k in ("nx", "ny", "nz")) else None
    uv = None
    for pair in _UV_NAMES:
        if all(k in columns for k in pair):
            uv = stack(*pair)
            break
    return checked_mesh(name, pos, nrm, uv, idx)


def _read_binary(name: str, data: np.ndarray, header: _Header, lay: _Layout) -> Mesh:
    """Decode the binary body; ``data`` holds the bytes after the header (uint8 array)."""
    n, vprops, m = lay.n, lay.vprops, lay.m
    end = "<" if header.fmt == "binary_little_endian" else ">"
    vdtype = np.dtype([(p, end + t) for p, t in vprops])
    fdtype = np.dtype([("n", end + lay.count_t), ("i", end + lay.index_t, (3,))])
    start = 0
    fstart = start + n * vdtype.itemsize
    expected = fstart + m * fdtype.itemsize
    # Every vertex record is there: read_ply's _check_size refused a shorter body.
    # A face with another vertex count shifts all later records: look at the
    # counts first so that case is named rather than reported as truncation.
    avail = min(m, (len(data) - fstart) // fdtype.itemsize)
    faces = np.frombuffer(data, dtype=fdtype, count=avail, offset=fstart)
    if avail and (faces["n"] != 3).any():
        if not lay.own:
            raise _General  # polygons from another tool: triangulated by the general reader
        bad = int(np.argmax(faces["n"] != 3))
        raise ModelError(
            f"{name}: face {bad} has {int(faces['n'][bad])} vertices; only triangles are supported"
        )
    if len(data) < expected:
        if not lay.own:
            raise _General
        raise ModelError(
            f"{name}: truncated: {m} faces need {m * fdtype.itemsize} bytes, "
            f"the file has {len(data) - fstart}"
        )
    if len(data) > expected:
        raise ModelError(f"{name}: {len(data) - expected} unexpected bytes after the last face")
    # One copy out of the packed records; astype is a no-op for our own uint32.
    idx = np.ascontiguousarray(faces["i"]).astype(
        np.uint32 if lay.index_t[0] == "u" else np.int64, copy=False
    )
    if lay.own:
        # Fast path, our own layout: one (N, 8) float32 view, checked for finiteness in
        # one contiguous pass (the per-attribute search only runs to name a failure).
        v = np.frombuffer(data, dtype=end + "f4", count=n * 8, offset=start).reshape(n, 8)
        ok = bool(np.isfinite(v).all())
        return checked_mesh(name, v[:, 0:3], v[:, 3:6], v[:, 6:8], idx, known_finite=ok)
    verts = np.frombuffer(data, dtype=vdtype, count=n, offset=start)
    return _to_mesh(name, {p: verts[p] for p, _ in vprops}, idx)


_STRUCT = {"i1": "b", "u1": "B", "i2": "h", "u2": "H", "i4": "i", "u4": "I"}

_List = tuple[np.ndarray, np.ndarray]
"""A list property of an element: counts (count,) int64 and all values, flat."""
_Element = tuple[str, int, list[tuple[str, ...]]]
"""A header's element: its name, record count and properties (as ``_Header.elements``)."""


def _binary_element(name: str, data: np.ndarray, start: int, element: _Element, end: str
                    ) -> tuple[dict[str, np.ndarray | _List], int]:
    """Decode one element of a binary body from byte ``start``; return its properties
    (scalars: (count,) arrays; lists: ``_List``) and the offset after it.

    Lists of one length throughout (all triangles, all quads) are read as one strided
    record array (after checking that every count is that length); mixed lengths are
    walked record by record, reading only the counts, then gathered in one go.
    """
    ename, count, props = element
    sizes = [np.dtype(p[1]).itemsize for p in props]
    if all(p[0] == "scalar" for p in props):
        dt = np.dtype([(p[2], end + p[1]) for p in props])
        if start + count * dt.itemsize > len(data):
            raise ModelError(f"{name}: truncated in element '{ename}'")
        rec = np.frombuffer(data, dt, count, start)
        return {p[2]: rec[p[2]] for p in props}, start + count * dt.itemsize
    fields: list[tuple[str, str] | tuple[str, str, tuple[int]]] = []
    pos = start
    firsts = []
    for p, size in zip(props, sizes, strict=True):
        if p[0] == "scalar":
            fields.append((p[-1], end + p[1]))
            pos += size
            continue
        if pos + size > len(data):
            raise ModelError(f"{name}: truncated in element '{ename}'")
        k = int(np.frombuffer(data, end + p[1], 1, pos)[0]) if count else 0
        firsts.append(k)
        fields += [(p[-1] + "#n", end + p[1]), (p[-1], end + p[2], (max(k, 0),))]
        pos += size + max(k, 0) * np.dtype(p[2]).itemsize
    dt = np.dtype(fields)
    if min(firsts) >= 0 and start + count * dt.itemsize <= len(data):
        rec = np.frombuffer(data, dt, count, start)
        lists = [p for p in props if p[0] == "list"]
        if all((rec[p[-1] + "#n"] == k).all() for p, k in zip(lists, firsts, strict=True)):
            out: dict[str, np.ndarray | _List] = {}
            for p, k in zip(lists, firsts, strict=True):
                out[p[-1]] = (np.full(count, k, np.int64), rec[p[-1]].reshape(-1))
            for p in props:
                if p[0] == "scalar":
                    out[p[-1]] = rec[p[-1]]
            return out, start + count * dt.itemsize
    return _binary_element_walk(name, data, start, element, end)


def _binary_element_walk(name: str, data: np.ndarray, start: int, element: _Element, end: str
                         ) -> tuple[dict[str, np.ndarray | _List], int]:
    """``_binary_element`` for lists of mixed lengths: one pass reading only the counts
    (a face element: one read per face), then every value gathered at once."""
    ename, count, props = element
    sizes = [np.dtype(p[1]).itemsize for p in props]
    # Per list: the fixed bytes before it (scalars since the previous list), its count
    # reader, count size and value size; then the fixed bytes after the last list.
    lists: list[tuple[int, Any, int, int, list[int]]] = []
    fixed = 0
    for p, size in zip(props, sizes, strict=True):
        if p[0] == "scalar":
            fixed += size
            continue
        # struct reads one count several times faster than numpy does (the loop's cost).
        lists.append((fixed, struct.Struct(end + _STRUCT[p[1]]).unpack_from, size,
                      np.dtype(p[2]).itemsize, []))
        fixed = 0
    tail = fixed
    starts: list[int] = []
    buf = data.data
    pos = start
    try:
        for _ in range(count):
            starts.append(pos)
            for before, unpack, csize, isize, ks in lists:
                pos += before
                k = unpack(buf, pos)[0]
                ks.append(k)
                pos += csize + k * isize
            pos += tail
    except struct.error:
        pos = len(data) + 1
    if pos > len(data):
        raise ModelError(f"{name}: truncated: element '{ename}' {len(starts) - 1} runs past "
                         "the end")
    out: dict[str, np.ndarray | _List] = {}
    cur = np.asarray(starts, np.int64)
    counts = iter(np.asarray(ks, np.int64) for *_, ks in lists)
    for p, size in zip(props, sizes, strict=True):
        dt = np.dtype(end + p[1])
        if p[0] == "scalar":
            out[p[-1]] = data[cur[:, None] + np.arange(size)].view(dt).reshape(-1)
            cur = cur + size
            continue
        k = next(counts)
        if k.size and k.min() < 0:
            raise ModelError(f"{name}: {ename} {int(np.argmax(k < 0))} has a negative list "
                             "count")
        vdt = np.dtype(end + p[2])
        first = cur + size
        # Byte offset of every value: its record's first value plus its rank times size.
        rank = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
        at = (np.repeat(first, k) + rank * vdt.itemsize)[:, None] + np.arange(vdt.itemsize)
        out[p[-1]] = (k, data[at].view(vdt).reshape(-1))
        cur = first + k * vdt.itemsize
    return out, pos


def _fan(counts: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """(T, 3) int64 triangles of polygons given as counts (F,) and their indices, flat:
    each polygon of k >= 3 corners becomes the fan (v0, v[j], v[j+1]), keeping its
    winding; polygons of fewer corners give none."""
    starts = np.cumsum(counts) - counts
    tris = np.maximum(counts - 2, 0)
    first = np.repeat(starts, tris)
    j = np.arange(int(tris.sum())) - np.repeat(np.cumsum(tris) - tris, tris) + 1
    flat = flat.astype(np.int64)
    return np.stack([flat[first], flat[first + j], flat[first + j + 1]], axis=1)


def _read_binary_general(name: str, data: np.ndarray, header: _Header) -> Mesh:
    """Any binary PLY with vertex and face elements: every element decoded (the others
    skipped), the faces' polygons triangulated as fans."""
    end = "<" if header.fmt == "binary_little_endian" else ">"
    decoded: dict[str, dict[str, np.ndarray | _List]] = {}
    pos = 0
    for element in header.elements:
        decoded[element[0]], pos = _binary_element(name, data, pos, element, end)
    if pos != len(data):
        raise ModelError(f"{name}: {len(data) - pos} unexpected bytes after the last element")
    verts = {k: v for k, v in decoded["vertex"].items() if isinstance(v, np.ndarray)}
    face = decoded["face"]
    key = "vertex_indices" if "vertex_indices" in face else "vertex_index"
    counts, flat = face[key]
    if flat.size and flat.dtype.kind == "i" and flat.min() < 0:
        raise ModelError(f"{name}: a face has a negative vertex index")
    return _to_mesh(name, verts, _fan(counts, flat))


def _read_ascii(name: str, data: bytes, header: _Header, lay: _Layout) -> Mesh:
    n, vprops, m = lay.n, lay.vprops, lay.m
    body = data[header.body :].replace(b"\r\n", b"\n").split(b"\n")
    if len(body) < n + m or (m and not body[n + m - 1].strip()):
        raise ModelError(f"{name}: truncated: expected {n} vertex lines and {m} face lines")
    k = len(vprops)
    try:
        vtok = b" ".join(body[:n]).split()
        if len(vtok) != n * k:
            raise ValueError
        verts = np.array(vtok, dtype=np.float64).reshape(n, k)
    except (ValueError, OverflowError):
        for no, line in enumerate(body[:n]):
            try:
                ok = len([float(x) for x in line.split()]) == k
            except ValueError:
                ok = False
            if not ok:
                raise ModelError(
                    f"{name}: vertex {no}: expected {k} numbers, "
                    f"got {quote(line.decode('ascii', 'replace'))}"
                ) from None
        raise ModelError(f"{name}: malformed vertex data") from None
    faces_txt = body[n : n + m]
    try:
        ftok = b" ".join(faces_txt).split()
        if len(ftok) != 4 * m:
            raise ValueError
        faces = np.array(ftok, dtype=np.int64).reshape(m, 4)
        if (faces[:, 0] != 3).any():
            raise ValueError
    except (ValueError, OverflowError):
        _ascii_face_error(name, faces_txt, n, lay.own)
        raise ModelError(f"{name}: malformed face data") from None
    if any(line.strip() for line in body[n + m :]):
        raise ModelError(f"{name}: unexpected data after the last face")
    return _to_mesh(name, {p: verts[:, c] for c, (p, _) in enumerate(vprops)}, faces[:, 1:])


def _check_indices(name: str, no: int, index: list[int], n: int) -> None:
    """Raise ModelError naming face ``no`` if one of its vertex indices (Python integers,
    any size) is outside 0..n-1."""
    bad = [i for i in index if not 0 <= i < n]
    if bad:
        what = "a negative vertex index" if bad[0] < 0 else (
            f"vertex {_num(bad[0])}, out of range (the file has {n})")
        raise ModelError(f"{name}: face {no} refers to {what}")


def _ascii_face_error(name: str, lines: list[bytes], n: int, own: bool) -> None:
    """Find and raise the first bad face line (Python integers: any size is named, not
    overflowed); raise _General for polygons in another tool's layout."""
    polygons = False
    for no, line in enumerate(lines):
        words = line.split()
        if not words or not all(w.lstrip(b"-").isdigit() for w in words):
            text = quote(line.decode("ascii", "replace"))
            raise ModelError(f"{name}: face {no}: malformed face line {text}")
        count, *index = (_int(w) for w in words)
        if count != len(index):
            raise ModelError(
                f"{name}: face {no}: the count {_num(abs(count))} does not match its "
                f"{len(index)} indices"
            )
        _check_indices(name, no, index, n)
        if count != 3:
            if own:
                raise ModelError(
                    f"{name}: face {no} has {count} vertices; only triangles are supported")
            polygons = True
    if polygons:
        raise _General


def _check_ascii_lists(name: str, header: _Header, data: bytes) -> None:
    """Check an ascii file's face records before the general reader sees them.

    trimesh reads list counts and indices through floats: a count or an index beyond
    2^53 (or 2^64) would be misread silently. Here every face record's values are
    Python integers, of any size: a count must fit its type and match the values
    that follow, an index must be in 0..N-1. Records are one per non-blank line, as
    every PLY writer puts them.
    """
    names = [e[0] for e in header.elements]
    n = header.elements[names.index("vertex")][1]
    lines = (ln for ln in data[header.body :].split(b"\n") if ln.strip())
    for ename, count, props in header.elements:
        if ename != "face":
            for _ in range(count):
                next(lines, None)
            continue
        for no in range(count):
            line = next(lines, b"")
            words = line.split()
            at = 0
            try:
                for prop in props:
                    if prop[0] == "scalar":
                        at += 1
                        continue
                    k = _int(words[at])
                    if not 0 <= k <= _COUNT_MAX[prop[1]]:
                        raise ModelError(f"{name}: face {no}: list count {_num(abs(k))} is out "
                                         f"of range for its type")
                    values = [_int(w) for w in words[at + 1 : at + 1 + k]]
                    if len(values) != k:
                        raise ModelError(f"{name}: face {no}: the count {k} does not match "
                                         f"its {len(values)} values")
                    if prop[3] in ("vertex_indices", "vertex_index"):
                        _check_indices(name, no, values, n)
                    at += 1 + k
            except (ValueError, IndexError):
                raise ModelError(f"{name}: face {no}: malformed face line "
                                 f"{quote(line.decode('ascii', 'replace'))}") from None
            if at != len(words):
                raise ModelError(f"{name}: face {no}: {len(words)} values, its properties "
                                 f"take {at}")
        return


def read_ply(path: str | os.PathLike[str]) -> Mesh:
    """Read a PLY/.3d model (ascii or binary) into a validated Mesh.

    Checks the header (magic, format, element and property lines), the file's size
    against the header (before reading the data), the record counts against the
    data, that every index is < N and that all values are finite. The project's own
    layout (and any PLY of one vertex and one triangle face element) is decoded
    by the fast path; other PLY (polygons, extra elements, face properties) by the
    general decoder (binary) or trimesh (ascii), polygons triangulated. Absent
    normals are computed, absent texture coordinates are zero (``Mesh.has_uvs``
    False). Any problem raises ModelError("path: what is wrong"), one line.
    """
    name = os.fspath(path)
    try:
        # A regular file (no FIFO, no device); its size is bounded by its header's counts
        # (_check_size), not by inputs.LIMITS.
        with open_input(name) as f:
            head = f.read(_HEAD_CHUNK)
            if not head.startswith(b"ply"):
                raise ModelError(not_ply_message(name, head))
            # Headers are small, but comments can make one longer than a chunk.
            while b"end_header" not in head and len(head) < _MAX_HEADER:
                more = f.read(_HEAD_CHUNK)
                if not more:
                    break
                head += more
            header = _parse_header(name, head)
            size = os.fstat(f.fileno()).st_size - header.body
            _check_size(name, header, size)
            lay = _layout(name, header)
            f.seek(0 if header.fmt == "ascii" else header.body)
            if header.fmt == "ascii":
                text = f.read()
            else:
                # Read the body straight into a numpy buffer: one copy, no bytes object
                # (whose fresh pages cost as much again as the read itself).
                body = np.empty(max(size, 0), dtype=np.uint8)
                if f.readinto(body.data) != body.size:
                    raise ModelError(f"{name}: file changed size while being read")
    except OSError as exc:
        raise ModelError(f"{name}: cannot read: {exc.strerror or exc}") from None
    except MemoryError:
        raise ModelError(f"{name}: not enough memory to read it") from None
    try:
        if lay is None:
            raise _General
        if header.fmt == "ascii":
            return _read_ascii(name, text, header, lay)
        return _read_binary(name, body, header, lay)
    except _General:
        if header.fmt != "ascii":
            # Decoded here: trimesh reads binary lists only when all have one length.
            return _read_binary_general(name, body, header)
        _check_ascii_lists(name, header, text)
        return read_foreign(name, ".ply")


