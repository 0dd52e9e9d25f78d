"""Other groups' text model formats: which layout a file is in, and its numbers.

A file is read as lines of numbers. Commas, semicolons, parentheses, brackets and braces
separate numbers as blanks do (``1,0,0``, ``1;0;0``, ``(1, 0, 0)``, ``x y z, nx ny nz, u
v``); blank lines and ``//`` or ``#`` comments are skipped. A line may start with a word:
``v``/``p`` (a position), ``n``/``vn`` (a normal), ``t``/``vt`` (texture coordinates); a
first line holding only a word is the model's name. The layouts, tried in this order
(``read_text``; each names why it does not fit, for the one-line refusal):

* prefixed lines: ``v``/``p``, ``n``, ``t`` lines, the k-th of each kind one vertex;
* one vertex a line (3: x y z, 5: x y z u v, 6: x y z nx ny nz, 8: all) or one triangle a
  line (9 numbers), after an optional count line (``19200``, ``# 19200``, ``19200.0``, a
  count and a flag), which must count the vertices (or the triangles);
* a line each for position, normal and texture coordinates of each vertex, after a flags
  line (``1;1;1``: positions, normals, texture coordinates) and a count;
* sections (all positions, then all normals, then all texture coordinates), each after
  its count line or a line naming it;
* a header ``VERTICES TRIANGLES [anything]`` (or a count line before each section), the
  vertices, the triangles' vertex indices (0- or 1-based, three a line or one), then
  optionally as many normals and texture coordinates as vertices;
* a few long lines: all positions, then optionally all indices, normals, coordinates.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple, overload

import numpy as np

from .errors import ModelError, quote

_SEPARATORS = bytes.maketrans(b",;()[]{}\t", b"         ")
_BLANKS = bytes.maketrans(b",;()[]{}\t\r\f\v", b"            ")
#: What a file of nothing but numbers and separators holds: all it holds is deleted.
_PLAIN = b"0123456789+-.eE ,;()[]{}\t\r\n\f\v"


class _Again(Exception):
    """A file of plain numbers holds something else after all: read it line by line."""
_WORD = re.compile(rb"([A-Za-z_][A-Za-z_]*)\s*[:=]?\s*")
_NUMERIC_WORDS = (b"nan", b"inf", b"infinity")
_WINDOWS_NAN = re.compile(rb"(?i)1\.#(IND|QNAN|SNAN|INF)0*|nan\((ind|snan)\)")
POSITION, NORMAL, TEXCOORD = (b"v", b"p"), (b"n", b"vn"), (b"t", b"vt")
#: What a vertex line of each width holds: (position, normal, texture coordinates) columns.
_WIDTHS = {3: "x y z", 5: "x y z u v", 6: "x y z nx ny nz", 8: "x y z nx ny nz u v"}


@dataclass
class Found:
    """What a reader found: float64 positions (N, 3), normals (N, 3) or None, texture
    coordinates (N, 2) or None, int64 faces (M, 3) or None (each three consecutive
    vertices a triangle), and the layout in words for ``generator info``."""

    positions: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    faces: np.ndarray | None = None
    layout: str = ""
    notes: list[str] = field(default_factory=list)


class NotThis(Exception):
    """This layout does not fit the file; the message says why (a few words)."""


class Line(NamedTuple):
    no: int          # 1-based line number in the file
    word: bytes      # the leading word, lower case ("" if none)
    width: int       # how many numbers follow it
    text: bytes      # the numbers, separators turned to blanks ("" when read in one pass)


def lines(data: bytes) -> tuple[list[Line], bytes | None]:
    """The file's non-blank, non-comment lines, and (for a file of nothing but numbers and
    separators, read in one pass without looking at each line in Python) all its numbers
    separated by blanks; None for other files, whose lines carry their own numbers."""
    if not data.translate(None, _PLAIN):
        text = data.translate(_BLANKS)
        arr = np.frombuffer(text, np.uint8)
        newlines = np.flatnonzero(arr == 10)
        token = arr > 32
        start = token.copy()
        start[1:] &= ~token[:-1]
        line = np.searchsorted(newlines, np.flatnonzero(start))  # 0-based line of each token
        counts = np.bincount(line, minlength=len(newlines) + 1)
        used = np.flatnonzero(counts)
        return [Line(no, b"", width, b"") for no, width in
                zip((used + 1).tolist(), counts[used].tolist(), strict=True)], text
    return _lines(data), None


def _lines(data: bytes) -> list[Line]:
    out: list[Line] = []
    for no, raw in enumerate(data.split(b"\n"), 1):
        s = raw.strip()
        if not s or s.startswith((b"//", b"--", b"%")):
            continue
        if s.startswith(b"#"):
            rest = s[1:].strip()
            if out or not re.fullmatch(rb"\d+(\.0*)?", rest):
                continue  # a comment (only "# 19200" first is a count)
            s = rest
        word = b""
        m = _WORD.match(s)
        if m and m.group(1).lower() not in _NUMERIC_WORDS:
            word, s = m.group(1).lower(), s[m.end():]
        text = s.translate(_SEPARATORS)
        out.append(Line(no, word, len(text.split()), text))
    return out


def numbers(name: str, body: list[Line], joined: bytes | None = None) -> np.ndarray:
    """All the numbers of ``body`` (``joined``: all of them, blank-separated, where
    ``lines`` gave them), float64; ModelError naming the first line that holds something
    else (NotThis when ``joined`` holds something else: ask again without)."""
    if joined is None:
        joined = b" ".join(line.text for line in body)
        fast = False
    else:
        fast = True
    want = sum(line.width for line in body)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = np.fromstring(joined, dtype=np.float64, sep=" ")
    except ValueError:
        values = np.zeros(0)
    if values.size == want:
        return values
    if fast:
        raise _Again
    for line in body:
        for token in line.text.split():
            try:
                float(token)
            except ValueError:
                raise ModelError(f"{name}: line {line.no}: {quote(token.decode('latin-1'))} is not "
                                 "a number") from None
    raise ModelError(f"{name}: malformed numbers")


def _count(line: Line, values: np.ndarray, pair: bool = False) -> int | None:
    """The count a count line gives (a whole number alone, or with a flag after it where
    ``pair``), else None."""
    if line.word or line.width not in ((1, 2) if pair else (1,)) or values.size == 0:
        return None
    v = float(values[0])
    return int(v) if v.is_integer() and 0 <= v < 2**40 else None


def _nan_or_inf(m: re.Match[bytes]) -> bytes:
    return b"inf" if (m.group(1) or b"").upper() == b"INF" else b"nan"


def read_text(name: str, data: bytes) -> Found:
    """The layout ``data`` is in and its arrays; ModelError when none fits, naming what
    was tried and why each does not fit, or what is ambiguous."""
    if b"#" in data or b"(" in data:  # Windows' printf of a NaN or an infinity
        data = _WINDOWS_NAN.sub(_nan_or_inf, data)
    recs, joined = lines(data)
    try:
        return _read_lines(name, recs, joined)
    except _Again:
        return _read_lines(name, _lines(data), None)


def _read_lines(name: str, recs: list[Line], joined: bytes | None) -> Found:
    if not recs:
        raise NotThis("no numbers in it")
    words = {r.word for r in recs}
    if words & set(POSITION + NORMAL + TEXCOORD):
        return _prefixed(name, recs)
    name_line = ""
    if recs[0].word and recs[0].width == 0:
        name_line, recs = recs[0].word.decode("latin-1"), recs[1:]
    if not recs:
        raise NotThis("no numbers in it")
    stray = next((r for r in recs if r.word and r.width), None)
    if stray is not None:
        raise NotThis(f"line {stray.no} starts with {quote(stray.word.decode('latin-1'))}, "
                      "as no text format read here has it")
    rows = Rows(numbers(name, recs, joined), [r.width for r in recs])
    tried: list[str] = []
    for layout in (_indexed, _per_line, _flags, _sections, _one_count, _unheaded,
                   _long_lines):
        try:
            found = layout(recs, rows)
        except NotThis as exc:
            tried.append(f"{layout.__doc__}: {exc}")
            continue
        if name_line:
            found.layout += f", named {name_line!r}"
        return found
    raise NotThis(f"tried {'; '.join(tried)}")


class Rows:
    """The numbers of each line: ``rows[i]`` those of line i, ``rows[a:b]`` those of lines
    a to b-1 in one flat array (a view: the lines' numbers are consecutive)."""

    def __init__(self, values: np.ndarray, widths: list[int]) -> None:
        self.values = values
        self.ends = np.cumsum(np.asarray(widths, dtype=np.int64))
        self.starts = self.ends - np.asarray(widths, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.ends)

    @overload
    def __getitem__(self, key: int) -> np.ndarray: ...
    @overload
    def __getitem__(self, key: slice) -> np.ndarray: ...

    def __getitem__(self, key: int | slice) -> np.ndarray:
        if isinstance(key, slice):
            a, b, _ = key.indices(len(self.ends))
            if a >= b:
                return self.values[:0]
            return self.values[self.starts[a]:self.ends[b - 1]]
        return self.values[self.starts[key]:self.ends[key]]


def _block(flat: np.ndarray, width: int) -> np.ndarray:
    return flat.reshape(-1, width)


def _split(width: int, block: np.ndarray) -> tuple[np.ndarray, np.ndarray | None,
                                                   np.ndarray | None]:
    """(positions, normals, uvs) of vertex rows of ``width`` numbers."""
    if width == 3:
        return block, None, None
    if width == 5:
        return block[:, :3], None, block[:, 3:5]
    if width == 6:
        return block[:, :3], block[:, 3:6], None
    return block[:, :3], block[:, 3:6], block[:, 6:8]


def _prefixed(name: str, recs: list[Line]) -> Found:
    kinds: dict[str, list[Line]] = {"position": [], "normal": [], "texcoord": []}
    if recs[0].word not in (*POSITION, *NORMAL, *TEXCOORD) and recs[0].width == 0:
        recs = recs[1:]  # the model's name
    head = [r for r in recs if not r.word]
    for r in recs:
        kind = ("position" if r.word in POSITION else "normal" if r.word in NORMAL else
                "texcoord" if r.word in TEXCOORD else None)
        if kind is None and r.word:
            raise ModelError(f"{name}: line {r.no}: a line starting with "
                             f"{quote(r.word.decode('latin-1'))} among v, n and t lines")
        if kind is not None:
            kinds[kind].append(r)
    pos_lines = kinds["position"]
    if not pos_lines:
        raise ModelError(f"{name}: normals or texture coordinates but no 'v' position lines")
    arrays = {}
    for kind, want in (("position", (3, 4)), ("normal", (3,)), ("texcoord", (2, 3))):
        got = kinds[kind]
        bad = next((r for r in got if r.width not in want), None)
        if bad is not None:
            raise ModelError(f"{name}: line {bad.no}: a {kind} line of {bad.width} numbers, not "
                             f"{' or '.join(map(str, want))}")
        if got and len(got) != len(pos_lines):
            raise ModelError(f"{name}: {len(got):,} {kind} lines for {len(pos_lines):,} "
                             "positions")
        if got:
            width = got[0].width
            if any(r.width != width for r in got):
                raise ModelError(f"{name}: {kind} lines of different lengths")
            arrays[kind] = numbers(name, got).reshape(-1, width)
    if len(head) > 1 or (head and head[0].width != 1):
        raise ModelError(f"{name}: line {head[0].no}: numbers without a v, n or t before them")
    if head:
        count = _count(head[0], numbers(name, head))
        if count not in (len(pos_lines), len(pos_lines) // 3):
            raise ModelError(f"{name}: the count line says {count}, the file has "
                             f"{len(pos_lines):,} 'v' lines")
    uv = arrays.get("texcoord")
    kinds_found = " ".join(k for k, w in (("v", "position"), ("n", "normal"), ("t", "texcoord"))
                           if w in arrays)
    return Found(arrays["position"][:, :3], arrays.get("normal"),
                 uv[:, :2] if uv is not None else None,
                 layout=f"text, lines prefixed {kinds_found}")


def _header_count(recs: list[Line], rows: Rows) -> tuple[int | None, str, int]:
    """(the count of a leading count line or None, how it is written, lines it takes)."""
    count = _count(recs[0], rows[0], pair=True)
    if count is None and recs[0].width == 3 and len(recs) > 1 and recs[1].width != 3:
        first = float(rows[0][0])  # "36 18 0.707107" before lines of another width
        if first.is_integer():
            return int(first), "a header line", 1
    if count is None:
        return None, "", 0
    shown = "a count and a flag" if recs[0].width == 2 else "a vertex count line"
    return count, shown, 1


def _per_line(recs: list[Line], rows: Rows) -> Found:
    """one vertex (or triangle) a line"""
    count, shown, skip = _header_count(recs, rows)
    body = recs[skip:]
    widths = {r.width for r in body}
    if len(widths) != 1:
        few = sorted(widths)[:4]
        raise NotThis(f"lines of {', '.join(map(str, few))} numbers")
    width = widths.pop()
    if width not in (*_WIDTHS, 9):
        raise NotThis(f"lines of {width} numbers")
    block = _block(rows[skip:], width)
    if width == 9:
        block, what = block.reshape(-1, 3), "one triangle a line (x y z three times)"
    else:
        what = f"one vertex a line ({_WIDTHS[width]})"
    n = len(block)
    if count is not None and count not in (n, n // 3, len(body), len(body) * 3):
        raise NotThis(f"the count line says {count:,}, the file has {n:,} vertices")
    if count is not None and count != n and count == n // 3:
        shown = "a triangle count line"
    pos, nrm, uv = _split(3 if width == 9 else width, block)
    return Found(pos, nrm, uv, layout=f"text, {shown + ', then ' if shown else ''}{what}")


def _flags(recs: list[Line], rows: Rows) -> Found:
    """a flags line, a count, then a line per attribute"""
    if len(recs) < 2 or recs[0].width != 3 or not set(rows[0].tolist()) <= {0.0, 1.0}:
        raise NotThis("no flags line (such as 1;1;1) first")
    count = _count(recs[1], rows[1])
    if count is None:
        raise NotThis("no count after the flags line")
    on = [bool(f) for f in rows[0]]
    pattern = [w for w, o in zip((3, 3, 2), on, strict=True) if o]
    body = recs[2:]
    if not on[0] or len(body) != count * len(pattern):
        raise NotThis(f"{len(body):,} lines, not {count:,} vertices of {len(pattern)} lines")
    if any(r.width != pattern[i % len(pattern)] for i, r in enumerate(body)):
        raise NotThis("the lines do not repeat position, normal, texture coordinates")
    flat = rows[2:].reshape(count, sum(pattern))
    nrm = flat[:, 3:6] if on[1] else None
    uv = flat[:, -2:] if on[2] else None
    return Found(flat[:, :3], nrm, uv, layout="text, a flags line and a count, then a line "
                 "each for position, normal and texture coordinates")


def _runs(recs: list[Line], rows: Rows) -> list[tuple[int | None, int, int]]:
    """Sections: (the count that starts it or None, first line, end line) of each run of
    lines between count lines or lines naming a section."""
    marks = [i for i, r in enumerate(recs) if r.width == 0 or _count(r, rows[i]) is not None]
    if not marks or marks[0] != 0:
        marks = [-1, *marks]
    out = []
    for k, i in enumerate(marks):
        end = marks[k + 1] if k + 1 < len(marks) else len(recs)
        count = _count(recs[i], rows[i]) if i >= 0 and recs[i].width else None
        out.append((count, i + 1, end))
    return out


def _sections(recs: list[Line], rows: Rows) -> Found:
    """sections of positions, normals and coordinates"""
    runs = _runs(recs, rows)
    if not 2 <= len(runs) <= 3:
        raise NotThis(f"{len(runs)} sections, not 2 or 3")
    blocks = []
    for count, a, b in runs:
        widths = {r.width for r in recs[a:b]}
        if len(widths) != 1 or (count is not None and count != b - a):
            raise NotThis(f"line {recs[a - 1].no if a else 1}: a section whose lines do not "
                          "match its count or length")
        blocks.append(_block(rows[a:b], widths.pop()))
    pos = blocks[0]
    if pos.shape[1] != 3 or any(len(b) != len(pos) for b in blocks):
        raise NotThis("sections of different lengths")
    nrm = next((b for b in blocks[1:] if b.shape[1] == 3), None)
    uv = next((b for b in blocks[1:] if b.shape[1] == 2), None)
    if sum(b is not None for b in (nrm, uv)) != len(blocks) - 1:
        raise NotThis("a section that is neither normals nor texture coordinates")
    return Found(pos, nrm, uv, layout="text, sections (positions, normals, texture "
                 "coordinates), each after its count")


def _indexed(recs: list[Line], rows: Rows) -> Found:
    """vertices, then triangles' indices"""
    first = rows[0]
    if recs[0].width in (2, 3) and len(first) >= 2 and all(float(v).is_integer()
                                                           for v in first[:2]):
        nv, nt, skip = int(first[0]), int(first[1]), 1
        header = "a header line (vertices, triangles)"
    else:
        count = _count(recs[0], first)
        if count is None:
            raise NotThis("no header line of counts")
        nv, nt, skip, header = count, -1, 1, "a vertex count line"
    width = recs[skip].width if len(recs) > skip else 0
    if width not in _WIDTHS or len(recs) < skip + nv:
        raise NotThis(f"no {nv:,} vertex lines after the header")
    if any(r.width != width for r in recs[skip:skip + nv]):
        raise NotThis(f"not {nv:,} vertex lines of {width} numbers after the header")
    verts = _block(rows[skip:skip + nv], width)
    at = skip + nv
    if nt < 0:
        count = _count(recs[at], rows[at]) if at < len(recs) else None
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
    pos, nrm, uv = _split(width, verts)
    extra = [_block(rows[a:b], recs[a].width) for a, b in ((at, at + nv), (at + nv, at + 2 * nv))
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


def _long_lines(recs: list[Line], rows: Rows) -> Found:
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


def _one_count(recs: list[Line], rows: Rows) -> Found:
    """one count, then positions, normals and texture coordinates"""
    count = _count(recs[0], rows[0])
    if count is None or count == 0:
        raise NotThis("no count line first")
    body = recs[1:]
    if len(body) < count or any(r.width != 3 for r in body[:count]):
        raise NotThis(f"not {count:,} position lines after the count")
    pos = _block(rows[1:count + 1], 3)
    nrm = None
    at = count + 1
    if len(recs) >= at + count and all(r.width == 3 for r in recs[at:at + count]):
        nrm, at = _block(rows[at:at + count], 3), at + count
    rest = rows[at:]
    if rest.size not in (0, 2 * count) or (nrm is None and rest.size == 0):
        raise NotThis(f"{rest.size:,} numbers after the positions and normals, not "
                      f"{2 * count:,} texture coordinates")
    uv = rest.reshape(-1, 2) if rest.size else None
    return Found(pos, nrm, uv, layout="text, a vertex count, then all positions, all "
                 "normals" + (", all texture coordinates" if uv is not None else ""))


def _unheaded(recs: list[Line], rows: Rows) -> Found:
    """vertices, then indices one a line, no counts"""
    width = recs[0].width
    nv = next((i for i, r in enumerate(recs) if r.width != width), len(recs))
    if width not in _WIDTHS or nv == len(recs) or recs[nv].width != 1:
        raise NotThis("no run of vertex lines followed by one index a line")
    ni = next((i for i, r in enumerate(recs[nv:], nv) if r.width != 1), len(recs)) - nv
    faces, base = _base(rows[nv:nv + ni], nv)
    pos, nrm, uv = _split(width, _block(rows[:nv], width))
    at = nv + ni
    for want in (3, 2):
        if at + nv <= len(recs) and all(r.width == want for r in recs[at:at + nv]):
            block, at = _block(rows[at:at + nv], want), at + nv
            nrm, uv = (block, uv) if want == 3 else (nrm, block)
    if at != len(recs):
        raise NotThis(f"line {recs[at].no}: more than vertices, indices, normals and "
                      "texture coordinates")
    return Found(pos, nrm, uv, faces, layout=f"text, vertices, then {base} indices one a "
                 "line" + (", normals" if nrm is not None else "")
                 + (", texture coordinates" if uv is not None else ""))


__all__ = ["Found", "NotThis", "read_text"]
