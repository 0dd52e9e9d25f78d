"""Other groups' text layouts that list indices or put each kind of attribute apart: a
header of counts and an index section, one count for all sections, vertices then
indices without counts, a few long lines, a count then all vertices on one line, a line
each for position, normal and texture coordinates, vertices then ``i`` index lines.
foreign_text.read_text tries them with its own; each returns a ``Found`` or raises
``NotThis`` saying why it does not fit.
"""

from __future__ import annotations

import numpy as np

from .foreign_text import WIDTHS, Found, Line, NotThis, Rows, block_of, columns, count_of


def indexed(recs: list[Line], rows: Rows) -> Found:
    """vertices, then triangles' indices"""
    first = rows[0]
    if recs[0].width in (2, 3) and len(first) >= 2 and all(float(v).is_integer()
                                                           for v in first[:2]):
        nv, nt, skip = int(first[0]), int(first[1]), 1
        header = "a header line (vertices, triangles)"
    else:
        count = count_of(recs[0], first)
        if count is None:
            raise NotThis("no header line of counts")
        nv, nt, skip, header = count, -1, 1, "a vertex count line"
    width = recs[skip].width if len(recs) > skip else 0
    if width not in WIDTHS or len(recs) < skip + nv:
        raise NotThis(f"no {nv:,} vertex lines after the header")
    if any(r.width != width for r in recs[skip:skip + nv]):
        raise NotThis(f"not {nv:,} vertex lines of {width} numbers after the header")
    verts = block_of(rows[skip:skip + nv], width)
    at = skip + nv
    if nt < 0:
        count = count_of(recs[at], rows[at]) if at < len(recs) else None
        if count is None:
            raise NotThis("no index count after the vertices")
        at += 1
        per = recs[at].width if at < len(recs) else 0
        left = len(recs) - at  # the count counts indices, or (three a line) triangles
        nt = count // 3 if per == 1 or left not in (count, count + nv, count + 2 * nv) \
            else count
    per = recs[at].width if at < len(recs) else 0
    lines_ = nt * 3 if per == 1 else nt
    if per not in (1, 3) or len(recs) < at + lines_ or any(
            r.width != per for r in recs[at:at + lines_]):
        raise NotThis(f"no {nt:,} triangles' indices after the {nv:,} vertices")
    idx = rows[at:at + lines_]
    at += lines_
    pos, nrm, uv = columns(width, verts)
    extra = [block_of(rows[a:b], recs[a].width) for a, b in ((at, at + nv), (at + nv, at + 2 * nv))
             if b <= len(recs) and all(r.width == recs[a].width for r in recs[a:b])]
    for block in extra:
        if block.shape[1] == 3 and nrm is None:
            nrm = block
        elif block.shape[1] == 2 and uv is None:
            uv = block
    used = at + nv * len(extra)
    if used != len(recs):
        raise NotThis(f"{len(recs) - used:,} lines more than the header's counts take")
    faces, base = _base(idx, nv)
    return Found(pos, nrm, uv, faces, layout=f"text, {header}, vertices, then {base} "
                 "indices" + (", normals, texture coordinates" if extra else ""))


def _base(idx: np.ndarray, nv: int) -> tuple[np.ndarray, str]:
    """Faces from the indices ``idx`` of ``nv`` vertices, and whether they were 0- or
    1-based: the reading that uses every vertex (NotThis when neither or both do)."""
    if idx.size == 0 or (idx != np.round(idx)).any() or idx.size % 3:
        raise NotThis("indices that are not whole numbers in threes")
    ints = idx.astype(np.int64)
    lo, hi = int(ints.min()), int(ints.max())
    if lo == 0 and hi < nv:
        return ints.reshape(-1, 3), "0-based"
    if lo >= 1 and hi == nv:
        return (ints - 1).reshape(-1, 3), "1-based"
    if lo >= 1 and hi < nv:
        raise NotThis(f"indices {lo}..{hi} of {nv:,} vertices, 0- or 1-based alike "
                      "(ambiguous)")
    raise NotThis(f"indices {lo}..{hi} out of range for {nv:,} vertices")


def long_lines(recs: list[Line], rows: Rows) -> Found:
    """a few long lines (positions, indices, normals, coordinates)"""
    if len(recs) > 4 or rows[0].size % 3 or rows[0].size < 9:
        raise NotThis("not a few lines of many numbers")
    pos = rows[0].reshape(-1, 3)
    n = len(pos)
    faces, nrm, uv, base = None, None, None, ""
    for row in (rows[i] for i in range(1, len(rows))):
        if row.size == 3 * n and nrm is None and not (faces is None and _whole(row, n)):
            nrm = row.reshape(-1, 3)
        elif row.size == 2 * n and uv is None:
            uv = row.reshape(-1, 2)
        elif faces is None and nrm is None and uv is None:
            faces, base = _base(row, n)
        else:
            raise NotThis(f"a line of {row.size:,} numbers for {n:,} positions")
    return Found(pos, nrm, uv, faces, layout="text, a line of all positions"
                 + (f", a line of {base} indices" if faces is not None else "")
                 + (", a line of normals" if nrm is not None else "")
                 + (", a line of texture coordinates" if uv is not None else ""))


def _whole(row: np.ndarray, n: int) -> bool:
    return bool((row == np.round(row)).all() and row.min() >= 0 and row.max() <= n)


