"""Commands a user can discover: ``vkengine --help`` and each command's, a misspelt
command, ``vkengine demo`` (also from a read-only installation), one rule for output
folders, the hint to ``vkengine check`` and the window's start banner."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.commands import cli, demo
from vkengine.data import data_dir

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


@pytest.fixture()
def scene(tmp_path: Path) -> Path:
    return scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=16)


@pytest.fixture()
def no_display(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def one_line(capsys: pytest.CaptureFixture, stream: str = "err") -> str:
    text = getattr(capsys.readouterr(), stream)
    assert "Traceback" not in text and text.count("\n") == 1, text
    return text.rstrip("\n")


def available(name: str) -> bool:
    """Whether the module of command ``name`` is there (vkengine.commands.examples is being written
    by someone else: these tests do not depend on it)."""
    return importlib.util.find_spec(cli.SUBCOMMANDS[name]) is not None


# -- vkengine --help ------------------------------------------------------------------------

def test_help_lists_every_command_and_the_output_formats(capsys: pytest.CaptureFixture
                                                         ) -> None:
    with pytest.raises(SystemExit) as done:
        cli.main(["--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    for name in ("check", "models", "compare", "batch", "demo", "examples"):
        assert name in cli.SUBCOMMANDS
        line = next(ln for ln in text.splitlines() if ln.startswith(f"  {name} "))
        assert cli.SUBCOMMAND_HELP[name] in line
    for ext in (".png", ".jpg", ".bmp", ".tif", ".webp", ".gif", ".mp4"):
        assert ext in text, ext
    assert "ffmpeg" in text and "OUT.png" not in text and "to a PNG" not in text
    assert "keys (window):" in text and "H print this list" in text


@pytest.mark.parametrize("name", sorted(cli.SUBCOMMANDS))
def test_each_command_has_its_own_help(name: str, capsys: pytest.CaptureFixture) -> None:
    if not available(name):
        pytest.skip(f"{cli.SUBCOMMANDS[name]} is not written yet")
    with pytest.raises(SystemExit) as done:
        cli.main([name, "--help"])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: vkengine {name}")


def test_help_imports_nothing_heavy() -> None:
    """Printing the help imports nothing beyond what ``import vkengine`` already does: not
    numpy through the window's controls, nor the scene loader, Vulkan, GLFW or Pillow."""
    probe = ("import sys, vkengine; before = set(sys.modules); from vkengine.commands import cli; "
             "cli.build_parser().format_help(); "
             "print(' '.join(sorted(set(sys.modules) - before)))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    heavy = ("numpy", "vulkan", "glfw", "PIL", "vkengine.scene", "vkengine.controls",
             "vkengine.gpu", "vkengine.rendering", "generator")
    new = done.stdout.split()
    assert not [m for m in new if m.startswith(heavy)], new


