"""The windowed engine: a GLFW window, its swapchain and the interactive controls.

The same ``SceneRenderer`` that draws offscreen draws here, into swapchain images, with
two frames in flight. The swapchain is recreated on resize and survives minimising.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from .controls import FlyCamera, OrbitCamera
from .errors import EngineError
from .gpu.context import Context, create_context
from .gpu.image import DEPTH, Image, barrier, copy_to_buffer, create_image
from .gpu.memory import create_buffer
from .gpu.swapchain import Swapchain, SwapchainFns, create_swapchain, surface_format
from .gpu.vk import ffi, vk
from .rendering.offscreen import FrameLoop
from .rendering.renderer import DEPTH_FORMAT, POLYGON_MODES, RenderOptions, SceneRenderer
from .scene import Scene

SLOTS = 2
PRESENT_LAYOUT = vk.VK_IMAGE_LAYOUT_PRESENT_SRC_KHR
# run() records the resident memory after these frames (a leak check for --frames).
RSS_FRAMES = (100, 600)
# In first-person mode these keys move the camera, so their toggles (A axes, S screenshot)
# are not taken from them there.
MOVEMENT_KEYS = ("KEY_W", "KEY_A", "KEY_S", "KEY_D")


def resident_mb() -> float:
    """This process's resident memory in MB (Linux /proc; 0.0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


class Targets:
    """Swapchain plus the depth / multisample images and framebuffers sized to it."""

    def __init__(self, ctx: Context, renderer: SceneRenderer, swapchain: Swapchain) -> None:
        self.ctx, self.renderer, self.swapchain = ctx, renderer, swapchain
        w, h = swapchain.width, swapchain.height
        s = renderer.samples
        self.images: list[Image] = [create_image(
            ctx, w, h, DEPTH_FORMAT, vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
            aspect=DEPTH, samples=s)]
        depth = self.images[0]
        msaa = None
        if s > 1:
            msaa = create_image(ctx, w, h, swapchain.format,
                                vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
                                | vk.VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT, samples=s)
            self.images.append(msaa)
        self.framebuffers = []
        for view in swapchain.views:
            views = [msaa.view, depth.view, view] if msaa else [view, depth.view]
            self.framebuffers.append(vk.vkCreateFramebuffer(ctx.device, vk.VkFramebufferCreateInfo(
                renderPass=renderer.render_pass, attachmentCount=len(views), pAttachments=views,
                width=w, height=h, layers=1), None))
        self.render_done = [vk.vkCreateSemaphore(ctx.device, vk.VkSemaphoreCreateInfo(), None)
                            for _ in swapchain.images]
        self.render_done_arrays = [ffi.new("VkSemaphore[1]", [x]) for x in self.render_done]

    def destroy(self, keep_swapchain: bool = False) -> None:
        dev = self.ctx.device
        for sem in self.render_done:
            vk.vkDestroySemaphore(dev, sem, None)
        self.render_done = []
        for fb in self.framebuffers:
            self.renderer.forget_framebuffer(fb)
            vk.vkDestroyFramebuffer(dev, fb, None)
        self.framebuffers = []
        for img in reversed(self.images):
            img.destroy()
        self.images = []
        if not keep_swapchain:
            self.swapchain.destroy()


class Presenter:
    """Presents frames from a thread of its own.

    On lavapipe, vkQueuePresentKHR waits for the frame to be rendered and then copies it
    to the X server; presenting on this thread lets the main thread prepare the next
    frame meanwhile (test_4_6: 4.2 ms a frame when presenting inline, of which 3.0 ms
    waiting). The thread first waits for the frame's fence, outside any lock, then
    presents holding ``lock``, which also guards submits and acquires (the queue and the
    swapchain need external synchronisation). At most one present is outstanding.
    """

    def __init__(self, app: WindowApp) -> None:
        import queue
        import threading

        self.app = app
        self.lock = threading.Lock()
        self._jobs: queue.Queue = queue.Queue()
        self._result = vk.VK_SUCCESS
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="vkengine-present",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        app = self.app
        while True:
            slot = self._jobs.get()
            try:
                if slot is None:
                    return
                app.loop.wait(slot)
                with self.lock:
                    self._result = app.fns.present(app.ctx.queue, app.present_infos[slot])
            except BaseException as exc:   # handed to the main thread by present()
                self._error = exc
            finally:
                self._jobs.task_done()

    def drain(self) -> int:
        """Wait until no present is outstanding; the last one's VkResult."""
        self._jobs.join()
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        return self._result

    def present(self, slot: int) -> int:
        """Queue slot ``slot``'s frame for presenting; the previous present's VkResult."""
        result = self.drain()
        if result not in (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR, vk.VK_ERROR_OUT_OF_DATE_KHR):
            raise EngineError(f"vkQueuePresentKHR failed (VkResult {result})")
        self._result = vk.VK_SUCCESS
        self._jobs.put(slot)
        return result

    def acquire(self, swapchain: object, semaphore: object, index: object) -> int:
        """vkAcquireNextImageKHR without holding the lock while an image is not free.

        Polls with a zero timeout (a blocking acquire under the lock would keep the present
        that frees an image from running); between polls it waits for that present.
        """
        deadline = time.monotonic() + 10.0
        while True:
            with self.lock:
                res = self.app.fns.acquire(self.app.ctx.device, swapchain, 0, semaphore,
                                           ffi.NULL, index)
            if res not in (vk.VK_NOT_READY, vk.VK_TIMEOUT) or time.monotonic() > deadline:
                return res
            if self._jobs.unfinished_tasks:
                self._jobs.join()   # the present in flight frees an image: wait, do not poll
            else:
                time.sleep(0.0002)

    def stop(self) -> None:
        if self._thread.is_alive():
            self._jobs.join()
            self._jobs.put(None)
            self._thread.join()


