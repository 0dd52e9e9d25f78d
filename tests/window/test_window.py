"""The window (issue 6), driven as a user would: a real GLFW window on a private Xvfb.

Mouse and keyboard input is real X input: ``xdotool`` sends it through the XTEST
extension (the server treats it like a device's), and GLFW receives it via ``poll_events``.
Xvfb has no window manager; the GLFW window gets the input focus on its own, and
``xdotool windowfocus --sync`` makes sure of it before keys are pressed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.reference import prepare_scene
from helpers.scenes import colour, model, scene_file
from helpers.window import (
    LIGHT,
    SUMMARY,
    assert_same_picture,
    close_from_outside,
    diff,
    drag,
    pump,
    start_engine,
    window_id,
    xdotool,
)
from PIL import Image

import vkengine
from vkengine.rendering.renderer import RenderOptions
from vkengine.scene import load_scene

pytestmark = pytest.mark.vulkan

BODY = ('<group><transform><translate x="-0.6" y="0" z="0"/></transform>'
        + model("sphere.3d", colour(diffuse="220 120 60", specular="255 255 255",
                                    shininess=40))
        + '</group><group><transform><translate x="0.7" y="0.3" z="-0.5"/>'
        '<rotate angle="30" x="1" y="1" z="0"/></transform>'
        + model("box.3d", colour(diffuse="60 160 220", ambient="20 20 20")) + "</group>")
RSS = re.compile(r"RSS frame 100: ([\d.]+) MB, frame 600: ([\d.]+) MB")


@pytest.fixture(scope="session", autouse=True)
def _tools() -> None:
    if shutil.which("xdotool") is None:
        pytest.fail("xdotool is not installed (Debian package 'xdotool'); run 'make test'")


@pytest.fixture
def lit_scene(tmp_path: Path) -> Path:
    return scene_file(tmp_path, BODY, LIGHT, size=160)


@pytest.fixture(scope="module")
def textured_scene(tmp_path_factory: pytest.TempPathFactory, reference: Path) -> Path:
    return prepare_scene(reference / "phase4" / "test_4_6.xml",
                         tmp_path_factory.mktemp("test_4_6"))


# -- 1. the window shows what the offscreen renderer renders --------------------------------

@pytest.mark.window
@pytest.mark.parametrize("options", [dict(), dict(axes=True, shading="gouraud")],
                         ids=["phong", "gouraud-axes"])
def test_window_and_offscreen_are_the_same_picture(open_app: Callable, lit_scene: Path,
                                                   options: dict) -> None:
    app = open_app(lit_scene, RenderOptions(**options))
    app.clock.time = 0.75
    pump(app)
    img = app.capture()
    assert img.shape == (160, 160, 4)
    ref = vkengine.render(lit_scene, time=0.75, **options)
    assert_same_picture(img, ref)
    assert img[..., :3].max() > 100   # something is drawn, not a black frame


@pytest.mark.window
def test_textured_reference_scene_window_matches_offscreen(open_app: Callable,
                                                           textured_scene: Path) -> None:
    app = open_app(textured_scene, RenderOptions(axes=True, shading="gouraud"))
    scene = app.scene
    assert (scene.width, scene.height) == (512, 512)
    for t in (0.0, 2.5):
        app.clock.time = t
        img = app.capture()
        assert img.shape == (512, 512, 4)
        assert_same_picture(img, vkengine.render(textured_scene, time=t, axes=True,
                                                 shading="gouraud"))


@pytest.mark.window
def test_many_animated_instances_window_matches_offscreen(open_app: Callable,
                                                         tmp_path: Path) -> None:
    # 80 orbiting boxes: enough for the GPU animation and culling pass in both renderers.
    groups = "".join(
        f'<group><transform><rotate time="{3 + i % 7}" x="0" y="1" z="0"/>'
        f'<translate x="{0.4 + (i % 10) * 0.1:.2f}" y="{(i // 10 - 4) * 0.12:.2f}" z="0"/>'
        f'<scale x="0.05" y="0.05" z="0.05"/></transform>'
        + model("box.3d", colour(diffuse=f"{60 + 2 * i} 140 200")) + "</group>"
        for i in range(80))
    path = scene_file(tmp_path, groups, LIGHT, size=160)
    app = open_app(path)
    assert app.renderer.culling is not None
    for t in (0.0, 1.3):
        app.clock.time = t
        img = app.capture()
        assert img[..., :3].max() > 100
        assert_same_picture(img, vkengine.render(path, time=t))


@pytest.mark.window
def test_window_has_scene_size_and_title_with_frame_rate(open_app: Callable,
                                                         lit_scene: Path) -> None:
    app = open_app(lit_scene, present="fifo")   # the default (Xvfb does not pace it)
    name = app.scene.name
    assert name in app.title
    wid = window_id(app)
    assert wid in xdotool("search", "--name", re.escape(name)).split()
    assert name in xdotool("getwindowname", wid)
    geometry = xdotool("getwindowgeometry", wid)
    assert "160x160" in geometry
    assert app.glfw.get_framebuffer_size(app.window) == (160, 160)
    # Scene time runs while not paused; the title gets frames/s and ms twice a second.
    app.clock.paused = False
    n, title, t0 = 30, "", time.monotonic()
    while "frames/s" not in title and time.monotonic() - t0 < 20:
        n *= 2       # until one run() lasts more than half a second
        summary = app.run(frames=n)
        title = xdotool("getwindowname", wid)
    assert re.search(rf"{re.escape(name)}.* \d+ frames/s, [\d.]+ ms", title), title
    assert app.clock.time > 0.4 and summary["frames"] == n


# -- 2. input through the real window --------------------------------------------------------

def press(app: object, key: str, until: Callable[[], bool]) -> None:
    xdotool("windowfocus", "--sync", window_id(app))
    xdotool("key", key)
    pump(app, until)
    assert until(), f"key {key!r} had no effect"


@pytest.mark.window
def test_mouse_drags_move_the_orbit_camera(open_app: Callable, textured_scene: Path) -> None:
    app = open_app(textured_scene)
    scene_view = app.scene.camera.view_matrix()
    before = app.capture()
    np.testing.assert_allclose(app.view_matrix(), scene_view)
    orbit = app.camera.orbit
    az, el, r, target = orbit.azimuth, orbit.elevation, orbit.radius, orbit.target.copy()

    drag(app, 1, (200, 200), (300, 240))           # left: rotate
    assert orbit.azimuth == pytest.approx(az - 0.01 * 100, abs=1e-6)
    assert orbit.elevation == pytest.approx(el + 0.01 * 40, abs=1e-6)
    assert orbit.radius == pytest.approx(r)
    assert not np.allclose(app.view_matrix(), scene_view, atol=1e-3)
    rotated = app.capture()
    assert diff(rotated, before).mean() > 2

    drag(app, 3, (250, 250), (250, 210))           # right: zoom (drag up comes closer)
    assert orbit.radius < r
    r2 = orbit.radius
    xdotool("click", "--repeat", "2", "5")         # wheel down: further away
    pump(app, lambda: orbit.radius > r2)
    assert orbit.radius > r2

    drag(app, 2, (250, 250), (300, 250))           # middle: pan
    assert not np.allclose(orbit.target, target)
    assert diff(app.capture(), rotated).mean() > 1


@pytest.mark.window
def test_keys_through_the_real_window(open_app: Callable, textured_scene: Path,
                                      tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture) -> None:
    monkeypatch.chdir(tmp_path)
    app = open_app(textured_scene)
    opts = app.options
    fill = app.capture()
    assert app.renderer.polygon == "fill"

    press(app, "f", lambda: app.renderer.polygon == "line")
    wire = app.capture()
    assert diff(wire, fill).mean() > 5
    press(app, "f", lambda: app.renderer.polygon == "point")
    press(app, "f", lambda: app.renderer.polygon == "fill")
    assert_same_picture(app.capture(), fill)

    press(app, "s", lambda: len(app.shots.saved) == 1)
    shot = app.shots.saved[0]
    assert shot.parent == tmp_path and shot.suffix == ".png"
    assert f"screenshot saved to {shot}" in capsys.readouterr().out
    with Image.open(shot) as im:
        saved = np.asarray(im.convert("RGBA"))
    assert saved.shape == (512, 512, 4)
    assert_same_picture(saved, fill)

    press(app, "a", lambda: opts.axes)
    axes = app.capture()
    assert diff(axes, fill).max() > 100
    press(app, "a", lambda: not opts.axes)
    press(app, "p", lambda: opts.paths)
    press(app, "n", lambda: opts.normals)
    assert diff(app.capture(), fill).max() > 50
    press(app, "n", lambda: not opts.normals)

    assert app.clock.paused
    press(app, "space", lambda: not app.clock.paused)
    press(app, "space", lambda: app.clock.paused)
    press(app, "plus", lambda: app.clock.speed == 2.0)
    press(app, "minus", lambda: app.clock.speed == 1.0)
    press(app, "minus", lambda: app.clock.speed == 0.5)
    printed: list[str] = []
    press(app, "h", lambda: printed.append(capsys.readouterr().out) or "Esc" in "".join(printed))

    # C: first person; WASD held down moves, the mouse looks; R: back to the scene camera.
    scene_view = app.scene.camera.view_matrix()
    press(app, "c", lambda: app.camera.mode == "fly")
    start = app.camera.fly.position.copy()
    forward = app.camera.fly.forward.copy()
    xdotool("windowfocus", "--sync", window_id(app))
    xdotool("keydown", "w")
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.5:
            app.run(frames=30)   # each run() starts with dt = 0: long runs
    finally:
        xdotool("keyup", "w")
    pump(app)
    moved = app.camera.fly.position - start
    assert np.dot(moved, forward) > 0.5 and np.linalg.norm(np.cross(moved, forward)) < 1e-3
    # In first person A and S move: they do not toggle the axes or save screenshots.
    xdotool("key", "s", "a")
    press(app, "space", lambda: not app.clock.paused)   # X events come in order: s, a arrived
    assert not opts.axes and len(app.shots.saved) == 1
    press(app, "space", lambda: app.clock.paused)
    # The cursor is captured: the mouse looks around without a button.
    assert app.input.captured
    wid = window_id(app)
    yaw = app.camera.fly.yaw
    pump(app)   # GLFW keeps a captured cursor at the window's centre, (256, 256)
    xdotool("mousemove", "--window", wid, "316", "256")
    pump(app, lambda: app.camera.fly.yaw != yaw)
    assert app.camera.fly.yaw == pytest.approx(yaw + 0.003 * 60, abs=1e-6)
    # Esc frees the cursor and the window stays open; a free mouse does not look.
    press(app, "Escape", lambda: not app.input.captured)
    assert not app.glfw.window_should_close(app.window)
    assert "cursor released" in capsys.readouterr().out
    yaw = app.camera.fly.yaw
    xdotool("mousemove", "--window", wid, "100", "120")
    pump(app)
    assert app.camera.fly.yaw == yaw
    xdotool("click", "1")   # a click in the window takes the cursor again
    pump(app, lambda: app.input.captured)
    assert app.input.captured and app.camera.fly.yaw == yaw
    press(app, "c", lambda: app.camera.mode == "orbit")
    # Switching back keeps the first-person view where it was.
    np.testing.assert_allclose(app.camera.orbit.eye, app.camera.fly.position, atol=1e-4)
    np.testing.assert_allclose(app.view_matrix(), app.camera.fly.view(), atol=1e-4)
    press(app, "r", lambda: np.allclose(app.view_matrix(), scene_view))
    assert_same_picture(app.capture(), fill)

    assert not app.glfw.window_should_close(app.window)
    press(app, "q", lambda: app.glfw.window_should_close(app.window))
    assert app.run()["frames"] == 0        # the loop ends at once
    app.glfw.set_window_should_close(app.window, False)
    press(app, "Escape", lambda: app.glfw.window_should_close(app.window))


# -- 3. resizing and minimising --------------------------------------------------------------

@pytest.mark.window
def test_hundred_resizes_then_the_right_picture(open_app: Callable, lit_scene: Path) -> None:
    app = open_app(lit_scene)
    glfw = app.glfw
    rng = np.random.default_rng(6)
    sizes = [(int(w), int(h)) for w, h in rng.integers(40, 420, size=(100, 2))]
    sizes[-1] = (301, 187)
    for w, h in sizes:
        glfw.set_window_size(app.window, w, h)
        pump(app, lambda w=w, h=h: (app.screen.targets.swapchain.width,
                                    app.screen.targets.swapchain.height) == (w, h), timeout=5)
        sc = app.screen.targets.swapchain
        assert (sc.width, sc.height) == (w, h) == glfw.get_framebuffer_size(app.window)
    app.clock.time = 1.25
    assert_same_picture(app.capture(), vkengine.render(lit_scene, time=1.25, size=(301, 187)))


@pytest.mark.window
def test_minimise_and_restore(open_app: Callable, lit_scene: Path) -> None:
    app = open_app(lit_scene)
    glfw = app.glfw
    wid = window_id(app)
    app.clock.time = 0.5
    ref = vkengine.render(lit_scene, time=0.5)
    pump(app)

    # glfwIconifyWindow asks the window manager; Xvfb has none, so nothing happens.
    glfw.iconify_window(app.window)
    pump(app)
    glfw.restore_window(app.window)
    pump(app)
    assert_same_picture(app.capture(), ref)

    # What a window manager does to minimise on X11: unmap the window (its size stays).
    xdotool("windowunmap", "--sync", wid)
    assert app.run(frames=10)["frames"] == 10
    xdotool("windowmap", "--sync", wid)
    pump(app)
    assert_same_picture(app.capture(), ref)

    # Zero size (how other platforms minimise; X11 windows cannot be 0x0): the
    # framebuffer-size callback says 0x0, so no swapchain can be made and nothing drawn.
    real_size = glfw.get_framebuffer_size
    sc = app.screen.targets.swapchain
    glfw_module = sys.modules[glfw.__name__]
    try:
        glfw_module.get_framebuffer_size = lambda window: (0, 0)
        app.resized()
        for _ in range(3):
            assert app.draw_frame() is False
        assert app.screen.targets.swapchain is sc
        with pytest.raises(vkengine.EngineError, match="minimised"):
            app.capture()
    finally:
        glfw_module.get_framebuffer_size = real_size
    app.resized()
    assert app.draw_frame() is True
    assert app.screen.targets.swapchain is not sc
    assert_same_picture(app.capture(), ref)


# -- 4. vkengine SCENE --frames N ----------------------------------------------------------

def run_engine(*args: str, display: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "DISPLAY": display, "VKENGINE_VALIDATION": "1"}
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.run([sys.executable, "-m", "vkengine", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=ROOT)


@pytest.mark.window
def test_frames_600_textured_scene(xdisplay: str, textured_scene: Path) -> None:
    done = run_engine(str(textured_scene), "--frames", "600", display=xdisplay)
    assert done.returncode == 0, done.stderr
    assert "validation" not in done.stderr, done.stderr
    m = SUMMARY.search(done.stdout)
    assert m, done.stdout
    frames, fps, mean, p99, cpu = int(m[1]), *map(float, m.groups()[1:])
    assert frames == 600 and fps > 0 and 0 < mean <= p99 and cpu > 0
    assert "512x512" in done.stdout
    rss = RSS.search(done.stdout)
    assert rss, done.stdout
    at100, at600 = map(float, rss.groups())
    assert abs(at600 - at100) <= 5.0, (at100, at600)


@pytest.mark.window
@pytest.mark.parametrize("mode", ["immediate", "mailbox", "fifo"])
def test_present_modes(xdisplay: str, lit_scene: Path, mode: str) -> None:
    done = run_engine(str(lit_scene), "--frames", "20", "--present", mode, display=xdisplay)
    assert done.returncode == 0, done.stderr
    assert SUMMARY.search(done.stdout)[1] == "20"


def test_help_lists_the_keys(lit_scene: Path) -> None:
    done = run_engine("--help", display=":0")
    assert done.returncode == 0
    for text in ("left-drag", "right-drag", "wheel", "middle-drag", "WASD", "shift",
                 "C switch", "R reset", "F fill", "A axes", "P ", "N normals", "Space",
                 "+ / -", "S save", "H print", "Esc", "Q quit", "--frames", "--present"):
        assert text in done.stdout, text


# -- 5. the on-screen overlay ---------------------------------------------------------------

def test_overlay_atlas_is_what_the_script_draws() -> None:
    from vkengine.assets import make_font

    done = subprocess.run([sys.executable, str(Path(make_font.__file__)), "--check"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    atlas = make_font.build_atlas()
    assert atlas.shape == (48, 96, 4)
    glyphs = {c: make_font.glyph_bits(chr(c)).tobytes() for c in range(33, 127)}
    assert len(set(glyphs.values())) == len(glyphs)   # every printable glyph differs
    assert not make_font.glyph_bits(" ").any()


def test_overlay_text_layout() -> None:
    from vkengine.assets import make_font as font
    from vkengine.rendering.overlay import MARGIN, layout_text, text_scale

    assert [text_scale(w) for w in (160, 959, 960, 1500, 4000)] == [1, 1, 2, 3, 3]
    v = layout_text([("Ab c", (1, 1, 1, 1)), ("x" * 500, (1, 0, 0, 1))], 200, 100)
    cols = (200 - 2 * MARGIN) // font.CELL_W                  # what fits in 200 pixels
    assert v.shape == (6 * (1 + 3 + cols), 8) and v.dtype == np.float32
    px = (v[:, 0:2] + 1.0) / 2.0 * np.array([200, 100])       # back to pixels
    np.testing.assert_allclose(px, np.round(px), atol=1e-4)   # pixel-aligned quads
    assert px[:, 0].max() <= 200 and px[:, 1].min() == 0
    # The panel covers every glyph; "A" is the second quad, sampling its atlas cell.
    assert px[:6, 0].max() >= px[6:, 0].max() and px[:6, 1].max() >= px[6:, 1].max()
    u, w = font.cell_origin(ord("A"))
    assert v[6:12, 2].min() == u and v[6:12, 2].max() == u + font.CELL_W
    assert v[6:12, 3].min() == w and (v[-6:, 4:] == (1, 0, 0, 1)).all()


@pytest.mark.window
def test_overlay_in_the_window_and_its_screenshots(open_app: Callable, lit_scene: Path,
                                                   tmp_path: Path,
                                                   capsys: pytest.CaptureFixture) -> None:
    shots = tmp_path / "shots"
    shots.mkdir()
    (shots / "screenshot_scene_001.png").write_bytes(b"an earlier run's")
    app = open_app(lit_scene, overlay_seconds=60.0, screenshots=str(shots))
    ref = vkengine.render(lit_scene)
    assert app.text.visible()
    shown = app.capture()
    d = diff(shown, ref).max(axis=2)
    ys, xs = np.nonzero(d)
    # Text at the top left, white on a dark panel; the rest of the picture untouched.
    assert ys.max() < 110 and xs.min() < 10 and d[110:].max() == 0
    assert (shown[ys, xs, :3] == 255).all(axis=1).sum() > 200
    press(app, "s", lambda: len(app.shots.saved) == 1)
    assert app.shots.saved[0] == shots / "screenshot_scene_002.png"   # 001 was taken
    with Image.open(app.shots.saved[0]) as im:
        assert_same_picture(np.asarray(im.convert("RGBA")), shown)
    press(app, "o", lambda: not app.text.visible())
    assert "overlay off" in capsys.readouterr().out
    assert_same_picture(app.capture(), ref)
    press(app, "o", lambda: app.text.visible())
    assert diff(app.capture(), ref).max() > 100


@pytest.mark.window
def test_overlay_hides_itself_after_the_start(open_app: Callable, lit_scene: Path) -> None:
    app = open_app(lit_scene, overlay_seconds=1.0)
    assert app.text.visible()
    t0 = time.monotonic()
    pump(app, lambda: not app.text.visible(), timeout=30)
    assert time.monotonic() - t0 > 0.5
    assert_same_picture(app.capture(), vkengine.render(lit_scene))


# -- 6. the window or the display taken away from outside -----------------------------------

@pytest.mark.window
def test_window_closed_from_outside_exits_with_one_line(xdisplay: str, lit_scene: Path,
                                                        tmp_path: Path) -> None:
    proc, wid = start_engine(lit_scene, xdisplay, tmp_path)
    close_from_outside(proc, wid, xdisplay)
    out, err = (tmp_path / "out.txt").read_text(), (tmp_path / "err.txt").read_text()
    assert out.splitlines()[-1] == "vkengine: the window was closed from outside"
    assert err == ""   # no "X Error of failed request", no validation message


@pytest.mark.window
def test_lost_display_exits_with_one_line(lit_scene: Path, tmp_path: Path) -> None:
    from helpers.xvfb import start_xvfb, stop_xvfb

    server, display = start_xvfb()   # a server of this test's own: it is killed
    try:
        proc, _ = start_engine(lit_scene, display, tmp_path)
    finally:
        stop_xvfb(server)
    assert proc.wait(timeout=60) == 1
    err = (tmp_path / "err.txt").read_text()
    assert err == f"vkengine: lost the connection to the X display {display}; exiting\n"


@pytest.mark.window
def test_screenshot_that_cannot_be_written_is_one_line(open_app: Callable, lit_scene: Path,
                                                       tmp_path: Path,
                                                       capsys: pytest.CaptureFixture) -> None:
    taken = tmp_path / "a_file"
    taken.write_text("not a folder")
    app = open_app(lit_scene, screenshots=str(taken))
    xdotool("windowfocus", "--sync", window_id(app))
    xdotool("key", "s")
    printed: list[str] = []
    pump(app, lambda: printed.append(capsys.readouterr().err) or "screenshot" in "".join(
        printed))
    err = "".join(printed)
    assert err.startswith("vkengine: cannot save the screenshot: ") and err.count("\n") == 1
    assert f"{taken} is not a folder" in err and not app.shots.saved
    assert app.draw_frame()   # the window goes on


@pytest.mark.window
def test_an_unexpected_x_error_is_one_line(xdisplay: str, lit_scene: Path,
                                           tmp_path: Path) -> None:
    # An X error about no window of ours (here a pixmap that does not exist; Mesa's
    # swapchain on a 16-bit display sends one now and then) would get Xlib's five lines.
    script = tmp_path / "x_error.py"
    script.write_text(
        "import ctypes, sys\n"
        "from vkengine.rendering.renderer import RenderOptions\n"
        "from vkengine.scene import load_scene\n"
        "from vkengine.window import WindowApp, WindowOptions\n"
        "app = WindowApp(load_scene(sys.argv[1]), RenderOptions(), WindowOptions())\n"
        "app.draw_frame()\n"
        "x11 = ctypes.CDLL('libX11.so.6')\n"
        "x11.XFreePixmap.argtypes = [ctypes.c_void_p, ctypes.c_ulong]\n"
        "x11.XSync.argtypes = [ctypes.c_void_p, ctypes.c_int]\n"
        "display = app.glfw.get_x11_display()\n"
        "x11.XFreePixmap(display, 0x7777)\n"
        "x11.XSync(display, 0)\n"
        "print('not reached')\n")
    env = {**os.environ, "DISPLAY": xdisplay}
    env.pop("WAYLAND_DISPLAY", None)
    done = subprocess.run([sys.executable, str(script), str(lit_scene)], capture_output=True,
                          text=True, timeout=120, env=env, cwd=ROOT)
    assert done.returncode == 1
    assert "not reached" not in done.stdout
    assert done.stderr == (f"vkengine: the X display {xdisplay} refused a request (X error 4 "
                           "BadPixmap, request 54.0); exiting\n"), done.stderr


# -- hardening: frame rates and sizes the window cannot take -------------------------------

@pytest.mark.window
def test_a_window_fps_whose_frame_time_is_infinite_is_refused(display: str,
                                                              lit_scene: Path) -> None:
    from vkengine.window import WindowApp, WindowOptions

    with pytest.raises(vkengine.EngineError, match="frame time"):
        WindowApp(load_scene(lit_scene), RenderOptions(), WindowOptions(fps=5e-324))


@pytest.mark.window
def test_frame_steps_where_the_clock_cannot_step_keep_the_window_drawing(
        open_app: Callable, lit_scene: Path, capsys: pytest.CaptureFixture) -> None:
    app = open_app(lit_scene, fps=30.0)
    glfw = app.glfw
    for start in (1e308, -1e308, 5e15):
        app.clock.time = start
        app.input.actions[glfw.KEY_RIGHT_BRACKET]()
        app.input.actions[glfw.KEY_LEFT_BRACKET]()
        assert app.clock.time == start and app.clock.paused
        assert app.draw_frame()
    out = capsys.readouterr().out
    assert out.count("no frame step") == 6 and "Traceback" not in out
    app.clock.time = 1.0
    app.input.actions[glfw.KEY_RIGHT_BRACKET]()
    assert app.clock.time == pytest.approx(31 / 30)


@pytest.mark.window
def test_a_window_resized_past_the_device_limit_is_kept_within_it(
        open_app: Callable, lit_scene: Path, tmp_path: Path,
        caplog: pytest.LogCaptureFixture) -> None:
    app = open_app(lit_scene, screenshots=str(tmp_path))
    limit = app.ctx.max_target_size
    pump(app)
    caplog.clear()
    for _ in range(2):   # from outside, as a window manager or xdotool would
        xdotool("windowsize", "--sync", window_id(app), str(limit[0] + 3616), "64")
        pump(app, lambda: app.screen.targets.swapchain.width == limit[0], frames=6)
    sc = app.screen.targets.swapchain
    assert (sc.width, sc.height) == (limit[0], 64)
    assert app.glfw.get_framebuffer_size(app.window) == (limit[0], 64)
    # One warning, logged (the command line prints it as "vkengine: warning: ...").
    told = [r for r in caplog.records if r.name.startswith("vkengine")]
    assert [r.levelname for r in told] == ["WARNING"], told
    assert told[0].getMessage().startswith(f"the window was resized to {limit[0] + 3616}x64")
    app.request_screenshot()
    pump(app, lambda: bool(app.shots.saved))
    with Image.open(app.shots.saved[0]) as shot:
        assert shot.size == (limit[0], 64)
