"""``vkengine models`` on a submission it did not write (issue 32 sections 1-3, 5, 17, 18 and
issue 30 section 5): where it writes, what it replaces, what it reads, what it prints,
how much it makes, and other groups' comments and argument orders."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from helpers.models_cmd import CONTROL, PATCH, SECRET, every_file, run, write_scene

import generator as g

pytestmark = pytest.mark.cpu


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


# -- 1. a model is made only inside the scene's folder tree ---------------------------------

def test_models_are_made_only_inside_the_scene_folder(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "elsewhere").mkdir()
    group = tmp_path / "group"
    group.mkdir()
    (group / "linked").symlink_to(tmp_path / "elsewhere")     # a folder link out of the tree
    (group / "dangling.3d").symlink_to(tmp_path / "elsewhere" / "new" / "d.3d")
    absolute = tmp_path / "abs" / "deep" / "box_1_1.3d"
    scene = write_scene(group, "".join([
        '<model file="../up/box_1_1.3d"/>\n',
        f'<model file="{absolute}"/>\n',
        '<model file="linked/box_1_2.3d"/>\n',
        '<model file="dangling.3d"/> <!-- generator box 1 1 dangling.3d -->\n',
        '<model file="inside/box_2_1.3d"/>\n',
    ]))
    outside = {k: v for k, v in every_file(tmp_path).items() if not k.startswith("group")}
    code, out, err = run(scene, capsys)
    assert code == 1
    lines = err.splitlines()
    assert len(lines) == 4, err
    for line, shown in zip(lines, ["up/box_1_1.3d", "abs/deep/box_1_1.3d",
                                   "elsewhere/box_1_2.3d", "elsewhere/new/d.3d"], strict=True):
        assert line.startswith(f"vkengine models: {shown}: refused: it is outside the scene's "
                               "folder tree (group); not made ('vkengine models --allow-dir "
                               "DIR' allows a folder on purpose)"), line
    # nothing made, no folder made, outside the tree; the model inside is made
    assert {k: v for k, v in every_file(tmp_path).items() if not k.startswith("group")} == outside
    assert g.read_model(group / "inside" / "box_2_1.3d").triangle_count == 12
    assert out.splitlines()[-1].endswith("5 models, 1 made, 0 present, 4 could not be made")
    # a scene that is a link to a scene elsewhere: its models are beside the target, outside
    # the tree of the folder the scene was named in
    real = write_scene(tmp_path / "elsewhere", '<model file="box_1_1.3d"/>\n', "real.xml")
    (group / "evil.xml").symlink_to(real)
    code, _, err = run(group / "evil.xml", capsys)
    assert code == 1 and "elsewhere/box_1_1.3d: refused" in err
    assert not (tmp_path / "elsewhere" / "box_1_1.3d").exists()


def test_allow_dir_widens_the_tree_on_purpose(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path / "course" / "phase1", '<model file="../models/box_1_1.3d"/>\n')
    code, _, err = run(scene, capsys)
    assert code == 1 and "refused" in err and not (tmp_path / "course" / "models").exists()
    code, out, err = run(scene, capsys, "--allow-dir", str(tmp_path / "course"))
    assert code == 0, err
    assert "1 made" in out and (tmp_path / "course" / "models" / "box_1_1.3d").is_file()


def test_a_folder_swapped_for_a_link_after_the_check_is_not_written_through(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The check is made again when the file is opened: the write opens each folder from
    the tree's root without following links, so a link put there meanwhile is refused."""
    root = tmp_path / "group"
    (root / "models").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    target = root / "models" / "s.3d"
    # as vkengine models would: the path resolved and checked first ...
    assert target.resolve().is_relative_to(root)
    # ... then the folder becomes a link to elsewhere before the generator writes
    (root / "models").rmdir()
    (root / "models").symlink_to(tmp_path / "elsewhere")
    with g.confined((str(root),)), pytest.raises(PermissionError, match="outside"):
        g.write_model(str(target), g.box(1, 1))
    # and where the link is put between the writer's own look and its open: the folder is
    # opened one name at a time from the root, without following links
    with pytest.raises(PermissionError, match="'models' on its way is not a folder"):
        g.open_folder(str(root / "models"), (str(root),))
    assert os.listdir(tmp_path / "elsewhere") == []
    # a path outside the roots, and folders made for it: refused, nothing made
    with g.confined((str(root),)), pytest.raises(PermissionError, match="outside"):
        g.write_model(str(tmp_path / "x" / "s.3d"), g.box(1, 1))
    with pytest.raises(PermissionError):
        g.open_folder(str(tmp_path / "new" / "deep"), (str(root),), make=True)
    assert not (tmp_path / "new").exists() and not (tmp_path / "x").exists()
    # reads too (a patch file a comment names): a link put in a checked file's place is
    # refused when the file is opened, unread
    from generator.inputs import read_input

    (tmp_path / "elsewhere" / "secret.patch").write_text(SECRET)
    (root / "t.patch").symlink_to(tmp_path / "elsewhere" / "secret.patch")
    with g.confined((str(root),)), pytest.raises(PermissionError, match="may be read in"):
        read_input(root / "t.patch", "patch")
    # the link put there after the path was resolved: O_NOFOLLOW on the last name
    import generator.inputs as inputs

    with monkeypatch.context() as m, g.confined((str(root),)), \
            pytest.raises(OSError, match="link put in its place"):
        m.setattr(inputs.os.path, "realpath", os.path.abspath)
        read_input(root / "t.patch", "patch")
    with g.confined((str(tmp_path),)):   # where it is allowed, it is read as before
        assert read_input(root / "t.patch", "patch") == SECRET.encode()
    # inside: written, in place, no temporary file left
    (root / "models").unlink()
    with g.confined((str(root),)):
        os.close(g.open_folder(str(root / "models" / "a"), (str(root),), make=True))
        g.write_model(str(root / "models" / "a" / "s.3d"), g.box(1, 1))
    assert os.listdir(root / "models" / "a") == ["s.3d"]


