"""``vkengine batch --report DIR``: a grading report, one folder a browser opens offline.

    DIR/index.html     one page: a summary by group and by scene, then a section per group
                       with each scene's render, reference and difference heat map
    DIR/img/           the images: full size and thumbnails (at most 256 px on the long side)
    DIR/results.csv    one row per scene and time (the columns: ``COLUMNS``)
    DIR/results.json   the same rows, the groups and a summary (docs/report-schema.json)

Rows are grouped by the first folder under the root of the command-line argument that named
the scene (a directory, a glob's folder part, a list file's or a scene file's folder), so
``vkengine batch submissions --compare REFDIR --report DIR`` groups by
``submissions/<group>/``. The page needs no network: its style and its small script (sort
by a header click, filter by text, expand a scene's objects) are inline, allowed by the
page's Content-Security-Policy by their hash and nothing else. Everything that comes from
the submissions (paths, names, error messages, warnings, object labels) is HTML-escaped,
and no script is embedded with data. Files are written under DIR only, under names made
here (``img/0007_render.png``), never from the scene paths; each is written to a temporary
file in its folder and renamed, so a symbolic link already there is replaced, not followed.

Pure Python: ``html``, ``csv``, ``json``, and Pillow and numpy for the pictures. The
thumbnails and heat maps are made in the batch's workers from each render while it is in
memory (``worker_pictures``: no image is decoded again); the heat maps are palette PNGs.
The files are written by a few threads.

The modules: this one groups the rows (``make_rows``), writes under DIR (``Folder``) and
writes the report (``write_report``); ``report_rows`` has the rows, the groups and the
results files, ``report_pictures`` the thumbnails and heat maps, ``report_html`` the page's
content and ``report_page`` its template (style, script, skeleton).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import json
import os
import re
import secrets
import tempfile
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from generator.inputs import read_input

from ..errors import EngineError
from .report_html import page
from .report_page import SCRIPT, STYLE  # noqa: F401  (importable from here too)
from .report_pictures import (  # noqa: F401  (importable from here too)
    THUMB,
    heat_index,
    heat_palette,
    make_pictures,
    read_picture,
    regions_picture,
    thumbnail,
    worker_pictures,
)
from .report_rows import (  # noqa: F401  (importable from here too)
    COLUMNS,
    STATUSES,
    WHERE,
    Group,
    Row,
    results_csv,
    results_json,
    summarise,
)

if TYPE_CHECKING:
    from .batch_plan import Job, Outcome

BROWSER_FORMATS = {".png", ".jpg", ".webp", ".bmp"}   # renders copied as they are
_SAFE_NAME = re.compile(r"(img/)?[a-z0-9_]+\.(png|jpg|webp|bmp|html|csv|json)")


# -- grouping the rows --------------------------------------------------------------------

def _has_magic(text: str) -> bool:
    return any(c in text for c in "*?[")


def _root(arg: str) -> Path:
    """The folder under which ``arg``'s scenes are grouped by their first folder."""
    if _has_magic(arg):
        parts = Path(arg).parts
        fixed = list(parts[:next(i for i, p in enumerate(parts) if _has_magic(p))])
        return Path(os.path.normpath(Path(*fixed))) if fixed else Path(".")
    p = Path(arg)
    try:
        folder = p.is_dir()
    except OSError:   # a name the system refuses (too long): planning has said so already
        folder = False
    return Path(os.path.normpath(p if folder else p.parent))


def _holding(scene: Path, roots: Sequence[Path]) -> Iterator[tuple[Path, tuple[str, ...]]]:
    """(root, ``scene``'s path parts within it) for each of ``roots`` that holds it, in order."""
    norm = Path(os.path.normpath(scene))
    for root in roots:
        try:
            rel = norm.relative_to(root)
        except ValueError:
            continue
        if rel.parts[:1] != ("..",):
            yield root, rel.parts


def grouping(scene: Path, roots: Sequence[Path]) -> tuple[str, str]:
    """(group, the scene's path within it): the first folder under the first root that
    holds the scene; a scene right in its root is in the root folder's group."""
    for root, parts in _holding(scene, roots):
        if len(parts) > 1:
            return parts[0], Path(*parts[1:]).as_posix()
        return (root.absolute().name or "/"), Path(*parts).as_posix()
    norm = Path(os.path.normpath(scene))
    return (norm.absolute().parent.name or "/"), norm.name


