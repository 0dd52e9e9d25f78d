"""The windowed engine: a GLFW window, its swapchain and the interactive controls.

The same ``SceneRenderer`` that draws offscreen draws here, into swapchain images, with
two frames in flight. The swapchain is recreated on resize and survives minimising. The
pieces: ``Targets`` (what is sized to the swapchain), a presenter (``presenting.py``:
through the Vulkan swapchain or X shared memory, overlapping the next frame), ``Input``
(GLFW callbacks to camera, clock and toggles), ``ReloadWatcher`` (live editing: the
scene's files polled, the scene reloaded when they change), ``TitleBar`` (frames/s and
errors in the title), ``OverlayText`` (when the overlay is shown, its vertices),
``ScreenshotFolder`` (where S saves), ``XDisplayGuard`` (a window or display taken away
from outside ends the program with one line), ``LoopStats`` (``--frames`` timings), and
``WindowApp``, which owns the Vulkan objects and runs the frame loop.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from .api import file_signature
from .controls import CAMERA_MODES, KEYS, OVERLAY_KEYS, CameraRig, SceneClock
from .errors import EngineError
from .gpu import driver
from .gpu.context import Context, create_context
from .gpu.framebuffer import Framebuffer
from .gpu.image import DEPTH, barrier, copy_to_buffer, create_image
from .gpu.lifetime import DeletionQueue
from .gpu.memory import create_buffer
from .gpu.swapchain import Swapchain
from .gpu.sync import Semaphore
from .gpu.vk import ffi, vk
from .presenting import OPTIONAL_EXTENSIONS, choose_presenter
from .rendering import overlay as text
from .rendering.frame import FrameLoop
from .rendering.overlay import Overlay
from .rendering.record import WINDOW_DENSITY
from .rendering.renderer import DEPTH_FORMAT, POLYGON_MODES, RenderOptions, SceneRenderer
from .scene import Scene, load_scene

# run() records the resident memory after these frames (a leak check for --frames).
RSS_FRAMES = (100, 600)
# In first-person mode these keys move the camera, so their toggles (A axes, S screenshot)
# are not taken from them there.
MOVEMENT_KEYS = ("KEY_W", "KEY_A", "KEY_S", "KEY_D")
# The core protocol's error codes, for the one line an unexpected X error gets.
X_ERRORS = dict(enumerate(("Success", "BadRequest", "BadValue", "BadWindow", "BadPixmap",
                           "BadAtom", "BadCursor", "BadFont", "BadMatch", "BadDrawable",
                           "BadAccess", "BadAlloc", "BadColor", "BadGC", "BadIDChoice",
                           "BadName", "BadLength", "BadImplementation")))
# Live editing: the scene's files are looked at this often; a change is reloaded once the
# files have stayed the same for one more look (an editor may write a file in pieces).
WATCH_INTERVAL = 0.25
# The [ and ] keys step the clock only within this many scene seconds of 0 (about 30,000
# years): beyond, 1/fps steps are lost in the float's precision.
MAX_CLOCK = 1e12


@dataclass
class WindowOptions:
    """How ``vkengine SCENE.xml`` runs its window (the CLI's window options)."""

    size: tuple[int, int] | None = None   # None: the scene's window, fitted to the screen
    present: str = "fifo"
    device: str | None = None
    frames: int | None = None             # draw this many frames, print timings, exit
    stats: bool = False
    time: float = 0.0                     # the clock's start, in scene seconds
    fps: float = 30.0                     # the frame that [ and ] step by is 1 / fps
    screenshots: Path | str = "."         # where S saves its PNGs
    overlay_seconds: float = 4.0          # the overlay is shown this long at start
    watch: bool = True                    # reload the scene when its files change
    visible: bool = True


def resident_mb() -> float:
    """This process's resident memory in MB (Linux /proc; 0.0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def scene_files(scene: Scene) -> list[Path]:
    """Every file the scene is made of: its XML, its models and its textures."""
    textures = [m.texture for m in scene.materials if m.texture is not None]
    return [Path(scene.path), *scene.model_files, *textures]


class ReloadWatcher:
    """Polls the (mtime, size) of files; ``poll`` says when to reload.

    ``poll(now)`` is True when the files differ from what was last loaded and have not
    changed since the previous look, ``WATCH_INTERVAL`` earlier: a reload 0.25 to 0.5 s
    after the last write, never half-way through one. Polling (a few ``stat`` calls, four
    times a second) needs no inotify and works for files on any file system.
    """

    def __init__(self, paths: list[Path], interval: float = WATCH_INTERVAL) -> None:
        self.interval = interval
        self.paths: list[Path] = []
        self._loaded: tuple = ()
        self._seen: tuple = ()
        self._next = 0.0
        self.watch(paths)

    def watch(self, paths: list[Path]) -> None:
        """Watch ``paths`` from now on; files already watched keep the state last loaded."""
        known = dict(zip(self.paths, self._loaded, strict=True))
        self.paths = list(dict.fromkeys(Path(p) for p in paths))
        self._loaded = tuple(known[p] if p in known else file_signature(p) for p in self.paths)
        self._seen = self._loaded

    def poll(self, now: float) -> bool:
        if now < self._next:
            return False
        self._next = now + self.interval
        # (mtime, size); None for a file missing (an editor replacing it) or unreadable.
        stamps = tuple(file_signature(p) for p in self.paths)
        settled = stamps == self._seen
        self._seen = stamps
        if stamps == self._loaded or not settled:
            return False
        self._loaded = stamps   # this state is the one about to be loaded
        return True


class TitleBar:
    """The window title: scene name, frames/s and ms (twice a second), and the last
    reload error until a reload succeeds."""

    def __init__(self, glfw: object, window: object, name: str) -> None:
        self.glfw, self.window = glfw, window
        self.base = f"{name} - vkengine"
        self.error: str | None = None
        self.fps = 0.0
        self._since, self._frames, self._rate = time.perf_counter(), 0, ""

    @property
    def text(self) -> str:
        title = self.base + self._rate
        return f"{title} - ERROR: {self.error}" if self.error else title

    def start(self, now: float) -> None:
        """Count frames from ``now`` (a frame loop starts: time before it is not frames)."""
        self._since, self._frames = now, 0

    def frame(self, now: float) -> None:
        self._frames += 1
        if now - self._since >= 0.5:
            self.fps = self._frames / (now - self._since)
            self._rate = f" - {self.fps:.0f} frames/s, {1000.0 / max(self.fps, 1e-9):.2f} ms"
            self._since, self._frames = now, 0
            self.show()

    def show(self) -> None:
        self.glfw.set_window_title(self.window, self.text)


class XDisplayGuard:
    """One line instead of an Xlib dump when the window or the display goes away.

    GLFW's X11 backend leaves Xlib's default handlers in place: an X error about a window
    another client destroyed (``xdotool windowclose``) prints a five-line "X Error of
    failed request" and exits, and a lost connection (the X server killed, the client
    disconnected by ``xdotool windowkill`` / ``xkill``) prints "XIO: fatal IO error" and
    calls exit(). Installed through ctypes on libX11 (the library GLFW itself uses):

    * errors about one of our windows mark it ``gone`` and are otherwise ignored; the
      frame loop then ends like a closed window (one line, exit 0, everything freed);
      other X errors go to the handler that was there before if the program set one;
      where that is Xlib's default (which prints five lines and exits) they are one
      line naming the error and the request, and exit status 1 (Mesa's swapchain on a
      16-bit display, for one, fails so now and then; shared memory presents there);
    * a lost connection prints one line and ends the process at once with exit status 1.
      Xlib gives no way back from this handler (if it returns, Xlib exits), and no Vulkan
      or X call can be made any more, so ``os._exit`` is the one clean way out; 1 is the
      engine's "it failed" status, because the run did not end as the user asked (a
      script running ``--frames N`` must see that it was cut short).
    """

    gone: ClassVar[set[int]] = set()
    _windows: ClassVar[set[int]] = set()
    # (libX11, the previous handlers, our two callbacks: ctypes must keep them alive)
    _installed: ClassVar[tuple | None] = None

    _ERROR = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
    _IO_ERROR = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p)

    class _Event(ctypes.Structure):   # XErrorEvent
        _fields_ = [("type", ctypes.c_int), ("display", ctypes.c_void_p),
                    ("resourceid", ctypes.c_ulong), ("serial", ctypes.c_ulong),
                    ("error_code", ctypes.c_ubyte), ("request_code", ctypes.c_ubyte),
                    ("minor_code", ctypes.c_ubyte)]

    def __init__(self, window_id: int) -> None:
        self.window_id = int(window_id)
        cls = type(self)
        if cls._installed is None:
            cls._install()
        cls._windows.add(self.window_id)
        cls.gone.discard(self.window_id)

    @property
    def window_gone(self) -> bool:
        return self.window_id in self.gone

    def probe(self, display: object) -> bool:
        """Ask the X server (one round trip) whether the window still exists; marks it
        gone if not. For after a Vulkan surface error, which comes before any X error."""
        x11 = type(self)._installed[0]
        attributes = ctypes.create_string_buffer(512)   # XWindowAttributes is 136 bytes
        x11.XGetWindowAttributes(display, self.window_id, attributes)
        return not self.window_gone

    @classmethod
    def _install(cls) -> None:
        name = ctypes.util.find_library("X11") or "libX11.so.6"
        x11 = ctypes.CDLL(name)
        x11.XSetErrorHandler.restype = ctypes.c_void_p
        x11.XSetErrorHandler.argtypes = [ctypes.c_void_p]
        x11.XSetIOErrorHandler.restype = ctypes.c_void_p
        x11.XSetIOErrorHandler.argtypes = [ctypes.c_void_p]
        x11.XGetWindowAttributes.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_void_p]
        previous: list = []

        def on_error(display: int, event: int) -> int:
            e = ctypes.cast(event, ctypes.POINTER(cls._Event)).contents
            if e.resourceid in cls._windows:
                cls.gone.add(int(e.resourceid))
                return 0
            if previous[0] and previous[0] != previous[1]:
                return cls._ERROR(previous[0])(display, event)
            where = os.environ.get("DISPLAY", "")
            name = X_ERRORS.get(e.error_code, "an extension's")
            print(f"vkengine: the X display {where} refused a request (X error "
                  f"{e.error_code} {name}, request {e.request_code}.{e.minor_code}); exiting",
                  file=sys.stderr, flush=True)
            os._exit(1)

        def on_io_error(display: int) -> int:
            where = os.environ.get("DISPLAY", "")
            print(f"vkengine: lost the connection to the X display {where}; exiting",
                  file=sys.stderr, flush=True)
            os._exit(1)

        error_cb, io_cb = cls._ERROR(on_error), cls._IO_ERROR(on_io_error)
        previous.append(x11.XSetErrorHandler(ctypes.cast(error_cb, ctypes.c_void_p)))
        # Xlib's default handler: what setting None installs (its address is not exported).
        x11.XSetErrorHandler(None)
        previous.append(x11.XSetErrorHandler(ctypes.cast(error_cb, ctypes.c_void_p)))
        old_io = x11.XSetIOErrorHandler(ctypes.cast(io_cb, ctypes.c_void_p))
        cls._installed = (x11, previous[0], old_io, error_cb, io_cb)

    def release(self) -> None:
        """Stop guarding this window (after it was destroyed)."""
        type(self)._windows.discard(self.window_id)


class Input:
    """GLFW callbacks: mouse and keys move the camera, the clock and the toggles.

    First person captures the cursor (GLFW_CURSOR_DISABLED): the mouse looks around
    without a button, as in every first-person viewer; Esc gives the cursor back (a
    click in the window takes it again), and Esc with a free cursor quits.
    """

    def __init__(self, app: WindowApp) -> None:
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

    def on_mouse(self, window: object, button: int, action: int, mods: int) -> None:
        pressed = action == self.glfw.PRESS
        if pressed and self.app.camera.mode == "fly" and not self.captured:
            self.capture(True)   # a click takes the cursor back; it is not a drag
            return
        self.buttons[button] = pressed
        self.cursor = self.glfw.get_cursor_pos(window)

    def on_cursor(self, window: object, x: float, y: float) -> None:
        dx, dy = x - self.cursor[0], y - self.cursor[1]
        self.cursor = (x, y)
        if self.captured:
            self.app.camera.drag("look", dx, dy)
            return
        # Left before right before middle, as listed in button_names.
        held = [name for b, name in self.button_names.items() if self.buttons.get(b)]
        if held:
            self.app.camera.drag(held[0], dx, dy)

    def on_key(self, window: object, key: int, scancode: int, action: int, mods: int) -> None:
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


def _key_actions(app: WindowApp, inp: Input) -> dict[int, object]:
    """Key code -> what it does (the list in ``controls.KEYS``)."""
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
        i = POLYGON_MODES.index(app.renderer.polygon)
        opts.polygon = POLYGON_MODES[(i + 1) % len(POLYGON_MODES)]
        say(f"polygon mode: {opts.polygon}")

    def toggle(name: str) -> object:
        return lambda: setattr(opts, name, not getattr(opts, name))

    def speed(k: float) -> object:
        def change() -> None:
            clock.speed *= k
            say(f"time speed x{clock.speed:g}")
        return change

    def step(frames: int) -> object:
        def go() -> None:
            before = clock.time
            t = clock.step(frames)
            # Near the largest floats a step is no time at all, or infinite (then no frame
            # could be drawn): the clock stays where it was.
            if not math.isfinite(t) or t == before or abs(t) > MAX_CLOCK:
                clock.time = before
                say(f"time {before:.4g} s (paused): no frame step of 1/{clock.fps:g} s "
                    "from here")
                return
            say(f"time {t:.4f} s (paused)")
        return go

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


class LoopStats:
    """Frame times of one ``run()``, and the resident memory at ``RSS_FRAMES``."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.rss: dict[int, float] = {}
        self.cpu0, self.wall0 = time.thread_time(), time.perf_counter()

    def add(self, seconds: float) -> int:
        self.times.append(seconds)
        if len(self.times) in RSS_FRAMES:
            self.rss[len(self.times)] = resident_mb()
        return len(self.times)

    def summary(self) -> dict:
        wall = time.perf_counter() - self.wall0
        n = len(self.times)
        ms = np.array(self.times or [0.0]) * 1000.0
        return {"frames": n, "fps": n / wall if wall else 0.0,
                "mean_ms": float(ms.mean()), "p99_ms": float(np.percentile(ms, 99)),
                "cpu_ms": (time.thread_time() - self.cpu0) * 1000.0 / max(n, 1),
                "rss_mb_at": self.rss}


