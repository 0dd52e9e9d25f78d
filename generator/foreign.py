"""Other groups' own .3d model formats, told apart by their content.

Every group of the course wrote its own generator, and its .3d files are in its own
format: text (foreign_text.py: a vertex a line, sections, indices...), XML (``<point
x=".." y=".." z=".."/>``, ``<vertex .../>``) or binary (a 32-bit count, then float32 or
float64 records of 3 or 8 values; or a count of floats, then sections of them).
``read_course`` reads a file that is not PLY in any of them; OBJ text in a .3d file goes
to the OBJ reader. Each three consecutive vertices are a triangle unless the file lists
indices; normals the file lacks are computed (winding.crease_normals), texture
coordinates it lacks are zero (``Mesh.has_uvs`` False); a model whose triangles face
both ways is drawn from both sides (winding.py).
Every failure is one line, ``ModelError("path: what is wrong")``, naming what was tried
where no format fits and what is ambiguous where two do.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from .errors import ModelError, quote
from .foreign_text import Found, NotThis, read_text
from .formats import checked_mesh
from .infer import command_hint
from .inputs import LIMITS
from .mesh import Mesh
from .winding import crease_normals, double_sided, outward_faces, unique_rows, winding

#: How a refusal starts: what the file is not.
NEITHER = ("not this project's model format (PLY 1.0; bad magic, expected 'ply'), nor one of "
           "the other groups' formats read here")
_OBJ_FACE = re.compile(rb"(?m)^[ \t]*f[ \t]+-?\d")
_OBJ_VERTEX = re.compile(rb"(?m)^[ \t]*v[ \t]+[-+.\d]")
_CONTROL = bytes(b for b in range(32) if b not in b"\t\n\r\f\v")


def kind_of(data: bytes) -> str:
    """"xml", "obj", "binary" or "text": what ``data`` looks like."""
    head = data[:4096]
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith(b"<"):
        return "xml"
    if head.translate(None, _CONTROL) != head:
        return "binary"
    if b"f" in data and _OBJ_FACE.search(data) and _OBJ_VERTEX.search(data):
        return "obj"
    return "text"


def read_course(name: str, data: bytes) -> tuple[Mesh, str]:
    """The Mesh of another group's model file ``name`` (its bytes ``data``, not PLY), and
    the format read, in words."""
    data = data.removesuffix(b"\x1a")  # DOS's end-of-file mark
    kind = kind_of(data)
    if kind == "obj":
        from .formats import read_foreign

        return read_foreign(name, ".obj"), "OBJ text (read as .obj)"
    try:
        limit = LIMITS["text model"]
        if kind != "binary" and len(data) > limit:
            raise ModelError(f"{name}: {len(data):,} bytes of text, over the limit of "
                             f"{limit:,} bytes for a text model file")
        if kind == "xml":
            found = _xml(name, data)
        elif kind == "binary":
            found = _binary(name, data)
        else:
            found = read_text(name, data.removeprefix(b"\xef\xbb\xbf"))
        return to_mesh(name, found)
    except NotThis as exc:
        raise ModelError(f"{name}: {NEITHER}: {exc}{command_hint(name)}") from None
    except ModelError as exc:
        text = str(exc)
        raise ModelError(text if "; make it with" in text else text + command_hint(name)) \
            from None


def to_mesh(name: str, found: Found) -> tuple[Mesh, str]:
    """Check and assemble what a reader found; (the Mesh, the format in words)."""
    pos = np.asarray(found.positions, dtype=np.float64)
    n = len(pos)
    notes = list(found.notes)
    faces = found.faces
    if faces is None:
        if n == 0 or n % 3:
            raise ModelError(f"{name}: {n:,} vertices, not a multiple of 3 (read as "
                             f"{found.layout}; each three consecutive vertices are a triangle)")
        faces = np.arange(n, dtype=np.int64).reshape(-1, 3)
    bad = ~np.isfinite(pos.astype(np.float32)).all(axis=1) if n else np.zeros(0, bool)
    if bad.any():
        raise ModelError(f"{name}: vertex {int(np.argmax(bad))} has a non-finite position "
                         "(NaN, inf or beyond float32's range)")
    nrm, uv = found.normals, found.uvs
    if nrm is not None and not np.isfinite(nrm).all():
        bad_normals = int((~np.isfinite(nrm).all(axis=1)).sum())
        nrm, notes = None, [*notes, f"{bad_normals:,} of its normals are not numbers: all "
                            "computed"]
    if nrm is not None and not (np.linalg.norm(nrm, axis=1) > 1e-6).any():
        nrm, notes = None, [*notes, "its normals are all zero: computed"]
    if uv is not None and not np.isfinite(uv).all():
        uv, notes = None, [*notes, "texture coordinates that are not numbers: dropped"]
    if int(faces.max(initial=0)) >= n or int(faces.min(initial=0)) < 0:
        raise ModelError(f"{name}: an index out of range for {n:,} vertices")
    wound = winding(pos, faces, nrm)
    if nrm is None:
        pos, nrm, uv, faces = _with_normals(pos, uv, faces, wound)
        notes.append("normals computed")
    if wound.describe():
        notes.append(wound.describe())
        faces = double_sided(faces)
    if uv is None:
        notes.append("no texture coordinates")
    mesh = checked_mesh(name, pos, nrm, uv, faces)
    return mesh, "; ".join([found.layout, *notes])


def _with_normals(pos: np.ndarray, uv: np.ndarray | None, faces: np.ndarray,
                  wound: object) -> tuple[np.ndarray, np.ndarray, np.ndarray | None,
                                          np.ndarray]:
    """Vertices with crease normals: each corner its own vertex, then equal vertices
    (position, normal and texture coordinates) shared again."""
    out = outward_faces(pos, faces, wound)  # type: ignore[arg-type]
    corner = crease_normals(pos, out)
    turned = (out != faces).any(axis=1)
    corner[turned] = corner[turned][:, ::-1]
    c = faces.reshape(-1)
    rows = [pos[c], corner.reshape(-1, 3)]
    if uv is not None:
        rows.append(np.asarray(uv, dtype=np.float64)[c])
    table = np.concatenate(rows, axis=1)
    uniq, inverse = unique_rows(table)
    faces = inverse.reshape(-1, 3).astype(np.int64)
    return uniq[:, :3], uniq[:, 3:6], (uniq[:, 6:8] if uv is not None else None), faces


# --- XML -------------------------------------------------------------------------------------

_POINT_TAGS = ("point", "vertex", "v", "p", "ponto", "vertice")
_COUNT_ATTRS = ("size", "count", "n", "points", "vertices", "npoints", "nvertices")
_UV_NAMES = (("u", "v"), ("s", "t"), ("tu", "tv"), ("texu", "texv"), ("tx", "ty"))
_PAIR = re.compile(r"([A-Za-z]+)\s*=\s*\"?([-+0-9.eE]+|nan|inf)\"?")


def _xml(name: str, data: bytes) -> Found:
    if b"<!DOCTYPE" in data[:65536].upper() or b"<!ENTITY" in data[:65536].upper():
        raise ModelError(f"{name}: XML with a document type or entities, which model files "
                         "do not have; not read")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ModelError(f"{name}: malformed XML: {exc}") from None
    points = [el for el in root.iter() if el.tag.lower() in _POINT_TAGS]
    if not points:
        raise ModelError(f"{name}: XML without <point> or <vertex> elements, the XML model "
                         "formats read here")
    records = [_xml_values(name, el, k) for k, el in enumerate(points)]
    pos = np.array([[r["x"], r["y"], r["z"]] for r in records], dtype=np.float64)
    nrm = None
    if all("nx" in r and "ny" in r and "nz" in r for r in records):
        nrm = np.array([[r["nx"], r["ny"], r["nz"]] for r in records], dtype=np.float64)
    uv = None
    for a, b in _UV_NAMES:
        if all(a in r and b in r for r in records):
            uv = np.array([[r[a], r[b]] for r in records], dtype=np.float64)
            break
    tag = points[0].tag
    _check_count(name, root, len(points), tag)
    shape = root.get("type") or root.get("name") or ""
    return Found(pos, nrm, uv, layout=f"XML, <{root.tag}> of <{tag}> elements"
                 + (f" (type {quote(shape, 30)})" if shape else ""))


def _xml_values(name: str, el: ET.Element, k: int) -> dict[str, float]:
    raw = {key.lower(): value for key, value in el.attrib.items()}
    if "x" not in raw and el.text:
        pairs = _PAIR.findall(el.text)
        if pairs:
            raw = {key.lower(): value for key, value in pairs}
        else:
            words = el.text.replace(",", " ").replace(";", " ").split()
            raw = dict(zip(("x", "y", "z", "nx", "ny", "nz", "u", "v"), words, strict=False))
    out = {}
    for key, value in raw.items():
        try:
            out[key] = float(value)
        except ValueError:
            if key in ("x", "y", "z", "nx", "ny", "nz", "u", "v", "s", "t"):
                raise ModelError(f"{name}: <{el.tag}> {k}: {key}={quote(value, 30)} is not a "
                                 "number") from None
    missing = [c for c in "xyz" if c not in out]
    if missing:
        raise ModelError(f"{name}: <{el.tag}> {k} has no {', '.join(missing)}")
    return out


def _check_count(name: str, root: ET.Element, n: int, tag: str) -> None:
    for el in (root, *root):
        for key, value in el.attrib.items():
            if key.lower() not in _COUNT_ATTRS:
                continue
            try:
                count = float(value)
            except ValueError:
                continue
            if count.is_integer() and int(count) in (n, n // 3 if n % 3 == 0 else -1):
                return
            raise ModelError(f"{name}: <{el.tag} {key}=\"{value}\"> but {n:,} <{tag}> "
                             "elements in it")


# --- binary ----------------------------------------------------------------------------------

_RECORDS = (3, 8, 6, 5)
_COLUMNS = {3: "x y z", 5: "x y z u v", 6: "x y z nx ny nz", 8: "x y z nx ny nz u v"}


def _binary(name: str, data: bytes) -> Found:
    if len(data) < 4:
        raise ModelError(f"{name}: {len(data)} bytes, too short for a model")
    n = int.from_bytes(data[:4], "little", signed=True)
    rest = len(data) - 4
    fits = []
    for per, counted in ((1, "vertices"), (3, "triangles")):
        for k in _RECORDS:
            for size in (4, 8):
                if n > 0 and n * per * k * size == rest:
                    fits.append((k, size, counted))
    tried = ("a 32-bit count of vertices or triangles, then float32 or float64 records of "
             "3, 5, 6 or 8 values")
    if not fits and (found := _float_sections(data, n)) is not None:
        return found
    if not fits:
        raise ModelError(f"{name}: {NEITHER}: binary, {len(data):,} bytes, where {tried} "
                         f"would take 4 + a multiple of the count ({n:,}){command_hint(name)}")
    sane = [f for f in fits if _plausible(np.frombuffer(data, f"<f{f[1]}", offset=4)
                                          .reshape(-1, f[0]))]
    if not sane:
        raise ModelError(f"{name}: binary: no reading as {tried} gives finite coordinates of "
                         f"a sensible size{command_hint(name)}")
    if len(sane) > 1:
        shown = " or ".join(f"{k} float{8 * s} values a vertex" for k, s, _ in sane)
        raise ModelError(f"{name}: binary: ambiguous, {shown} fit the count {n:,} and the "
                         f"size alike{command_hint(name)}")
    k, size, counted = sane[0]
    block = np.frombuffer(data, f"<f{size}", offset=4).reshape(-1, k).astype(np.float64)
    nrm = block[:, 3:6] if k in (6, 8) else None
    uv = block[:, 3:5] if k == 5 else block[:, 6:8] if k == 8 else None
    return Found(block[:, :3], nrm, uv, layout=f"binary, a 32-bit count of {counted}, then "
                 f"float{8 * size} records ({_COLUMNS[k]})")


def _float_sections(data: bytes, n: int) -> Found | None:
    """A 32-bit count of floats, then that many float32 of positions, as many of normals,
    then texture coordinates (2 a vertex; a section that is short, as one group's spheres
    have it, is dropped); None where the file is not that, or its numbers not coordinates.
    (No reading of _binary's fits a file of this size: 8 to 10.7 bytes per counted float.)"""
    rest = (len(data) - 4) // 4
    if n <= 0 or n % 3 or (len(data) - 4) % 4 or not 2 * n <= rest <= 2 * n + 2 * n // 3:
        return None
    values = np.frombuffer(data, "<f4", offset=4).astype(np.float64)
    pos, nrm = values[:n].reshape(-1, 3), values[n:2 * n].reshape(-1, 3)
    finite = np.isfinite(nrm).all(axis=1)
    if not _plausible(pos) or finite.mean() < 0.9 or (np.abs(nrm[finite]) > 1e3).any():
        return None
    notes = []
    with np.errstate(all="ignore"):
        unit = np.abs(np.linalg.norm(nrm, axis=1) - 1) < 1e-2
    if not unit.all():
        notes.append(f"{int((~unit).sum()):,} of its {len(nrm):,} normals are not unit "
                     "vectors: all computed")
        nrm = None  # type: ignore[assignment]
    uv = None
    if rest == 2 * n + 2 * n // 3:
        uv = values[2 * n:].reshape(-1, 2)
    elif rest > 2 * n:
        notes.append(f"texture coordinates for {(rest - 2 * n) // 2:,} of its {n // 3:,} "
                     "vertices: dropped")
    return Found(pos, nrm, uv, layout="binary, a 32-bit count of floats, then float32 "
                 "sections (positions, normals, texture coordinates)", notes=notes)


def _plausible(block: np.ndarray) -> bool:
    """Whether ``block`` (records of one reading) looks like coordinates: finite, of a
    sensible size, no denormal noise, and unit normals where a record has them."""
    with np.errstate(all="ignore"):
        v = block.astype(np.float64)
        if not np.isfinite(v).all():
            return False
        a = np.abs(v)
        if (a > 1e7).any() or ((a > 0) & (a < 1e-20)).any():
            return False
        if block.shape[1] in (6, 8):
            length = np.linalg.norm(v[:, 3:6], axis=1)
            ok = (np.abs(length - 1) < 1e-2) | (length < 1e-6)
            return bool(ok.mean() > 0.99)
    return True


__all__ = ["kind_of", "read_course", "to_mesh"]
