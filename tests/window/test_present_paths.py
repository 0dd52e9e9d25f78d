"""How frames reach the X server (``vkengine/window/present.py``), checked on the screen.

Both paths, X shared memory (``shm``, what the engine picks on Xvfb with lavapipe) and the
Vulkan swapchain (``wsi``), must put the offscreen renderer's picture into the window:
the tests read the X server's own pixels back (``PIL.ImageGrab``), not the image the
engine rendered. An X server without MIT-SHM, a forced path that cannot be had and a
misspelt ``VKENGINE_PRESENT`` are each checked too.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file
from helpers.window import LIGHT, SUMMARY, assert_same_picture, pump
from PIL import ImageGrab

import vkengine

pytestmark = pytest.mark.vulkan

SHM = "X shared memory (MIT-SHM)"
BODY = ('<group><transform><rotate time="4" x="0" y="1" z="0"/></transform>'
        + model("box.3d", colour(diffuse="200 90 40", specular="255 255 255", shininess=30))
        + '</group><group><transform><translate x="0.8" y="0.2" z="0"/></transform>'
        + model("sphere.3d", colour(diffuse="40 120 220")) + "</group>")


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    return scene_file(tmp_path, BODY, LIGHT, size=180)


@pytest.fixture(params=["shm", "wsi"])
def path(request: pytest.FixtureRequest, xdisplay: str,
         monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setenv("DISPLAY", xdisplay)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("VKENGINE_PRESENT", request.param)
    return request.param


def on_screen(app: object, display: str) -> np.ndarray:
    """The window's pixels as the X server holds them, (H, W, 3) uint8."""
    app.screen.presenter.drain()
    app.loop.wait_all()
    glfw = app.glfw
    x, y = glfw.get_window_pos(app.window)
    w, h = glfw.get_framebuffer_size(app.window)
    deadline = time.monotonic() + 5
    while True:   # the server copies the last put before it answers the grab
        shot = np.asarray(ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=display)
                          .convert("RGBA"))
        if shot[..., :3].max() > 0 or time.monotonic() > deadline:
            return shot


@pytest.mark.window
def test_the_x_screen_shows_the_rendered_frame(open_app: Callable, scene: Path, path: str,
                                               xdisplay: str) -> None:
    app = open_app(scene)
    assert (app.screen.presenter.description == SHM) == (path == "shm")
    for t in (0.0, 1.5):
        app.clock.time = t
        pump(app, frames=3)
        shot = on_screen(app, xdisplay)
        assert shot.shape == (180, 180, 4)
        ref = vkengine.render(scene, time=t)
        assert_same_picture(shot, ref)
        assert shot[..., :3].max() > 100


@pytest.mark.window
def test_after_resizes_the_x_screen_shows_the_frame(open_app: Callable, scene: Path,
                                                    path: str, xdisplay: str) -> None:
    app = open_app(scene)
    glfw = app.glfw
    for w, h in [(97, 243), (400, 120), (263, 171)]:
        glfw.set_window_size(app.window, w, h)
        pump(app, lambda w=w, h=h: (app.screen.targets.swapchain.width,
                                    app.screen.targets.swapchain.height) == (w, h), timeout=5)
    app.clock.time = 0.7
    pump(app, frames=3)
    assert_same_picture(on_screen(app, xdisplay),
                        vkengine.render(scene, time=0.7, size=(263, 171)))