class Targets:
    """Swapchain plus the depth / multisample images and framebuffers sized to it."""

    def __init__(self, ctx: Context, renderer: SceneRenderer, overlay: Overlay,
                 swapchain: Swapchain, semaphores: bool = True) -> None:
        self.ctx, self.renderer, self.swapchain = ctx, renderer, swapchain
        self.deletions = q = DeletionQueue()   # the swapchain is not in it (see destroy)
        w, h = swapchain.width, swapchain.height
        s = renderer.samples
        with q.guard():
            depth = q.adopt(create_image(
                ctx, w, h, DEPTH_FORMAT, vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                aspect=DEPTH, samples=s))
            msaa = None
            if s > 1:
                msaa = q.adopt(create_image(ctx, w, h, swapchain.format,
                                            vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
                                            | vk.VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                                            samples=s))
            self.framebuffers: list[Framebuffer] = []
            for view in swapchain.views:
                views = [msaa.view, depth.view, view] if msaa else [view, depth.view]
                fb = q.adopt(Framebuffer.create(ctx, renderer.render_pass, views, w, h))
                q.push(lambda fb=fb: renderer.forget_framebuffer(fb.handle))
                self.framebuffers.append(fb)
            self.overlay_framebuffers = [q.adopt(overlay.framebuffer(v, w, h))
                                         for v in swapchain.views]
            # Per swapchain image (not per frame): signalled when its frame is drawn.
            self.render_done = [q.adopt(Semaphore.create(ctx)) for _ in swapchain.images
                                ] if semaphores else []

    def destroy(self, keep_swapchain: bool = False) -> None:
        """Destroy what is sized to the swapchain, and it too unless ``keep_swapchain``
        (a resize hands it to its successor first)."""
        self.deletions.flush()
        if not keep_swapchain:
            self.swapchain.destroy()