def group_folder(scene: Path, inputs: Sequence[str]) -> Path:
    """The folder of ``scene``'s group (the submission): the first folder under the root of
    the arguments that holds it, or that root for a scene right in it; a scene named
    alone, its own folder. A batch reads only files inside it (``Job.tree``)."""
    for root, parts in _holding(scene, [_root(a) for a in inputs]):
        if parts:
            return root / parts[0] if len(parts) > 1 else root
    return Path(os.path.normpath(scene)).parent


def where(error: str | None) -> tuple[str | None, int | None]:
    """(file, line) that a one-line error names first (``file:LINE: what``), else Nones."""
    m = WHERE.match(error or "")
    return (m.group("file"), int(m.group("line"))) if m else (None, None)


def make_rows(jobs: Sequence[Job], outcomes: Sequence[Outcome], inputs: Sequence[str],
              compared: bool | None = None) -> list[Row]:
    """A ``Row`` per job and time, in the batch's order; ``compared``: whether the batch
    had references (default: whether any scene found one). A row's verdict is its time's
    comparison (``Outcome.comparisons``); one at a time the batch did not render counts
    in the first row."""
    roots = [_root(a) for a in inputs]
    if compared is None:
        compared = any(j.reference is not None for j in jobs)
    rows = []
    for i, (job, out) in enumerate(zip(jobs, outcomes, strict=True)):
        group, scene = grouping(job.scene, roots)
        file, line = where(out.error)
        by_k = _comparisons_by_time(out.comparisons)
        for k, t in enumerate(job.times):
            c = by_k.get(k)
            if out.error is not None:
                status = "error"
            elif c is not None:
                status = "pass" if c["passed"] else "fail"
            elif k == 0 and job.reference is None and compared:
                status = "no reference"
            else:
                status = "rendered"
            c = c or {}
            rows.append(Row(
                i, k, group, scene, str(job.scene), t, status,
                passed=c.get("passed"), mae=c.get("mae"), iou=c.get("iou"),
                max_mae=c.get("max_mae"), min_iou=c.get("min_iou"), error=out.error,
                error_file=file, error_line=line, warnings=list(out.warnings),
                render_ms=1000 * out.seconds[k] if k < len(out.seconds) else None,
                objects=list(c.get("objects", [])), reason=c.get("reason", ""),
                failed_objects=list(c.get("failed_objects", [])),
                notes=list(c.get("notes", []))))
    return rows


def _comparisons_by_time(comparisons: Sequence[dict]) -> dict[int, dict]:
    """Time index -> its comparison; one at a time not rendered (``k`` None) is folded into
    the first time's (failing it when it failed, its reason after a ``t=T:``)."""
    by_k: dict[int, dict] = {}
    for c in comparisons:
        if c["k"] is not None:
            by_k.setdefault(c["k"], dict(c))
    for c in comparisons:
        if c["k"] is None:
            first = by_k.setdefault(0, {**c, "reason": "", "failed_objects": [],
                                        "notes": [], "passed": True})
            if not c["passed"]:
                first["passed"] = False
                first["reason"] = "; ".join(x for x in (first["reason"],
                                                       f"t={c['time']:g}: {c['reason']}") if x)
                first["failed_objects"] = [*first["failed_objects"], *c["failed_objects"]]
    return by_k


# -- writing under DIR only ---------------------------------------------------------------