def one_count(recs: list[Line], rows: Rows) -> Found:
    """one count, then positions, normals and texture coordinates"""
    count = count_of(recs[0], rows[0])
    if count is None or count == 0:
        raise NotThis("no count line first")
    body = recs[1:]
    if len(body) < count or any(r.width != 3 for r in body[:count]):
        raise NotThis(f"not {count:,} position lines after the count")
    pos = block_of(rows[1:count + 1], 3)
    nrm = None
    at = count + 1
    if len(recs) >= at + count and all(r.width == 3 for r in recs[at:at + count]):
        nrm, at = block_of(rows[at:at + count], 3), at + count
    rest = rows[at:]
    if rest.size not in (0, 2 * count) or (nrm is None and rest.size == 0):
        raise NotThis(f"{rest.size:,} numbers after the positions and normals, not "
                      f"{2 * count:,} texture coordinates")
    uv = rest.reshape(-1, 2) if rest.size else None
    return Found(pos, nrm, uv, layout="text, a vertex count, then all positions, all "
                 "normals" + (", all texture coordinates" if uv is not None else ""))


def unheaded(recs: list[Line], rows: Rows) -> Found:
    """vertices, then indices one a line, no counts"""
    width = recs[0].width
    nv = next((i for i, r in enumerate(recs) if r.width != width), len(recs))
    if width not in WIDTHS or nv == len(recs) or recs[nv].width != 1:
        raise NotThis("no run of vertex lines followed by one index a line")
    ni = next((i for i, r in enumerate(recs[nv:], nv) if r.width != 1), len(recs)) - nv
    faces, base = _base(rows[nv:nv + ni], nv)
    pos, nrm, uv = columns(width, block_of(rows[:nv], width))
    at = nv + ni
    for want in (3, 2):
        if at + nv <= len(recs) and all(r.width == want for r in recs[at:at + nv]):
            block, at = block_of(rows[at:at + nv], want), at + nv
            nrm, uv = (block, uv) if want == 3 else (nrm, block)
    if at != len(recs):
        raise NotThis(f"line {recs[at].no}: more than vertices, indices, normals and "
                      "texture coordinates")
    return Found(pos, nrm, uv, faces, layout=f"text, vertices, then {base} indices one a "
                 "line" + (", normals" if nrm is not None else "")
                 + (", texture coordinates" if uv is not None else ""))


def count_one_line(recs: list[Line], rows: Rows) -> Found:
    """a count, then all vertices on one line"""
    count = count_of(recs[0], rows[0])
    if count is None or count == 0 or len(recs) != 2:
        raise NotThis("not a count line and one line of numbers")
    size = rows[1].size
    width = size // count if size % count == 0 else 0
    if width not in WIDTHS:
        raise NotThis(f"{size:,} numbers on the line for a count of {count:,}, not 3, 5, 6 or "
                      "8 a vertex")
    pos, nrm, uv = columns(width, block_of(rows[1], width))
    return Found(pos, nrm, uv, layout=f"text, a vertex count line, then all vertices on one "
                 f"line ({WIDTHS[width]})")


#: The lines of a vertex where each attribute has its own line: their widths.
_ATTRIBUTE_LINES = {(3, 3, 2): "position, normal, texture coordinates",
                    (3, 2): "position, texture coordinates"}


def attribute_lines(recs: list[Line], rows: Rows) -> Found:
    """a line each for position, normal and texture coordinates"""
    count = count_of(recs[0], rows[0])
    skip = 1 if count is not None else 0
    widths = np.fromiter((r.width for r in recs[skip:]), np.int64, len(recs) - skip)
    pattern = next((p for p in _ATTRIBUTE_LINES if len(widths) and len(widths) % len(p) == 0
                    and (widths.reshape(-1, len(p)) == np.asarray(p)).all()), None)
    if pattern is None:
        raise NotThis("lines that do not repeat 3, 3 and 2 (or 3 and 2) numbers")
    k, shown = len(pattern), _ATTRIBUTE_LINES[pattern]
    n = len(widths) // k
    if count is not None and count not in (n, n // 3):
        raise NotThis(f"the count line says {count:,}, the file has {n:,} vertices")
    flat = rows[skip:].reshape(n, sum(pattern))
    nrm = flat[:, 3:6] if k == 3 else None
    return Found(flat[:, :3], nrm, flat[:, -2:], layout="text, "
                 + ("a vertex count line, then " if skip else "") + f"a line each for {shown}")


def i_lines(recs: list[Line], rows: Rows) -> Found:
    """vertex lines, then 'i' lines of indices"""
    nv = next((k for k, r in enumerate(recs) if r.word == b"i"), len(recs))
    skip = 1 if nv > 1 and recs[0].width == 1 and count_of(recs[0], rows[0]) == nv - 1 else 0
    widths = {r.width for r in recs[skip:nv]}
    if len(widths) != 1 or (width := widths.pop()) not in WIDTHS:
        raise NotThis(f"not {nv - skip:,} vertex lines of 3, 5, 6 or 8 numbers before the "
                      "first 'i' line")
    stray = next((r for r in recs[nv:] if r.word != b"i" or not r.width), None)
    if stray is not None:
        raise NotThis(f"line {stray.no}: not an 'i' line of indices among them")
    faces, base = _base(rows[nv:], nv - skip)
    pos, nrm, uv = columns(width, block_of(rows[skip:nv], width))
    return Found(pos, nrm, uv, faces, layout=f"text, vertices ({WIDTHS[width]}), then {base} "
                 "indices on 'i' lines")


__all__ = ["attribute_lines", "count_one_line", "i_lines", "indexed", "long_lines",
           "one_count", "unheaded"]