# -- 2. only this generator's own files are replaced -----------------------------------------

def test_files_the_generator_did_not_write_are_never_replaced(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, "".join([
        '<model file="text.3d"/> <!-- generator box 1 1 text.3d -->\n',
        '<model file="theirs.3d"/> <!-- generator sphere 1 8 4 theirs.3d -->\n',
        '<model file="obj.obj"/> <!-- generator box 2 2 obj.obj -->\n',
        '<model file="ours.3d"/> <!-- generator box 1 2 ours.3d -->\n',
        '<model file="group.3d"/> <!-- generator box 1 1 group.3d -->\n',
    ]))
    # a text file named like a model, with a line that reads like this generator's mark,
    # that no reader takes: kept, with one line
    (tmp_path / "text.3d").write_text("# generator box 1 1 text.3d\nour notes, not a model\n")
    # another group's own text format (generator/foreign.py reads it): a readable model
    # of another format, kept and never called stale
    (tmp_path / "group.3d").write_text("# generator box 1 1 group.3d\n3\n0 0 0\n1 0 0\n0 1 0\n")
    # a readable model another program wrote (no mark): readable, never "stale"
    g.write_model(tmp_path / "theirs.3d", g.cone(1, 1, 5, 1), comment="blender export")
    g.write_model(tmp_path / "obj.obj", g.box(1, 1))
    g.write_model(tmp_path / "ours.3d", g.box(1, 1), comment="generator box 1 1 ours.3d")
    before = {p: (tmp_path / p).read_bytes()
              for p in ("text.3d", "theirs.3d", "obj.obj", "group.3d")}
    code, out, err = run(scene, capsys)
    assert code == 1
    (line,) = err.splitlines()
    assert line.startswith("vkengine models: text.3d: it exists and this generator did not write")
    assert "stale" not in out.replace("ours.3d", "")[: out.find("ours")]
    assert "running: generator box 1 2 ours.3d  (stale: it was made by 'generator box 1 1 " \
           "ours.3d'" in out
    assert {p: (tmp_path / p).read_bytes() for p in before} == before
    assert out.splitlines()[-1].endswith("5 models, 1 made, 3 present, 1 could not be made")


# -- 3. inputs a scene names are read only from its tree, and never quoted -------------------