class Folder:
    """The report folder: files are written only under it, under names made here."""

    def __init__(self, root: Path) -> None:
        try:
            root.mkdir(exist_ok=True)
        except OSError as exc:
            raise EngineError(f"--report {root}: cannot create it ({exc.strerror or exc})"
                              ) from None
        if not root.is_dir():
            raise EngineError(f"--report {root}: not a directory")
        self.root = root.resolve()
        img = self.root / "img"
        if img.is_symlink() or (img.exists() and not img.is_dir()):
            raise EngineError(f"--report {root}: {img} is not a folder (a link or a file); "
                              "remove it or choose another folder")
        try:
            img.mkdir(exist_ok=True)
        except OSError as exc:
            raise EngineError(_cannot_write(self.root, "img/", exc)) from None

    def write(self, name: str, write: Callable[[io.BufferedWriter], object]) -> str:
        """Write ``name`` (``img/x.png``, ``index.html``...) through a temporary file in
        its folder, renamed over it; returns ``name``."""
        if not _SAFE_NAME.fullmatch(name):
            raise ValueError(f"not a report file name: {name!r}")
        target = self.root / name
        if target.parent != self.root and (target.parent.is_symlink()
                                           or target.parent.resolve().parent != self.root):
            raise EngineError(f"--report: {target.parent} is not a folder of the report")
        tmp = ""
        try:
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".report-", suffix=".tmp")
            with os.fdopen(fd, "wb") as fh:
                write(fh)
            os.chmod(tmp, 0o644)
            os.replace(tmp, target)
        except BaseException as exc:
            if tmp:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
            if isinstance(exc, OSError):   # a full disk, a read-only folder: one line
                raise EngineError(_cannot_write(self.root, name, exc)) from None
            raise
        return name

    def remove(self, name: str) -> None:
        """Remove the report's file ``name`` where it exists (a link: the link only)."""
        if not _SAFE_NAME.fullmatch(name):
            raise ValueError(f"not a report file name: {name!r}")
        try:
            os.unlink(self.root / name)
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise EngineError(_cannot_write(self.root, name, exc)) from None

    def write_bytes(self, name: str, data: bytes) -> str:
        return self.write(name, lambda fh: fh.write(data))

    def copy(self, name: str, source: Path) -> str:
        """``source`` as ``name``: a hard link (renamed over ``name``, so nothing there is
        followed), or a copy where the file systems differ or links are refused."""
        if not _SAFE_NAME.fullmatch(name):
            raise ValueError(f"not a report file name: {name!r}")
        target = self.root / name
        tmp = target.parent / f".report-{secrets.token_hex(8)}.tmp"
        try:
            os.link(source, tmp)
            os.replace(tmp, target)
        except OSError:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            return self.write_bytes(name, read_input(source, "image"))
        return name

    def write_image(self, name: str, pixels: np.ndarray) -> str:
        from PIL import Image

        im = Image.fromarray(np.ascontiguousarray(pixels[..., :3]), "RGB")
        return self.write(name, lambda fh: im.save(fh, format="PNG", compress_level=1))



def _utf8(text: str) -> bytes:
    """``text`` as UTF-8, where a name that was not (a Latin-1 name from an old zip, carried
    by Python as surrogate escapes) shows its bytes escaped: ``gr\\xe9``. (results.json
    keeps them as JSON escapes, from which the name's bytes are recovered.)"""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace"
                                                            ).encode("utf-8")


def _cannot_write(root: Path, name: str, exc: OSError) -> str:
    import errno

    why = ("the file size limit (ulimit -f) was reached" if exc.errno == errno.EFBIG
           else exc.strerror or str(exc))
    return (f"--report {root}: cannot write {name} ({why}); the report is incomplete "
            "(its index.html is written last, after every other file)")


# -- the report ---------------------------------------------------------------------------

def write_report(folder: Path, jobs: Sequence[Job], outcomes: Sequence[Outcome],
                 inputs: Sequence[str], refdir: Path | None = None) -> Path:
    """Write the report of a batch (``jobs`` and their ``outcomes``, the command line's
    ``inputs``) into ``folder``; returns the path of its index.html. The pictures are the
    workers' (``Outcome.pictures``, see ``worker_pictures``) where they made them, else
    made here from the batch's images."""
    out = Folder(folder)
    # An earlier run's page goes first: a run that fails half-way leaves no page that
    # looks complete over a mix of old and new files.
    out.remove("index.html")
    rows = make_rows(jobs, outcomes, inputs, refdir is not None)
    refs = _write_references(out, jobs, outcomes)

    def one(row: Row) -> None:
        _write_pictures(out, row, jobs[row.index], outcomes[row.index], refs)

    with ThreadPoolExecutor(4) as pool:   # mostly file writes: the GIL is released
        list(pool.map(one, rows))
    groups = summarise(rows)
    generated = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    meta = {"generated": generated, "references": None if refdir is None else str(refdir),
            "inputs": list(inputs)}
    out.write("results.csv", lambda fh: fh.write(_utf8(results_csv(rows))))
    out.write("results.json", lambda fh: fh.write(
        json.dumps(results_json(rows, groups, meta), indent=1).encode("utf-8")))
    out.write("index.html", lambda fh: fh.write(_utf8(page(rows, groups, meta))))
    return out.root / "index.html"


