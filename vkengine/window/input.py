"""Input: GLFW's callbacks move the camera, the clock and the toggles (``Input``), and
what each key does (the list in ``keys.KEYS``). ``Input`` reaches the window through
``WindowActions``, the few things of it that keys and the mouse use (``WindowApp`` has
them), so this module does not import the app back."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

from ..controls import MAX_CLOCK, cycle_polygon, step_clock
from ..gpu.choices import polygon_modes
from ..keys import KEYS
from .handles import Glfw, GlfwWindow

if TYPE_CHECKING:
    from ..controls import CameraRig, SceneClock
    from ..gpu.context import Context
    from ..rendering.renderer import RenderOptions, SceneRenderer
    from ..scene import Scene
    from .title import OverlayText

# In first-person mode these keys move the camera, so their toggles (A axes, S screenshot)
# are not taken from them there.
MOVEMENT_KEYS = ("KEY_W", "KEY_A", "KEY_S", "KEY_D")
#: What a key does.
Action = Callable[[], None]


class WindowActions(Protocol):
    """What of the window the keys and the mouse use (``WindowApp`` has all of it)."""

    @property
    def glfw(self) -> Glfw: ...
    @property
    def window(self) -> GlfwWindow | None: ...
    @property
    def ctx(self) -> Context: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def renderer(self) -> SceneRenderer: ...
    @property
    def options(self) -> RenderOptions: ...
    @property
    def camera(self) -> CameraRig: ...
    @property
    def clock(self) -> SceneClock: ...
    @property
    def text(self) -> OverlayText: ...

    def resized(self) -> None:
        """The framebuffer changed size: rebuild the swapchain before the next frame."""

    def request_screenshot(self) -> None:
        """Save the next frame to a PNG."""


class Input:
    """GLFW callbacks: mouse and keys move the camera, the clock and the toggles.

    First person captures the cursor (GLFW_CURSOR_DISABLED): the mouse looks around
    without a button, as in every first-person viewer; Esc gives the cursor back (a
    click in the window takes it again), and Esc with a free cursor quits.
    """

    def __init__(self, app: WindowActions) -> None:
        self.app = app
        glfw, win = app.glfw, app.window
        self.glfw = glfw
        self.buttons: dict[int, bool] = {}
        self.cursor = (0.0, 0.0)
        self.captured = False
        self.button_names = {glfw.MOUSE_BUTTON_LEFT: "left", glfw.MOUSE_BUTTON_RIGHT: "right",
                             glfw.MOUSE_BUTTON_MIDDLE: "middle"}
        self.movement = {getattr(glfw, k) for k in MOVEMENT_KEYS}
        self.actions = _key_actions(app, self)
        glfw.set_framebuffer_size_callback(win, lambda w, width, height: app.resized())
        glfw.set_key_callback(win, self.on_key)
        glfw.set_mouse_button_callback(win, self.on_mouse)
        glfw.set_cursor_pos_callback(win, self.on_cursor)
        glfw.set_scroll_callback(win, lambda w, dx, dy: app.camera.scroll(dy))

    def capture(self, on: bool) -> None:
        """Take (``on``) or give back the cursor; only first person takes it."""
        glfw = self.glfw
        self.captured = on
        glfw.set_input_mode(self.app.window, glfw.CURSOR,
                            glfw.CURSOR_DISABLED if on else glfw.CURSOR_NORMAL)
        self.cursor = glfw.get_cursor_pos(self.app.window)

    def on_mouse(self, window: GlfwWindow, button: int, action: int, mods: int) -> None:
        pressed = action == self.glfw.PRESS
        if pressed and self.app.camera.mode == "fly" and not self.captured:
            self.capture(True)   # a click takes the cursor back; it is not a drag
            return
        self.buttons[button] = pressed
        self.cursor = self.glfw.get_cursor_pos(window)

    def on_cursor(self, window: GlfwWindow, x: float, y: float) -> None:
        dx, dy = x - self.cursor[0], y - self.cursor[1]
        self.cursor = (x, y)
        if self.captured:
            self.app.camera.drag("look", dx, dy)
            return
        # Left before right before middle, as listed in button_names.
        held = [name for b, name in self.button_names.items() if self.buttons.get(b)]
        if held:
            self.app.camera.drag(held[0], dx, dy)

    def on_key(self, window: GlfwWindow, key: int, scancode: int, action: int, mods: int) -> None:
        if action != self.glfw.PRESS:
            return
        if self.app.camera.mode == "fly" and key in self.movement:
            return   # WASD: polled by walk()
        act = self.actions.get(key)
        if act is not None:
            act()

    def walk(self, dt: float) -> None:
        """First person: move while W A S D are held (shift: five times faster)."""
        app = self.app
        if app.camera.mode != "fly":
            return
        glfw, win = self.glfw, app.window

        def down(k: int) -> int:
            return int(glfw.get_key(win, k) == glfw.PRESS)

        f = down(glfw.KEY_W) - down(glfw.KEY_S)
        r = down(glfw.KEY_D) - down(glfw.KEY_A)
        fast = down(glfw.KEY_LEFT_SHIFT)
        app.camera.walk(f, r, dt * (20.0 if fast else 4.0))


def _key_actions(app: WindowActions, inp: Input) -> dict[int, Action]:
    """Key code -> what it does (the list in ``keys.KEYS``)."""
    glfw = app.glfw
    opts, clock = app.options, app.clock

    def say(line: str) -> None:
        print(f"vkengine: {line}", flush=True)

    def escape() -> None:
        if inp.captured:
            inp.capture(False)
            say("cursor released (click to look around again; Esc again quits)")
        else:
            glfw.set_window_should_close(app.window, True)

    def camera_mode() -> None:
        name = app.camera.toggle()
        inp.capture(app.camera.mode == "fly")
        say(f"camera: {name}")

    def reset() -> None:
        app.camera.reset(app.scene.camera)
        inp.capture(False)

    def polygon() -> None:
        modes = polygon_modes(app.ctx.limits)   # line and point need fillModeNonSolid
        say(cycle_polygon(opts, app.renderer.polygon, modes, app.ctx.device_name))

    def toggle(name: str) -> Action:
        return lambda: setattr(opts, name, not getattr(opts, name))

    def speed(k: float) -> Action:
        def change() -> None:
            clock.speed *= k
            say(f"time speed x{clock.speed:g}")
        return change

    def step(frames: int) -> Action:
        return lambda: say(step_clock(clock, frames))

    def overlay() -> None:
        say(f"overlay {'on' if app.text.toggle() else 'off'}")

    def pause() -> None:
        clock.paused = not clock.paused

    return {
        glfw.KEY_ESCAPE: escape,
        glfw.KEY_Q: lambda: glfw.set_window_should_close(app.window, True),
        glfw.KEY_C: camera_mode, glfw.KEY_R: reset, glfw.KEY_F: polygon,
        glfw.KEY_A: toggle("axes"), glfw.KEY_P: toggle("paths"), glfw.KEY_N: toggle("normals"),
        glfw.KEY_SPACE: pause,
        glfw.KEY_EQUAL: speed(2.0), glfw.KEY_KP_ADD: speed(2.0),
        glfw.KEY_MINUS: speed(0.5), glfw.KEY_KP_SUBTRACT: speed(0.5),
        glfw.KEY_LEFT_BRACKET: step(-1), glfw.KEY_RIGHT_BRACKET: step(1),
        glfw.KEY_S: lambda: app.request_screenshot(), glfw.KEY_O: overlay,
        glfw.KEY_H: lambda: print(KEYS, flush=True),
    }


__all__ = ["MAX_CLOCK", "MOVEMENT_KEYS", "Action", "Input", "WindowActions"]
