"""The static template of the report's index.html: its style sheet (``STYLE``), its small
script (``SCRIPT``: sort by a header click, filter by text, expand a scene's objects) and the
page's skeleton (``document``), with the Content-Security-Policy that lets the inline script
run by its hash and nothing else.

This module is a template: CSS and JavaScript as Python strings, so that the page needs no
network and no file beside it. The page's content is made by ``vkengine.commands.report_html``.
"""

from __future__ import annotations

import base64
import hashlib
from html import escape

STYLE = """
:root { --fg: #1d232a; --muted: #5d6975; --line: #d9dee3; --bg: #f6f7f9; --card: #fff;
  --error: #8b1a1a; --fail: #c2410c; --pass: #1f7a3a; --noref: #55627a; }
* { box-sizing: border-box; }
body { margin: 0; font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color: var(--fg); background: var(--bg); }
main { max-width: 1280px; margin: 0 auto; padding: 16px 20px 48px; }
h1 { font-size: 22px; margin: 4px 0; }
h2 { font-size: 17px; margin: 0 0 4px; display: flex; align-items: center; gap: 8px; }
header p, .facts { color: var(--muted); margin: 2px 0 8px; }
section { background: var(--card); border: 1px solid var(--line); border-radius: 8px;
  padding: 12px 14px; margin: 14px 0; }
.summaries { display: grid; grid-template-columns: minmax(0, 1fr) minmax(0, 1fr);
  gap: 14px; align-items: start; }
.summaries section { margin: 0; overflow-x: auto; }
.summaries th { white-space: normal; vertical-align: bottom; }
@media (max-width: 1100px) { .summaries { grid-template-columns: 1fr; } }
table { border-collapse: collapse; width: 100%; }
th, td { padding: 4px 8px; border-bottom: 1px solid var(--line); text-align: left;
  vertical-align: middle; }
th { font-weight: 600; font-size: 12px; color: var(--muted); cursor: pointer;
  user-select: none; white-space: nowrap; background: var(--card); position: sticky; top: 0; }
th:hover { color: var(--fg); }
th[aria-sort="ascending"]::after { content: " ▲"; }
th[aria-sort="descending"]::after { content: " ▼"; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.pic { padding: 3px; width: 1%; }
img.thumb { display: block; width: min(150px, 11vw); height: auto; background: #000;
  border-radius: 3px; }
.none { color: var(--muted); display: block; text-align: center; width: min(150px, 11vw); }
.badge { display: inline-block; padding: 1px 7px; border-radius: 9px; font-size: 12px;
  font-weight: 600; color: #fff; white-space: nowrap; }
.badge.error { background: var(--error); } .badge.fail { background: var(--fail); }
.badge.pass { background: var(--pass); } .badge.no-reference { background: var(--noref); }
.badge.rendered { background: #7a8794; }
tbody.error > tr:first-child { background: #fdf0f0; }
tbody.fail > tr:first-child { background: #fff5ec; }
.bad { color: var(--fail); font-weight: 600; }
td.bad { color: var(--error); }
.lim { color: var(--muted); font-size: 11px; margin-left: 3px; }
td.warn { color: #8a6d00; cursor: help; }
td.error { color: var(--error); max-width: 470px; overflow-wrap: anywhere; }
code.where { background: #fbe3e3; padding: 1px 5px; border-radius: 4px; font-weight: 600; }
.why { color: var(--fail); font-weight: 600; font-size: 13px; margin-top: 3px;
  overflow-wrap: anywhere; max-width: 420px; }
.note { color: var(--muted); font-size: 12px; overflow-wrap: anywhere; max-width: 420px; }
.scene { font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 13px;
  overflow-wrap: anywhere; }
.bar { display: inline-block; width: 48px; height: 7px; background: #f1d2c5;
  border-radius: 4px; margin-right: 6px; vertical-align: middle; overflow: hidden; }
.bar > span { display: block; height: 100%; background: var(--pass); }
.tools { margin: 6px 0; display: flex; gap: 10px; align-items: center; }
.filter { width: 260px; padding: 4px 8px; border: 1px solid var(--line); border-radius: 5px;
  font: inherit; }
.count { color: var(--muted); font-size: 12px; }
button.expand { border: 1px solid var(--line); background: #fff; border-radius: 4px;
  cursor: pointer; padding: 0 5px; font-size: 12px; }
tr.detail > td { background: #fafbfc; }
.objects { display: flex; gap: 16px; align-items: flex-start; padding: 6px 0; }
img.regions { width: 320px; height: auto; background: #000; border-radius: 3px; }
table.inner { width: auto; } table.inner td, table.inner th { font-size: 12px; }
table.inner th { position: static; cursor: default; }
tr.worst td { font-weight: 600; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
  margin-right: 5px; }
.legend { display: inline-flex; align-items: center; gap: 6px; }
.heat { display: inline-block; width: 120px; height: 9px; border-radius: 3px;
  background: linear-gradient(90deg, #000, #2828c8, #dc1e1e, #fadc28, #fff);
  border: 1px solid var(--line); }
@media print {
  body { background: #fff; font-size: 10pt; }
  main { max-width: none; padding: 0; }
  section { border: none; padding: 0; margin: 0 0 10px; }
  .summaries { display: block; }
  section.group { break-before: page; }
  .tools, button.expand { display: none; }
  tbody { break-inside: avoid; }
  th { position: static; }
  a { color: inherit; text-decoration: none; }
  img.thumb, .none { width: 88px; }
  img.regions { width: 220px; }
  tbody[hidden] { display: none; }
}
"""

