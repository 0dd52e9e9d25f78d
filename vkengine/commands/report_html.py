"""The content of the report's index.html: the summary by group and by scene, a section
per group with each scene's figures and pictures, and the objects' table of a scene. Every
text that comes from the submissions is HTML-escaped here (``_e``); the style, the script
and the page's skeleton are the template's (``vkengine.commands.report_page``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from html import escape
from pathlib import Path

from .report_page import document
from .report_pictures import PALETTE
from .report_rows import STATUSES, WHERE, Group, Row, natural, row_order, scene_statuses

# -- the page -----------------------------------------------------------------------------

def _e(text: object) -> str:
    return escape(str(text), quote=True)


def _num(v: float | None, fmt: str) -> tuple[str, str]:
    """(the cell's text, its sort key) for a number that may be missing."""
    return ("–", "") if v is None else (format(v, fmt), repr(float(v)))


def _td(text: str, sort: str | None = None, cls: str = "", title: str = "",
        raw: bool = False) -> str:
    attrs = ""
    if sort is not None:
        attrs += f' data-sort="{_e(sort)}"'
    if cls:
        attrs += f' class="{cls}"'
    if title:
        attrs += f' title="{_e(title)}"'
    return f"<td{attrs}>{text if raw else _e(text)}</td>"


def _badge(status: str) -> str:
    return f'<span class="badge {status.replace(" ", "-")}">{_e(status)}</span>'


def _thumb(row: Row, role: str, alt: str) -> str:
    if role not in row.images:
        return '<span class="none">–</span>'
    return (f'<a href="{_e(row.images[role])}"><img class="thumb" src="'
            f'{_e(row.images[role + "_thumb"])}" alt="{_e(alt)}"></a>')


def _figure(v: float | None, limit: float | None, fmt: str, worse: Callable) -> str:
    text, _ = _num(v, fmt)
    if v is None:
        return text
    bad = limit is not None and worse(v, limit)
    lim = "" if limit is None else f'<span class="lim">{"≤" if fmt == ".2f" else "≥"}' \
                                   f" {limit:g}</span>"
    return f'<span class="{"bad" if bad else "ok"}">{_e(text)}</span>{lim}'


def _error(row: Row) -> str:
    text = row.error or ""
    m = WHERE.match(text)
    if m and row.error_file is not None:   # where() read it from the same match
        head, rest = text[:m.end()].rstrip(": "), text[m.end():]
        return (f'<code class="where">{_e(Path(row.error_file).name)}:{row.error_line}</code> '
                f'<span class="msg" title="{_e(head)}">{_e(rest)}</span>')
    return f'<span class="msg">{_e(text)}</span>'


def _scene_body(row: Row, order: int, *, objects: bool, times: bool) -> str:
    warn = "\n".join(row.warnings[:20]) + ("\n…" if len(row.warnings) > 20 else "")
    expand = ""
    if objects and row.objects:
        expand = ('<button class="expand" type="button" aria-expanded="false" '
                  'title="the error of each top-level group">▸</button> ')
    cells = [
        _td(_badge(row.status), str(STATUSES.index(row.status)), raw=True),
        _td(f'{expand}<span class="scene">{_e(row.scene)}</span>{_why(row)}', row.scene,
            raw=True, title=row.path),
    ]
    if times:
        cells.append(_td(f"{row.time:g}", repr(row.time), cls="n"))
    cells += [
        _td(_figure(row.mae, row.max_mae, ".2f", lambda v, m: v > m), _num(row.mae, "")[1],
            cls="n", raw=True),
        _td(_figure(row.iou, row.min_iou, ".3f", lambda v, m: v < m), _num(row.iou, "")[1],
            cls="n", raw=True),
        _td(str(len(row.warnings)), str(len(row.warnings)), cls="n" + (" warn" if
                                                                       row.warnings else ""),
            title=warn),
        _td(*_num(row.render_ms, ".0f"), cls="n"),
    ]
    if row.status == "error":
        cells.append(f'<td class="error" colspan="3" data-sort="{_e(row.error or "")}">'
                     f"{_error(row)}</td>")
    else:
        cells.append(_td(_thumb(row, "render", f"render of {row.scene}"),
                         _num(row.render_ms, "")[1], cls="pic", raw=True))
        cells.append(_td(_thumb(row, "reference", f"reference of {row.scene}"), row.scene,
                         cls="pic", raw=True))
        cells.append(_td(_thumb(row, "difference", f"difference of {row.scene}"),
                         _num(row.mae, "")[1], cls="pic", raw=True))
    body = f'<tbody data-order="{order}" class="{row.status.replace(" ", "-")}"><tr>' + \
        "".join(cells) + "</tr>"
    if objects and row.objects:
        body += _objects_row(row, len(cells) + 2)
    return body + "</tbody>"


def _why(row: Row) -> str:
    """The verdict's reason under the scene's name (and what could not be reproduced)."""
    out = ""
    if row.status == "fail" and row.reason:
        out += f'<div class="why">{_e(row.reason)}</div>'
    for note in row.notes:
        out += f'<div class="note">note: {_e(note)}</div>'
    return out


def _objects_row(row: Row, span: int) -> str:
    worst = max(range(len(row.objects)), key=lambda i: row.objects[i]["mae"])
    lines = []
    for i, o in enumerate(row.objects):
        c = PALETTE[i % len(PALETTE)]
        mark = ' class="worst"' if i == worst and len(row.objects) > 1 else ""
        lines.append(f"<tr{mark}><td class=\"n\"><span class=\"swatch\" style=\"background:"
                     f"rgb{c}\"></span>{i + 1}</td><td>{_e(o['label'])}</td>"
                     f"<td class=\"n\">{o['mae']:.2f}</td><td class=\"n\">{o['iou']:.3f}</td>"
                     f"<td class=\"n\">{o['pixels']}</td>"
                     f"<td>{_e(o.get('why') or ('pass' if o.get('passed', True) else ''))}"
                     "</td></tr>")
    pic = ""
    if "objects" in row.images:
        pic = (f'<a href="{_e(row.images["objects"])}"><img class="regions" src="'
               f'{_e(row.images["objects"])}" alt="object regions of {_e(row.scene)}"></a>')
    return (f'<tr class="detail" hidden><td colspan="{span}"><div class="objects">{pic}'
            '<table class="inner"><thead><tr><th>#</th><th>top-level group</th><th>MAE</th>'
            '<th>IoU</th><th>pixels</th><th>verdict</th></tr></thead><tbody>' + "".join(lines) +
            "</tbody></table></div></td></tr>")


def _filter(label: str) -> str:
    return (f'<div class="tools"><input type="search" class="filter" placeholder="filter '
            f'{_e(label)}…" aria-label="filter {_e(label)}"> <span class="count"></span></div>')


def _head(cols: Sequence[tuple[str, str]]) -> str:
    return "<thead><tr>" + "".join(
        f'<th data-type="{t}" title="sort by {_e(c)}">{_e(c)}</th>' for c, t in cols) + \
        "</tr></thead>"


def _summary(groups: Sequence[Group]) -> str:
    cols = [("status", "num"), ("group", "text"), ("passed", "num"), ("worst MAE", "num"),
            ("failed to load", "num"), ("did not match", "num"), ("no reference", "num"),
            ("warnings", "num")]
    body = []
    for n, g in enumerate(groups):
        frac = g.passed / g.scenes if g.scenes else 1.0
        bar = f'<span class="bar"><span style="width:{100 * frac:.0f}%"></span></span>'
        body.append(
            f'<tbody data-order="{n}" class="{g.status}"><tr>'
            + _td(_badge(g.status), str(["fail", "rendered", "pass"].index(g.status)),
                  raw=True)
            + _td(f'<a href="#g{n}">{_e(g.name)}</a>', g.name, raw=True)
            + _td(f"{bar}{g.passed} of {g.scenes}", repr(frac), cls="n", raw=True)
            + _td(*_num(g.worst_mae, ".2f"), cls="n")
            + _td(str(g.errors), str(g.errors), cls="n" + (" bad" if g.errors else ""))
            + _td(str(g.mismatched), str(g.mismatched), cls="n" + (" bad" if g.mismatched
                                                                   else ""))
            + _td(str(g.no_reference), str(g.no_reference), cls="n")
            + _td(str(g.warnings), str(g.warnings), cls="n")
            + "</tr></tbody>")
    return ('<section class="summary"><h2>Groups</h2>' + _filter("groups")
            + '<table class="sortable" id="groups">' + _head(cols) + "".join(body)
            + "</table></section>")


def _by_scene(rows: Sequence[Row]) -> str:
    scenes: dict[str, list[Row]] = {}
    status = scene_statuses(rows)
    scene_maes: dict[int, list[float]] = {}
    for r in rows:
        if r.mae is not None:
            scene_maes.setdefault(r.index, []).append(r.mae)
    for r in rows:
        if r.k == 0:   # a scene once, by its status over its times, its worst MAE
            worst = max(scene_maes.get(r.index, []), default=None)
            scenes.setdefault(Path(r.scene).name, []).append(
                replace(r, status=status[r.index], mae=worst))
    cols = [("scene", "text"), ("passed", "num"), ("worst MAE", "num"),
            ("failed to load", "num"), ("did not match", "num"), ("no reference", "num"),
            ("median ms", "num")]
    items = []
    for name, rs in scenes.items():
        passed = sum(r.status in ("pass", "rendered") for r in rs)
        maes = [r.mae for r in rs if r.mae is not None]
        ms = sorted(r.render_ms for r in rs if r.render_ms is not None)
        items.append((passed / len(rs), name, rs, passed, max(maes) if maes else None,
                      ms[len(ms) // 2] if ms else None))
    items.sort(key=lambda t: (t[0], natural(t[1])))
    body = []
    for n, (frac, name, rs, passed, worst, median) in enumerate(items):
        errors = sum(r.status == "error" for r in rs)
        fails = sum(r.status == "fail" for r in rs)
        nref = sum(r.status == "no reference" for r in rs)
        bar = f'<span class="bar"><span style="width:{100 * frac:.0f}%"></span></span>'
        body.append(
            f'<tbody data-order="{n}"><tr>' + _td(name, name)
            + _td(f"{bar}{passed} of {len(rs)}", repr(frac), cls="n", raw=True)
            + _td(*_num(worst, ".2f"), cls="n")
            + _td(str(errors), str(errors), cls="n" + (" bad" if errors else ""))
            + _td(str(fails), str(fails), cls="n" + (" bad" if fails else ""))
            + _td(str(nref), str(nref), cls="n") + _td(*_num(median, ".0f"), cls="n")
            + "</tr></tbody>")
    return ('<section class="summary"><h2>Scenes across groups</h2>' + _filter("scenes")
            + '<table class="sortable" id="scenes">' + _head(cols) + "".join(body)
            + "</table></section>")


def _group_section(n: int, g: Group, *, times: bool, objects: bool) -> str:
    cols = [("status", "num"), ("scene", "text")] + ([("time", "num")] if times else []) + [
        ("MAE", "num"), ("IoU", "num"), ("warnings", "num"), ("ms", "num"),
        ("render", "num"), ("reference", "text"), ("difference", "num")]
    rows = sorted(g.rows, key=row_order)
    worst = "–" if g.worst_mae is None else f"{g.worst_mae:.2f}"
    facts = (f"{g.passed} of {g.scenes} passed · worst MAE {worst} · {g.errors} failed to "
             f"load · {g.mismatched} did not match · {g.no_reference} without reference")
    return (f'<section class="group {g.status}" id="g{n}"><h2>{_badge(g.status)} '
            f'{_e(g.name)}</h2><p class="facts">{_e(facts)}</p>' + _filter(f"{g.name}'s scenes")
            + f'<table class="sortable scenes" data-group="{_e(g.name)}">' + _head(cols)
            + "".join(_scene_body(r, i, objects=objects, times=times)
                      for i, r in enumerate(rows))
            + "</table></section>")


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def page(rows: Sequence[Row], groups: Sequence[Group], meta: dict) -> str:
    """index.html: everything inline (the template: ``report_page.document``)."""
    from .compare_measures import LIT, TEXTURED, WIRE
    from .grading import OWN, OWN_OBJECT

    first = [r for r in rows if r.k == 0]
    status = scene_statuses(rows)
    n = {s: sum(v == s for v in status.values()) for s in STATUSES}
    times = len({r.time for r in rows}) > 1 or any(r.k for r in rows)
    objects = any(r.objects for r in rows)
    compared = meta.get("references") is not None
    counts = ", ".join(f"{n[s]} {s if s != 'error' else 'failed to load'}"
                       for s in ("pass", "fail", "error", "no reference", "rendered") if n[s])
    refs = (f"against the references in <code>{_e(meta['references'])}</code>" if compared
            else "without references")
    wire = f"none / {WIRE[1]:g}" if WIRE[0] is None else f"{WIRE[0]:g} / {WIRE[1]:g}"
    header = (
        f"<header><h1>vkengine grading report</h1><p>{_plural(len(groups), 'group')}, "
        f"{_plural(len(first), 'scene')} {refs}: {_e(counts)}. Made {_e(meta['generated'])} from "
        f"<code>{_e(' '.join(meta['inputs']))}</code>.</p>"
        f"<p>MAE: mean absolute RGB difference of the blurred images (0..255, at most "
        f"{LIT[0]:g} lit, {TEXTURED[0]:g} textured); IoU: overlap of the drawn masks (at "
        f"least {LIT[1]:g}; wireframe: MAE {wire}) against course screenshots; against "
        f"references this engine made, MAE at most {OWN[0]:g} and IoU at least {OWN[1]:g}, "
        f"and within every top-level group's region MAE at most {OWN_OBJECT[0]:g} and IoU "
        f"at least {OWN_OBJECT[1]:g}. "
        '<span class="legend">difference: <span class="heat"></span> 0 to 64+</span> · '
        "click a header to sort, type to filter; failing rows come first."
        + (" ▸ opens a scene's objects." if objects else "") + "</p></header>")
    body = ('<div class="summaries">' + _summary(groups) + _by_scene(rows) + "</div>"
            + "".join(_group_section(i, g, times=times, objects=objects)
                      for i, g in enumerate(groups)))
    title = f"vkengine report: {_plural(len(groups), 'group')}, {_plural(len(first), 'scene')}"
    return document(title, header, body)