def run_engine(scene: Path, display: str, present: str | None,
               wrapper: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    env = {**os.environ, "DISPLAY": display}
    env.pop("WAYLAND_DISPLAY", None)
    env.pop("VKENGINE_PRESENT", None)
    if present is not None:
        env["VKENGINE_PRESENT"] = present
    return subprocess.run([*wrapper, sys.executable, "-m", "vkengine", str(scene), "--frames",
                           "30"], capture_output=True, text=True, timeout=120, env=env,
                          cwd=ROOT)


def presented_through(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr   # no validation message, no warning
    assert SUMMARY.search(done.stdout)[1] == "30"
    line = [x for x in done.stdout.splitlines() if x.startswith("vkengine: presented")]
    assert len(line) == 1, done.stdout
    return line[0].removeprefix("vkengine: presented through ")


@pytest.mark.window
@pytest.mark.parametrize("present, expected", [
    (None, SHM), ("auto", SHM), ("shm", SHM),
    ("wsi", "the Vulkan swapchain (VKENGINE_PRESENT=wsi)")])
def test_the_path_is_said(scene: Path, xdisplay: str, present: str | None,
                          expected: str) -> None:
    assert presented_through(run_engine(scene, xdisplay, present)) == expected


@pytest.fixture(scope="module")
def no_shm_display() -> Iterator[str]:
    """An Xvfb of its own without the MIT-SHM extension."""
    from helpers.xvfb import start_xvfb, stop_xvfb

    server, display = start_xvfb(extra=("-extension", "MIT-SHM"))
    try:
        yield display
    finally:
        stop_xvfb(server)


@pytest.mark.parametrize("present", [None, "shm"])
def test_without_mit_shm_the_swapchain_presents(scene: Path, no_shm_display: str,
                                                present: str | None) -> None:
    said = presented_through(run_engine(scene, no_shm_display, present))
    assert said == "the Vulkan swapchain (the X server has no MIT-SHM extension)"


@pytest.mark.window
def test_memory_the_server_cannot_attach_falls_back(scene: Path, xdisplay: str) -> None:
    # The engine in an IPC namespace of its own: its segments are invisible to the X
    # server, as on a server in another container (or another machine).
    unshare = ("unshare", "--ipc")
    probe = subprocess.run([*unshare, "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("needs 'unshare --ipc' (root or user namespaces): "
                    + probe.stderr.decode().strip())
    said = presented_through(run_engine(scene, xdisplay, None, unshare))
    assert said == ("the Vulkan swapchain (the X server cannot attach this process's shared "
                    "memory (X error 10: it runs on another machine or in another IPC "
                    "namespace))")


@pytest.mark.window
def test_a_misspelt_path_is_one_line(scene: Path, xdisplay: str) -> None:
    done = run_engine(scene, xdisplay, "fast")
    assert done.returncode == 1
    assert done.stderr == ("vkengine: VKENGINE_PRESENT='fast': use one of auto, wsi, "
                           "shm\n"), done.stderr


@pytest.mark.parametrize("wanted, count", [("", 3), ("5", 5), ("1", 2), ("99", 8), ("x", 3),
                                           ("\u00b2", 3), ("9" * 5000, 8)],
                         ids=["unset", "5", "1", "99", "x", "superscript", "5000-digits"])
def test_shared_memory_image_count(wanted: str, count: int,
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    from vkengine.window.shm import shm_image_count

    monkeypatch.setenv("VKENGINE_SWAPCHAIN_IMAGES", wanted)
    assert shm_image_count() == count


# What a window that is no X11 one does: a Wayland window's GLFW, and the swapchain's
# presenter replaced by one that notes why it was chosen (no device needed).
_NOT_X11 = """
import os, sys
import vkengine.window
from vkengine.window import choose, present
X11 = ("vkengine.gpu.xshm", "vkengine.window.shm", "vkengine.window.xdisplay")
print(sorted(m for m in X11 if m in sys.modules))
class Glfw:
    PLATFORM_X11, PLATFORM_WAYLAND = 0x00060004, 0x00060003
    def get_platform(self):
        return self.PLATFORM_WAYLAND
present.WsiPresenter = lambda ctx, surface, mode, why: why
for want in ("auto", "shm", "wsi"):
    os.environ[present.PATH_VAR] = want
    print(choose.choose_presenter(None, Glfw(), None, None, "fifo"))
print(sorted(m for m in X11 if m in sys.modules))
"""


def test_the_x_shared_memory_code_is_imported_only_for_an_x11_window() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-c", _NOT_X11], capture_output=True, text=True,
                          timeout=120, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["[]", "not an X11 window", "not an X11 window",
                                        "VKENGINE_PRESENT=wsi", "[]"], done.stdout


@pytest.mark.window
def test_two_shared_memory_images_show_the_frame(open_app: Callable, scene: Path,
                                                 xdisplay: str,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("VKENGINE_PRESENT", "shm")
    monkeypatch.setenv("VKENGINE_SWAPCHAIN_IMAGES", "2")
    app = open_app(scene)
    assert len(app.screen.targets.swapchain.images) == 2
    for t in (0.3, 0.9, 2.1):   # each image in turn, and back to the first
        app.clock.time = t
        pump(app, frames=1)
        assert_same_picture(on_screen(app, xdisplay), vkengine.render(scene, time=t))


_XCB_GRAB = """
typedef struct xcb_connection_t xcb_connection_t;
typedef struct { unsigned int sequence; } xcb_get_image_cookie_t;
typedef struct { uint8_t response_type; uint8_t depth; uint16_t sequence; uint32_t length;
                 uint32_t visual; uint8_t pad0[20]; } xcb_get_image_reply_t;
xcb_connection_t *xcb_connect(const char *displayname, int *screenp);
void xcb_disconnect(xcb_connection_t *c);
xcb_get_image_cookie_t xcb_get_image(xcb_connection_t *c, uint8_t format, uint32_t drawable,
    int16_t x, int16_t y, uint16_t width, uint16_t height, uint32_t plane_mask);
xcb_get_image_reply_t *xcb_get_image_reply(xcb_connection_t *c,
    xcb_get_image_cookie_t cookie, void **e);
uint8_t *xcb_get_image_data(const xcb_get_image_reply_t *R);
int xcb_get_image_data_length(const xcb_get_image_reply_t *R);
void free(void *ptr);
"""


def grab_565(display: str, window: int, width: int, height: int) -> np.ndarray:
    """A 16-bit window's pixels as the X server holds them, (H, W, 3) uint8 (Pillow's
    ImageGrab refuses 16-bit displays)."""
    import cffi

    ffi = cffi.FFI()
    ffi.cdef(_XCB_GRAB)
    xcb, libc = ffi.dlopen("libxcb.so.1"), ffi.dlopen(None)
    conn = xcb.xcb_connect(display.encode(), ffi.NULL)
    try:
        reply = xcb.xcb_get_image_reply(
            conn, xcb.xcb_get_image(conn, 2, window, 0, 0, width, height, 0xFFFFFFFF),
            ffi.NULL)
        assert reply != ffi.NULL and reply.depth == 16
        data = bytes(ffi.buffer(xcb.xcb_get_image_data(reply),
                                xcb.xcb_get_image_data_length(reply)))
        libc.free(reply)
    finally:
        xcb.xcb_disconnect(conn)
    words = np.frombuffer(data, "<u2").reshape(height, -1)[:, :width].astype(np.uint32)
    return np.stack([((words >> shift & top) * 255 + top // 2) // top
                     for shift, top in ((11, 31), (5, 63), (0, 31))], axis=-1).astype(np.uint8)


@pytest.fixture(scope="module")
def display_16() -> Iterator[str]:
    """An Xvfb of its own whose screen is 16 bits deep (5-6-5), as some VNC servers are."""
    from helpers.xvfb import start_xvfb, stop_xvfb

    server, display = start_xvfb(screen="1024x768x16")
    try:
        yield display
    finally:
        stop_xvfb(server)


def test_a_16_bit_display_shows_the_frame(scene: Path, display_16: str,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    # Mesa's swapchain failed on such a screen in about one run of two (BadLength on
    # X_PutImage); shared memory in the window's own 5-6-5 pixels does not.
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene
    from vkengine.window import WindowApp, WindowOptions

    monkeypatch.setenv("DISPLAY", display_16)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("VKENGINE_PRESENT", raising=False)
    app = WindowApp(load_scene(scene), RenderOptions(),
                    WindowOptions(present="immediate", overlay_seconds=0.0))
    try:
        app.clock.paused = True
        assert app.screen.presenter.description == SHM
        pump(app, frames=3)
        app.screen.presenter.drain()
        app.loop.wait_all()
        w, h = app.glfw.get_framebuffer_size(app.window)
        ref = vkengine.render(scene, time=0.0)[..., :3].astype(int)
        deadline = time.monotonic() + 5
        while True:
            shot = grab_565(display_16, app.glfw.get_x11_window(app.window), w, h)
            if shot.max() > 0 or time.monotonic() > deadline:
                break
        assert shot.shape == (180, 180, 3) and shot.max() > 100
        # 5-6-5 holds each channel to 1/31 or 1/63: within one such step of the render
        # (255/31 = 8.2), and off by half a step on average at most.
        for pixels in (shot, app.capture()[..., :3]):   # the screen, the screenshot path
            d = np.abs(pixels.astype(int) - ref)
            assert d.max() <= 9 and d.mean() < 3, (d.mean(), d.max())
    finally:
        app.close()