class OverlayText:
    """Whether the overlay is shown, and its vertices for the current text.

    Shown for ``seconds`` from the start, then hidden, until O decides (``toggle``).
    """

    def __init__(self, seconds: float) -> None:
        self.shown: bool | None = None   # None: by the start-up timer
        self.until = time.monotonic() + seconds
        self._cache: tuple = (None, None)

    def visible(self) -> bool:
        if self.shown is None:
            return time.monotonic() < self.until
        return self.shown

    def toggle(self) -> bool:
        self.shown = not self.visible()
        return self.shown

    def vertices(self, lines: list[tuple[str, tuple]], width: int, height: int) -> np.ndarray:
        """``layout_text`` of ``lines``, laid out again only when the text or size changed."""
        key = (tuple(lines), width, height)
        if key != self._cache[0]:
            self._cache = (key, text.layout_text(lines, width, height))
        return self._cache[1]


def overlay_lines(app: WindowApp) -> list[tuple[str, tuple]]:
    """The overlay's text, (line, rgba) pairs: rate, clock, camera, error, short key list."""
    fps = app.titlebar.fps   # measured over half a second: none in the first one
    rate = f"{fps:.0f} frames/s  {1000.0 / fps:.2f} ms" if fps else "measuring frames/s"
    lines = [(rate, text.TEXT), (app.clock.status(), text.TEXT),
             (f"camera {CAMERA_MODES[app.camera.mode]}", text.TEXT)]
    if app.titlebar.error:
        lines.append((f"reload failed: {app.titlebar.error}", text.ERROR))
    lines.append(("", text.TEXT))
    lines += [(line, text.TEXT) for line in OVERLAY_KEYS.splitlines()]
    return lines


