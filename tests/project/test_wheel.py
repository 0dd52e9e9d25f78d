"""The engine as a user gets it from a wheel: built from this tree, installed outside it,
run from an empty folder.

The wheel is built once (``pip wheel --no-deps --no-build-isolation``: the test extra brings
setuptools, so nothing is fetched) and installed without its dependencies into a private
folder (``pip install --target``); the commands then run with that folder first on
``PYTHONPATH`` and the dependencies from this interpreter's environment, in a temporary
working folder, so nothing can be read from the checkout. What is checked is package data:
shaders, the demo's scene and textures, the examples and the font must all come with the
wheel, and the engine must find them there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

pytestmark = pytest.mark.vulkan

ROOT = Path(__file__).resolve().parents[2]
LIGHT = '<light type="directional" dirx="1" diry="1" dirz="1"/>'
SCENE = f"""<world>
  <window width="160" height="120"/>
  <camera><position x="0" y="1" z="4"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/>
    <projection fov="60" near="0.1" far="100"/></camera>
  <lights>{LIGHT}</lights>
  <group><models>
    <model file="ball.3d"> <!-- generator sphere 1 16 8 ball.3d -->
      <color><diffuse R="200" G="40" B="40"/></color></model>
  </models></group>
</world>
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                           "--no-build-isolation", "--disable-pip-version-check", "-q",
                           "-w", str(out), str(ROOT)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    (path,) = out.glob("vkengine-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    site = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                           "--disable-pip-version-check", "--target", str(site), str(wheel)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return site


def env_for(site: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DISPLAY")}
    return {**env, "PYTHONPATH": str(site), "PYTHONWARNINGS": "error",
            "XDG_CACHE_HOME": str(site.parent / "cache"), **extra}


def run(site: Path, cwd: Path, *args: str, **extra: str) -> subprocess.CompletedProcess:
    """``python -m MODULE ARGS`` (the console scripts' modules) from the installed copy."""
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env=env_for(site, **extra))


def lit_pixels(png: Path) -> int:
    rgb = np.asarray(Image.open(png).convert("RGB"), dtype=np.int32)
    return int((rgb.sum(axis=2) > 30).sum())


def test_wheel_holds_every_data_file_of_the_checkout(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = [f"vkengine/_data/shaders/{p.name}" for p in (ROOT / "shaders").glob("*.spv")]
    wanted += [f"vkengine/_data/shaders/{p.name}" for p in (ROOT / "shaders").iterdir()
               if p.suffix in (".vert", ".frag", ".comp", ".glsl")]
    wanted += [f"vkengine/_data/scenes/textures/{p.name}"
               for p in (ROOT / "scenes" / "textures").glob("*.png")]
    wanted += ["vkengine/_data/scenes/solar_system.xml", "vkengine/assets/font_5x7.png",
               "vkengine/_data/scenes/models/teapot.patch",
               "vkengine/_data/examples/notebook.ipynb"]
    wanted += [f"vkengine/_data/examples/{p.relative_to(ROOT / 'examples').as_posix()}"
               for p in (ROOT / "examples").rglob("*.xml")]
    missing = sorted(set(wanted) - names)
    assert not missing, f"the wheel lacks {len(missing)} data file(s): {missing[:10]}"
    assert not [n for n in names if n.endswith(".3d")], "generated models were packaged"
    meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("/METADATA")))
    assert b"License-Expression: MIT" in meta and b"Classifier:" in meta


def test_installed_copy_is_the_one_imported(installed: Path, tmp_path: Path) -> None:
    done = run(installed, tmp_path, "-c", "import vkengine, generator, vkengine.data as d; "
               "print(vkengine.__file__); print(generator.__file__); "
               "print(d.data_dir('shaders'))")
    assert done.returncode == 0, done.stderr
    for line in done.stdout.split():
        assert Path(line).resolve().is_relative_to(installed.resolve()), done.stdout


