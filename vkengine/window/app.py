"""The window itself: ``WindowApp`` owns the window's Vulkan objects and runs the frame
loop; ``run_window`` is ``vkengine SCENE.xml`` with a display.

The frame loop owns each frame's steps: it waits for the frame slot, asks the presenter
for an image, records the scene and the overlay, submits the frame itself and then hands
it to the presenter (``present.Presenter``).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..controls import CameraRig, SceneClock
from ..errors import EngineError
from ..frame_rate import check_fps
from ..gpu import driver
from ..gpu.context import Context, create_context
from ..gpu.lifetime import DeletionQueue
from ..gpu.vk import ffi, vk
from ..modes import PresentMode
from ..rendering.frame import FrameData, FrameLoop
from ..rendering.overlay import Overlay
from ..rendering.record import WINDOW_DENSITY
from ..rendering.renderer import RenderOptions, SceneRenderer
from ..scene import Scene, load_scene
from .choose import choose_presenter
from .handles import CData, Glfw, GlfwWindow
from .input import Input
from .present import OPTIONAL_EXTENSIONS, PresentImages
from .reload import ReloadWatcher, scene_files
from .screen import Screen
from .screenshot import Capture, ScreenshotFolder, record_copy
from .targets import Targets
from .title import RSS_FRAMES, LoopStats, OverlayText, TitleBar, overlay_lines

if TYPE_CHECKING:
    from .xdisplay import XDisplayGuard

# Its warnings are logged (vkengine/log.py; screen.py's resize line, a reloaded scene's
# warnings); its own lines (the keys, the frame summary, "reloaded ...") are what the
# window says to the person at it: printed.

# pyGLFW's switch between the X11 and the Wayland build of GLFW in its wheel.
GLFW_BUILD_VAR = "PYGLFW_LIBRARY_VARIANT"


@dataclass
class WindowOptions:
    """How ``vkengine SCENE.xml`` runs its window (the CLI's window options)."""

    size: tuple[int, int] | None = None   # None: the scene's window, fitted to the screen
    present: PresentMode = "fifo"
    device: str | None = None
    frames: int | None = None             # draw this many frames, print timings, exit
    stats: bool = False
    time: float = 0.0                     # the clock's start, in scene seconds
    fps: float = 30.0                     # the frame that [ and ] step by is 1 / fps
    screenshots: Path | str = "."         # where S saves its PNGs
    overlay_seconds: float = 4.0          # the overlay is shown this long at start
    watch: bool = True                    # reload the scene when its files change
    visible: bool = True
    # What a user without a display is told to do instead (``vkengine demo``: --offscreen).
    offscreen_hint: str = "use --output OUT.png to render to a file"


def choose_glfw_build(env: MutableMapping[str, str] = os.environ) -> str:
    """Which of the ``glfw`` wheel's two builds of GLFW to load, set in ``env`` before the
    first ``import glfw``: the Wayland one where only ``WAYLAND_DISPLAY`` is set (the
    package itself takes it only with ``XDG_SESSION_TYPE=wayland``), else the X11 one
    (with ``DISPLAY``, XWayland included). A user's own ``PYGLFW_LIBRARY_VARIANT`` is
    kept."""
    if not env.get(GLFW_BUILD_VAR):
        if env.get("WAYLAND_DISPLAY") and not env.get("DISPLAY"):
            env[GLFW_BUILD_VAR] = "wayland"
        else:
            return "x11" if env.get("XDG_SESSION_TYPE") != "wayland" else "wayland"
    return env[GLFW_BUILD_VAR].lower()


class WindowApp:
    """One window showing one scene; ``run()`` is the frame loop."""

    def __init__(self, scene: Scene, options: RenderOptions,
                 settings: WindowOptions | None = None) -> None:
        build = choose_glfw_build()
        import glfw

        self.glfw: Glfw = glfw
        self.scene = scene
        self.options = options
        self.settings = settings or WindowOptions()
        check_fps(self.settings.fps)   # before anything opens: [ and ] step by 1 / fps
        if build == "wayland":   # libwayland's own line would precede ours
            from .wayland import check_wayland_runtime

            check_wayland_runtime(self.settings.offscreen_hint)
        # GLFW's own warning would precede our one-line message: report through ours.
        glfw.ERROR_REPORTING = "ignore"
        driver.select()   # before GLFW asks the Vulkan loader for its extensions
        if not glfw.init():
            said = glfw_error_text(glfw)
            reason = f"{said}; " if said else ""
            raise EngineError("cannot open a window: GLFW could not connect to the display "
                              f"({reason}is DISPLAY or WAYLAND_DISPLAY right?); "
                              f"{self.settings.offscreen_hint}")
        # close() runs these in reverse: the X guard goes last, after glfw.terminate
        # (XCloseDisplay), where errors of the last requests arrive.
        self.deletions = q = DeletionQueue()
        self.xguard: XDisplayGuard | None = None
        self._said_gone = False
        q.push(self._release_xguard)
        q.push(glfw.terminate)
        with q.guard():
            self.window: GlfwWindow | None = self._open_window()
            self.xguard = self._x_guard()
            self.ctx, self.surface = self._open_device()
            self.screen = self._open_screen()
            self.renderer = self._new_renderer(self.scene)
            q.push(lambda: self.renderer.destroy())   # the one drawing then (reload: another)
            self.overlay = q.adopt(Overlay(self.ctx, self.screen.format, self.screen.layout))
            self.loop = q.adopt(FrameLoop(self.ctx, present=self.screen.presenter.semaphores,
                                          swapchain=self.screen.presenter.swapchain_array))
            q.push(self.screen.destroy_targets)
            q.push(self.ctx.wait_idle)
            q.push(self.screen.presenter.stop)   # first of all: it presents from the above
            # A window manager keeps the window within what the device renders into; where
            # none does (or a client resizes it past that), Screen.recreate shrinks it back.
            g = self.glfw
            g.set_window_size_limits(self.window, g.DONT_CARE, g.DONT_CARE,
                                     *self.ctx.max_target_size)
            self.screen.recreate(self.renderer, self.overlay)
            # The controls: camera, clock, screenshots, overlay, title, the file watcher
            # and the input.
            s = self.settings
            self.camera = CameraRig(scene.camera)
            self.clock = SceneClock(s.time, s.fps)
            self.frames = 0
            self._capture: Capture | None = None   # what the next frame is also read for
            self.shots = ScreenshotFolder(s.screenshots)
            self.text = OverlayText(s.overlay_seconds)
            self.titlebar = TitleBar(g, self.window, scene.name)
            self.watcher = ReloadWatcher(scene_files(scene)) if s.watch else None
            self.input = Input(self)

    # -- set-up, in steps ------------------------------------------------------------------

    def _open_window(self) -> GlfwWindow:
        """The GLFW window, at the scene's size fitted to the screen."""
        glfw, s = self.glfw, self.settings
        glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
        glfw.window_hint(glfw.VISIBLE, glfw.TRUE if s.visible else glfw.FALSE)
        w, h = s.size or _fit_screen(glfw, self.scene.width, self.scene.height)
        window = glfw.create_window(w, h, f"{self.scene.name} - vkengine", None, None)
        if not window:
            raise EngineError("cannot create a window on this display")
        self.deletions.push(self._destroy_window)
        return window

    def _x_guard(self) -> XDisplayGuard | None:
        """On X11, the guard that tells a window destroyed by another client."""
        glfw = self.glfw
        if glfw.get_platform() != glfw.PLATFORM_X11:
            return None
        from .xdisplay import XDisplayGuard

        try:
            return XDisplayGuard(glfw.get_x11_window(self.window))
        except (OSError, AttributeError):   # no loadable libX11: Xlib's defaults
            return None

    def _open_device(self) -> tuple[Context, CData]:
        """The Vulkan context and the window's surface."""
        exts = list(self.glfw.get_required_instance_extensions() or [])
        ctx, surface = create_context(device=self.settings.device, instance_extensions=exts,
                                      surface_factory=self._make_surface,
                                      optional_extensions=OPTIONAL_EXTENSIONS)
        self.deletions.push(ctx.destroy)
        self.deletions.push(self._destroy_surface)
        return ctx, surface

    def _make_surface(self, instance: CData) -> CData:
        out = ffi.new("VkSurfaceKHR*")
        if self.glfw.create_window_surface(instance, self.window, None, out) != 0:
            raise EngineError("cannot create a Vulkan surface for the window")
        return out[0]

    def _open_screen(self) -> Screen:
        """The presenter (the window's present path) and, later, its images."""
        presenter = choose_presenter(self.ctx, self.glfw, self.window, self.surface,
                                     self.settings.present)
        self.deletions.push(presenter.close)
        return Screen(self.ctx, self.glfw, self.window, presenter)

    @property
    def title(self) -> str:
        return self.titlebar.text

    def view_matrix(self) -> np.ndarray:
        return self.camera.view(self.scene.camera)

    def resized(self) -> None:
        self.screen.resized = True

    # -- swapchain and live reload ---------------------------------------------------------

    def reload(self) -> bool:
        """Load the scene file again and draw it from now on, keeping the camera (unless it
        was never moved: then the file's camera), the clock and the toggles. On any error
        the last good scene stays on screen and the error goes to the title, the overlay
        and one line on stderr; False then."""
        t0 = time.perf_counter()
        scene = None
        try:
            scene = load_scene(self.scene.path)
            self.screen.presenter.drain()   # the new renderer uploads through the queue
            self.ctx.wait_idle()
            renderer = self._new_renderer(scene)
        except EngineError as exc:
            if self.watcher is not None:   # a scene that loaded names the files to fix
                self.watcher.watch(scene_files(scene or self.scene))
            self.titlebar.error = str(exc)
            self.titlebar.show()
            print(f"vkengine: reload failed: {exc}", file=sys.stderr, flush=True)
            return False
        self._adopt(scene, renderer)
        print(f"vkengine: reloaded {scene.path} "
              f"({(time.perf_counter() - t0) * 1000:.0f} ms)", flush=True)
        return True

    def _adopt(self, scene: Scene, renderer: SceneRenderer) -> None:
        """Draw ``scene`` with ``renderer`` from the next frame on (a reload that worked)."""
        scene.log_warnings()
        self.screen.detach()   # framebuffers of the old render pass
        self.renderer.destroy()
        self.renderer, self.scene = renderer, scene
        self.screen.attach(renderer, self.overlay)
        self.camera.adopt(scene.camera)
        if self.watcher is not None:
            self.watcher.watch(scene_files(scene))
        self.titlebar.error = None
        self.titlebar.base = f"{scene.name} - vkengine"
        self.titlebar.show()

    def _new_renderer(self, scene: Scene) -> SceneRenderer:
        return SceneRenderer(self.ctx, scene, self.screen.format, self.screen.layout,
                             self.options,
                             hand_over_density=WINDOW_DENSITY)

    # -- frames -----------------------------------------------------------------------------

    def draw_frame(self) -> bool:
        """Acquire, prepare, record, submit, present one frame; False if nothing was drawn."""
        screen = self.screen
        if screen.resized and not screen.recreate(self.renderer, self.overlay):
            return False
        t = screen.current()
        frame = self.loop.current
        self.loop.wait(frame)
        image = screen.presenter.acquire(frame, t.swapchain)
        if image is None:   # out of date
            screen.recreate(self.renderer, self.overlay)
            return False
        capture = self._capture
        self._record(frame, t, image, capture)
        self._submit(frame, t, image)
        if screen.presenter.present(frame, image):
            screen.resized = True
        if capture is not None:
            self._read_capture(frame, t.swapchain, capture)
        self.loop.advance()
        self.frames += 1
        return True

    def _record(self, frame: FrameData, t: Targets, image: int,
                capture: Capture | None) -> None:
        """Record ``frame`` into its command buffer: the scene, the overlay when shown, the
        copy a screenshot reads, and what the presenter adds at the end."""
        cmd = self.loop.start(frame)
        sc = t.swapchain
        proj = self.renderer.camera_matrices(sc.width, sc.height)[1]
        self.renderer.prepare(frame, self.clock.time, self.view_matrix(), proj)
        self.renderer.record(frame, t.framebuffers[image].handle, sc.width, sc.height)
        if self.text.visible():
            lines = overlay_lines(self.titlebar, self.clock, self.camera)
            self.overlay.record(frame, t.overlay_framebuffers[image].handle,
                                sc.width, sc.height,
                                self.text.vertices(lines, sc.width, sc.height))
        if capture is not None:
            capture.buffer = record_copy(self.ctx, cmd, sc, image, self.screen.layout)
        self.screen.presenter.record_end(cmd, sc, image)

    def _submit(self, frame: FrameData, t: Targets, image: int) -> None:
        """Submit ``frame``: the presenter sets up its semaphores, the queue is shared with
        the presenter's under its lock."""
        presenter = self.screen.presenter
        presenter.before_submit(frame, t.render_done[image].array if t.render_done else None)
        with presenter.queue_lock:
            self.loop.submit(frame)

    def _read_capture(self, frame: FrameData, sc: PresentImages, capture: Capture) -> None:
        """Once ``frame`` is rendered, its pixels into ``capture`` (and a PNG for S)."""
        self.loop.wait(frame)
        self._capture = None
        capture.read(sc)
        if capture.save and capture.pixels is not None:
            self.shots.save(capture.pixels, self.scene.name)

    def request_screenshot(self) -> None:
        """The next frame is also written to a PNG (the S key)."""
        self._capture = Capture(save=True)

    def capture(self) -> np.ndarray:
        """Draw one frame and return its swapchain image as (H, W, 4) uint8 RGBA."""
        request = Capture()
        for _ in range(100):
            self._capture = request
            if self.draw_frame() and request.pixels is not None:
                return request.pixels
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
        self.screen.presenter.drain()   # the last frame shown too
        self.loop.wait_all()
        return stats.summary()

    def close(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        self.deletions.flush()

    def _release_xguard(self) -> None:
        if self.xguard is not None:
            self.xguard.release()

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


def glfw_error_text(glfw: Glfw) -> str:
    """GLFW's description of its last error ("X11: Failed to open display :1"), or "" (none,
    or a libglfw older than 3.3, which has no glfwGetError). EngineError escapes whatever
    control characters it holds."""
    try:
        _, text = glfw.get_error()
    except AttributeError:
        return ""
    return text.decode("utf-8", "replace") if text else ""


def _fit_screen(glfw: Glfw, width: int, height: int) -> tuple[int, int]:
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
            _print_summary(app, s)
        if settings.stats:
            for line in app.renderer.stats().lines():
                print(f"  {line}")
    return 0


def _print_summary(app: WindowApp, s: dict) -> None:
    """What ``--frames N`` prints after the run: timings, the present path, memory."""
    sc = app.screen.current().swapchain
    print(f"vkengine: {s['frames']} frames, {s['fps']:.1f} frames/s, mean "
          f"{s['mean_ms']:.2f} ms, p99 {s['p99_ms']:.2f} ms, Python CPU "
          f"{s['cpu_ms']:.3f} ms/frame ({app.ctx.device_name}, "
          f"{sc.width}x{sc.height})\n"
          f"vkengine: presented through {app.screen.presenter.description}")
    rss = s["rss_mb_at"]
    if len(rss) == len(RSS_FRAMES):
        print("vkengine: RSS " + ", ".join(f"frame {k}: {v:.1f} MB"
                                           for k, v in rss.items()))


__all__ = ["WindowApp", "WindowOptions", "run_window"]
