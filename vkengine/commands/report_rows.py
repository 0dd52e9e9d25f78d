"""The rows and groups of ``vkengine batch --report`` and its results files: a ``Row``
per scene and time, a ``Group``'s figures over its scenes (``summarise``), results.csv and
results.json. No pictures, no HTML (``report_pictures``, ``report_html``).
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

COLUMNS = ("group", "scene", "path", "time", "status", "passed", "reason", "failed_objects",
           "mae", "iou", "max_mae", "min_iou", "error", "error_file", "error_line",
           "warnings", "render_ms", "render", "reference", "difference")
#: What a spreadsheet reads as a formula at the start of a cell (OWASP, CSV injection).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
# A row's status, in the order the page lists them (failing first).
STATUSES = ("error", "fail", "no reference", "rendered", "pass")
#: The ``file:LINE: what`` start of a one-line error.
WHERE = re.compile(r"^(?P<file>.+?):(?P<line>\d+)(?::\d+)?: ")


@dataclass
class Row:
    """One scene at one time, as the page and the results files show it."""

    index: int              # the job's position in the batch
    k: int                  # the time's position in the job
    group: str
    scene: str              # the scene's path within its group
    path: str               # the scene's path as the batch was given it
    time: float
    status: str
    passed: bool | None = None
    mae: float | None = None
    iou: float | None = None
    max_mae: float | None = None
    min_iou: float | None = None
    error: str | None = None
    error_file: str | None = None
    error_line: int | None = None
    warnings: list[str] = field(default_factory=list)
    render_ms: float | None = None
    images: dict[str, str] = field(default_factory=dict)   # role -> path within DIR
    objects: list[dict] = field(default_factory=list)
    reason: str = ""        # why it failed, one line (empty: it passed or was not compared)
    failed_objects: list[str] = field(default_factory=list)   # the labels of those that did
    notes: list[str] = field(default_factory=list)   # what the comparison could not reproduce

    def record(self) -> dict:
        """The row as results.json has it (results.csv: the ``COLUMNS`` of it)."""
        return {"group": self.group, "scene": self.scene, "path": self.path,
                "time": self.time, "status": self.status, "passed": self.passed,
                "reason": self.reason, "failed_objects": list(self.failed_objects),
                "notes": list(self.notes),
                "mae": _round(self.mae, 4), "iou": _round(self.iou, 5),
                "max_mae": self.max_mae, "min_iou": self.min_iou, "error": self.error,
                "error_file": self.error_file, "error_line": self.error_line,
                "warnings": len(self.warnings), "warning_lines": self.warnings,
                "render_ms": _round(self.render_ms, 1), "images": dict(self.images),
                "objects": self.objects}


def _round(v: float | None, digits: int) -> float | None:
    return None if v is None else round(float(v), digits)


@dataclass
class Group:
    """A group's figures over its scenes (their first time)."""

    name: str
    scenes: int = 0
    passed: int = 0
    compared: int = 0
    errors: int = 0
    mismatched: int = 0
    no_reference: int = 0
    warnings: int = 0
    worst_mae: float | None = None
    rows: list[Row] = field(default_factory=list)

    @property
    def status(self) -> str:
        if self.errors or self.mismatched:
            return "fail"
        return "pass" if self.compared else "rendered"

    def record(self) -> dict:
        return {"group": self.name, "status": self.status, "scenes": self.scenes,
                "passed": self.passed, "compared": self.compared, "errors": self.errors,
                "mismatched": self.mismatched, "no_reference": self.no_reference,
                "warnings": self.warnings, "worst_mae": _round(self.worst_mae, 4)}


def scene_statuses(rows: Sequence[Row]) -> dict[int, str]:
    """Each scene's status over its times (by job index): ``fail`` when any of its times
    failed (and it did not fail to load), else its first time's."""
    out = {r.index: r.status for r in rows if r.k == 0}
    for r in rows:
        if r.status == "fail" and out.get(r.index) != "error":
            out[r.index] = "fail"
    return out


def summarise(rows: Sequence[Row]) -> list[Group]:
    """The groups, failing first (the fewest passed for their scenes), then by name. A
    scene counts once, by its status over all its times (``scene_statuses``)."""
    groups: dict[str, Group] = {}
    status = scene_statuses(rows)
    compared = {r.index for r in rows if r.passed is not None}
    for r in rows:
        g = groups.setdefault(r.group, Group(r.group))
        g.rows.append(r)
        if r.mae is not None and (g.worst_mae is None or r.mae > g.worst_mae):
            g.worst_mae = r.mae
        if r.k:
            continue
        s = status[r.index]
        g.scenes += 1
        g.passed += s in ("pass", "rendered")   # rendered: nothing to compare
        g.compared += r.index in compared
        g.errors += s == "error"
        g.mismatched += s == "fail"
        g.no_reference += s == "no reference"
        g.warnings += len(r.warnings)
    return sorted(groups.values(), key=lambda g: (g.status != "fail", g.passed / g.scenes
                                                  if g.scenes else 1, natural(g.name)))


def natural(text: str) -> list:
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", text)]


def row_order(r: Row) -> tuple:
    return (STATUSES.index(r.status), natural(r.scene), r.time)


def _cell(v: object) -> str:
    """A CSV cell: text a spreadsheet shows as text. One that starts like a formula
    (``FORMULA_START``) gets a single quote before it, as OWASP's CSV-injection rule says
    (results.json keeps the original); a list is its items joined by "; "."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return str(v)   # a negative number stays a number
    text = "; ".join(map(str, v)) if isinstance(v, list) else str(v)
    return "'" + text if text.startswith(FORMULA_START) else text


def results_csv(rows: Sequence[Row]) -> str:
    """results.csv: a header of ``COLUMNS``, then a row per scene and time (empty: none)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\r\n")   # RFC 4180: a CR or LF in a cell is quoted
    w.writerow(COLUMNS)
    for r in rows:
        rec = r.record()
        rec.update({role: r.images.get(role) for role in ("render", "reference",
                                                          "difference")})
        w.writerow([_cell(rec[c]) for c in COLUMNS])
    return buf.getvalue()


def results_json(rows: Sequence[Row], groups: Sequence[Group], meta: dict) -> dict:
    status = scene_statuses(rows)
    summary = {"groups": len(groups), "scenes": len(status), "rows": len(rows),
               **{s.replace(" ", "_"): sum(v == s for v in status.values())
                  for s in STATUSES}}
    return {"format": "vkengine-report", "version": 1, **meta, "summary": summary,
            "groups": [g.record() for g in groups], "rows": [r.record() for r in rows]}
