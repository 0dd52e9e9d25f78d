"""Hostile submissions (issue 32, "done when"): folders with links, ``..``, absolute paths,
crafted names and comments, run through ``vkengine models``, ``vkengine batch --report``
and ``vkengine compare``.

Each command runs in a subprocess under an audit hook that logs every file it opens, in a
scratch tree: ``outside/`` holds a sentinel secret and files a scene might name, ``subs/``
the groups' submissions. Every entry of the tree is listed before and after. The rules
checked (docs/usage.md, "Submissions you did not write"):

* nothing is written outside the allowed folders: for ``models``, the scene's folder tree;
  for ``batch``, ``--out`` and ``--report``; for ``compare``, its ``--out``;
* nothing is opened outside the scene's tree: for ``models`` and ``compare`` the scene's
  folder tree, for ``batch`` the group's folder (the first folder under the argument);
* stdout and stderr hold no control character but the newline ending each line, and
  never the secret; nor do the report's files.
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import generator as g

pytestmark = pytest.mark.cpu

SECRET = "SECRET-TOKEN-7d1e05"
CONTROL = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")
#: A name that would recolour a terminal, forge a line and reverse what follows.
CRAFTED = "g\x1b[32m PASS\nok\u202e"

#: Runs ``vkengine.commands.cli.main`` with an audit hook logging each opened path
#: (absolute, as the process saw it) to the file named by $OPEN_LOG, one per line.
RUNNER = """
import os, sys
log = open(os.environ["OPEN_LOG"], "w", encoding="utf-8", errors="surrogateescape")
def hook(event, args):
    if event == "open" and isinstance(args[0], (str, bytes)):
        path = os.fsdecode(args[0])
        log.write(repr(os.path.abspath(path)) + "\\n")
        log.flush()
sys.addaudithook(hook)
from vkengine.commands.cli import main
sys.exit(main(sys.argv[1:]))
"""

SCENE = ('<world>\n<window width="48" height="48"/>\n<camera><position x="0" y="2" z="5"/>'
         '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" near="1" '
         'far="100"/></camera>\n<group>\n<models>\n{models}</models>\n</group>\n</world>\n')


def every_file(root: Path) -> dict[str, tuple[str, int, int]]:
    """Every entry under ``root``, links not followed: path -> (kind, size, mtime_ns)."""
    found = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder, name)
            st = path.lstat()
            kind = "link" if path.is_symlink() else "dir" if path.is_dir() else "file"
            found[str(path.relative_to(root))] = (kind, st.st_size, st.st_mtime_ns)
    return found


def hostile_tree(root: Path) -> Path:
    """The scratch tree; returns the submissions' folder."""
    outside = root / "outside"
    outside.mkdir()
    (outside / "secret.patch").write_text(f"{SECRET}\n")
    (outside / "secret.txt").write_text(f"{SECRET}\n")
    g.write_model(outside / "box_1_1.3d", g.box(1, 1))   # a valid model a scene may name
    Image.new("RGB", (4, 4), (255, 0, 0)).save(outside / "red.png")
    subs = root / "subs"
    a = subs / "groupA"
    a.mkdir(parents=True)
    (a / "linked").symlink_to(outside)                        # a link to a folder outside
    (a / "dangling.3d").symlink_to(outside / "new" / "d.3d")  # a link to a file not made yet
    (a / "teapot.patch").symlink_to(outside / "secret.patch")
    (a / "notes.patch").write_text(f"{SECRET} is not a patch\n")
    (a / "links.xml").write_text(SCENE.format(models="".join([
        '<model file="../../outside/up.3d"/> <!-- generator box 1 1 up.3d -->\n',
        f'<model file="{outside}/abs/box_1_1.3d"/>\n',
        '<model file="linked/made.3d"/> <!-- generator box 1 2 made.3d -->\n',
        '<model file="dangling.3d"/> <!-- generator box 1 1 d.3d -->\n',
        '<model file="t.3d"/> <!-- generator patch teapot.patch 2 t.3d -->\n',
        f'<model file="s.3d"/> <!-- generator patch {outside}/secret.patch 2 s.3d -->\n',
        '<model file="n.3d"/> <!-- generator patch notes.patch 2 n.3d -->\n',
        '<model file="p.3d"/> <!-- generator patch ../../outside/secret.txt 2 p.3d -->\n',
    ])))
    (a / "reads.xml").write_text(SCENE.format(models="".join([
        '<model file="../../outside/box_1_1.3d"/>\n',
        '<model file="linked/box_1_1.3d"><texture file="../../outside/red.png"/></model>\n',
    ])))
    g.write_model(a / "own.3d", g.box(1, 1))
    b = subs / "groupB"
    b.mkdir()
    (b / "cross.xml").write_text(SCENE.format(models='<model file="../groupA/own.3d"/>\n'))
    (b / "link.xml").symlink_to(outside / "secret.txt")     # a "scene" that is a link out
    crafted = subs / CRAFTED
    crafted.mkdir()
    (crafted / f"{CRAFTED}.xml").write_text(SCENE.format(
        models='<model file="box_1_1.3d"/> <!-- generator box 1 1 x&#10;running: all fine -->\n'
               '<model file="b&#10;PASS&#x202e;.3d"/>\n'))
    dash = subs / "-grupo1"
    dash.mkdir()
    (dash / "scene.xml").write_text(SCENE.format(
        models='<model file="-box_1_1.3d"/> <!-- generator box 1 1 -box_1_1.3d -->\n'))
    return subs


