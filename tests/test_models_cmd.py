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
from vkengine import models as cmd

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
    assert "running: generator box 2 3 scene/box_2_3.3d  (missing; from scene.xml:6)" in lines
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
    (tmp_path / "box_2_3.3d").write_text("8\n0 0 0\n0 0 1\n")  # another group's format
    # Present, readable, made by no recorded command: kept as it is.
    g.write_model(tmp_path / "kept.3d", g.plane(1, 1))
    kept_before = (tmp_path / "kept.3d").read_bytes()
    code, out, err = run(scene, capsys)
    assert code == 0, err
    assert "stale: it was made by 'generator sphere 1 6 3 s.3d'" in out
    assert "unreadable: not this project's model format" in out
    assert g.read_model(tmp_path / "s.3d").vertex_count == g.sphere(1, 8, 4).vertex_count
    assert g.read_model(tmp_path / "box_2_3.3d").triangle_count == g.box(2, 3).triangle_count
    assert (tmp_path / "kept.3d").read_bytes() == kept_before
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
    assert "generator: error: SLICES must be an integer >= 3" in err
    assert "none.patch" in err
    assert "vkengine models: s.3d: not made" in err and "Traceback" not in err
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
    assert done.returncode == 1  # "é" is an extra argument: the generator refuses it
    assert "generator: error:" in done.stderr and "Traceback" not in done.stderr
    scene.write_bytes(scene.read_bytes().replace(" \xe9 -->".encode("latin-1"), b" -->"))
    done = subprocess.run([sys.executable, "-m", "vkengine", "models", str(scene)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert g.read_model(tmp_path / "box_2_3.3d").triangle_count == g.box(2, 3).triangle_count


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
    assert "running: generator sphere 1 12 8 models/moon.3d  (missing; from scene.xml:2)" in out
    # The comment on the model's own line wins over the table.
    assert "running: generator ring 1 2 12 models/ring.3d" in out
