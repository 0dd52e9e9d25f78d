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
* a line each for position, normal and texture coordinates of each vertex, no header;
* sections (all positions, then all normals, then all texture coordinates), each after
  its count line or a line naming it; a section of count 0 (no lines) is absent;
* a header ``VERTICES TRIANGLES [anything]`` (or a count line before each section), the
  vertices, the triangles' vertex indices (0- or 1-based, three a line or one), then
  optionally as many normals and texture coordinates as vertices;
* a few long lines: all positions, then optionally all indices, normals, coordinates;
* a count line, then all the vertices' numbers on one line (3, 5, 6 or 8 a vertex);
* vertex lines, then ``i`` lines of indices (``i0``, ``i12``; 0- or 1-based).

(The layouts with indices, or with one count for all sections, are foreign_layouts.py's.)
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
WIDTHS = {3: "x y z", 5: "x y z u v", 6: "x y z nx ny nz", 8: "x y z nx ny nz u v"}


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


def count_of(line: Line, values: np.ndarray, pair: bool = False) -> int | None:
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
    stray = next((r for r in recs if r.word and r.width and r.word != b"i"), None)
    if stray is not None:
        raise NotThis(f"line {stray.no} starts with {quote(stray.word.decode('latin-1'))}, "
                      "as no text format read here has it")
    rows = Rows(numbers(name, recs, joined), [r.width for r in recs])
    tried: list[str] = []
    from . import foreign_layouts as more  # (which imports this module's helpers)

    layouts = (more.i_lines,) if any(r.word == b"i" for r in recs) else (
        more.indexed, _per_line, _flags, more.attribute_lines, _sections, more.one_count,
        more.unheaded, more.long_lines, more.count_one_line)
    for layout in layouts:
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


def block_of(flat: np.ndarray, width: int) -> np.ndarray:
    return flat.reshape(-1, width)


def columns(width: int, block: np.ndarray) -> tuple[np.ndarray, np.ndarray | None,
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
        count = count_of(head[0], numbers(name, head))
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
    count = count_of(recs[0], rows[0], pair=True)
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
    if width not in (*WIDTHS, 9):
        raise NotThis(f"lines of {width} numbers")
    block = block_of(rows[skip:], width)
    if width == 9:
        block, what = block.reshape(-1, 3), "one triangle a line (x y z three times)"
    else:
        what = f"one vertex a line ({WIDTHS[width]})"
    n = len(block)
    if count is not None and count not in (n, n // 3, len(body), len(body) * 3):
        raise NotThis(f"the count line says {count:,}, the file has {n:,} vertices")
    if count is not None and count != n and count == n // 3:
        shown = "a triangle count line"
    pos, nrm, uv = columns(3 if width == 9 else width, block)
    return Found(pos, nrm, uv, layout=f"text, {shown + ', then ' if shown else ''}{what}")


def _flags(recs: list[Line], rows: Rows) -> Found:
    """a flags line, a count, then a line per attribute"""
    if len(recs) < 2 or recs[0].width != 3 or not set(rows[0].tolist()) <= {0.0, 1.0}:
        raise NotThis("no flags line (such as 1;1;1) first")
    count = count_of(recs[1], rows[1])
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
    marks = [i for i, r in enumerate(recs) if r.width == 0 or count_of(r, rows[i]) is not None]
    if not marks or marks[0] != 0:
        marks = [-1, *marks]
    out = []
    for k, i in enumerate(marks):
        end = marks[k + 1] if k + 1 < len(marks) else len(recs)
        count = count_of(recs[i], rows[i]) if i >= 0 and recs[i].width else None
        out.append((count, i + 1, end))
    return out


def _sections(recs: list[Line], rows: Rows) -> Found:
    """sections of positions, normals and coordinates"""
    every = _runs(recs, rows)
    runs = [r for r in every if not (r[0] == 0 and r[1] == r[2])]  # "0": none of this kind
    empty = len(every) - len(runs)
    if not (1 if empty else 2) <= len(runs) <= 3:
        raise NotThis(f"{len(runs)} sections, not 2 or 3")
    blocks = []
    for count, a, b in runs:
        widths = {r.width for r in recs[a:b]}
        if len(widths) != 1 or (count is not None and count != b - a):
            raise NotThis(f"line {recs[a - 1].no if a else 1}: a section whose lines do not "
                          "match its count or length")
        blocks.append(block_of(rows[a:b], widths.pop()))
    pos = blocks[0]
    if pos.shape[1] != 3 or any(len(b) != len(pos) for b in blocks):
        raise NotThis("sections of different lengths")
    nrm = next((b for b in blocks[1:] if b.shape[1] == 3), None)
    uv = next((b for b in blocks[1:] if b.shape[1] == 2), None)
    if sum(b is not None for b in (nrm, uv)) != len(blocks) - 1:
        raise NotThis("a section that is neither normals nor texture coordinates")
    return Found(pos, nrm, uv, layout="text, sections (positions, normals, texture "
                 "coordinates), each after its count"
                 + (f", {empty} of them empty (count 0)" if empty else ""))


__all__ = ["Found", "NotThis", "read_text"]