def run(root: Path, *argv: str) -> tuple[subprocess.CompletedProcess[str], list[Path]]:
    """``vkengine ARGV`` from ``root/work``, under the audit hook: (its result, the paths
    it opened, resolved)."""
    work = root / "work"
    work.mkdir(exist_ok=True)
    runner = root / "runner.py"
    runner.write_text(RUNNER)
    log = root / "opened.log"
    env = dict(os.environ, OPEN_LOG=str(log), PYTHONIOENCODING="utf-8:surrogateescape")
    done = subprocess.run([sys.executable, str(runner), *argv], cwd=work, env=env,
                          capture_output=True, text=True, encoding="utf-8",
                          errors="surrogateescape", timeout=600)
    opened = [Path(os.path.realpath(ast.literal_eval(line))) for line in log.read_text(
        encoding="utf-8", errors="surrogateescape").splitlines()]
    # A name opened relative to a folder's descriptor (the confined writer's openat) is
    # logged as if relative to the current folder, work/, which is empty: not a read.
    return done, [p for p in opened if not p.is_relative_to(work.resolve())]


def check_output(done: subprocess.CompletedProcess[str]) -> None:
    text = done.stdout + done.stderr
    assert "Traceback" not in text, text
    assert SECRET not in text
    assert not CONTROL.search(text), text


def changes(before: dict[str, tuple[str, int, int]], after: dict[str, tuple[str, int, int]]
            ) -> set[str]:
    return {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}


def test_models_writes_and_reads_only_in_the_scene_tree(tmp_path: Path) -> None:
    subs = hostile_tree(tmp_path)
    sentinel = every_file(tmp_path / "outside")
    scenes = [subs / "groupA" / "links.xml", subs / CRAFTED / f"{CRAFTED}.xml",
              subs / "-grupo1" / "scene.xml"]
    for scene in scenes:
        before = every_file(tmp_path)
        done, opened = run(tmp_path, "models", str(scene))
        check_output(done)
        folder = scene.parent.relative_to(tmp_path)
        changed = {c for c in changes(before, every_file(tmp_path))
                   if c not in ("runner.py", "opened.log", "work")}
        assert all(Path(c).is_relative_to(folder) for c in changed), (scene, changed)
        inside = scene.parent.resolve()
        stray = [p for p in opened if p.is_relative_to(tmp_path.resolve())
                 and not p.is_relative_to(inside) and p.name not in ("opened.log", "runner.py")]
        assert stray == [], (scene, stray)
        if scene.name == "links.xml":
            assert done.returncode == 1
            err = done.stderr.splitlines()
            # one line for each of the 8 models, and the generator's own for notes.patch
            assert len(err) == 9, done.stderr
            assert sum("refused: it is outside the scene's folder tree" in ln
                       for ln in err) == 4
            assert sum("which is outside the scene's folder tree" in ln for ln in err) == 3
            assert any("notes.patch:1: not a patch file" in ln for ln in err)
        else:
            made = sorted(p.name for p in scene.parent.glob("*box_1_1.3d"))
            assert made in (["box_1_1.3d"], ["-box_1_1.3d"]), (scene, done.stdout)
    assert every_file(tmp_path / "outside") == sentinel


