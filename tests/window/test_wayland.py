"""The window on Wayland, and the X11-only code kept out of every run that is not on X11.

The Wayland compositor is weston (Debian package ``weston``, in the Makefile's DEBS): its
x11 backend, drawing with pixman into a window on a private Xvfb. Weston's headless
backend cannot be used: it announces no ``wl_seat``, and GLFW 3.4 (the ``glfw`` wheel's
Wayland build) then calls ``wl_seat_get_version(NULL)`` in ``glfwInit`` and crashes
(docs/platforms.md). The engine runs as a client with ``WAYLAND_DISPLAY`` set and no
``DISPLAY``: it loads GLFW's Wayland build (window/app.py ``choose_glfw_build``), makes
its surface with ``VK_KHR_wayland_surface`` and presents through the Vulkan swapchain.
Where weston is missing these tests are skipped, saying so.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import ROOT
from helpers.scenes import model, scene_file
from helpers.window import LIGHT, SUMMARY

pytestmark = pytest.mark.vulkan

WESTON = shutil.which("weston")
SOCKET = "vkengine-test"
X11 = ("vkengine.gpu.xshm", "vkengine.window.shm", "vkengine.window.xdisplay")
# The glfw package's own folder, found without importing it (that loads its X11 build).
_GLFW = importlib.util.find_spec("glfw")
GLFW_WAYLAND = _GLFW is not None and _GLFW.origin is not None and (
    Path(_GLFW.origin).parent / "wayland" / "libglfw.so").is_file()

needs_weston = pytest.mark.skipif(
    WESTON is None or not GLFW_WAYLAND,
    reason="weston is not installed (Debian: 'weston'; make test installs it)"
    if WESTON is None else "this glfw package has no Wayland build (glfw/wayland/libglfw.so)")


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return scene_file(tmp_path_factory.mktemp("wayland"), model("sphere.3d"), LIGHT)


@pytest.fixture(scope="module")
def wayland(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A weston on a private Xvfb; yields the environment of a Wayland-only client."""
    from helpers.xvfb import start_xvfb, stop_xvfb

    assert WESTON is not None
    server, display = start_xvfb(screen="1280x1024x24")
    runtime = tmp_path_factory.mktemp("xdg-runtime")
    runtime.chmod(0o700)
    log = runtime / "weston.log"
    with open(log, "w") as out:
        weston = subprocess.Popen(
            [WESTON, "--backend=x11-backend.so", "--use-pixman", f"--socket={SOCKET}",
             "--idle-time=0", "--width=1024", "--height=768"],
            env={**os.environ, "DISPLAY": display, "XDG_RUNTIME_DIR": str(runtime)},
            stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while not (runtime / SOCKET).exists() and weston.poll() is None:
            if time.monotonic() > deadline:
                break
            time.sleep(0.05)
        if not (runtime / SOCKET).exists():
            pytest.fail(f"weston did not start: {log.read_text()[-2000:]}", pytrace=False)
        env = {k: v for k, v in os.environ.items()
               if k not in ("DISPLAY", "PYGLFW_LIBRARY_VARIANT", "XDG_SESSION_TYPE")}
        env.update(WAYLAND_DISPLAY=SOCKET, XDG_RUNTIME_DIR=str(runtime))
        yield env
    finally:
        weston.terminate()
        try:
            weston.wait(timeout=10)
        except subprocess.TimeoutExpired:
            weston.kill()
            weston.wait()
        stop_xvfb(server)


@needs_weston
@pytest.mark.window
@pytest.mark.parametrize("present", ["fifo", "mailbox"])
def test_a_window_on_wayland_draws_and_presents(wayland: dict[str, str], scene: Path,
                                                present: str) -> None:
    done = subprocess.run([sys.executable, "-m", "vkengine", str(scene), "--frames", "30",
                           "--present", present], capture_output=True, text=True,
                          timeout=120, env=wayland, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr   # no validation message, no warning
    assert SUMMARY.search(done.stdout)[1] == "30", done.stdout
    assert "vkengine: presented through the Vulkan swapchain (not an X11 window)" \
        in done.stdout.splitlines(), done.stdout


# The engine's window in-process, then what it loaded: GLFW's Wayland build (the folder
# of the wheel's libglfw.so), no X11 code.
_WINDOW_MODULES = f"X11 = {X11!r}\n" + """
import sys
from vkengine.commands import cli
code = cli.main([sys.argv[1], "--frames", "5"])
import glfw
from pathlib import Path
print(code, Path(glfw._glfw._name).parent.name, sorted(m for m in X11 if m in sys.modules))
"""


@needs_weston
@pytest.mark.window
def test_a_wayland_window_loads_no_x11_code(wayland: dict[str, str], scene: Path) -> None:
    done = subprocess.run([sys.executable, "-c", _WINDOW_MODULES, str(scene)],
                          capture_output=True, text=True, timeout=120, env=wayland, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "0 wayland []", done.stdout


# Offscreen, even with an X display there: nothing of X11 is loaded.
_OFFSCREEN_MODULES = f"X11 = {X11!r}\n" + """
import sys
import vkengine
picture = vkengine.render(sys.argv[1])
print(picture.shape[2], sorted(m for m in X11 if m in sys.modules))
"""


def test_an_offscreen_render_loads_no_x11_code(scene: Path) -> None:
    env = {**os.environ, "DISPLAY": ":0"}
    done = subprocess.run([sys.executable, "-c", _OFFSCREEN_MODULES, str(scene)],
                          capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "4 []", done.stdout


@pytest.mark.parametrize("env, build, variable", [
    ({"WAYLAND_DISPLAY": "wayland-0"}, "wayland", "wayland"),
    ({"WAYLAND_DISPLAY": "wayland-0", "DISPLAY": ":0"}, "x11", None),   # XWayland
    ({"DISPLAY": ":0"}, "x11", None),
    ({"WAYLAND_DISPLAY": "wayland-0", "PYGLFW_LIBRARY_VARIANT": "x11"}, "x11", "x11"),
    ({"DISPLAY": ":0", "XDG_SESSION_TYPE": "wayland"}, "wayland", None),
    ({}, "x11", None)])
def test_the_glfw_build_follows_the_display(env: dict[str, str], build: str,
                                            variable: str | None) -> None:
    from vkengine.window.app import GLFW_BUILD_VAR, choose_glfw_build

    assert choose_glfw_build(env) == build
    assert env.get(GLFW_BUILD_VAR) == variable