def test_a_patch_file_outside_the_tree_is_never_read(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    secret = tmp_path / "home" / "token.patch"
    secret.parent.mkdir()
    secret.write_text(f"{SECRET}\n")
    group = tmp_path / "group"
    group.mkdir()
    (group / "teapot.patch").symlink_to(secret)           # a link in the tree, to outside
    (group / "fake.patch").write_text(f"{SECRET}: not a patch\n")   # in the tree, no patch
    scene = write_scene(group, "".join([
        f'<model file="a.3d"/> <!-- generator patch {secret} 4 a.3d -->\n',
        '<model file="b.3d"/> <!-- generator patch ../home/token.patch 4 b.3d -->\n',
        '<model file="c.3d"/> <!-- generator patch teapot.patch 4 c.3d -->\n',
        '<model file="d.3d"/> <!-- generator patch fake.patch 4 d.3d -->\n',
    ]))
    code, out, err = run(scene, capsys)
    assert code == 1
    assert SECRET not in out + err
    line = {m: next(ln for ln in err.splitlines() if f" group/{m}: " in ln)
            for m in ("a.3d", "b.3d", "c.3d", "d.3d")}
    for m in ("a.3d", "b.3d"):
        assert "home/token.patch, which is outside the scene's folder tree (group): not read" \
               in line[m], line[m]
    assert "teapot.patch, which is outside the scene's folder tree" in line["c.3d"]
    assert "fake.patch:1: not a patch file (its first line is not the number of patches)" in err
    assert not any((group / m).exists() for m in ("a.3d", "b.3d", "c.3d", "d.3d"))


def test_a_patch_path_from_the_repository_root(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 30 section 5: a comment written from the repository's root, and the
    ../../patches folder, within the tree --allow-dir names."""
    repo = tmp_path / "repo"
    (repo / "patches").mkdir(parents=True)
    (repo / "patches" / "teapot.patch").write_text(PATCH)
    scene = write_scene(repo / "scenes" / "phase3", '<model file="b.3d"/> <!-- generator patch '
                        'patches/teapot.patch 3 b.3d -->\n<model file="bezier_2.3d"/>\n')
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 0, err
    assert "patches/teapot.patch is taken from repo/, above the scene" in out
    # bezier_2.3d: the teapot's patch file in ../../patches/, within the tree
    assert "running: generator patch repo/patches/teapot.patch 2 repo/scenes/phase3/" \
           "bezier_2.3d" in out
    assert g.read_model(scene.parent / "b.3d").vertex_count == 16
    assert g.read_model(scene.parent / "bezier_2.3d").vertex_count == 9


# -- 5. names printed with their control characters escaped ---------------------------------

def test_crafted_names_cannot_forge_lines_or_escapes(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    forged = "x\n\x1b[32mrunning: generator box 1 1 ok.3d  (all fine)\x1b[0m\u202e"
    folder = tmp_path / f"g{forged}"
    # XML keeps a newline written as &#10; in an attribute (no ESC: XML has none)
    in_xml = "\nrunning: generator box 1 1 ok.3d  (all fine)\u202e".replace("\n", "&#10;")
    scene = write_scene(folder, f'<model file="m{in_xml}.3d"/>\n'
                        '<model file="box_1_1.3d"/> <!-- generator box 1 1 box_1_1.3d -->\n'
                        '<model file="p.3d"/> <!-- generator patch bad.patch 2 p.3d -->\n')
    (folder / "bad.patch").write_text("no patch\n")
    code, out, err = run(scene, capsys)
    assert code == 1
    assert not CONTROL.search(out + err), (out + err)
    # one line per model and the summary: a forged "running" line stays inside its own;
    # the generator's own message names the folder escaped too
    errs = err.splitlines()
    assert len(errs) == 3 and "cannot tell how to make it" in errs[0]
    assert errs[1].startswith("generator: error: gx\\n\\x1b[32m") and "bad.patch:1: not a patch" \
        in errs[1]
    assert len(out.splitlines()) == 3
    assert [ln for ln in out.splitlines() if ln.startswith("running:")] == out.splitlines()[:2]
    assert "\\x1b[32m" in out and "\\n" in err and "\\u202e" in err
    assert (folder / "box_1_1.3d").is_file()
    # a scene the loader refuses: its one line escaped too
    (folder / "scene.xml").write_text("<world>\x1b</world>")
    code, out, err = run(scene, capsys)
    assert code == 1 and len(err.splitlines()) == 1 and not CONTROL.search(err)
    from vkengine.errors import printable

    assert printable("a\tb\x00\udcff") == "a\\tb\\x00\\udcff"


# -- 17. a total budget for one run -----------------------------------------------------------

def test_a_run_has_a_total_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, "".join(f'<model file="sphere_1_100_{50 + k}.3d"/>\n'
                                          for k in range(5)))
    code, out, err = run(scene, capsys, "--max-vertices", "8000")
    assert code == 1
    lines = err.splitlines()
    # the second sphere would pass the total: refused before it is built, then one line
    assert lines[-1].startswith("vkengine models: scene.xml: the run's budget is spent")
    assert "would have 5,250 vertices, more than the 2,851 left of this run's total" in err
    assert lines[-1].endswith("a model of 5,250 vertices was refused, 2,851 are left of the "
                              "total of 8,000 (--max-vertices); no more models are made in "
                              "this run (raise the total to make them)")
    made = sorted(p.name for p in tmp_path.glob("*.3d"))
    assert made == ["sphere_1_100_50.3d"]
    assert out.splitlines()[-1].endswith("5 models, 1 made, 0 present, 4 could not be made")
    # raised on purpose, all are made
    code, out, err = run(scene, capsys, "--max-vertices", "100000")
    assert code == 0, err
    # time and bytes: spent after the first model
    (tmp_path / "sphere_1_100_51.3d").unlink()
    (tmp_path / "sphere_1_100_52.3d").unlink()
    code, out, err = run(scene, capsys, "--max-bytes", "1")
    assert code == 1 and len(err.splitlines()) == 1
    assert "bytes written, the total is 1 (--max-bytes); no more models" in err
    assert out.splitlines()[-1].endswith("5 models, 1 made, 3 present, 1 could not be made")
    code, out, err = run(scene, capsys, "--max-seconds", "1e-9")
    assert code == 1 and "s spent, the total is 1e-09 s (--max-seconds)" in err
    assert out.splitlines()[-1].endswith("5 models, 0 made, 4 present, 1 could not be made")


# -- 18. a path starting with "-" is never an option -------------------------------------

def test_a_folder_named_like_an_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "-grupo1").mkdir()
    (tmp_path / "-grupo1" / "teapot.patch").write_text(PATCH)
    scene = write_scene(tmp_path / "-grupo1", '<model file="-h.3d"/> <!-- generator box 1 1 '
                        '-h.3d -->\n<model file="b.3d"/> <!-- generator patch teapot.patch 2 '
                        "b.3d -->\n")
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert "running: generator box 1 1 ./-grupo1/-h.3d" in out
    assert "running: generator patch ./-grupo1/teapot.patch 2 ./-grupo1/b.3d" in out
    assert g.read_model(tmp_path / "-grupo1" / "-h.3d").triangle_count == 12


# -- issue 30 section 5: other groups' comments and argument orders --------------------------

def test_other_groups_comments_and_orders(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, "".join([
        '<model file="inner.3d">\n  <!-- generator sphere 1 8 4 inner.3d -->\n'
        '  <color><diffuse R="200" G="0" B="0"/></color>\n</model>\n',
        '<model file="t.3d"/> <!-- generator torus 0.5 2 12 8 t.3d -->\n',
        '<model file="r.3d"/> <!-- generator ring 3 40 1 r.3d -->\n',
        '<model file="q.3d"/> <!-- generator ring 2 2 10 q.3d -->\n',
        '<model file="late.3d">\n  <color/>\n  <!-- generator box 1 1 late.3d -->\n</model>\n',
    ]))
    code, out, err = run(scene, capsys)
    lines = out.splitlines()
    assert lines[0].startswith("running: generator sphere 1 8 4 inner.3d  (missing; from the "
                               "comment at scene.xml:6)")
    assert lines[1] == ("running: generator torus 2 0.5 12 8 t.3d  (missing; from the comment "
                        "at scene.xml:10; read as another group's torus TUBE_RADIUS RADIUS "
                        "(glutSolidTorus's order): torus 2 0.5 12 8)")
    assert lines[2] == ("running: generator ring 2 3 40 r.3d  (missing; from the comment at "
                        "scene.xml:11; read as another group's ring OUTER_RADIUS SLICES WIDTH: "
                        "ring 2 3 40)")
    q_line, late_line = err.splitlines()
    assert q_line.endswith("is refused by this generator: INNER_RADIUS 2 must be smaller than "
                           "OUTER_RADIUS 2")
    # a comment after another child is not the model's own
    assert late_line.startswith("vkengine models: late.3d: missing; cannot tell how to make it")
    np.testing.assert_array_equal(g.read_model(tmp_path / "t.3d").positions,
                                  g.torus(2, 0.5, 12, 8).positions)
    np.testing.assert_array_equal(g.read_model(tmp_path / "r.3d").positions,
                                  g.ring(2, 3, 40).positions)
    assert code == 1


def test_the_usual_parameters_never_replace_a_file_that_reads(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, '<model file="sphere.3d"/>\n')
    g.write_model(tmp_path / "sphere.3d", g.sphere(2, 20, 20),
                  comment="generator sphere 2 20 20 sphere.3d")
    before = (tmp_path / "sphere.3d").read_bytes()
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert "running" not in out and "1 present" in out
    assert (tmp_path / "sphere.3d").read_bytes() == before


def test_backslash_paths_in_models_and_comments(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """A Windows student's ``models\\sphere.3d`` (issue 30 §2): the file is made in the folder
    ``models`` with the comment's parameters, never as a name with a backslash in it; the
    comment on a table row is matched the same way."""
    scene = write_scene(tmp_path, "".join([
        '<model file="models\\sphere.3d"/> <!-- generator sphere 1 16 8 models\\sphere.3d -->\n',
        '<model file="models\\box.3d"/>\n',
        '<!--\n  models\\box.3d  generator box 2 3 models\\box.3d\n-->\n',
    ]))
    code, out, err = run(scene, capsys)
    assert code == 0, out + err
    assert "generator sphere 1 16 8 models/sphere.3d  (missing; from the comment" in out, out
    assert "generator box 2 3 models/box.3d" in out, out
    assert sorted(os.listdir(tmp_path / "models")) == ["box.3d", "sphere.3d"]
    assert not any("\\" in name for name in os.listdir(tmp_path))
    assert g.read_model(tmp_path / "models" / "sphere.3d").vertex_count \
        == g.sphere(1, 16, 8).vertex_count