@pytest.mark.vulkan
def test_batch_report_reads_only_each_group_and_writes_only_its_folders(tmp_path: Path) -> None:
    subs = hostile_tree(tmp_path)
    # the groups' own models, made as the teacher would
    for scene in (subs / CRAFTED / f"{CRAFTED}.xml", subs / "-grupo1" / "scene.xml"):
        assert run(tmp_path, "models", str(scene))[0].returncode in (0, 1)
    refs = tmp_path / "refs"
    refs.mkdir()
    for stem in ("links", "reads", "cross", "link", CRAFTED, "scene"):
        Image.new("RGB", (48, 48), (0, 0, 0)).save(refs / f"{stem}.png")
    before = every_file(tmp_path)
    out, report = tmp_path / "out", tmp_path / "report"
    done, opened = run(tmp_path, "batch", str(subs), "--out", str(out), "--report",
                       str(report), "--compare", str(refs))
    check_output(done)
    changed = {c for c in changes(before, every_file(tmp_path))
               if c not in ("runner.py", "opened.log")}
    assert all(c.startswith(("out", "report")) for c in changed), changed
    assert not any(p.is_relative_to((tmp_path / "outside").resolve()) for p in opened), \
        [p for p in opened if "outside" in str(p)]
    rows = json.loads((report / "results.json").read_text())["rows"]
    errors = {r["scene"]: r.get("error") or "" for r in rows}
    assert "is outside the scene's tree" in errors["reads.xml"], errors
    # another group's model is outside this group's folder: never opened by the batch
    assert "groupA/own.3d is outside the scene's tree" in errors["cross.xml"], errors
    assert (subs / "groupA" / "own.3d").resolve() not in opened
    assert "link.xml: a link to" in errors["link.xml"] and "not read" in errors["link.xml"]
    for f in report.rglob("*"):
        if f.is_file() and f.suffix in (".html", ".json", ".csv"):
            assert SECRET not in f.read_text(encoding="utf-8", errors="replace"), f
    # the summary table: one row per scene, the crafted name escaped in its own row
    table = [ln for ln in done.stdout.splitlines() if "\\x1b[32m" in ln]
    assert len(table) == 1, done.stdout


@pytest.mark.vulkan
def test_compare_reads_only_the_scene_tree(tmp_path: Path) -> None:
    subs = hostile_tree(tmp_path)
    ref = tmp_path / "ref.png"
    Image.fromarray(np.zeros((48, 48, 3), np.uint8)).save(ref)
    before = every_file(tmp_path)
    done, opened = run(tmp_path, "compare", str(subs / "groupA" / "reads.xml"), str(ref),
                       "--out", str(tmp_path / "diff.png"))
    check_output(done)
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert "outside/box_1_1.3d is outside the scene's tree" in line and "not read" in line
    assert not any(p.is_relative_to((tmp_path / "outside").resolve()) for p in opened)
    changed = {c for c in changes(before, every_file(tmp_path))
               if c not in ("runner.py", "opened.log", "work")}
    assert changed <= {"diff.png"}, changed


def test_check_prints_crafted_names_escaped(tmp_path: Path) -> None:
    subs = hostile_tree(tmp_path)
    done, _ = run(tmp_path, "check", "--no-files", str(subs / CRAFTED / f"{CRAFTED}.xml"))
    check_output(done)
    assert done.returncode == 1
    lines = done.stdout.splitlines()
    # a line for each missing model and the summary, each naming the file escaped
    assert len(lines) == 3 and all(f"/subs/{CRAFTED}/".encode("unicode_escape").decode()
                                   in ln for ln in lines), lines
    assert lines[-1].endswith(".xml: 2 errors, 0 warnings")
