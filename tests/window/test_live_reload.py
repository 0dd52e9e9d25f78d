"""Live editing in the window (issue 14.3): the scene's files are watched and reloaded.

The end-to-end test runs ``vkengine SCENE.xml`` as a user does, on the test Xvfb, presses
keys with xdotool and edits the files while the window runs; it reads what the engine
prints and the screenshots the S key writes. Waits poll for a condition with a generous
deadline (the machine is shared), never a fixed sleep.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file
from helpers.window import LIGHT, assert_same_picture, diff, drag, xdotool
from PIL import Image

import vkengine
from generator import sphere, write_model
from vkengine.rendering.renderer import RenderOptions
from vkengine.window import ReloadWatcher

pytestmark = pytest.mark.vulkan

DEADLINE = 60.0   # seconds for any one thing to happen


def wait_for(what: str, done: Callable[[], object], timeout: float = DEADLINE) -> object:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = done()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


def body(diffuse: str, spin: bool = True) -> str:
    """A sphere of colour ``diffuse`` and a box turning once every 4 s (when ``spin``)."""
    rotate = '<rotate time="4" x="0" y="1" z="0"/>' if spin else ""
    return ('<group><transform><translate x="-0.5" y="0" z="0"/><scale x="0.6" y="0.6" '
            'z="0.6"/></transform>' + model("sphere.3d", colour(diffuse=diffuse)) + "</group>"
            f'<group><transform><translate x="0.6" y="0" z="0"/>{rotate}'
            '<scale x="0.6" y="0.6" z="0.6"/></transform>'
            + model("box.3d", colour(diffuse="60 160 220")) + "</group>")


def write_scene(path: Path, diffuse: str) -> None:
    """Rewrite the scene file in place, as an editor saving it does."""
    scene_file(path.parent, body(diffuse), LIGHT, size=160)


# -- the watcher on its own ------------------------------------------------------------------

def test_watcher_reloads_once_the_files_have_settled(tmp_path: Path) -> None:
    a, b = tmp_path / "a.xml", tmp_path / "b.3d"
    a.write_text("one")
    b.write_text("model")
    w = ReloadWatcher([a, b], interval=0.25)
    assert not w.poll(0.0)                        # nothing changed
    a.write_text("two!")
    assert not w.poll(0.1)                        # between looks: not looked at
    assert not w.poll(0.3)                        # changed since the last look: wait
    assert w.poll(0.6)                            # the same on the next look: reload
    assert not w.poll(0.9)                        # reloaded state: nothing more
    b.unlink()                                    # a missing file is a change too
    assert not w.poll(1.2) and w.poll(1.5)
    b.write_text("model again")
    assert not w.poll(1.8)
    a.write_text("three")                         # still being written: keeps waiting
    assert not w.poll(2.1)
    assert w.poll(2.4)
    # New files to watch (a reloaded scene names other models) start from their state now.
    c = tmp_path / "c.png"
    c.write_text("x")
    w.watch([a, c])
    assert w.paths == [a, c] and not w.poll(2.7) and not w.poll(3.0)
    c.write_text("xy")
    assert not w.poll(3.3) and w.poll(3.6)


# -- in the window, in this process: what a reload keeps --------------------------------------

@pytest.fixture
def edited_scene(tmp_path: Path) -> Path:
    path = tmp_path / "scene.xml"
    write_scene(path, "220 120 60")
    return path


def run_until(app: object, done: Callable[[], bool], timeout: float = DEADLINE) -> None:
    """The frame loop (which polls the watcher) until ``done()``."""
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        app.run(frames=5)
    assert done(), "the window did not reload"


@pytest.mark.window
def test_reload_keeps_the_moved_camera_time_and_toggles(
        open_app: Callable, edited_scene: Path) -> None:
    app = open_app(edited_scene, RenderOptions(axes=True))
    app.clock.time = 0.75
    drag(app, 1, (60, 80), (100, 90))          # the user turns the orbit camera
    orbit = app.camera.orbit
    az, el, r = orbit.azimuth, orbit.elevation, orbit.radius
    before = app.capture()
    old = app.renderer

    write_scene(edited_scene, "40 220 40")     # the sphere turns green
    run_until(app, lambda: app.renderer is not old)
    assert app.camera.orbit is orbit and (orbit.azimuth, orbit.elevation, orbit.radius) == (
        az, el, r)
    assert app.clock.time == 0.75 and app.clock.paused and app.options.axes
    after = app.capture()
    changed = diff(after, before).max(axis=2) > 30
    assert changed.any()
    assert after[changed][:, 1].mean() > after[changed][:, 0].mean()   # green now
    assert app.title.endswith("vkengine") or "frames/s" in app.title


@pytest.mark.window
def test_reload_takes_the_files_camera_until_the_user_moves(
        open_app: Callable, edited_scene: Path) -> None:
    app = open_app(edited_scene)
    app.clock.time = 0.5
    assert_same_picture(app.capture(), vkengine.render(edited_scene, time=0.5))
    text = edited_scene.read_text()
    edited_scene.write_text(text.replace('<position x="0" y="0" z="3"/>',
                                         '<position x="1" y="1.5" z="2.5"/>'))
    assert edited_scene.read_text() != text, "the test scene's camera changed"
    old = app.renderer
    run_until(app, lambda: app.renderer is not old)
    assert app.scene.camera.position[1] == pytest.approx(1.5)
    assert_same_picture(app.capture(), vkengine.render(edited_scene, time=0.5))


# -- the engine as a user runs it ---------------------------------------------------------------

class Engine:
    """``vkengine SCENE ...`` running on the test display, its output in files."""

    def __init__(self, x_display: str, args: list[str], tmp: Path) -> None:
        self.out, self.err = tmp / "stdout.txt", tmp / "stderr.txt"
        env = {**os.environ, "DISPLAY": x_display, "VKENGINE_VALIDATION": "1"}
        env.pop("WAYLAND_DISPLAY", None)
        with open(self.out, "w") as out, open(self.err, "w") as err:
            self.proc = subprocess.Popen([sys.executable, "-m", "vkengine", *args],
                                         stdout=out, stderr=err, env=env, cwd=ROOT)
        self.window = ""

    def stdout(self) -> str:
        return self.out.read_text()

    def stderr(self) -> str:
        return self.err.read_text()

    def find_window(self, name: str) -> str:
        def search() -> str:
            assert self.proc.poll() is None, self.stderr()
            found = subprocess.run(["xdotool", "search", "--name", re.escape(name)],
                                   capture_output=True, text=True, timeout=30)
            return found.stdout.split()[0] if found.stdout.split() else ""
        self.window = wait_for("the window", search)
        return self.window

    def key(self, key: str) -> None:
        xdotool("windowfocus", "--sync", self.window)
        xdotool("key", key)

    def title(self) -> str:
        return xdotool("getwindowname", self.window)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def engine(display: str, tmp_path: Path) -> Iterator[Callable[..., Engine]]:
    """``engine(*args)``: start ``vkengine *args`` (killed after the test if still running)."""
    started: list[Engine] = []

    def start(*args: str) -> Engine:
        e = Engine(display, list(args), tmp_path)
        started.append(e)
        return e

    yield start
    for e in started:
        e.stop()


def screenshot(e: Engine, folder: Path) -> np.ndarray:
    """Press S; the (H, W, 4) pixels of the PNG whose path the engine printed."""
    count = e.stdout().count("screenshot saved to ")
    e.key("s")
    text = wait_for("a screenshot", lambda: e.stdout().count("screenshot saved to ") > count
                    and e.stdout())
    path = Path(re.findall(r"screenshot saved to (\S+)", text)[-1])
    assert path.parent == folder.resolve() and path.is_file()
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def overlay_off(e: Engine) -> None:
    """O until the engine says the overlay is off (it starts shown for a few seconds)."""
    while True:
        n = len(re.findall(r"overlay (on|off)", e.stdout()))
        e.key("o")
        said = wait_for("the overlay toggle", lambda n=n: re.findall(
            r"overlay (on|off)", e.stdout())[n:])
        if said[-1] == "off":
            return


@pytest.mark.window
def test_edit_break_and_fix_the_scene_while_the_window_runs(engine: Callable,
                                                             tmp_path: Path) -> None:
    scene = tmp_path / "scene.xml"
    write_scene(scene, "220 120 60")
    shots = tmp_path / "shots"                 # made on the first screenshot
    e = engine(str(scene), "--time", "1.5", "--screenshots", str(shots),
               "--present", "immediate")
    e.find_window("scene")
    wait_for("the start-up lines", lambda: "H lists the keys" in e.stdout())
    assert f"screenshots go to {shots.resolve()}" in e.stdout()

    # --time 1.5 started the clock there; ] pauses on the next frame boundary (1/30 s).
    e.key("bracketright")
    t = float(wait_for("a frame step", lambda: re.findall(r"time ([\d.]+) s \(paused\)",
                                                          e.stdout()))[-1])
    assert 1.5 < t < 1.5 + 120 and abs(t * 30 - round(t * 30)) < 0.01   # printed to 0.1 ms
    e.key("bracketright")
    e.key("bracketleft")
    e.key("bracketleft")
    wait_for("three more steps", lambda: len(re.findall(r"\(paused\)", e.stdout())) == 4)
    t2 = float(re.findall(r"time ([\d.]+) s \(paused\)", e.stdout())[-1])
    assert t2 == pytest.approx(t - 1 / 30, abs=1e-4)
    overlay_off(e)
    shot = screenshot(e, shots)
    assert_same_picture(shot, vkengine.render(scene, time=t2))

    # An edit of the colour: reloaded, same time and camera, the new colour.
    write_scene(scene, "40 220 40")
    wait_for("the reload", lambda: e.stdout().count("vkengine: reloaded") == 1)
    green = screenshot(e, shots)
    assert_same_picture(green, vkengine.render(scene, time=t2))
    assert diff(green, shot).max() > 100

    # Broken XML: the last good picture stays, the error is in the title and on stderr.
    good = scene.read_text()
    scene.write_text(good[: len(good) // 2])
    err = wait_for("the reload error", lambda: "reload failed" in e.stderr() and e.stderr())
    lines = [ln for ln in err.splitlines() if "reload failed" in ln]
    assert len(lines) == 1 and str(scene) in lines[0], err
    assert "Traceback" not in err
    wait_for("the error in the title", lambda: "ERROR" in e.title())
    assert str(scene) in e.title()
    assert_same_picture(screenshot(e, shots), green)

    # Fixed: it recovers, and the title loses the error.
    write_scene(scene, "60 60 230")
    wait_for("the recovery", lambda: e.stdout().count("vkengine: reloaded") == 2)
    wait_for("the title without the error", lambda: "ERROR" not in e.title())
    assert_same_picture(screenshot(e, shots), vkengine.render(scene, time=t2))

    # A model the scene names changes: reloaded too (the box becomes a ball).
    write_model(tmp_path / "box.3d", sphere(0.7, 16, 8))
    wait_for("the model reload", lambda: e.stdout().count("vkengine: reloaded") == 3)
    ball = screenshot(e, shots)
    assert_same_picture(ball, vkengine.render(scene, time=t2))

    e.key("q")
    assert e.proc.wait(timeout=DEADLINE) == 0, e.stderr()
    assert e.stderr().count("\n") == 1, e.stderr()   # the one reload error line
    assert sorted(p.name for p in shots.iterdir()) == [
        f"screenshot_scene_{k:03d}.png" for k in range(1, 6)]


@pytest.mark.window
def test_a_broken_model_keeps_the_picture_until_it_is_fixed(
        open_app: Callable, edited_scene: Path, capsys: pytest.CaptureFixture) -> None:
    app = open_app(edited_scene)
    good = app.capture()
    old = app.renderer
    box = edited_scene.parent / "box.3d"
    saved = box.read_bytes()
    box.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    run_until(app, lambda: app.titlebar.error is not None)
    assert app.renderer is old and str(box) in app.title and "ERROR" in app.title
    err = capsys.readouterr().err
    assert err.count("reload failed") == 1 and str(box) in err, err
    assert_same_picture(app.capture(), good)
    box.write_bytes(saved)
    run_until(app, lambda: app.renderer is not old)
    assert app.titlebar.error is None and "ERROR" not in app.title
    assert_same_picture(app.capture(), good)


@pytest.mark.window
def test_a_model_made_a_symlink_loop_keeps_the_picture_until_it_is_fixed(
        open_app: Callable, edited_scene: Path, capsys: pytest.CaptureFixture) -> None:
    """The scene's model replaced by a symbolic-link loop while the window runs: one reload
    error naming the file (no traceback), the old picture kept; a real file again reloads."""
    app = open_app(edited_scene)
    good = app.capture()
    old = app.renderer
    box = edited_scene.parent / "box.3d"
    saved = box.read_bytes()
    box.unlink()
    box.symlink_to(box.name)   # box.3d -> box.3d
    run_until(app, lambda: app.titlebar.error is not None)
    assert app.renderer is old and str(box) in app.title and "ERROR" in app.title
    err = capsys.readouterr().err
    assert err.count("reload failed") == 1 and str(box) in err and "loop" in err, err
    assert "Traceback" not in err
    assert_same_picture(app.capture(), good)
    box.unlink()
    box.write_bytes(saved)
    run_until(app, lambda: app.renderer is not old)
    assert app.titlebar.error is None
    assert_same_picture(app.capture(), good)


@pytest.mark.window
def test_an_edited_texture_is_reloaded(open_app: Callable, tmp_path: Path) -> None:
    texture = tmp_path / "skin.png"
    Image.fromarray(np.full((8, 8, 3), (230, 40, 40), np.uint8)).save(texture)
    path = scene_file(tmp_path, model("plane.3d", colour(diffuse="255 255 255"),
                                      texture="skin.png"), LIGHT, size=96,
                      camera='<camera><position x="0" y="3" z="0.01"/><lookAt x="0" y="0" '
                      'z="0"/><up x="0" y="1" z="0"/><projection fov="60" near="0.5" '
                      'far="100"/></camera>')
    app = open_app(path)
    red = app.capture()
    assert red[48, 48, 0] > 2 * red[48, 48, 1]
    old = app.renderer
    Image.fromarray(np.full((8, 8, 3), (40, 200, 40), np.uint8)).save(texture)
    run_until(app, lambda: app.renderer is not old)
    green = app.capture()
    assert green[48, 48, 1] > 2 * green[48, 48, 0]
    assert_same_picture(green, vkengine.render(path))
