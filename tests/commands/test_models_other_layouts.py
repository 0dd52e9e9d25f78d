"""``vkengine models`` on the layouts and comments other groups' repositories have (issue 30
section 5, from engineer g's survey, items 1, 5 and 7): a patch file somewhere else in the
allowed tree, the 2021/22 ``generator bezier ...`` comment and ``<generator argv=...>``
element, and models named without parameters. Every test checks containment: nothing
outside the allowed trees is read or written."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers.models_cmd import PATCH, SECRET, every_file, run, write_scene

import generator as g
from vkengine.commands.models_guard import SEARCH_DEPTH

pytestmark = pytest.mark.cpu


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


def made_from(model: Path, patch: Path, tessellation: int) -> None:
    """``model`` holds what ``generator patch PATCH T`` makes."""
    want = g.patch(str(patch), tessellation)
    got = g.read_model(model)
    assert got.vertex_count == want.vertex_count
    assert (got.positions == want.positions).all()


def outside(tmp_path: Path) -> tuple[Path, dict[str, tuple[int, int]]]:
    """A folder outside every tree, holding a 'teapot.patch' that is a secret."""
    home = tmp_path / "home"
    home.mkdir()
    (home / "teapot.patch").write_text(f"{SECRET}\n")
    return home, every_file(home)


# -- 1. the patch file elsewhere in the allowed tree ----------------------------------------

def test_a_patch_in_a_sibling_folder_is_found_with_allow_dir(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Alef-Keuffer's layout: test_files_phase_4/*.xml, the patch in ../test_files_phase_3."""
    repo = tmp_path / "repo"
    (repo / "test_files_phase_3").mkdir(parents=True)
    patch = repo / "test_files_phase_3" / "teapot.patch"
    patch.write_text(PATCH)
    home, before = outside(tmp_path)
    scene = write_scene(repo / "test_files_phase_4", '<model file="teapot.3d"/>\n')
    # Without --allow-dir the sibling is outside the scene's tree: not found, not read.
    code, out, err = run(scene, capsys)
    assert code == 1 and not (scene.parent / "teapot.3d").exists()
    assert "no .patch file anywhere in the allowed tree" in err
    assert "--allow-dir DIR" in err
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 0, err
    assert ("none in the usual places: repo/test_files_phase_3/teapot.patch is used (found by "
            "a search of the allowed tree)") in out
    made_from(scene.parent / "teapot.3d", patch, 10)
    assert every_file(home) == before and SECRET not in out + err


