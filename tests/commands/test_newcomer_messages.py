"""Issue 32, §13, 19, 20: the messages a user gets, and a newcomer's first mistakes.

* §13: ``vkengine demo`` has the render command's frame-rate check (one check, GIF delays
  included).
* §19: no warning of Pillow's; ``check`` refuses what rendering refuses (a 513th light);
  ``examples ""``; a missing parent named once; a dead display told of ``--offscreen`` in
  the demo; no line of libwayland's; engine errors without raw control characters.
* §20: ``vkengine render scene.xml``, a scene whose missing models its comments can make,
  ``--version``, the generator's extra number, the sdist's docs/.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np
import pytest
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan

ROOT = Path(__file__).resolve().parents[2]
LIGHT = '<light type="directional" dirx="0.3" diry="0.5" dirz="1"/>'


def run(*args: str, env: dict[str, str] | None = None, cwd: Path | None = None,
        timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vkengine", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=cwd)


def one_line(done: subprocess.CompletedProcess, code: int, *parts: str) -> None:
    assert done.returncode == code, done.stdout + done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    for part in parts:
        assert part in done.stderr, done.stderr


# -- §13 the demo's frame rate ----------------------------------------------------------------

def test_demo_and_render_share_the_frame_rate_check(tmp_path: Path) -> None:
    """A denormal --fps (its frame time infinite) and a tiny one with a GIF (a delay its 16
    bits cannot hold): one line each, before anything is made."""
    done = run("demo", "--offscreen", "-o", str(tmp_path / "d.png"), "--frames", "2",
               "--fps", "5e-324", "--size", "16x16")
    one_line(done, 2, "--fps", "frame time")
    done = run("demo", "--offscreen", "-o", str(tmp_path / "d.gif"), "--frames", "2",
               "--fps", "0.001", "--size", "16x16")
    one_line(done, 1, "--fps", "GIF")
    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=16)
    done = run(str(scene), "-o", str(tmp_path / "s.gif"), "--frames", "2", "--fps", "0.001")
    one_line(done, 1, "--fps", "GIF")
    assert not list(tmp_path.glob("*.gif")) and not list(tmp_path.glob("d_*"))


# -- §19 messages ----------------------------------------------------------------------------

def test_a_palette_reference_with_transparency_gives_no_pillow_warning(tmp_path: Path) -> None:
    im = Image.fromarray((np.arange(256).reshape(16, 16) % 4).astype(np.uint8), "P")
    im.putpalette([255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255] + [0] * 756)
    im.save(tmp_path / "ref.png", transparency=b"\x00\x80\xff\xff")
    Image.fromarray(np.zeros((16, 16, 3), np.uint8)).save(tmp_path / "r.png")
    done = run("compare", str(tmp_path / "r.png"), str(tmp_path / "ref.png"))
    assert done.returncode == 1, done.stderr   # a failed comparison, nothing else
    assert done.stderr == "", done.stderr


def test_check_refuses_the_513th_light_as_rendering_does(tmp_path: Path) -> None:
    light = '<light type="point" posx="0" posy="0" posz="5"/>'
    scene = scene_file(tmp_path, model("sphere.3d", colour()), light * 513, size=16)
    done = run("check", str(scene))
    assert done.returncode == 1, done.stdout
    assert "at most 512" in done.stdout and "1 error" in done.stdout, done.stdout
    ok = scene_file(tmp_path, model("sphere.3d", colour()), light * 512, size=16)
    assert run("check", str(ok)).returncode == 0


def test_examples_messages_name_things_once(tmp_path: Path) -> None:
    done = run("examples", "", cwd=tmp_path)
    one_line(done, 1, "empty name")
    assert ". exists" not in done.stderr
    done = run("examples", str(tmp_path / "no" / "dir"))
    one_line(done, 1, "does not exist")
    assert "DIR DIR" not in done.stderr


def test_the_demo_without_a_display_is_told_of_offscreen(tmp_path: Path) -> None:
    env = {**os.environ, "DISPLAY": ":93"}   # no X server there
    env.pop("WAYLAND_DISPLAY", None)
    done = run("demo", env=env, cwd=tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "--offscreen" in done.stderr and "--output OUT.png" not in done.stderr, done.stderr


def test_no_line_of_libwayland_without_xdg_runtime_dir(tmp_path: Path) -> None:
    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=16)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "XDG_RUNTIME_DIR")}
    env.update(WAYLAND_DISPLAY="wayland-0", PYGLFW_LIBRARY_VARIANT="")
    done = run(str(scene), env=env)
    one_line(done, 1, "XDG_RUNTIME_DIR")
    assert not done.stderr.startswith("error:"), done.stderr


def test_engine_errors_show_control_characters_escaped() -> None:
    for name in ("a\nb.xml", "c\rd\x1b[32m.xml", "e\0f.xml"):
        with pytest.raises(EngineError) as err:
            vkengine.Renderer.load(name)   # static: no Vulkan
        text = str(err.value)
        assert not any(ord(c) < 32 or ord(c) == 127 for c in text), repr(text)
    assert str(EngineError("x\ny\0z")) == "x\\ny\\x00z"


# -- §20 a newcomer's first mistakes -------------------------------------------------------------

def test_a_command_word_before_the_scene_gets_did_you_mean(tmp_path: Path) -> None:
    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=16)
    done = run("render", str(scene), "-o", "x.png", cwd=tmp_path)
    one_line(done, 2, "did you mean", f"vkengine {scene} -o x.png")
    assert not (tmp_path / "x.png").exists()
    done = run("frobnicate", str(scene), cwd=tmp_path)
    one_line(done, 2, "no command", "vkengine SCENE.xml")


def test_missing_models_the_comments_can_make_name_vkengine_models(tmp_path: Path) -> None:
    scene = tmp_path / "s.xml"
    scene.write_text('<world><group><models><model file="box_2_3.3d"/> '
                     "<!-- generator box 2 3 box_2_3.3d --></models></group></world>")
    done = run(str(scene), "-o", str(tmp_path / "x.png"))
    assert done.returncode == 1, done.stderr
    assert "model file not found" in done.stderr
    assert f"vkengine models {scene}" in done.stderr, done.stderr


def test_version() -> None:
    done = run("--version")
    assert done.returncode == 0, done.stderr
    from importlib.metadata import version

    assert done.stdout.startswith(f"vkengine {version('vkengine')}"), done.stdout


def test_the_generator_names_the_extra_number(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "generator", "sphere", "1", "32", "16", "8",
                           "s.3d"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    one_line(done, 2, "too many", "STACKS '16': 8", "'s.3d'")
    assert "unrecognized" not in done.stderr and not (tmp_path / "s.3d").exists()


def test_the_sdist_ships_the_docs(tmp_path: Path) -> None:
    """``vkengine --help`` and the README point into docs/: the source distribution has it."""
    done = subprocess.run([sys.executable, "setup.py", "-q", "sdist", "-d", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    (sdist,) = tmp_path.glob("vkengine-*.tar.gz")
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    for doc in ("docs/usage.md", "docs/scene-format.md", "docs/report-schema.json"):
        assert doc in names, sorted(n for n in names if n.startswith("docs"))