class WindowApp:
    """One window showing one scene; ``run()`` is the frame loop."""

    def __init__(self, scene: Scene, options: RenderOptions, size: tuple[int, int] | None = None,
                 present: str = "fifo", device: str | None = None, visible: bool = True) -> None:
        import glfw

        self.glfw = glfw
        self.scene = scene
        self.options = options
        self.present = present
        # GLFW's own warning would precede our one-line message: report through ours.
        glfw.ERROR_REPORTING = "ignore"
        if not glfw.init():
            raise EngineError("cannot open a window: GLFW could not connect to the display "
                              "(is DISPLAY right?); use --output OUT.png to render to a file")
        self._owned: list = []
        self.window = None
        try:
            glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
            glfw.window_hint(glfw.VISIBLE, glfw.TRUE if visible else glfw.FALSE)
            w, h = size or _fit_screen(glfw, scene.width, scene.height)
            self.title = f"{scene.name} - vkengine"
            self.window = glfw.create_window(w, h, self.title, None, None)
            if not self.window:
                raise EngineError("cannot create a window on this display")
            exts = list(glfw.get_required_instance_extensions() or [])
            self.ctx, self.surface = create_context(device=device, instance_extensions=exts,
                                                    surface_factory=self._make_surface)
            self._setup()
        except BaseException:
            self.close()
            raise

    def _make_surface(self, instance: object) -> object:
        out = ffi.new("VkSurfaceKHR*")
        if self.glfw.create_window_surface(instance, self.window, None, out) != 0:
            raise EngineError("cannot create a Vulkan surface for the window")
        return out[0]

    def _setup(self) -> None:
        ctx = self.ctx
        self.format = surface_format(ctx, self.surface)
        self.renderer = SceneRenderer(ctx, self.scene, self.format, PRESENT_LAYOUT,
                                      self.options, slots=SLOTS)
        self.fns = SwapchainFns.load(ctx)
        self.loop = FrameLoop(ctx, SLOTS)
        self.acquired = [vk.vkCreateSemaphore(ctx.device, vk.VkSemaphoreCreateInfo(), None)
                         for _ in range(SLOTS)]
        self.acquired_arrays = [ffi.new("VkSemaphore[1]", [s]) for s in self.acquired]
        self.wait_stage = ffi.new("VkPipelineStageFlags[1]",
                                  [vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT])
        self.submits = []
        for i in range(SLOTS):
            s = ffi.new("VkSubmitInfo*")
            s.sType = vk.VK_STRUCTURE_TYPE_SUBMIT_INFO
            s.waitSemaphoreCount = 1
            s.pWaitSemaphores = self.acquired_arrays[i]
            s.pWaitDstStageMask = self.wait_stage
            s.commandBufferCount = 1
            s.pCommandBuffers = self.loop.cmd_arrays[i]
            s.signalSemaphoreCount = 1
            self.submits.append(s)
        self.swapchain_array = ffi.new("VkSwapchainKHR[1]")
        # Per slot: the acquired image's index and the present info that shows it.
        self.image_indices = [ffi.new("uint32_t*") for _ in range(SLOTS)]
        self.present_infos = []
        for i in range(SLOTS):
            info = ffi.new("VkPresentInfoKHR*")
            info.sType = vk.VK_STRUCTURE_TYPE_PRESENT_INFO_KHR
            info.waitSemaphoreCount = 1
            info.swapchainCount = 1
            info.pSwapchains = self.swapchain_array
            info.pImageIndices = self.image_indices[i]
            self.present_infos.append(info)
        self.presenter = Presenter(self)
        self.targets: Targets | None = None
        self._recreate()
        self.camera_mode = "orbit"
        self.reset_camera()
        self.time = 0.0
        self.speed = 1.0
        self.paused = False
        self.slot = 0
        self.frames = 0
        self._capture: dict | None = None
        self._resized = False
        self._mouse: dict[int, bool] = {}
        self._cursor = (0.0, 0.0)
        self.screenshots: list[Path] = []
        glfw = self.glfw
        glfw.set_framebuffer_size_callback(self.window, self._on_resize)
        glfw.set_key_callback(self.window, self._on_key)
        glfw.set_mouse_button_callback(self.window, self._on_mouse)
        glfw.set_cursor_pos_callback(self.window, self._on_cursor)
        glfw.set_scroll_callback(self.window, self._on_scroll)

    # -- swapchain ------------------------------------------------------------------------

    def _recreate(self) -> bool:
        """(Re)build the swapchain at the framebuffer's size; False while minimised."""
        w, h = self.glfw.get_framebuffer_size(self.window)
        if w == 0 or h == 0:
            return False
        self.presenter.drain()
        self.ctx.wait_idle()
        old = self.targets
        if old is not None:
            old.destroy(keep_swapchain=True)
        sc = create_swapchain(self.ctx, self.fns, self.surface, self.format, w, h,
                              self.present, old.swapchain if old else None)
        if old is not None:
            old.swapchain.destroy()
        self.targets = Targets(self.ctx, self.renderer, sc)
        self.swapchain_array[0] = sc.handle
        self._resized = False
        return True

    # -- input ------------------------------------------------------------------------------

    def reset_camera(self) -> None:
        cam = self.scene.camera
        self.orbit = OrbitCamera.from_eye(cam.position, cam.look_at, cam.up)
        self.fly = FlyCamera.from_eye(cam.position, cam.look_at)
        self._scene_view = True   # the scene's own matrix until the user moves

    def view_matrix(self) -> np.ndarray:
        if self._scene_view:
            return self.scene.camera.view_matrix()
        return self.orbit.view() if self.camera_mode == "orbit" else self.fly.view()

    def _on_resize(self, window: object, w: int, h: int) -> None:
        self._resized = True

    def _on_mouse(self, window: object, button: int, action: int, mods: int) -> None:
        self._mouse[button] = action == self.glfw.PRESS
        self._cursor = self.glfw.get_cursor_pos(window)

    def _on_cursor(self, window: object, x: float, y: float) -> None:
        glfw = self.glfw
        dx, dy = x - self._cursor[0], y - self._cursor[1]
        self._cursor = (x, y)
        if not any(self._mouse.values()):
            return
        self._scene_view = False
        if self.camera_mode == "fly":
            self.fly.look(dx, dy)
        elif self._mouse.get(glfw.MOUSE_BUTTON_LEFT):
            self.orbit.rotate(dx, dy)
        elif self._mouse.get(glfw.MOUSE_BUTTON_RIGHT):
            self.orbit.zoom(-dy / 20.0)
        elif self._mouse.get(glfw.MOUSE_BUTTON_MIDDLE):
            self.orbit.pan(dx, dy)

    def _on_scroll(self, window: object, dx: float, dy: float) -> None:
        self._scene_view = False
        if self.camera_mode == "orbit":
            self.orbit.zoom(dy)
        else:
            self.fly.move(dy, 0, 0, 0.5)

    def _on_key(self, window: object, key: int, scancode: int, action: int, mods: int) -> None:
        glfw = self.glfw
        if action != glfw.PRESS:
            return
        opts = self.options
        if self.camera_mode == "fly" and key in [getattr(glfw, k) for k in MOVEMENT_KEYS]:
            return   # WASD: polled by _poll_movement
        if key in (glfw.KEY_ESCAPE, glfw.KEY_Q):
            glfw.set_window_should_close(window, True)
        elif key == glfw.KEY_C:
            self.camera_mode = "fly" if self.camera_mode == "orbit" else "orbit"
            if self.camera_mode == "fly":
                self.fly = FlyCamera.from_eye(self.orbit.eye, self.orbit.target)
            else:   # orbit around the point straight ahead, as far as the old target was
                f = self.fly
                self.orbit = OrbitCamera.from_eye(
                    f.position, f.position + self.orbit.radius * f.forward, self.orbit.up)
            self._scene_view = False
            print(f"vkengine: camera: {'first person' if self.camera_mode == 'fly' else 'orbit'}")
        elif key == glfw.KEY_R:
            self.camera_mode = "orbit"
            self.reset_camera()
        elif key == glfw.KEY_F:
            i = POLYGON_MODES.index(self.renderer.polygon)
            opts.polygon = POLYGON_MODES[(i + 1) % len(POLYGON_MODES)]
            print(f"vkengine: polygon mode: {opts.polygon}")
        elif key == glfw.KEY_A:
            opts.axes = not opts.axes
        elif key == glfw.KEY_P:
            opts.paths = not opts.paths
        elif key == glfw.KEY_N:
            opts.normals = not opts.normals
        elif key == glfw.KEY_SPACE:
            self.paused = not self.paused
        elif key in (glfw.KEY_EQUAL, glfw.KEY_KP_ADD):
            self.speed *= 2.0
            print(f"vkengine: time speed x{self.speed:g}")
        elif key in (glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT):
            self.speed /= 2.0
            print(f"vkengine: time speed x{self.speed:g}")
        elif key == glfw.KEY_S:
            self._capture = {"save": True}
        elif key == glfw.KEY_H:
            from .cli import KEYS

            print(KEYS)

    def _poll_movement(self, dt: float) -> None:
        if self.camera_mode != "fly":
            return
        glfw, win = self.glfw, self.window
        f = (glfw.get_key(win, glfw.KEY_W) == glfw.PRESS) - (glfw.get_key(win, glfw.KEY_S)
                                                               == glfw.PRESS)
        r = (glfw.get_key(win, glfw.KEY_D) == glfw.PRESS) - (glfw.get_key(win, glfw.KEY_A)
                                                               == glfw.PRESS)
        if f or r:
            fast = glfw.get_key(win, glfw.KEY_LEFT_SHIFT) == glfw.PRESS
            self.fly.move(f, r, 0, dt * (20.0 if fast else 4.0))
            self._scene_view = False

    # -- frames -----------------------------------------------------------------------------

    def draw_frame(self) -> bool:
        """Acquire, prepare, record, submit, present one frame; False if nothing was drawn."""
        if self._resized and not self._recreate():
            return False
        t = self.targets
        i = self.slot
        self.loop.wait(i)
        res = self.presenter.acquire(t.swapchain.handle, self.acquired[i], self.image_indices[i])
        if res == vk.VK_ERROR_OUT_OF_DATE_KHR:
            self._recreate()
            return False
        if res not in (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR):
            raise EngineError(f"vkAcquireNextImageKHR failed (VkResult {res})")
        image = self.image_indices[i][0]
        cmd = self.loop.start(i)
        sc = t.swapchain
        proj = self.renderer.camera_matrices(sc.width, sc.height)[1]
        self.renderer.prepare(i, self.time, self.view_matrix(), proj)
        self.renderer.record(cmd, i, t.framebuffers[image], sc.width, sc.height)
        capture = self._capture
        if capture is not None:
            self._record_capture(cmd, sc, image, capture)
        submit = self.submits[i]
        submit.pSignalSemaphores = t.render_done_arrays[image]
        with self.presenter.lock:
            self.loop.submit(i, submit)
        self.present_infos[i].pWaitSemaphores = t.render_done_arrays[image]
        if self.presenter.present(i) in (vk.VK_ERROR_OUT_OF_DATE_KHR, vk.VK_SUBOPTIMAL_KHR):
            self._resized = True
        if capture is not None:
            self.loop.wait(i)
            self._finish_capture(capture, sc)
        self.slot = (i + 1) % SLOTS
        self.frames += 1
        return True

    def _record_capture(self, cmd: object, sc: Swapchain, image: int, capture: dict) -> None:
        buf = create_buffer(self.ctx, sc.width * sc.height * 4,
                            vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
        capture["buffer"] = buf
        img = sc.images[image]
        T = vk.VK_PIPELINE_STAGE_TRANSFER_BIT
        barrier(cmd, img, PRESENT_LAYOUT, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, vk.VK_ACCESS_TRANSFER_READ_BIT,
                vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, T)
        copy_to_buffer(cmd, img, buf.handle, sc.width, sc.height)
        barrier(cmd, img, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, PRESENT_LAYOUT,
                vk.VK_ACCESS_TRANSFER_READ_BIT, 0, T, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)

    def _finish_capture(self, capture: dict, sc: Swapchain) -> None:
        buf = capture.pop("buffer")
        px = buf.view(np.uint8).reshape(sc.height, sc.width, 4).copy()
        buf.destroy()
        if sc.format == vk.VK_FORMAT_B8G8R8A8_UNORM:
            px = px[..., [2, 1, 0, 3]]
        px[..., 3] = 255
        self._capture = None
        capture["pixels"] = px
        if capture.get("save"):
            from .api import write_png

            stem = Path(self.scene.name).stem
            path = Path.cwd() / f"screenshot_{stem}_{len(self.screenshots) + 1:03d}.png"
            write_png(path, px)
            self.screenshots.append(path)
            print(f"vkengine: screenshot saved to {path}", flush=True)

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

    def run(self, frames: int | None = None) -> dict:
        """The frame loop until the window closes or ``frames`` frames were drawn."""
        glfw = self.glfw
        times: list[float] = []
        cpu0, wall0 = time.thread_time(), time.perf_counter()
        last = wall0
        title_at, title_frames = wall0, 0
        rss: dict[int, float] = {}
        while not glfw.window_should_close(self.window):
            glfw.poll_events()
            now = time.perf_counter()
            dt = now - last
            last = now
            if not self.paused:
                self.time += dt * self.speed
            self._poll_movement(dt)
            if not self.draw_frame():
                glfw.wait_events_timeout(0.05)   # minimised: sleep instead of spinning
                continue
            times.append(time.perf_counter() - now)
            if len(times) in RSS_FRAMES:
                rss[len(times)] = resident_mb()
            title_frames += 1
            if now - title_at >= 0.5:
                fps = title_frames / (now - title_at)
                glfw.set_window_title(self.window, f"{self.title} - {fps:.0f} frames/s, "
                                      f"{1000.0 / max(fps, 1e-9):.2f} ms")
                title_at, title_frames = now, 0
            if frames is not None and len(times) >= frames:
                break
        self.loop.wait_all()
        wall = time.perf_counter() - wall0
        n = max(len(times), 1)
        ms = np.array(times or [0.0]) * 1000.0
        return {"frames": len(times), "fps": len(times) / wall if wall else 0.0,
                "mean_ms": float(ms.mean()), "p99_ms": float(np.percentile(ms, 99)),
                "cpu_ms": (time.thread_time() - cpu0) * 1000.0 / n, "rss_mb_at": rss}

    def close(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        ctx = getattr(self, "ctx", None)
        if getattr(self, "presenter", None) is not None:
            self.presenter.stop()
            self.presenter = None
        if ctx is not None and ctx.device is not None:
            ctx.wait_idle()
            if getattr(self, "loop", None) is not None:
                self.loop.destroy()
            for s in getattr(self, "acquired", []):
                vk.vkDestroySemaphore(ctx.device, s, None)
            self.acquired = []
            if getattr(self, "targets", None) is not None:
                self.targets.destroy()
                self.targets = None
            if getattr(self, "renderer", None) is not None:
                self.renderer.destroy()
                self.renderer = None
            if getattr(self, "surface", None) is not None:
                vk.vkGetInstanceProcAddr(ctx.instance, "vkDestroySurfaceKHR")(
                    ctx.instance, self.surface, None)
                self.surface = None
            ctx.destroy()
        if self.window is not None:
            self.glfw.destroy_window(self.window)
            self.window = None
        self.glfw.terminate()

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


def run_window(scene: Scene, args: argparse.Namespace, opts: RenderOptions) -> int:
    """``vkengine SCENE.xml`` with a display: the interactive window."""
    from .cli import KEYS

    with WindowApp(scene, opts, size=args.size, present=args.present,
                   device=args.device) as app:
        if args.frames is None:
            print(f"vkengine: {scene.name} on {app.ctx.device_name}; H lists the keys\n{KEYS}",
                  flush=True)
        s = app.run(args.frames)
        if args.frames is not None:
            print(f"vkengine: {s['frames']} frames, {s['fps']:.1f} frames/s, mean "
                  f"{s['mean_ms']:.2f} ms, p99 {s['p99_ms']:.2f} ms, Python CPU "
                  f"{s['cpu_ms']:.3f} ms/frame ({app.ctx.device_name}, "
                  f"{app.targets.swapchain.width}x{app.targets.swapchain.height})")
            rss = s["rss_mb_at"]
            if len(rss) == len(RSS_FRAMES):
                print("vkengine: RSS " + ", ".join(f"frame {k}: {v:.1f} MB"
                                                   for k, v in rss.items()))
        if args.stats:
            for line in app.renderer.stats().lines():
                print(f"  {line}")
    return 0