class ScreenshotFolder:
    """Where S saves: ``screenshot_<scene>_<NNN>.png``, NNN the first number not taken
    there (screenshots of earlier runs are kept); ``saved`` lists this run's."""

    def __init__(self, folder: Path | str) -> None:
        self.folder = Path(folder).expanduser().resolve()
        self.saved: list[Path] = []

    def save(self, px: np.ndarray, scene_name: str) -> Path | None:
        """Write (H, W, 4) uint8 ``px``; prints the path (or the one-line error)."""
        from .api import write_png

        stem = Path(scene_name).stem
        n = len(self.saved) + 1
        while (path := self.folder / f"screenshot_{stem}_{n:03d}.png").exists():
            n += 1
        try:
            if self.folder.exists() and not self.folder.is_dir():
                raise EngineError(f"{self.folder} is not a folder (--screenshots DIR)")
            # Made if missing, its parent never (checked before the window opened):
            # the rule for output folders, see vkengine.cli.
            self.folder.mkdir(exist_ok=True)
            write_png(path, px)
        except OSError as exc:   # the folder cannot be made
            why = f"{exc.filename or self.folder}: {exc.strerror or exc}"
            print(f"vkengine: cannot save the screenshot: {why}", file=sys.stderr, flush=True)
            return None
        except EngineError as exc:
            print(f"vkengine: cannot save the screenshot: {exc}", file=sys.stderr, flush=True)
            return None
        self.saved.append(path)
        print(f"vkengine: screenshot saved to {path}", flush=True)
        return path


