"""``vkengine models SCENE.xml``: missing and stale models made from the scene's
``<!-- generator ... -->`` comments or from their file names, in-process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REFERENCE

import generator as g
from vkengine.commands import models as cmd

pytestmark = pytest.mark.cpu

TEAPOT = REFERENCE / "teapot.patch"
PATCH = """1
0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15
16
""" + "".join(f"{x}, {y}, 0\n" for y in range(4) for x in range(4))


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Commands are printed with paths as seen from the current folder.
    monkeypatch.chdir(tmp_path)


def write_scene(folder: Path, models: str, name: str = "scene.xml",
                encoding: str = "utf-8") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    decl = f'<?xml version="1.0" encoding="{encoding}"?>\n' if encoding != "utf-8" else ""
    xml = (f'{decl}<world>\n<window width="64" height="64"/>\n<camera><position x="0" y="0" '
           'z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" '
           f'near="1" far="100"/></camera>\n<group>\n<models>\n{models}</models>\n</group>\n'
           "</world>\n")
    path = folder / name
    path.write_bytes(xml.encode(encoding))
    return path


def run(scene: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str, str]:
    code = cmd.main([str(scene), *extra])
    out = capsys.readouterr()
    return code, out.out, out.err


def recorded(path: Path) -> str:
    data = path.read_bytes()
    head = data[: data.index(b"end_header")].decode()
    return next(ln for ln in head.splitlines() if ln.startswith("comment "))


def test_missing_models_are_made_from_comments_and_names(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    (tmp_path / "scene" / "models").mkdir(parents=True)
    (tmp_path / "scene" / "teapot.patch").write_text(PATCH)
    scene = write_scene(tmp_path / "scene", "".join([
        '<model file="box_2_3.3d"/> <!-- generator box 2 3 box_2_3.3d -->\n',
        '<model file="cone.3d" > <!-- generator cone 1 2 4 3 cone.3d -->\n</model>\n',
        '<model file="bezier_4.3d"/> <!-- generator patch teapot.patch 4 bezier_4.3d -->\n',
        '<model file="plane_2_3.3d"/> <!-- generator 2 3 plane_2_3.3d -->\n',
        '<model file="models/sphere_1_8_4.3d"/>\n',
        '<model file="torus.obj"/> <!-- generator torus 3 1 12 7 torus.obj -->\n',
    ]))
    # Run from another folder: paths in the comments are relative to the scene's folder.
    monkeypatch.chdir(tmp_path)
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert err == ""
    lines = out.splitlines()
    assert ("running: generator box 2 3 scene/box_2_3.3d  (missing; from the comment at "
            "scene.xml:6)") in lines
    assert any(ln.startswith("running: generator patch scene/teapot.patch 4 scene/bezier_4.3d")
               for ln in lines)
    assert any("generator plane 2 3 scene/plane_2_3.3d" in ln and "names no shape" in ln
               for ln in lines)
    assert any("generator sphere 1 8 4 scene/models/sphere_1_8_4.3d" in ln
               and "from its file name" in ln for ln in lines)
    assert lines[-1].endswith("6 models, 6 made, 0 present, 0 could not be made")
    d = tmp_path / "scene"
    np.testing.assert_array_equal(g.read_model(d / "cone.3d").positions,
                                  g.cone(1, 2, 4, 3).positions)
    assert g.read_model(d / "bezier_4.3d").vertex_count == 25
    assert g.read_model(d / "torus.obj").triangle_count == g.torus(3, 1, 12, 7).triangle_count
    assert recorded(d / "box_2_3.3d") == "comment generator box 2 3 scene/box_2_3.3d"
    # Everything is there now: a second run makes nothing.
    code, out, _ = run(scene, capsys)
    assert code == 0 and "running" not in out and "0 made, 6 present" in out
    assert sorted(p.name for p in d.iterdir() if p.name.startswith(".")) == []


def test_stale_and_unreadable_models_are_remade(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, '<model file="s.3d"/> <!-- generator sphere 1 8 4 s.3d -->\n'
                        '<model file="box_2_3.3d"/>\n<model file="kept.3d"/>\n')
    g.write_model(tmp_path / "s.3d", g.sphere(1, 6, 3), comment="generator sphere 1 6 3 s.3d")
    # One of this generator's files, cut short: its header says it made it, so it is remade.
    g.write_model(tmp_path / "box_2_3.3d", g.box(1, 1), comment="generator box 1 1 box_2_3.3d")
    data = (tmp_path / "box_2_3.3d").read_bytes()
    (tmp_path / "box_2_3.3d").write_bytes(data[: len(data) - 7])
    # Present, readable, made by no recorded command: kept as it is.
    g.write_model(tmp_path / "kept.3d", g.plane(1, 1))
    kept_before = (tmp_path / "kept.3d").read_bytes()
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert "stale: it was made by 'generator sphere 1 6 3 s.3d'" in out
    assert "running: generator box 2 3 box_2_3.3d  (unreadable: " in out
    assert g.read_model(tmp_path / "s.3d").vertex_count == g.sphere(1, 8, 4).vertex_count
    assert g.read_model(tmp_path / "box_2_3.3d").triangle_count == g.box(2, 3).triangle_count
    assert (tmp_path / "kept.3d").read_bytes() == kept_before
    # Issue 32 section 2: a file this generator did not write (another group's format) is
    # never replaced, even named like one of its models: one line, exit 1.
    (tmp_path / "box_2_3.3d").write_text("8\n0 0 0\n0 0 1\n")
    code, out, err = run(scene, capsys)
    assert code == 1
    (line,) = err.splitlines()
    assert line.startswith("vkengine models: box_2_3.3d: it exists and this generator did not "
                           "write it") and "not replaced" in line
    assert (tmp_path / "box_2_3.3d").read_text() == "8\n0 0 0\n0 0 1\n"
    g.write_model(tmp_path / "box_2_3.3d", g.box(2, 3), comment="generator box 2 3 x.3d")
    # Recorded "2.0" is the same number as the wanted "2": not stale.
    g.write_model(tmp_path / "s.3d", g.sphere(1, 8, 4), comment="generator sphere 1.0 8 4 x.3d")
    code, out, _ = run(scene, capsys)
    assert code == 0 and "running" not in out


def test_what_cannot_be_inferred_is_named_and_fails(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, '<model file="cylinder.3d"/>\n<model file="bezier_10.3d"/>\n'
                        '<model file="box_1_1.3d"/>\n'
                        '<model file="w.3d"/> <!-- made with blender -->\n'
                        '<model file="next.3d"/>\n<!-- generator box 1 1 next.3d -->\n')
    code, out, err = run(scene, capsys)
    assert code == 1
    errs = err.splitlines()
    assert len(errs) == 4
    assert errs[0].startswith("vkengine models: cylinder.3d: missing; cannot tell how to make "
                              "it: no '<!-- generator ... -->' comment")
    assert "cylinder_RADIUS_HEIGHT_SLICES_STACKS.3d" in errs[0]
    assert "generator patch PATCHFILE 10 bezier_10.3d" in errs[1] and "none is in" in errs[1]
    assert errs[2].startswith("vkengine models: w.3d: missing")
    # A comment on the next line belongs to no model.
    assert errs[3].startswith("vkengine models: next.3d: missing")
    assert (tmp_path / "box_1_1.3d").exists()  # the others are still made
    assert out.splitlines()[-1].endswith("5 models, 1 made, 0 present, 4 could not be made")


def test_a_generator_error_leaves_no_file(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, '<model file="s.3d"/> <!-- generator sphere 1 2 10 s.3d -->\n'
                        '<model file="t.3d"/> <!-- generator patch none.patch 3 t.3d -->\n')
    code, _, err = run(scene, capsys)
    assert code == 1
    # Refused before the generator runs, naming the argument and what to run instead.
    s_line, t_line = err.splitlines()
    assert s_line.startswith("vkengine models: s.3d: missing; cannot tell how to make it: the "
                             "comment at scene.xml:6 ('generator sphere 1 2 10 s.3d') is "
                             "refused by this generator: SLICES must be an integer >= 3")
    assert s_line.endswith("; run instead: generator sphere 1 3 10 s.3d")
    assert "names none.patch is in none of the usual places" in t_line
    assert "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == ["scene.xml"]


def test_dry_run_makes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, '<model file="box_2_3.3d"/>\n')
    code, out, _ = run(scene, capsys, "--dry-run")
    assert code == 1 and "would run: generator box 2 3 box_2_3.3d" in out
    assert not (tmp_path / "box_2_3.3d").exists()


def test_latin1_scene_and_the_cli(tmp_path: Path) -> None:
    scene = write_scene(tmp_path, '<!-- modèle généré -->\n'
                        '<model file="box_2_3.3d"/> <!-- generator box 2 3 box_2_3.3d é -->\n',
                        encoding="ISO-8859-1")
    done = subprocess.run([sys.executable, "-m", "vkengine", "models", str(scene)],
                          capture_output=True, text=True, timeout=120)
    # "é" is an extra argument the generator refuses: the file name, which says box 2 3,
    # is taken instead, and the output says so.
    assert done.returncode == 0, done.stderr
    assert "the comment at scene.xml:8 says 'generator box 2 3 box_2_3.3d \xe9', but the " \
           "file name says box 2 3: made as the name says" in done.stdout
    assert "Traceback" not in done.stderr
    assert g.read_model(tmp_path / "box_2_3.3d").triangle_count == g.box(2, 3).triangle_count
    scene.write_bytes(scene.read_bytes().replace(" \xe9 -->".encode("latin-1"), b" -->"))
    done = subprocess.run([sys.executable, "-m", "vkengine", "models", str(scene)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "1 present" in done.stdout  # made by the same command the comment now says


def test_bad_scene_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "bad.xml").write_text("<world><group></world>")
    code, _, err = run(tmp_path / "bad.xml", capsys)
    assert code == 1 and len(err.splitlines()) == 1 and "bad.xml:1" in err


@pytest.mark.usefixtures("reference")   # skipped, or failed in CI, without ../shared
def test_course_reference_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # test_4_6.xml names all five course models, with their comments.
    ref = TEAPOT.parent / "phase4" / "test_4_6.xml"
    (tmp_path / "test_4_6.xml").write_bytes(ref.read_bytes())
    (tmp_path / "teapot.patch").write_bytes(TEAPOT.read_bytes())
    code, out, err = run(tmp_path / "test_4_6.xml", capsys)
    assert code == 0, err
    assert "5 made" in out
    assert g.read_model(tmp_path / "bezier_10.3d").vertex_count == 32 * 11 * 11


def test_table_of_commands_in_a_comment(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    # This project's scenes list their models in one header comment.
    scene = write_scene(tmp_path, '<model file="models/moon.3d"/>\n'
                        '<model file="models/ring.3d"/> <!-- generator ring 1 2 12 r.3d -->\n')
    scene.write_text("<!-- models:\n  models/moon.3d  generator sphere 1 12 8 models/moon.3d\n"
                     "  models/ring.3d  generator ring 1 3 40 models/ring.3d\n-->\n"
                     + scene.read_text())
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert ("running: generator sphere 1 12 8 models/moon.3d  (missing; from the comment at "
            "scene.xml:2)") in out
    # The comment on the model's own line wins over the table.
    assert "running: generator ring 1 2 12 models/ring.3d" in out


# ------------------------------------------------------------------ issue 21: other groups' scenes

def made_as(path: Path, mesh: g.Mesh) -> None:
    """The model file holds exactly ``mesh``."""
    got = g.read_model(path)
    np.testing.assert_array_equal(got.positions, mesh.positions)
    np.testing.assert_array_equal(got.indices, mesh.indices)


def test_a_stale_comment_gives_way_to_the_file_name(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "teapot.patch").write_text(PATCH)
    scene = write_scene(tmp_path, "".join([
        '<model file="sphere_1_8_8.3d"/> <!-- generator sphere 3 14 14 sphere_1_8_8.3d -->\n',
        '<model file="teapot.3d"/> <!-- generator cone 1 2 4 3 teapot.3d -->\n',
        '<model file="cometa.3d"/> <!-- generator box 2 3 cometa.3d -->\n',
    ]))
    code, out, err = run(scene, capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == ("running: generator sphere 1 8 8 sphere_1_8_8.3d  (missing; from its file "
                        "name; the comment at scene.xml:6 says 'generator sphere 3 14 14 "
                        "sphere_1_8_8.3d', but the file name says sphere 1 8 8: made as the name "
                        "says)")
    assert lines[1].startswith("running: generator patch teapot.patch 10 teapot.3d  (missing; "
                               "from the course's usual parameters (default); the comment at "
                               "scene.xml:7 says 'generator cone 1 2 4 3 teapot.3d', but the "
                               "file name says patch teapot.patch 10: made as the name says; "
                               "teapot.3d names no parameters")
    assert lines[2].startswith("running: generator patch teapot.patch 10 cometa.3d")
    assert "the comment at scene.xml:8 says 'generator box 2 3 cometa.3d'" in lines[2]
    made_as(tmp_path / "sphere_1_8_8.3d", g.sphere(1, 8, 8))
    made_as(tmp_path / "teapot.3d", g.patch(str(tmp_path / "teapot.patch"), 10))
    made_as(tmp_path / "cometa.3d", g.patch(str(tmp_path / "teapot.patch"), 10))
    # without the teapot's patch file anywhere: nothing is made, and one line says why
    (tmp_path / "teapot.patch").unlink()
    (tmp_path / "teapot.3d").unlink()
    code, out, err = run(scene, capsys)
    assert code == 1
    (line,) = err.splitlines()
    assert line.startswith("vkengine models: teapot.3d: missing; cannot tell how to make it: the "
                           "comment at scene.xml:7 says 'generator cone 1 2 4 3 teapot.3d', but "
                           "the file name says a patch (teapot.3d is the course's Bezier teapot")
    assert line.endswith("made nothing, fix the comment or the name")
    assert not (tmp_path / "teapot.3d").exists()


def test_other_groups_and_years_command_forms(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path, "".join([
        '<model file="c.3d"/> <!-- generator cylinder 1 2 10 c.3d -->\n',
        '<model file="s.3d"/> <!-- generator sphere 8 8 1 s.3d -->\n',
        '<model file="p.3d"/> <!-- generator plane 3 p.3d -->\n',
        '<model file="t.3d"/> <!-- generator torus 1 0.5 10 2 t.3d -->\n',
        '<model file="k.3d"/> <!-- generator cone 1 2 k.3d -->\n',
    ]))
    code, out, err = run(scene, capsys)
    assert code == 1
    lines = out.splitlines()
    assert lines[0] == ("running: generator cylinder 1 2 10 1 c.3d  (missing; from the comment "
                        "at scene.xml:6; cylinder RADIUS HEIGHT SLICES (another group's form): "
                        "STACKS 1 added)")
    assert lines[1] == ("running: generator sphere 1 8 8 s.3d  (missing; from the comment at "
                        "scene.xml:7; read as the 2021/22 sphere SLICES STACKS RADIUS: sphere 1 8 "
                        "8)")
    assert lines[2] == ("running: generator plane 3 1 p.3d  (missing; from the comment at "
                        "scene.xml:8; read as the 2021/22 plane SIZE (two triangles): DIVISIONS 1 "
                        "added)")
    t_line, k_line = err.splitlines()
    assert t_line == ("vkengine models: t.3d: missing; cannot tell how to make it: the comment at "
                      "scene.xml:9 ('generator torus 1 0.5 10 2 t.3d') is refused by this "
                      "generator: STACKS must be an integer >= 3 (got '2'); run instead: generator "
                      "torus 1 0.5 10 3 t.3d")
    assert k_line.endswith("is refused by this generator: cone takes 4 arguments, RADIUS HEIGHT "
                           "SLICES STACKS (got 2: 1 2)")
    made_as(tmp_path / "c.3d", g.cylinder(1, 2, 10, 1))
    made_as(tmp_path / "s.3d", g.sphere(1, 8, 8))
    made_as(tmp_path / "p.3d", g.plane(3, 1))
    assert not (tmp_path / "t.3d").exists() and not (tmp_path / "k.3d").exists()
    # the form as this generator writes it is stale-checked against what it records
    code, out, _ = run(scene, capsys)
    assert "3 present" in out and "running" not in out


@pytest.mark.parametrize("place", [".", "..", "models", "patches"])
def test_a_patch_file_is_found_in_the_usual_places(tmp_path: Path, place: str,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "scenes" / "phase3"
    (folder / place).mkdir(parents=True, exist_ok=True)
    (folder / place / "teapot.patch").write_text(PATCH)
    scene = write_scene(folder, '<model file="b.3d"/> <!-- generator patch teapot.patch 4 b.3d '
                        '-->\n<model file="bezier_3.3d"/>\n')
    extra: tuple[str, ...] = ()
    if place == "..":
        # Above the scene's folder: outside its tree (issue 32 section 3), named, not read,
        # until --allow-dir takes the folder in on purpose.
        code, out, err = run(scene, capsys)
        assert code == 1 and not (folder / "b.3d").exists()
        first = err.splitlines()[0]
        assert "the one in ../ (scenes/teapot.patch) is outside the scene's folder tree " \
               "(scenes/phase3): not read ('vkengine models --allow-dir DIR'" in first
        extra = ("--allow-dir", str(tmp_path / "scenes"))
    code, out, err = run(scene, capsys, *extra)
    assert code == 0, err
    shown = os.path.normpath(os.path.join("scenes/phase3", place, "teapot.patch"))
    lines = out.splitlines()
    assert lines[0].startswith(f"running: generator patch {shown} 4 scenes/phase3/b.3d  "
                               "(missing; from the comment at scene.xml:6")
    if place != ".":
        label = f"{place}/"
        assert lines[0].endswith(f"teapot.patch is not in the scene's folder: the one in {label} "
                                 f"({shown}) is used)")
    assert lines[1].startswith(f"running: generator patch {shown} 3 scenes/phase3/bezier_3.3d")
    made_as(folder / "b.3d", g.patch(str(folder / place / "teapot.patch"), 4))
    made_as(folder / "bezier_3.3d", g.patch(str(folder / place / "teapot.patch"), 3))


def test_bare_course_names_take_the_usual_parameters(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "teapot.patch").write_text(PATCH)
    folder = tmp_path / "phase4"
    scene = write_scene(folder, '<model file="sphere.3d"/>\n<model file="teapot.3d"/>\n'
                        '<model file="bezier_10.3d"/>\n<model file="comet.3d"/>\n'
                        '<model file="box_1_2.3d"/>\n<model file="sphere.3d"/> <!-- generator '
                        "sphere 1 20 20 sphere.3d -->\n")
    # The course's layout: teapot.patch in the folder above the scene's, outside its tree
    # until --allow-dir takes it in (issue 32 section 3): named, not read.
    code, out, err = run(scene, capsys, "--dry-run")
    assert "teapot.patch: the one in ../ (teapot.patch) is outside the scene's folder tree " \
           "(phase4): not read" in err.splitlines()[0]
    # --dry-run: every command with where it came from (comment, file name, default)
    code, out, err = run(scene, capsys, "--dry-run", "--allow-dir", str(tmp_path))
    assert code == 1 and err == ""
    assert out.splitlines() == [
        "would run: generator sphere 1 20 20 phase4/sphere.3d  (missing; from the comment at "
        "scene.xml:11)",
        "would run: generator patch teapot.patch 10 phase4/teapot.3d  (missing; from the "
        "course's usual parameters (default); teapot.3d names no parameters: the course's usual "
        "patch teapot.patch 10)",
        "would run: generator patch teapot.patch 10 phase4/bezier_10.3d  (missing; from its "
        "file name; PATCHFILE: teapot.patch, the course's teapot)",
        "would run: generator patch teapot.patch 10 phase4/comet.3d  (missing; from the course's "
        "usual parameters (default); comet.3d names no parameters: the course's usual patch "
        "teapot.patch 10)",
        "would run: generator box 1 2 phase4/box_1_2.3d  (missing; from its file name)",
        f"vkengine models: {scene}: 5 models, 0 present, 5 to make, 0 cannot be made",
    ]
    assert sorted(os.listdir(folder)) == ["scene.xml"]
    # without a comment, sphere.3d is the course's sphere 1 10 10
    scene.write_text(scene.read_text().replace(" <!-- generator sphere 1 20 20 sphere.3d -->", ""))
    code, out, err = run(scene, capsys, "--allow-dir", str(tmp_path))
    assert code == 0, err
    assert ("running: generator sphere 1 10 10 phase4/sphere.3d  (missing; from the course's "
            "usual parameters (default); sphere.3d names no parameters: the course's usual "
            "sphere 1 10 10)") in out
    made_as(folder / "sphere.3d", g.sphere(1, 10, 10))
    made_as(folder / "comet.3d", g.patch(str(tmp_path / "teapot.patch"), 10))


@pytest.mark.usefixtures("reference")
def test_every_course_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The course's scenes in a copy of their folders: every model made as the comment
    beside it says, except test_1_6's cylinder.3d, which one line names."""
    import re
    import shutil

    root = tmp_path / "reference"
    shutil.copytree(TEAPOT.parent, root)
    for xml in sorted(root.glob("phase*/*.xml")):
        # teapot.patch is in the folder above the phases': allowed on purpose
        code, _, err = run(xml, capsys, "--allow-dir", str(root))
        if xml.name == "test_1_6.xml":
            assert code == 1
            (line,) = err.splitlines()
            assert line.startswith("vkengine models: reference/phase1/cylinder.3d: missing; "
                                   "cannot tell how to make it: no '<!-- generator ... -->' "
                                   "comment beside its <model> and cylinder.3d names a "
                                   "cylinder without its parameters (cylinder RADIUS HEIGHT "
                                   "SLICES STACKS), and the course has no usual ones: write "
                                   "them in a comment beside its <model>, e.g. <!-- generator "
                                   "cylinder 1 2 16 1 cylinder.3d -->, or name the file "
                                   "cylinder_RADIUS_HEIGHT_SLICES_STACKS.3d")
            continue
        assert code == 0 and err == "", (xml, err)
        found = re.findall(r'<model file="([^"]+)" ?/?> <!-- generator (.*?) -->',
                           xml.read_text())
        assert found, xml
        for model, command in found:
            argv = command.split()[:-1]
            if argv[0][0].isdigit():     # "generator 2 3 box_2_3.3d": the box
                argv = ["box", *argv]
            if argv[0] == "patch":
                mesh = g.patch(str(TEAPOT), int(argv[2]))
            else:
                mesh = getattr(g, argv[0])(*(float(a) if "." in a else int(a)
                                              for a in argv[1:]))
            made_as(xml.parent / model, mesh)