def test_generator_and_render_from_the_wheel(installed: Path, tmp_path: Path) -> None:
    (tmp_path / "scene.xml").write_text(SCENE)
    made = run(installed, tmp_path, "-m", "vkengine", "models", "scene.xml")
    assert made.returncode == 0, made.stderr
    assert (tmp_path / "ball.3d").is_file()
    info = run(installed, tmp_path, "-m", "generator", "info", "ball.3d")
    assert info.returncode == 0 and "vert" in info.stdout, info.stdout + info.stderr
    checked = run(installed, tmp_path, "-m", "vkengine", "check", "scene.xml")
    assert checked.returncode == 0, checked.stdout + checked.stderr
    done = run(installed, tmp_path, "-m", "vkengine", "scene.xml", "-o", "x.png")
    assert done.returncode == 0, done.stderr
    assert lit_pixels(tmp_path / "x.png") > 2000
    rgb = np.asarray(Image.open(tmp_path / "x.png").convert("RGB"), dtype=np.int32)
    lit = rgb[rgb.sum(axis=2) > 200]   # the side the light reaches: its diffuse is red
    assert len(lit) > 500 and lit[:, 0].mean() > 1.8 * lit[:, 1].mean()
    same = run(installed, tmp_path, "-m", "vkengine", "compare", "scene.xml", "x.png",
               "--no-axes", "--shading", "phong")
    assert same.returncode == 0, same.stdout + same.stderr
    batch = run(installed, tmp_path, "-m", "vkengine", "batch", "scene.xml", "--out", "b")
    assert batch.returncode == 0, batch.stdout + batch.stderr
    assert lit_pixels(tmp_path / "b" / "scene.png") > 2000


def test_python_api_from_the_wheel(installed: Path, tmp_path: Path) -> None:
    (tmp_path / "scene.xml").write_text(SCENE)
    assert run(installed, tmp_path, "-m", "generator", "sphere", "1", "16", "8",
               "ball.3d").returncode == 0
    code = ("import vkengine, numpy; rgba = vkengine.render('scene.xml', size=(64, 48)); "
            "print(rgba.shape, int((rgba[..., :3].sum(axis=2) > 30).sum()))")
    done = run(installed, tmp_path, "-c", code)
    assert done.returncode == 0, done.stderr
    shape, lit = done.stdout.rsplit(" ", 1)
    assert shape == "(48, 64, 4)" and int(lit) > 200, done.stdout


def test_demo_from_the_wheel(installed: Path, tmp_path: Path) -> None:
    done = run(installed, tmp_path, "-m", "vkengine", "demo", "--offscreen", "--size", "320x180",
               "--output", "demo.png")
    assert done.returncode == 0, done.stdout + done.stderr
    assert lit_pixels(tmp_path / "demo.png") > 500
    # The package's own folder was not written to: the models went to the user's cache.
    assert not list(installed.rglob("*.3d"))


def test_examples_from_the_wheel(installed: Path, tmp_path: Path) -> None:
    done = run(installed, tmp_path, "-m", "vkengine", "examples", "ex")
    assert done.returncode == 0, done.stdout + done.stderr
    scenes = sorted((tmp_path / "ex").glob("*.xml"))
    assert len(scenes) >= 10
    first = scenes[0]
    assert run(installed, tmp_path / "ex", "-m", "vkengine", "models",
               first.name).returncode == 0
    done = run(installed, tmp_path / "ex", "-m", "vkengine", first.name, "-o", "first.png",
               "--size", "160x120")
    assert done.returncode == 0, done.stderr
    assert lit_pixels(tmp_path / "ex" / "first.png") > 200


@pytest.mark.window
def test_window_from_the_wheel(installed: Path, tmp_path: Path, xdisplay: str) -> None:
    (tmp_path / "scene.xml").write_text(SCENE)
    assert run(installed, tmp_path, "-m", "generator", "sphere", "1", "16", "8",
               "ball.3d").returncode == 0
    done = run(installed, tmp_path, "-m", "vkengine", "scene.xml", "--frames", "3",
               DISPLAY=xdisplay)
    assert done.returncode == 0, done.stdout + done.stderr


def test_a_missing_shader_says_reinstall(installed: Path, tmp_path: Path,
                                         tmp_path_factory: pytest.TempPathFactory) -> None:
    broken = tmp_path_factory.mktemp("broken") / "site"
    shutil.copytree(installed, broken, symlinks=True)
    for spv in (broken / "vkengine" / "_data" / "shaders").glob("lit_phong.*.spv"):
        spv.unlink()
    (tmp_path / "scene.xml").write_text(SCENE)
    assert run(broken, tmp_path, "-m", "generator", "sphere", "1", "16", "8",
               "ball.3d").returncode == 0
    done = run(broken, tmp_path, "-m", "vkengine", "scene.xml", "-o", "x.png")
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "reinstall vkengine" in lines[0], done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "x.png").exists()
