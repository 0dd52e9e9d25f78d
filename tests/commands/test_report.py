"""``vkengine batch --report DIR``: the grading report, its files, and the page in a browser.

The class: three groups of submissions. alpha passes (and has a demo scene without a
reference), bravo has a sphere of the wrong colour, charlie has a scene that fails to load:
its file is named ``<script>alert(1)</script>.xml`` (a folder ``<script>alert(1)<`` and a
file ``script>.xml``) and its error quotes a model named like a script. The page is opened
in headless Chromium (Debian's chromium and chromium-driver, which ``make`` installs);
without them the browser test is skipped with a reason, except where ``CI=true``, where it
fails.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import io
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, ROOT
from helpers.chromium import browser
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.commands import report

pytestmark = pytest.mark.vulkan

SCHEMA = ROOT / "docs" / "report-schema.json"
LIGHT = '<light type="directional" dirx="0.3" diry="0.5" dirz="1"/>'
EVIL = "<script>alert(1)</script>"
PAYLOAD = "<script>window.__pwned=1</script>"


# -- a small class ----------------------------------------------------------------------

def two_groups(sphere: str) -> str:
    """A scene body of two top-level groups: a sphere on the left, a box on the right."""
    return (f'<group><transform><translate x="-1.2" y="0" z="0"/></transform>'
            f"{model('sphere.3d', colour(diffuse=sphere))}</group>"
            f'<group><transform><translate x="1.3" y="0" z="0"/></transform>'
            f"{model('box.3d', colour(diffuse='60 120 230'))}</group>")


def write_scene(folder: Path, name: str, body: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    return scene_file(folder, body, LIGHT, size=320).rename(folder / name)


def make_class(tmp: Path) -> tuple[Path, Path]:
    """``tmp/submissions/{alpha,bravo,charlie}`` and ``tmp/refs`` (the references)."""
    subs, refs = tmp / "submissions", tmp / "refs"
    refs.mkdir()
    good = two_groups("230 230 230")
    for group in ("alpha", "bravo", "charlie"):
        write_scene(subs / group / "phase1", "cube.xml", model("box.3d", colour()))
    write_scene(subs / "alpha" / "phase1", "spheres.xml", good)
    write_scene(subs / "alpha", "demo.xml", model("sphere.3d", colour(diffuse="255 180 0")))
    write_scene(subs / "bravo" / "phase1", "spheres.xml", two_groups("230 30 30"))
    # charlie: the scene named like a script, whose error quotes a script.
    evil_dir = subs / "charlie" / EVIL.rpartition("/")[0]
    write_scene(evil_dir, EVIL.rpartition("/")[2] + ".xml",
                model(PAYLOAD.replace("<", "&lt;").replace(">", "&gt;") + ".3d"))
    # References in the course's look (axes, Gouraud) from alpha's scenes.
    for name in ("cube", "spheres"):
        img = vkengine.render(subs / "alpha" / "phase1" / f"{name}.xml", axes=True,
                              shading="gouraud")
        Image.fromarray(img[..., :3]).save(refs / f"{name}.png")
    return subs, refs


def run_batch(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine",
                           "batch", *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def class_report(tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("class")
    subs, refs = make_class(tmp)
    before = {p for p in tmp.rglob("*")}
    done = run_batch(str(subs), "--out", str(tmp / "out"), "--compare", str(refs),
                     "--objects", "--report", str(tmp / "report"))
    assert done.returncode == 1, done.stdout + done.stderr   # a failure and an error
    assert done.stdout.splitlines()[-1] == f"report: {(tmp / 'report').resolve()}/index.html"
    return {"tmp": tmp, "report": tmp / "report", "stdout": done.stdout, "before": before}


# -- the files --------------------------------------------------------------------------

def test_report_writes_only_its_folder_and_the_batch_out(class_report: dict) -> None:
    tmp, rep = class_report["tmp"], class_report["report"]
    new = {p for p in tmp.rglob("*")} - class_report["before"]
    outside = [p for p in new if not (p.is_relative_to(rep) or p.is_relative_to(tmp / "out"))]
    assert outside == []
    names = sorted(str(p.relative_to(rep)) for p in rep.rglob("*"))
    assert {"index.html", "results.csv", "results.json", "img"} <= set(names)
    assert all(re.fullmatch(r"img/[a-z0-9_]+\.(png|jpg)", n) for n in names
               if n.startswith("img/")), names
    for p in rep.rglob("*"):
        assert not p.is_symlink()
        if p.suffix in (".png", ".jpg"):
            with Image.open(p) as im:
                if p.stem.endswith("_t"):
                    assert max(im.size) <= report.THUMB
                im.load()


def test_results_csv_has_the_documented_columns(class_report: dict) -> None:
    with open(class_report["report"] / "results.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == report.COLUMNS
    doc = (ROOT / "docs" / "usage.md").read_text()
    for column in report.COLUMNS:
        assert f"`{column}`" in doc, f"column {column} is not documented in docs/usage.md"
    by = {(r["group"], r["scene"]): r for r in rows}
    assert len(rows) == 7
    assert by["alpha", "phase1/spheres.xml"]["status"] == "pass"
    assert by["alpha", "phase1/spheres.xml"]["passed"] == "true"
    assert float(by["alpha", "phase1/spheres.xml"]["mae"]) == 0
    assert by["alpha", "demo.xml"]["status"] == "no reference"
    assert by["alpha", "demo.xml"]["render"].startswith("img/")
    bad = by["bravo", "phase1/spheres.xml"]
    assert bad["status"] == "fail" and bad["passed"] == "false"
    assert float(bad["mae"]) > float(bad["max_mae"]) == 3
    err = by["charlie", EVIL + ".xml"]
    assert err["status"] == "error" and err["render"] == "" and err["mae"] == ""
    assert PAYLOAD in err["error"] and "model file not found" in err["error"]
    assert err["error_file"].endswith(EVIL + ".xml") and err["error_line"].isdigit()
    assert err["error"].startswith(f"{err['error_file']}:{err['error_line']}: ")
    assert all(float(r["render_ms"]) > 0 for r in rows if r["status"] != "error")
    assert {r["warnings"] for r in rows} == {"0"}


def test_results_csv_neutralises_formulas_and_json_keeps_the_original() -> None:
    """OWASP's CSV-injection rule: a cell starting with = + - @ tab or CR gets a single
    quote before it (a spreadsheet shows it as text); numbers stay numbers; the JSON
    keeps the text as it was."""
    names = ["=HYPERLINK(\"http://x\")", "+1+1", "-2+3", "@SUM(A1)", "\tTAB", "\rCR", "ok=1"]
    rows = [report.Row(i, 0, name, f"{name}.xml", f"{name}/s.xml", 0.0, "fail",
                       passed=False, mae=1.5, reason=name, failed_objects=[name])
            for i, name in enumerate(names)]
    cells = list(csv.DictReader(io.StringIO(report.results_csv(rows))))
    for name, cell in zip(names, cells, strict=True):
        quoted = name[0] in "=+-@\t\r"
        for column in ("group", "scene", "path", "reason", "failed_objects"):
            text = cell[column]
            assert text.startswith("'") == quoted, (column, text)
            assert text.removeprefix("'").startswith(name), (column, text)
        assert cell["mae"] == "1.5" and cell["passed"] == "false"
    data = report.results_json(rows, report.summarise(rows), {"generated": "now"})
    assert [r["group"] for r in data["rows"]] == names
    assert [r["failed_objects"] for r in data["rows"]] == [[n] for n in names]


def validate(value: object, schema: dict, where: str = "$") -> list[str]:
    """The subset of JSON Schema docs/report-schema.json uses: type, const, enum,
    properties, required, additionalProperties (false), items, minimum, maximum, pattern."""
    kinds = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}
    errors = []
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]

        def fits(t: str) -> bool:
            if t == "integer":
                return isinstance(value, int) and not isinstance(value, bool)
            if t == "number":
                return isinstance(value, int | float) and not isinstance(value, bool)
            return isinstance(value, kinds[t])

        if not any(fits(t) for t in types):
            return [f"{where}: {value!r} is not {' or '.join(types)}"]
    if "const" in schema and value != schema["const"]:
        errors.append(f"{where}: {value!r} is not {schema['const']!r}")
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{where}: {value!r} is not one of {schema['enum']}")
    if isinstance(value, int | float) and not isinstance(value, bool):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{where}: {value} < {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{where}: {value} > {schema['maximum']}")
    if isinstance(value, str) and "pattern" in schema and not re.search(schema["pattern"],
                                                                         value):
        errors.append(f"{where}: {value!r} does not match {schema['pattern']}")
    if isinstance(value, dict):
        props = schema.get("properties", {})
        errors += [f"{where}: no {k!r}" for k in schema.get("required", []) if k not in value]
        if schema.get("additionalProperties") is False:
            errors += [f"{where}: unexpected {k!r}" for k in value if k not in props]
        for k, v in value.items():
            if k in props:
                errors += validate(v, props[k], f"{where}.{k}")
    if isinstance(value, list) and "items" in schema:
        for i, v in enumerate(value):
            errors += validate(v, schema["items"], f"{where}[{i}]")
    return errors


def test_results_json_validates_against_the_documented_schema(class_report: dict) -> None:
    schema = json.loads(SCHEMA.read_text())
    data = json.loads((class_report["report"] / "results.json").read_text())
    assert validate(data, schema) == []
    assert validate({**data, "version": 2}, schema) != []   # the validator does check
    assert validate({**data, "rows": [{"group": 1}]}, schema) != []
    assert [g["group"] for g in data["groups"]] == ["bravo", "charlie", "alpha"]
    assert data["summary"] == {"groups": 3, "scenes": 7, "rows": 7, "error": 1, "fail": 1,
                               "no_reference": 1, "rendered": 0, "pass": 4}
    bad = next(r for r in data["rows"] if r["status"] == "fail")
    assert len(bad["objects"]) == 2 and "objects" in bad["images"]
    sphere, box = bad["objects"]
    assert "sphere.3d" in sphere["label"] and "box.3d" in box["label"]
    assert sphere["mae"] > 3 > box["mae"]   # the wrong colour is the sphere's


def test_the_page_escapes_what_comes_from_the_submissions(class_report: dict) -> None:
    html = (class_report["report"] / "index.html").read_text()
    scripts = re.findall(r"<script\b", html, re.I)
    assert len(scripts) == 1   # the page's own, at the end
    assert "window.__pwned" not in html.split("<script>")[-1]
    assert "&lt;script&gt;alert(1)&lt;/script&gt;.xml" in html
    assert "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in html
    assert not re.search(r"https?://", html.replace("http-equiv", ""))   # no network
    digest = re.search(r"script-src 'sha256-([^']+)'", html).group(1)
    body = html.rsplit("<script>", 1)[1].split("</script>", 1)[0]
    assert base64.b64encode(hashlib.sha256(body.encode()).digest()).decode() == digest


# -- pure functions ---------------------------------------------------------------------

def test_groups_are_the_first_folder_under_each_argument(tmp_path: Path) -> None:
    (tmp_path / "subs" / "g1").mkdir(parents=True)
    roots = [report._root(str(tmp_path / "subs")), report._root("other/*/x/*.xml")]
    assert report.grouping(tmp_path / "subs" / "g1" / "p" / "a.xml", roots) == ("g1",
                                                                               "p/a.xml")
    assert report.grouping(Path("other/g2/x/b.xml"), roots) == ("g2", "x/b.xml")
    assert report.grouping(tmp_path / "subs" / "top.xml", roots) == ("subs", "top.xml")
    # Outside every root (an absolute path in a list file, a '..'): its folder's name.
    assert report.grouping(tmp_path / "subs" / ".." / "z" / "c.xml", roots) == ("z", "c.xml")
    assert report.where("/a/b.xml:12:3: bad") == ("/a/b.xml", 12)
    assert report.where("/a/b.xml: scene file not found") == (None, None)


def test_heat_palette_is_compare_heat_map_scale() -> None:
    from vkengine.commands.compare import heat_map

    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    b = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    b[:10] = a[:10]
    pal = np.array(report.heat_palette(), np.int16).reshape(256, 3)
    got = pal[report.heat_index(a, b)]
    want = heat_map(a, b).astype(np.int16)
    whole = np.abs(a.astype(int) - b).sum(axis=2) % 3 == 0
    assert (got[whole] == want[whole]).all()
    assert np.abs(got - want).max() <= 8   # elsewhere the mean rounded to a whole level
    assert (got[:10] == 0).all()


def test_thumbnails_keep_lines_and_fit(tmp_path: Path) -> None:
    lines = np.zeros((512, 300, 3), np.uint8)
    lines[100, :] = 255   # a one-pixel line stays white in the thumbnail
    data, ext = report.thumbnail(lines)
    img = np.asarray(Image.open(io.BytesIO(data)))
    assert ext == ".jpg" and img.shape[:2] == (256, 150)
    assert img[50].min() > 240 and img[100].max() < 15   # the line, max-pooled to row 50
    filled = np.full((600, 800, 3), 128, np.uint8)
    data, ext = report.thumbnail(filled)
    assert ext == ".jpg" and Image.open(io.BytesIO(data)).size == (200, 150)


def test_report_folder_never_writes_through_links(tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "img").symlink_to(outside)
    with pytest.raises(vkengine.EngineError, match="img"):
        report.Folder(rep)
    (rep / "img").unlink()
    folder = report.Folder(rep)
    victim = outside / "victim.txt"
    victim.write_text("keep")
    (rep / "index.html").symlink_to(victim)
    folder.write_bytes("index.html", b"page")
    assert victim.read_text() == "keep" and (rep / "index.html").read_bytes() == b"page"
    assert not (rep / "index.html").is_symlink()
    for bad in ("../x.png", "/tmp/x.png", "img/../../x.png", "img/a/b.png"):
        with pytest.raises(ValueError):
            folder.write_bytes(bad, b"")


# -- the page in a browser --------------------------------------------------------------

def visible_rows(driver: object, selector: str) -> list[str]:
    return driver.execute_script(
        "return Array.from(document.querySelectorAll(arguments[0])).filter("
        "b => !b.hidden).map(b => b.rows[0].cells[arguments[1]].textContent.trim());",
        selector, 1)


def test_the_page_in_headless_chromium(class_report: dict) -> None:
    from selenium.common.exceptions import NoAlertPresentException
    from selenium.webdriver.common.by import By

    with tempfile.TemporaryDirectory(prefix="vkengine-chromium-") as profile:
        driver = browser(Path(profile))
        try:
            driver.get((class_report["report"] / "index.html").resolve().as_uri())
            driver.execute_script("return document.readyState")
            with pytest.raises(NoAlertPresentException):
                driver.switch_to.alert.text   # noqa: B018 (no script of the submissions ran)
            assert driver.execute_script("return window.__pwned") is None
            # The summary: failing groups first, then the passing one.
            groups = "#groups > tbody"
            assert visible_rows(driver, groups) == ["bravo", "charlie", "alpha"]
            # Each group's table: failing rows first.
            charlie = driver.find_element(By.CSS_SELECTOR, 'table[data-group="charlie"]')
            first = charlie.find_elements(By.CSS_SELECTOR, "tbody")[0]
            assert first.get_attribute("class") == "error"
            assert EVIL + ".xml" in first.text   # shown as text
            assert "window.__pwned=1" in first.text and "script>.xml:" in first.text
            assert first.find_elements(By.TAG_NAME, "img") == []   # the error, no picture
            alpha = driver.find_element(By.CSS_SELECTOR, 'table[data-group="alpha"]')
            assert [b.get_attribute("class") for b in alpha.find_elements(
                By.CSS_SELECTOR, ":scope > tbody")] == ["no-reference", "pass", "pass"]
            # Sort by a header click, then the other way.
            header = driver.find_element(By.CSS_SELECTOR, "#groups th:nth-child(2)")
            header.click()
            assert visible_rows(driver, groups) == ["alpha", "bravo", "charlie"]
            header.click()
            assert visible_rows(driver, groups) == ["charlie", "bravo", "alpha"]
            passed = driver.find_element(By.CSS_SELECTOR, "#groups th:nth-child(3)")
            passed.click()   # numeric: 1 of 2, 1 of 2, 2 of 3
            assert visible_rows(driver, groups)[-1] == "alpha"
            # The filter.
            box = driver.find_element(By.CSS_SELECTOR, "section.summary input.filter")
            box.send_keys("brav")
            assert visible_rows(driver, groups) == ["bravo"]
            box.clear()
            box.send_keys(" ")
            assert len(visible_rows(driver, groups)) == 3
            # Every image loaded.
            sizes = driver.execute_script(
                "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, "
                "i.getAttribute('src')]);")
            assert len(sizes) >= 6 + 5 * 2   # renders; references and differences
            assert all(done and width > 0 for done, width, _ in sizes), sizes
            # --objects: bravo's failing row opens on its regions and figures.
            bravo = driver.find_element(By.CSS_SELECTOR, 'table[data-group="bravo"]')
            row = bravo.find_elements(By.CSS_SELECTOR, ":scope > tbody")[0]
            assert row.get_attribute("class") == "fail"
            detail = row.find_element(By.CSS_SELECTOR, "tr.detail")
            assert not detail.is_displayed()
            row.find_element(By.CSS_SELECTOR, "button.expand").click()
            assert detail.is_displayed() and "sphere.3d" in detail.text
            # The row says what is wrong without opening a picture: the reason, by object.
            why = row.find_element(By.CSS_SELECTOR, ".why")
            assert why.is_displayed() and "sphere.3d at line" in why.text, why.text
            assert "MAE" in why.text
            assert detail.find_element(By.CSS_SELECTOR, "img.regions").get_property(
                "naturalWidth") == 320
            # Printing: the summary, then each group from a new page.
            pdf = base64.b64decode(driver.print_page())
            assert len(re.findall(rb"/Type\s*/Page\b", pdf)) >= 1 + 3
            ARTIFACTS.mkdir(exist_ok=True)
            driver.execute_script("window.scrollTo(0, 0)")
            assert driver.save_screenshot(str(ARTIFACTS / "report.png"))
            driver.execute_script("document.getElementById('g0').scrollIntoView()")
            assert driver.save_screenshot(str(ARTIFACTS / "report_group.png"))
        finally:
            driver.quit()
    with Image.open(ARTIFACTS / "report.png") as shot:
        assert shot.size[0] >= 1000 and len(shot.getcolors(1 << 20) or [0] * 999) > 50