@dataclass
class _References:
    """The references written into the report: each file (at each render size) once."""

    pictures: dict[tuple[str, int, int], tuple[int, np.ndarray | None]] = field(
        default_factory=dict)   # (file, w, h) -> (its number, its client area or None)
    ext: dict[int, str] = field(default_factory=dict)   # number -> its thumbnail's extension
    of: dict[tuple[int, int], tuple[str, int, int]] = field(
        default_factory=dict)   # (job, time index) -> its key

    def for_row(self, row: Row) -> tuple[int, np.ndarray | None] | None:
        key = self.of.get((row.index, row.k))
        return None if key is None else self.pictures.get(key)


def _render_size(job: Job, outcome: Outcome) -> tuple[int, int] | None:
    """(width, height) of a job's first render: the worker's pictures', else its file's."""
    if outcome.pictures:
        return outcome.pictures[0]["size"]
    img = read_picture(job.outputs[0]) if outcome.seconds else None
    return None if img is None else (img.shape[1], img.shape[0])


def _write_references(out: Folder, jobs: Sequence[Job], outcomes: Sequence[Outcome]
                      ) -> _References:
    """Each reference file (at each render size) cropped and written once."""
    from .compare_measures import client_area

    refs = _References()
    for i, job in enumerate(jobs):
        size = _render_size(job, outcomes[i]) if outcomes[i].seconds else None
        if size is None:
            continue
        for k, c in _comparisons_by_time(outcomes[i].comparisons).items():
            reference = Path(c["reference"])
            key = (str(reference), *size)
            refs.of[(i, k)] = key
            if key in refs.pictures:
                continue
            n = len(refs.pictures)
            img = read_picture(reference)
            if img is not None:
                with contextlib.suppress(EngineError):   # as the batch compared it
                    img, _ = client_area(img, *size)
                # The course's file as it is (copied: never linked to the references).
                out.write_bytes(f"img/ref_{n:03d}.png", read_input(reference, "image"))
                data, ext = thumbnail(img)
                out.write_bytes(f"img/ref_{n:03d}_t{ext}", data)
                refs.ext[n] = ext
            refs.pictures[key] = (n, img)
    return refs


def _write_pictures(out: Folder, row: Row, job: Job, o: Outcome, refs: _References) -> None:
    """One row's render, thumbnail, difference and object regions, into ``row.images``."""
    if row.k >= len(o.seconds):
        return
    stem = f"{row.index:04d}" + (f"_{row.k}" if len(job.times) > 1 else "")
    src = job.outputs[row.k]
    ext = src.suffix.lower().replace(".jpeg", ".jpg")
    ref = refs.for_row(row)
    pics = o.pictures[row.k] if row.k < len(o.pictures) else None
    img = None
    regions = o.regions is not None and row.k == 0 and bool(row.objects) and job.objects
    if pics is None or ext not in BROWSER_FORMATS or regions:
        img = read_picture(src)
        if img is None:
            return
        if pics is None:
            pics = make_pictures(img, None if ref is None else ref[1])
    try:
        if ext in BROWSER_FORMATS:   # the batch's own file, as it is
            row.images["render"] = out.copy(f"img/{stem}_render{ext}", src)
        else:
            assert img is not None  # read above: not a browser's format
            row.images["render"] = out.write_image(f"img/{stem}_render.png", img)
    except OSError:
        return
    row.images["render_thumb"] = out.write_bytes(f"img/{stem}_render_t{pics['thumb_ext']}",
                                                 pics["thumb"])
    if ref is not None and ref[1] is not None and "heat" in pics:
        row.images["reference"] = f"img/ref_{ref[0]:03d}.png"
        row.images["reference_thumb"] = f"img/ref_{ref[0]:03d}_t{refs.ext[ref[0]]}"
        row.images["difference"] = out.write_bytes(f"img/{stem}_diff.png", pics["heat"])
        row.images["difference_thumb"] = out.write_bytes(f"img/{stem}_diff_t.png",
                                                         pics["heat_thumb"])
    if (img is not None and regions and o.regions is not None
            and o.regions.shape[1] == img.shape[1]):   # compared at the render's size
        row.images["objects"] = out.write_image(f"img/{stem}_objects.png",
                                                regions_picture(img, o.regions))