def test_python_m_vkengine_demo_still_works() -> None:
    done = subprocess.run([sys.executable, "-m", "vkengine.commands.demo", "--help"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0 and done.stdout.startswith("usage: vkengine demo"), done.stderr


# -- a misspelt command -----------------------------------------------------------------------

@pytest.mark.parametrize("typed, meant", [("chek", "check"), ("demi", "demo"),
                                          ("compar", "compare"), ("bach", "batch")])
def test_misspelt_command_gets_a_suggestion(typed: str, meant: str, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.main([typed, "scene.xml"]) == 2
    assert one_line(capsys) == (f"vkengine: error: unknown command '{typed}': did you mean "
                                f"'{meant}'? (see 'vkengine --help')")


def test_a_file_or_an_xml_name_is_a_scene_not_a_misspelt_command(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture,
        no_display: None) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.main(["chek.xml", "-o", "x.png"]) == 1
    assert one_line(capsys) == "vkengine: chek.xml: scene file not found"
    Path("chek").write_text("<world/>")
    assert cli.main(["chek", "-o", "x.png"]) == 0   # a scene file of that name renders
    assert Path("x.png").is_file()


# -- one rule for output paths --------------------------------------------------------------

def test_output_file_in_a_missing_folder_is_refused(scene: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "nodir" / "x.png"
    for extra in ([], ["--frames", "2"]):
        assert cli.main([str(scene), "-o", str(out), *extra]) == 1
        assert one_line(capsys) == (f"vkengine: --output {out}: the folder {out.parent} does "
                                    "not exist (no folder is made for --output: create it "
                                    "first)")
    assert not out.parent.exists()
    (tmp_path / "f").write_text("")
    assert cli.main([str(scene), "-o", str(tmp_path / "f" / "x.png")]) == 1
    assert one_line(capsys).endswith(f"{tmp_path / 'f'} is not a folder")


def test_demo_output_in_a_missing_folder_is_refused(tmp_path: Path, no_display: None,
                                                    capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "nodir" / "demo.png"
    assert demo.main(["--offscreen", "--output", str(out)]) == 1
    assert one_line(capsys) == (f"vkengine demo: --output {out}: the folder {out.parent} "
                                "does not exist (no folder is made for --output: create it "
                                "first)")
    assert not out.parent.exists()


def test_compare_out_in_a_missing_folder_is_refused(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture) -> None:
    for name in ("a.png", "b.png"):
        Image.new("RGB", (8, 8)).save(tmp_path / name)
    out = tmp_path / "nodir" / "diff.png"
    assert cli.main(["compare", str(tmp_path / "a.png"), str(tmp_path / "b.png"),
                     "--out", str(out)]) == 2
    assert one_line(capsys) == (f"vkengine compare: --out {out}: the folder {out.parent} "
                                "does not exist (no folder is made for --out: create it first)")
    assert not out.parent.exists()


def run_batch(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vkengine", "batch", *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)


def test_batch_out_makes_the_last_folder_only(scene: Path, tmp_path: Path) -> None:
    deep = tmp_path / "a" / "b"
    done = run_batch(str(scene), "--out", str(deep))
    assert done.returncode == 2 and done.stderr == (
        f"vkengine batch: --out {deep}: its parent folder {deep.parent} does not exist (only "
        "the last folder of --out DIR is made: create the parent first)\n")
    assert not (tmp_path / "a").exists()
    new = tmp_path / "new"
    done = run_batch(str(scene), "--out", str(new), "--size", "8x8")
    assert done.returncode == 0, done.stderr
    assert (new / "scene.png").is_file()


def test_screenshots_folder_needs_its_parent(scene: Path, tmp_path: Path, no_display: None,
                                             capsys: pytest.CaptureFixture) -> None:
    deep = tmp_path / "a" / "b"
    assert cli.main([str(scene), "--screenshots", str(deep)]) == 1
    assert one_line(capsys) == (
        f"vkengine: --screenshots {deep}: its parent folder {deep.parent} does not exist "
        "(only the last folder of --screenshots DIR is made: create the parent first)")
    (tmp_path / "file").write_text("")
    assert cli.main([str(scene), "--screenshots", str(tmp_path / "file")]) == 1
    assert one_line(capsys) == f"vkengine: --screenshots {tmp_path / 'file'}: not a directory"
    # A missing last folder passes the check (it is made at the first screenshot).
    assert cli.main([str(scene), "--screenshots", str(tmp_path / "shots")]) == 2
    assert "no display available" in capsys.readouterr().err


def test_screenshot_makes_its_folder_but_not_the_parents(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture) -> None:
    from vkengine.window import ScreenshotFolder

    px = np.zeros((4, 4, 4), np.uint8)
    saved = ScreenshotFolder(tmp_path / "shots").save(px, "s.xml")
    assert saved == (tmp_path / "shots" / "screenshot_s_001.png").resolve() and saved.is_file()
    capsys.readouterr()
    assert ScreenshotFolder(tmp_path / "a" / "b").save(px, "s.xml") is None
    line = one_line(capsys)
    assert line.startswith("vkengine: cannot save the screenshot: ") and "a" in line
    assert not (tmp_path / "a").exists()


# -- an invalid scene's render points at vkengine check ---------------------------------------

def test_a_scene_with_more_problems_points_at_check(tmp_path: Path, no_display: None,
                                                    capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "bad.xml"
    path.write_text('<world><window width="8" height="8" colour="red"/>\n'
                    '<lights><light type="laser"/></lights></world>')
    assert cli.main([str(path), "-o", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "laser" in err[0], err
    assert err[1] == (f"vkengine: (the scene has 1 more problem: run 'vkengine check {path}' "
                      "to list every problem in the scene)")
    # One problem: one line, as before.
    path.write_text('<world><lights><light type="laser"/></lights></world>')
    assert cli.main([str(path), "-o", str(tmp_path / "o.png")]) == 1
    assert "laser" in one_line(capsys)


# -- vkengine demo ----------------------------------------------------------------------------

@pytest.mark.parametrize("flag, value", [("--size", "0x10"), ("--size", "big"),
                                         ("--fps", "0"), ("--fps", "nan"),
                                         ("--frames", "0"), ("--frames", "2.5"),
                                         ("--time", "-1")])
def test_demo_options_are_checked_like_the_engines(flag: str, value: str,
                                                   capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as done:
        cli.main(["demo", flag, value])
    assert done.value.code == 2
    line = one_line(capsys)
    assert line.startswith("vkengine demo: error: ") and flag in line, line


def wheel_like_scenes(folder: Path) -> Path:
    """What an installed package holds of scenes/: the scene, its textures and the
    generator's inputs, no models; everything read-only."""
    source = data_dir("scenes")
    files = ["solar_system.xml", "models/teapot.patch",
             *(p.relative_to(source).as_posix() for p in (source / "textures").glob("*.png"))]
    for rel in files:
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source / rel, folder / rel)
    for path in sorted(folder.rglob("*"), reverse=True):
        path.chmod(0o555 if path.is_dir() else 0o444)
    folder.chmod(0o555)
    return folder


def test_demo_from_a_read_only_installation(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            no_display: None,
                                            capsys: pytest.CaptureFixture) -> None:
    scenes = wheel_like_scenes(tmp_path / "site-packages" / "scenes")
    try:
        before = sorted(p.relative_to(scenes) for p in scenes.rglob("*"))
        monkeypatch.setattr(demo, "data_dir", lambda folder: scenes)
        if os.geteuid() == 0:
            # Permission bits do not stop root: say the write probe failed, as it does for
            # a user under a root-owned site-packages.
            monkeypatch.setattr(demo, "_writable", lambda folder: False)
        else:
            assert not demo._writable(scenes / "models")
        monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
        work = tmp_path / "work"
        work.mkdir()
        monkeypatch.chdir(work)
        assert demo.main(["--offscreen", "--size", "96x54"]) == 0
        out = capsys.readouterr().out
        cache = tmp_path / "cache" / "vkengine" / "demo"
        assert f"cannot be written: making the models in {cache}" in out
        assert f"wrote {Path('out') / 'solar_system.png'}" in out
        img = np.asarray(Image.open(work / "out" / "solar_system.png").convert("RGB"))
        assert img.shape == (54, 96, 3)
        luma = img @ np.array([0.299, 0.587, 0.114])
        assert luma.max() > 150 and (luma > 40).sum() > 20, "the Sun and planets are drawn"
        assert (cache / "models" / "sphere.3d").is_file()
        assert (cache / "textures" / "sun.png").is_file()
        assert (cache / "solar_system.xml").read_bytes() == (scenes /
                                                             "solar_system.xml").read_bytes()
        assert sorted(p.relative_to(scenes) for p in scenes.rglob("*")) == before
        # A second run finds the cache up to date: nothing is made again.
        assert demo.main(["--offscreen", "--size", "32x18", "-o", "again.png"]) == 0
        assert "generated" not in capsys.readouterr().out and (work / "again.png").is_file()
    finally:
        for path in [scenes, *scenes.rglob("*")]:
            path.chmod(0o755 if path.is_dir() else 0o644)


def test_demo_with_a_writable_scene_folder_makes_the_models_beside_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    scene = tmp_path / "mini.xml"
    scene.write_text("<!-- models:\n       models/s.3d   generator sphere 1 6 4 models/s.3d\n"
                     "-->\n<world/>\n", encoding="utf-8")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert demo.prepare(scene) == (scene, [tmp_path / "models" / "s.3d"])
    assert demo.prepare(scene) == (scene, [])
    assert not (tmp_path / "cache").exists()


def test_demo_cache_folder_follows_xdg(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", "/x/cache")
    assert demo.cache_dir() == Path("/x/cache/vkengine/demo")
    monkeypatch.setenv("XDG_CACHE_HOME", "relative")   # not absolute: ignored (XDG spec)
    assert demo.cache_dir() == Path.home() / ".cache" / "vkengine" / "demo"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert demo.cache_dir() == Path.home() / ".cache" / "vkengine" / "demo"


# -- the window's start banner ----------------------------------------------------------------

@pytest.mark.window
def test_window_start_banner_points_at_h_without_the_key_list(xdisplay: str, scene: Path,
                                                              tmp_path: Path) -> None:
    from helpers.window import close_from_outside, start_engine

    proc, wid = start_engine(scene, xdisplay, tmp_path)
    close_from_outside(proc, wid, xdisplay)
    out = (tmp_path / "out.txt").read_text()
    assert "H lists the keys" in out and "keys (window):" not in out, out