@pytest.mark.parametrize("where", ["src", "bezier", "a/b/c"])
def test_a_patch_under_the_repository_root(where: str, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """DrBr4n's src/teapot.patch and Qu4tro's bezier/teapot.patch, from a scene below."""
    repo = tmp_path / "repo"
    (repo / where).mkdir(parents=True)
    (repo / where / "teapot.patch").write_text(PATCH)
    scene = write_scene(repo / "scenes", '<model file="../3d/bezier_4.3d"/>\n'
                        '<model file="t.3d"/> <!-- generator patch teapot.patch 3 t.3d -->\n')
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 0, err
    made_from(repo / "3d" / "bezier_4.3d", repo / where / "teapot.patch", 4)
    made_from(scene.parent / "t.3d", repo / where / "teapot.patch", 3)
    assert f"teapot.patch is in none of the usual places: repo/{where}/teapot.patch is used" \
        in out


def test_which_patch_a_search_takes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The one named like the model, else teapot.patch (the nearest), else the only one;
    several others: named, none taken."""
    repo = tmp_path / "repo"
    for rel in ("x/comet.patch", "y/teapot.patch", "scenes/deep/teapot.patch", "z/other.patch"):
        (repo / rel).parent.mkdir(parents=True, exist_ok=True)
        (repo / rel).write_text(PATCH.replace("0, 0\n", f"0, {len(rel)}\n", 1))
    scene = write_scene(repo / "scenes", '<model file="comet.3d"/>\n<model file="teapot.3d"/>\n')
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 0, err
    made_from(scene.parent / "comet.3d", repo / "x/comet.patch", 10)
    made_from(scene.parent / "teapot.3d", repo / "scenes/deep/teapot.patch", 10)   # nearest
    assert "of 2 named so" in out
    for rel in ("y/teapot.patch", "scenes/deep/teapot.patch", "x/comet.patch"):
        (repo / rel).unlink()
    scene = write_scene(repo / "scenes", '<model file="bezier_2.3d"/>\n', "only.xml")
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 0, err
    assert "repo/z/other.patch is used (the only .patch file in the allowed tree)" in out
    made_from(scene.parent / "bezier_2.3d", repo / "z/other.patch", 2)
    (repo / "w").mkdir()
    (repo / "w" / "more.patch").write_text(PATCH)
    scene = write_scene(repo / "scenes", '<model file="bezier_3.3d"/>\n', "two.xml")
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 1 and not (scene.parent / "bezier_3.3d").exists()
    assert "2 .patch files in the allowed tree, none named" in err


def test_the_search_stays_in_the_tree(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Hidden folders, links to folders and links to files elsewhere are not followed,
    and the search goes no deeper than its bound."""
    home, before = outside(tmp_path)
    group = tmp_path / "group"
    (group / ".git").mkdir(parents=True)
    (group / ".git" / "teapot.patch").write_text(PATCH)        # hidden: skipped
    (group / "linked").symlink_to(home, target_is_directory=True)   # a link to a folder
    (group / "sub").mkdir()
    (group / "sub" / "teapot.patch").symlink_to(home / "teapot.patch")   # a link outside
    deep = group.joinpath(*["d"] * (SEARCH_DEPTH + 1))
    deep.mkdir(parents=True)
    (deep / "teapot.patch").write_text(PATCH)                  # below the bound
    scene = write_scene(group, '<model file="teapot.3d"/>\n'
                        '<model file="c.3d"/> <!-- generator patch teapot.patch 4 c.3d -->\n')
    made = every_file(group)
    code, out, err = run(scene, capsys)
    assert code == 1
    assert "no .patch file anywhere in the allowed tree" in err
    assert SECRET not in out + err
    assert every_file(home) == before and every_file(group) == made
    # Within the bound, a patch is found (the bound, not the depth, stopped it).
    os.rename(deep / "teapot.patch", group / "d" / "teapot.patch")
    code, out, err = run(scene, capsys)
    assert code == 0, err
    made_from(group / "teapot.3d", group / "d" / "teapot.patch", 10)
    made_from(group / "c.3d", group / "d" / "teapot.patch", 4)
    assert every_file(home) == before


# -- 7. the 2021/22 forms: "generator bezier ..." and <generator argv=...> ------------------

def test_the_2021_bezier_comment_and_generator_element(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    repo = tmp_path / "repo"
    (repo / "phase3").mkdir(parents=True)
    patch = repo / "phase3" / "teapot.patch"
    patch.write_text(PATCH)
    home, before = outside(tmp_path)
    scene = write_scene(repo / "phase4", "".join([
        '<model file="teapot.3d"/> <!-- generator bezier teapot.patch 4 bezier.3d -->\n',
        '<model file="pot.3d">\n<generator argv="bezier ../phase3/teapot.patch 3 teapot.3d"/>'
        "\n</model>\n",
        '<model file="e.3d"><generator argv="generator bezier ../phase3/teapot.patch 2"/>'
        "</model>\n",
        f'<model file="s.3d"><generator argv="bezier {home}/teapot.patch 2 s.3d"/></model>\n',
    ]))
    code, out, err = run(scene, capsys, "--allow-dir", str(repo))
    assert code == 1   # s.3d: its patch is outside every tree
    assert "'bezier' read as this generator's patch" in out
    assert ("the comment's output name bezier.3d is not the model's: made as teapot.3d, the "
            "name the scene reads") in out
    made_from(scene.parent / "teapot.3d", patch, 4)
    made_from(scene.parent / "pot.3d", patch, 3)
    made_from(scene.parent / "e.3d", patch, 2)
    assert not (scene.parent / "bezier.3d").exists() and not (scene.parent / "s.3d").exists()
    (line,) = err.splitlines()
    assert "s.3d" in line and "home/teapot.patch, which is outside" in line and "not read" in line
    assert every_file(home) == before and SECRET not in out + err


# -- 5. models named without parameters -----------------------------------------------------

def test_a_model_named_without_parameters_says_what_to_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = write_scene(tmp_path / "group", "".join(
        f'<model file="{m}.3d"/>\n' for m in ("torus", "cylinder", "ring", "sol", "icosphere")))
    code, _, err = run(scene, capsys)
    assert code == 1
    lines = {ln.split(":")[1].strip(): ln for ln in err.splitlines()}
    assert len(lines) == 5 and list(os.listdir(scene.parent)) == ["scene.xml"]
    for shape, names in (("torus", "MAJOR_RADIUS MINOR_RADIUS SLICES STACKS"),
                         ("cylinder", "RADIUS HEIGHT SLICES STACKS"),
                         ("ring", "INNER_RADIUS OUTER_RADIUS SLICES")):
        line = lines[f"group/{shape}.3d"]
        assert f"{shape}.3d names a {shape} without its parameters ({shape} {names})" in line
        example = line.rsplit("<!-- generator ", 1)[1].split(" -->")[0]
        # The command the line suggests is one this generator takes: written in a comment,
        # it makes the model.
        fixed = write_scene(tmp_path / "fixed", f'<model file="{shape}.3d"/> <!-- generator '
                            f"{example} -->\n", f"{shape}.xml")
        code, _, fix_err = run(fixed, capsys)
        assert code == 0, fix_err
        assert g.read_model(fixed.parent / f"{shape}.3d").vertex_count > 0
        assert f"name the file {shape}_{names.replace(' ', '_')}.3d" in line
    for name in ("sol", "icosphere"):
        line = lines[f"group/{name}.3d"]
        assert f"'{name}' is not a shape of this generator (plane, box, sphere" in line
        assert f"<!-- generator sphere 1 32 16 {name}.3d -->" in line


def test_the_search_has_an_entry_bound(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    """A tree of many entries is searched no further than SEARCH_ENTRIES."""
    from vkengine.commands import models_guard

    group = tmp_path / "group"
    (group / "a").mkdir(parents=True)
    for i in range(10):
        (group / "a" / f"f{i}.txt").write_text("x")
    (group / "z").mkdir()
    (group / "z" / "teapot.patch").write_text(PATCH)
    scene = write_scene(group, '<model file="teapot.3d"/>\n')
    monkeypatch.setattr(models_guard, "SEARCH_ENTRIES", 8)
    code, _, err = run(scene, capsys, "--dry-run")
    assert code == 1 and "no .patch file anywhere in the allowed tree" in err
    monkeypatch.setattr(models_guard, "SEARCH_ENTRIES", 50)
    _, out, err = run(scene, capsys, "--dry-run")
    assert "would run: generator patch group/z/teapot.patch 10" in out, err
    assert "group/z/teapot.patch is used" in out