SCRIPT = """
(function () {
  "use strict";
  function key(body, i) {
    var cell = body.rows[0].cells[i];
    if (!cell) { return ""; }
    var v = cell.getAttribute("data-sort");
    return v === null ? cell.textContent.trim() : v;
  }
  function count(table) {
    var bodies = Array.prototype.slice.call(table.tBodies);
    var shown = bodies.filter(function (b) { return !b.hidden; }).length;
    var out = table.parentNode.querySelector(".count");
    if (out) { out.textContent = shown + " of " + bodies.length; }
  }
  document.querySelectorAll("table.sortable").forEach(function (table) {
    var heads = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(heads, function (th, i) {
      th.tabIndex = 0;
      function sort() {
        var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
        Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
        th.setAttribute("aria-sort", dir > 0 ? "ascending" : "descending");
        var num = th.getAttribute("data-type") === "num";
        var bodies = Array.prototype.slice.call(table.tBodies);
        bodies.sort(function (a, b) {
          var x = key(a, i), y = key(b, i), r;
          if (num) {
            x = parseFloat(x); y = parseFloat(y);
            if (isNaN(x) || isNaN(y)) { r = isNaN(x) - isNaN(y); }
            else { r = dir * (x - y); }
          } else {
            r = dir * x.localeCompare(y, undefined, {numeric: true, sensitivity: "base"});
          }
          return r || (a.getAttribute("data-order") - b.getAttribute("data-order"));
        });
        bodies.forEach(function (b) { table.appendChild(b); });
      }
      th.addEventListener("click", sort);
      th.addEventListener("keydown", function (e) {
        if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sort(); }
      });
    });
    var input = table.parentNode.querySelector("input.filter");
    if (input) {
      input.addEventListener("input", function () {
        var words = input.value.toLowerCase().split(/\\s+/).filter(Boolean);
        Array.prototype.forEach.call(table.tBodies, function (b) {
          var text = b.rows[0].textContent.toLowerCase();
          b.hidden = !words.every(function (w) { return text.indexOf(w) >= 0; });
        });
        count(table);
      });
    }
    count(table);
  });
  document.querySelectorAll("button.expand").forEach(function (button) {
    button.addEventListener("click", function () {
      var detail = button.closest("tbody").querySelector("tr.detail");
      var open = button.getAttribute("aria-expanded") !== "true";
      button.setAttribute("aria-expanded", open ? "true" : "false");
      button.textContent = open ? "\\u25be" : "\\u25b8";
      detail.hidden = !open;
    });
  });
})();
"""



def document(title: str, header: str, body: str) -> str:
    """index.html around ``header`` and ``body`` (HTML already escaped): everything inline;
    the script runs by its hash in the page's CSP."""
    digest = base64.b64encode(hashlib.sha256(SCRIPT.encode("utf-8")).digest()).decode()
    csp = (f"default-src 'none'; img-src 'self' file: data:; style-src 'unsafe-inline'; "
           f"script-src 'sha256-{digest}'; base-uri 'none'; form-action 'none'")
    return ("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f'<meta http-equiv="Content-Security-Policy" content="{csp}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{escape(title, quote=True)}</title><style>{STYLE}</style></head>\n"
            f"<body><main>{header}{body}</main><script>{SCRIPT}</script></body></html>\n")