def record_copy(ctx: Context, cmd: object, sc: Swapchain, image: int, layout: int) -> object:
    """Record a copy of swapchain image ``image`` (in ``layout``, left so) into a new
    host buffer; returns the buffer (read it with ``read_copy`` once the frame is done)."""
    buf = create_buffer(ctx, sc.width * sc.height * 4, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
    img = sc.images[image]
    T = vk.VK_PIPELINE_STAGE_TRANSFER_BIT
    barrier(cmd, img, layout, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, vk.VK_ACCESS_TRANSFER_READ_BIT,
            vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, T)
    copy_to_buffer(cmd, img, buf.handle, sc.width, sc.height)
    barrier(cmd, img, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, layout,
            vk.VK_ACCESS_TRANSFER_READ_BIT, 0, T, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)
    return buf


def read_copy(buf: object, sc: Swapchain) -> np.ndarray:
    """(H, W, 4) uint8 RGBA, opaque, from a ``record_copy`` buffer (then destroyed)."""
    if sc.format == vk.VK_FORMAT_R5G6B5_UNORM_PACK16:   # a 16-bit X display's pixels
        words = buf.view(np.uint16)[:sc.height * sc.width].reshape(sc.height, sc.width)
        px = np.empty((sc.height, sc.width, 4), np.uint8)
        for i, (shift, top) in enumerate(((11, 31), (5, 63), (0, 31))):
            px[..., i] = ((words >> shift & top).astype(np.uint32) * 255 + top // 2) // top
    else:
        px = buf.view(np.uint8).reshape(sc.height, sc.width, 4).copy()
        if sc.format == vk.VK_FORMAT_B8G8R8A8_UNORM:
            px = px[..., [2, 1, 0, 3]]
    buf.destroy()
    px[..., 3] = 255
    return px


class WindowApp:
    """One window showing one scene; ``run()`` is the frame loop."""

    def __init__(self, scene: Scene, options: RenderOptions,
                 settings: WindowOptions | None = None) -> None:
        import glfw

        from .api import check_fps

        self.glfw = glfw
        self.scene = scene
        self.options = options
        self.settings = settings or WindowOptions()
        check_fps(self.settings.fps)   # before anything opens: [ and ] step by 1 / fps
        # GLFW's own warning would precede our one-line message: report through ours.
        glfw.ERROR_REPORTING = "ignore"
        driver.select()   # before GLFW asks the Vulkan loader for its extensions
        if not glfw.init():
            raise EngineError("cannot open a window: GLFW could not connect to the display "
                              "(is DISPLAY right?); use --output OUT.png to render to a file")
        self.window = None
        self.xguard: XDisplayGuard | None = None
        self._said_gone = False
        # close() runs these in reverse: the X guard goes last, after glfw.terminate
        # (XCloseDisplay), where errors of the last requests arrive.
        self.deletions = q = DeletionQueue()
        q.push(lambda: self.xguard is not None and self.xguard.release())
        q.push(glfw.terminate)
        with q.guard():
            glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
            glfw.window_hint(glfw.VISIBLE, glfw.TRUE if self.settings.visible else glfw.FALSE)
            w, h = self.settings.size or _fit_screen(glfw, scene.width, scene.height)
            self.window = glfw.create_window(w, h, f"{scene.name} - vkengine", None, None)
            if not self.window:
                raise EngineError("cannot create a window on this display")
            q.push(self._destroy_window)
            if glfw.get_platform() == glfw.PLATFORM_X11:
                try:
                    self.xguard = XDisplayGuard(glfw.get_x11_window(self.window))
                except (OSError, AttributeError):   # no loadable libX11: Xlib's defaults
                    self.xguard = None
            exts = list(glfw.get_required_instance_extensions() or [])
            self.ctx, self.surface = create_context(device=self.settings.device,
                                                    instance_extensions=exts,
                                                    surface_factory=self._make_surface,
                                                    optional_extensions=OPTIONAL_EXTENSIONS)
            q.push(self.ctx.destroy)
            q.push(self._destroy_surface)
            self._setup()

    def _make_surface(self, instance: object) -> object:
        out = ffi.new("VkSurfaceKHR*")
        if self.glfw.create_window_surface(instance, self.window, None, out) != 0:
            raise EngineError("cannot create a Vulkan surface for the window")
        return out[0]

    def _setup(self) -> None:
        ctx, s, q = self.ctx, self.settings, self.deletions
        # The present thread waits for frames of the loop made just below.
        self.presenter = choose_presenter(ctx, self.glfw, self.window, self.surface,
                                          s.present, lambda frame: self.loop.wait(frame))
        q.push(self.presenter.close)
        self.format = self.presenter.format
        self.renderer = self._new_renderer(self.scene)
        q.push(lambda: self.renderer.destroy())   # the one drawing then (reload replaces it)
        self.overlay = q.adopt(Overlay(ctx, self.format, self.layout))
        self.loop = q.adopt(FrameLoop(ctx, present=self.presenter.semaphores,
                                      swapchain=self.presenter.swapchain_array))
        self.targets: Targets | None = None
        q.push(lambda: self.targets is not None and self.targets.destroy())
        q.push(ctx.wait_idle)
        q.push(self.presenter.stop)   # first of all: it presents from the objects above
        # A window manager keeps the window within what the device renders into; where
        # none does (or a client resizes it past that), _recreate shrinks it back.
        self.glfw.set_window_size_limits(self.window, self.glfw.DONT_CARE,
                                         self.glfw.DONT_CARE, *ctx.max_target_size)
        self._said_clamped = False
        self._resized = not self._recreate()
        self.camera = CameraRig(self.scene.camera)
        self.clock = SceneClock(s.time, s.fps)
        self.frames = 0
        self._capture: dict | None = None
        self.shots = ScreenshotFolder(s.screenshots)
        self.text = OverlayText(s.overlay_seconds)
        self.titlebar = TitleBar(self.glfw, self.window, self.scene.name)
        self.watcher = ReloadWatcher(scene_files(self.scene)) if s.watch else None
        self.input = Input(self)

    @property
    def layout(self) -> int:
        """The layout render passes leave the window's images in."""
        return self.presenter.final_layout

    @property
    def title(self) -> str:
        return self.titlebar.text

    def view_matrix(self) -> np.ndarray:
        return self.camera.view(self.scene.camera)

    def resized(self) -> None:
        self._resized = True

    # -- swapchain and live reload ---------------------------------------------------------

    def _recreate(self) -> bool:
        """(Re)build the swapchain at the framebuffer's size; False while minimised."""
        w, h = self.glfw.get_framebuffer_size(self.window)
        if w == 0 or h == 0:
            return False
        limit = self.ctx.max_target_size
        if w > limit[0] or h > limit[1]:
            self._clamp_window(w, h, limit)
            self._resized = True   # drawn again once the window has the smaller size
            return False
        self.presenter.drain()
        self.ctx.wait_idle()
        old = self.targets
        if old is not None:
            old.destroy(keep_swapchain=True)
        sc = self.presenter.swapchain(w, h, old.swapchain if old else None)
        self.targets = self._targets(self.renderer, sc)
        self._resized = False
        return True

    def _clamp_window(self, width: int, height: int, limit: tuple[int, int]) -> None:
        """Shrink a window resized past the device's largest image (16384 on lavapipe)
        back to it; said once per window."""
        size = (min(width, limit[0]), min(height, limit[1]))
        if not self._said_clamped:
            self._said_clamped = True
            print(f"vkengine: warning: the window was resized to {width}x{height}; "
                  f"{self.ctx.device_name} renders at most {limit[0]}x{limit[1]}, so it is "
                  f"kept at {size[0]}x{size[1]}", file=sys.stderr, flush=True)
        self.glfw.set_window_size(self.window, *size)

    def reload(self) -> bool:
        """Load the scene file again and draw it from now on, keeping the camera (unless it
        was never moved: then the file's camera), the clock and the toggles. On any error
        the last good scene stays on screen and the error goes to the title, the overlay
        and one line on stderr; False then."""
        t0 = time.perf_counter()
        scene = None
        try:
            scene = load_scene(self.scene.path)
            self.presenter.drain()   # the new renderer uploads through the queue
            self.ctx.wait_idle()
            renderer = self._new_renderer(scene)
        except EngineError as exc:
            if self.watcher is not None:   # a scene that loaded names the files to fix
                self.watcher.watch(scene_files(scene or self.scene))
            self.titlebar.error = str(exc)
            self.titlebar.show()
            print(f"vkengine: reload failed: {exc}", file=sys.stderr, flush=True)
            return False
        for w in scene.warnings:
            print(f"vkengine: warning: {w}", file=sys.stderr)
        sc = self.targets.swapchain
        self.targets.destroy(keep_swapchain=True)   # framebuffers of the old render pass
        self.renderer.destroy()
        self.renderer, self.scene = renderer, scene
        self.targets = self._targets(renderer, sc)
        self.camera.adopt(scene.camera)
        if self.watcher is not None:
            self.watcher.watch(scene_files(scene))
        self.titlebar.error = None
        self.titlebar.base = f"{scene.name} - vkengine"
        self.titlebar.show()
        print(f"vkengine: reloaded {scene.path} "
              f"({(time.perf_counter() - t0) * 1000:.0f} ms)", flush=True)
        return True

    def _new_renderer(self, scene: Scene) -> SceneRenderer:
        return SceneRenderer(self.ctx, scene, self.format, self.layout, self.options,
                             hand_over_density=WINDOW_DENSITY)

    def _targets(self, renderer: SceneRenderer, sc: Swapchain) -> Targets:
        return Targets(self.ctx, renderer, self.overlay, sc, self.presenter.semaphores)

    # -- frames -----------------------------------------------------------------------------

    def draw_frame(self) -> bool:
        """Acquire, prepare, record, submit, present one frame; False if nothing was drawn."""
        if self._resized and not self._recreate():
            return False
        t = self.targets
        frame = self.loop.current
        self.loop.wait(frame)
        image = self.presenter.acquire(frame, t.swapchain)
        if image is None:   # out of date
            self._recreate()
            return False
        cmd = self.loop.start(frame)
        sc = t.swapchain
        proj = self.renderer.camera_matrices(sc.width, sc.height)[1]
        self.renderer.prepare(frame, self.clock.time, self.view_matrix(), proj)
        self.renderer.record(frame, t.framebuffers[image].handle, sc.width, sc.height)
        if self.text.visible():
            self.overlay.record(frame, t.overlay_framebuffers[image].handle,
                                sc.width, sc.height,
                                self.text.vertices(overlay_lines(self), sc.width, sc.height))
        capture = self._capture
        if capture is not None:
            capture["buffer"] = record_copy(self.ctx, cmd, sc, image, self.layout)
        self.presenter.record_end(cmd, sc, image)
        self.presenter.submit(self.loop, frame, t.render_done[image].array
                              if t.render_done else None)
        if self.presenter.present(frame, image):
            self._resized = True
        if capture is not None:
            self.loop.wait(frame)
            self._capture = None
            capture["pixels"] = read_copy(capture.pop("buffer"), sc)
            if capture.get("save"):
                self.shots.save(capture["pixels"], self.scene.name)
        self.loop.advance()
        self.frames += 1
        return True

    def request_screenshot(self) -> None:
        """The next frame is also written to a PNG (the S key)."""
        self._capture = {"save": True}

    def capture(self) -> np.ndarray:
        """Draw one frame and return its swapchain image as (H, W, 4) uint8 RGBA."""
        request: dict = {}
        for _ in range(100):
            self._capture = request
            if self.draw_frame():
                return request["pixels"]
            self.glfw.wait_events_timeout(0.01)   # minimised or out of date: try again
        self._capture = None
        raise EngineError("cannot capture the window: nothing could be drawn (minimised?)")

    def closed_from_outside(self, probe: bool = False) -> bool:
        """True (once said on stdout) when another X client destroyed the window;
        ``probe``: ask the X server rather than wait for an X error to say so."""
        if self.xguard is None:
            return False
        if probe:
            self.xguard.probe(self.glfw.get_x11_display())
        gone = self.xguard.window_gone
        if gone and not self._said_gone:
            self._said_gone = True
            print("vkengine: the window was closed from outside", flush=True)
        return gone

    def run(self, frames: int | None = None) -> dict:
        """The frame loop until the window closes or ``frames`` frames were drawn."""
        glfw = self.glfw
        stats = LoopStats()
        last = stats.wall0
        self.titlebar.start(last)
        while not glfw.window_should_close(self.window) and not self.closed_from_outside():
            glfw.poll_events()
            now = time.perf_counter()
            self.clock.advance(now - last)
            self.input.walk(now - last)
            last = now
            if self.watcher is not None and self.watcher.poll(now):
                self.reload()
            try:
                drawn = self.draw_frame()
            except Exception:
                # A window destroyed by another client shows first as a lost surface (an
                # EngineError, or the binding's exception from a swapchain rebuild).
                if self.closed_from_outside(probe=True):
                    break
                raise
            if not drawn:
                glfw.wait_events_timeout(0.05)   # minimised: sleep instead of spinning
                continue
            self.titlebar.frame(now)
            if stats.add(time.perf_counter() - now) == frames:
                break
        self.presenter.drain()   # the last frame shown too
        self.loop.wait_all()
        return stats.summary()

    def close(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        self.deletions.flush()

    def _destroy_window(self) -> None:
        self.glfw.destroy_window(self.window)
        self.window = None

    def _destroy_surface(self) -> None:
        ctx = self.ctx
        vk.vkGetInstanceProcAddr(ctx.instance, "vkDestroySurfaceKHR")(ctx.instance,
                                                                       self.surface, None)
        self.surface = None

    def __enter__(self) -> WindowApp:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _fit_screen(glfw: object, width: int, height: int) -> tuple[int, int]:
    """The scene's window size, scaled down to fit 90 % of the primary screen."""
    monitor = glfw.get_primary_monitor()
    mode = glfw.get_video_mode(monitor) if monitor else None
    if not mode:
        return width, height
    k = min(1.0, 0.9 * mode.size.width / width, 0.9 * mode.size.height / height)
    return max(int(width * k), 1), max(int(height * k), 1)


def run_window(scene: Scene, options: RenderOptions, settings: WindowOptions) -> int:
    """``vkengine SCENE.xml`` with a display: the interactive window."""
    with WindowApp(scene, options, settings) as app:
        if settings.frames is None:
            # The key list itself only when H is pressed (and in --help).
            print(f"vkengine: {scene.name} on {app.ctx.device_name}; H lists the keys; "
                  f"screenshots go to {app.shots.folder}; editing {Path(scene.path).name} "
                  "or its files reloads it", flush=True)
        s = app.run(settings.frames)
        if settings.frames is not None:
            print(f"vkengine: {s['frames']} frames, {s['fps']:.1f} frames/s, mean "
                  f"{s['mean_ms']:.2f} ms, p99 {s['p99_ms']:.2f} ms, Python CPU "
                  f"{s['cpu_ms']:.3f} ms/frame ({app.ctx.device_name}, "
                  f"{app.targets.swapchain.width}x{app.targets.swapchain.height})\n"
                  f"vkengine: presented through {app.presenter.description}")
            rss = s["rss_mb_at"]
            if len(rss) == len(RSS_FRAMES):
                print("vkengine: RSS " + ", ".join(f"frame {k}: {v:.1f} MB"
                                                   for k, v in rss.items()))
        if settings.stats:
            for line in app.renderer.stats().lines():
                print(f"  {line}")
    return 0
