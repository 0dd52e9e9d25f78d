"""How the window's frames reach the screen.

Two presenters with one interface, picked once per window by ``choose_presenter``:

* ``WsiPresenter``: the Vulkan swapchain (VK_KHR_swapchain), on every device and display;
* ``ShmPresenter``: for a software device (lavapipe) on an X server without DRI3, such as
  Xvfb or a VNC server. Mesa's WSI there writes each frame into the X socket; this one
  renders into shared memory the server maps and presents with one small request
  (``gpu/xshm.py``). 1900x900: 0.7 ms a present instead of 4 ms here. The X server has no
  vertical blank to wait for, so every present mode shows each frame at once, as
  Mesa's WSI does on these servers.

``VKENGINE_PRESENT=wsi`` always takes the swapchain, ``shm`` asks for shared memory on any
device and X server that allow it (``auto``, the default: where it is the faster).

Either way a frame is presented while the main thread prepares the next one: the WSI's
from a thread of its own (``_PresentThread``; ``lock`` guards the Vulkan queue and the
swapchain, which it shares with the main thread), shared memory's one frame later.
"""

from __future__ import annotations

import contextlib
import os
import queue
import threading
import time

from .errors import EngineError
from .gpu.context import Context
from .gpu.swapchain import (
    HOST_MEMORY,
    Swapchain,
    SwapchainFns,
    create_shm_swapchain,
    create_swapchain,
    host_memory_supported,
    image_count,
    shm_format,
    surface_format,
)
from .gpu.vk import check, ffi, lib, vk
from .gpu.xshm import XShm, XShmError, XShmUnavailable

PRESENT_LAYOUT = vk.VK_IMAGE_LAYOUT_PRESENT_SRC_KHR
# Results of acquire and present that are no error: an out-of-date or suboptimal
# swapchain is rebuilt.
PRESENT_OK = (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR, vk.VK_ERROR_OUT_OF_DATE_KHR)
PATH_VAR = "VKENGINE_PRESENT"
PATHS = ("auto", "wsi", "shm")
SHM_IMAGES = 3   # one drawn, one waiting for the X server's copy, one spare
# Device extensions a window asks for where the device has them.
OPTIONAL_EXTENSIONS = (HOST_MEMORY,)


class _PresentThread:
    """The thread that waits for each frame's fence, then presents it (``_present``)."""

    description = ""

    def __init__(self, wait_frame: object) -> None:
        self.lock = threading.Lock()
        self._wait_frame = wait_frame
        self._jobs: queue.Queue = queue.Queue()
        self._result = vk.VK_SUCCESS
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="vkengine-present",
                                        daemon=True)
        self._thread.start()

    def _present(self, frame: object, image: int) -> int:
        raise NotImplementedError

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            try:
                if job is None:
                    return
                self._wait_frame(job[0])
                self._result = self._present(*job)
            except BaseException as exc:   # handed to the main thread by drain()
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

    def _queue(self, frame: object, image: int) -> int:
        """Queue ``frame`` for presenting; the previous present's VkResult."""
        result = self.drain()
        check(result, "vkQueuePresentKHR", PRESENT_OK)
        self._result = vk.VK_SUCCESS
        self._jobs.put((frame, image))
        return result

    def stop(self) -> None:
        if self._thread.is_alive():
            self._jobs.join()
            self._jobs.put(None)
            self._thread.join()


class WsiPresenter(_PresentThread):
    """Presents through a VkSwapchainKHR (acquire, semaphores, vkQueuePresentKHR).

    On lavapipe, vkQueuePresentKHR waits for the frame to be rendered and then copies it
    to the X server; on the present thread the main thread prepares the next frame
    meanwhile (test_4_6: 4.2 ms a frame when presenting inline, of which 3.0 ms waiting).
    """

    final_layout = PRESENT_LAYOUT
    semaphores = True   # each frame waits for its image and signals its end

    def __init__(self, ctx: Context, surface: object, mode: str, wait_frame: object,
                 why: str) -> None:
        self.ctx, self.surface, self.mode = ctx, surface, mode
        self.fns = SwapchainFns.load(ctx)
        self.format = surface_format(ctx, surface)
        self.swapchain_array = ffi.new("VkSwapchainKHR[1]")
        self.description = f"the Vulkan swapchain ({why})"
        super().__init__(wait_frame)

    def swapchain(self, width: int, height: int, old: Swapchain | None) -> Swapchain:
        sc = create_swapchain(self.ctx, self.fns, self.surface, self.format, width, height,
                              self.mode, old)
        if old is not None:
            old.destroy()
        self.swapchain_array[0] = sc.handle
        return sc

    def acquire(self, frame: object, sc: Swapchain) -> int | None:
        """The image to draw ``frame`` into; None when the swapchain must be rebuilt.

        Polls with a zero timeout (a blocking acquire under the lock would keep the present
        that frees an image from running); between polls it waits for that present.
        """
        deadline = time.monotonic() + 10.0
        while True:
            with self.lock:
                res = self.fns.acquire(self.ctx.device, sc.handle, 0,
                                       frame.image_ready.handle, ffi.NULL, frame.image_index)
            if res not in (vk.VK_NOT_READY, vk.VK_TIMEOUT) or time.monotonic() > deadline:
                break
            if self._jobs.unfinished_tasks:
                self._jobs.join()   # the present in flight frees an image: wait, do not poll
            else:
                time.sleep(0.0002)
        if res == vk.VK_ERROR_OUT_OF_DATE_KHR:
            return None
        check(res, "vkAcquireNextImageKHR", (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR))
        return frame.image_index[0]

    def record_end(self, cmd: object, sc: Swapchain, image: int) -> None:
        """Nothing to add: the render pass leaves the image ready to present."""

    def submit(self, loop: object, frame: object, done: object) -> None:
        """Submit ``frame``, signalling ``done`` (its image's semaphore) for the present."""
        frame.submit.pSignalSemaphores = done
        with self.lock:
            loop.submit(frame)
        frame.present.pWaitSemaphores = done

    def present(self, frame: object, image: int) -> bool:
        """Queue ``frame`` for presenting; True when the swapchain should be rebuilt."""
        return self._queue(frame, image) in (vk.VK_ERROR_OUT_OF_DATE_KHR,
                                             vk.VK_SUBOPTIMAL_KHR)

    def _present(self, frame: object, image: int) -> int:
        with self.lock:
            return self.fns.present(self.ctx.queue, frame.present)

    def close(self) -> None:
        """The thread only: the swapchain goes with the window's targets."""
        self.stop()


class ShmPresenter:
    """Presents by asking the X server to copy shared-memory images (module docs).

    No thread: a frame is put into the window when the next one has been submitted
    (``present``), by then mostly rendered, so its rendering overlaps the recording of
    the next frame as with a present thread, without two Python threads taking turns
    with the interpreter lock on every call. The window shows a frame one frame later;
    ``drain`` puts the last one at once.
    """

    final_layout = vk.VK_IMAGE_LAYOUT_GENERAL
    semaphores = False
    swapchain_array = None
    description = "X shared memory (MIT-SHM)"

    def __init__(self, ctx: Context, xshm: XShm, wait_frame: object) -> None:
        self.ctx, self.xshm = ctx, xshm
        self.format = shm_format(ctx, xshm)   # the window's pixels (_probe checked it)
        self._wait_frame = wait_frame
        self._pending: dict[int, tuple] = {}    # image -> cookies of its last put
        self._sc = None                         # the current ShmSwapchain
        self._barriers: list = []               # per image: VkImageMemoryBarrier*
        self._next = 0
        self._last: tuple | None = None         # (frame, image) submitted, not yet put

    def swapchain(self, width: int, height: int, old: object) -> object:
        self.drain()
        self._wait_all()
        if old is not None:
            old.destroy()
        try:
            sc = create_shm_swapchain(self.ctx, self.xshm, self.format, width, height,
                                      shm_image_count())
        except XShmUnavailable as exc:
            raise EngineError(f"cannot share a {width}x{height} frame with the X server: "
                              f"{exc} (set {PATH_VAR}=wsi)") from None
        self._sc, self._next = sc, 0
        self._barriers = [host_read_barrier(image, self.final_layout) for image in sc.images]
        return sc

    def _wait(self, cookies: tuple) -> None:
        try:
            self.xshm.wait(cookies)
        except XShmError as exc:
            raise EngineError(f"presenting failed: {exc}") from None

    def _wait_all(self) -> None:
        pending, self._pending = self._pending, {}
        for cookies in pending.values():
            self._wait(cookies)

    def acquire(self, frame: object, sc: object) -> int:
        """The next image in turn, once the X server has copied it out of its last put."""
        image = self._next
        self._next = (image + 1) % len(sc.images)
        cookies = self._pending.pop(image, None)
        if cookies is not None:
            self._wait(cookies)
        return image

    def record_end(self, cmd: object, sc: object, image: int) -> None:
        """Make the frame's pixels visible to the host (the X server reads them)."""
        lib.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                                 vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 0, ffi.NULL, 0, ffi.NULL,
                                 1, self._barriers[image])

    def submit(self, loop: object, frame: object, done: object) -> None:
        loop.submit(frame)

    def present(self, frame: object, image: int) -> bool:
        """Put the frame submitted before this one; this one waits for the next call."""
        self.drain()
        self._last = (frame, image)
        return False

    def drain(self) -> int:
        """Put the last frame submitted, once it is rendered."""
        if self._last is not None:
            (frame, image), self._last = self._last, None
            self._wait_frame(frame)
            sc = self._sc
            img = sc.shm[image]
            self._pending[image] = self.xshm.put(img.segment, img.offset, img.stride_px,
                                                 sc.width, sc.height)
        return vk.VK_SUCCESS

    def stop(self) -> None:
        """Put nothing more (the objects go next)."""
        self._last = None

    def close(self) -> None:
        """Collect the last puts' results; the connection goes after the images."""
        self.stop()
        with contextlib.suppress(EngineError):   # the window is gone: nothing is shown
            self._wait_all()
        self.xshm.close()


def shm_image_count() -> int:
    """``SHM_IMAGES``, or ``VKENGINE_SWAPCHAIN_IMAGES`` (2 to 8) as for the swapchain."""
    return image_count(SHM_IMAGES, 2, 8)


def host_read_barrier(image: object, layout: int) -> object:
    """A prebuilt VkImageMemoryBarrier* (raw, for the frame loop): colour writes to
    ``image`` made visible to host reads, the layout kept."""
    b = ffi.new("VkImageMemoryBarrier*")
    b.sType = vk.VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER
    b.srcAccessMask = vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT
    b.dstAccessMask = vk.VK_ACCESS_HOST_READ_BIT
    b.oldLayout = b.newLayout = layout
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = vk.VK_QUEUE_FAMILY_IGNORED
    b.image = image
    b.subresourceRange.aspectMask = vk.VK_IMAGE_ASPECT_COLOR_BIT
    b.subresourceRange.levelCount = 1
    b.subresourceRange.layerCount = 1
    return b


def choose_presenter(ctx: Context, glfw: object, window: object, surface: object,
                     mode: str, wait_frame: object) -> WsiPresenter | ShmPresenter:
    """The presenter for this window (module docs); ``VKENGINE_PRESENT`` decides first."""
    want = os.environ.get(PATH_VAR, "").strip().lower() or "auto"
    if want not in PATHS:
        from generator.errors import quote  # the generator package only for this message

        raise EngineError(f"{PATH_VAR}={quote(want)}: use one of {', '.join(PATHS)}")
    why = _shm_refusal(ctx, glfw, want)
    if why is None:
        try:
            xshm = XShm(glfw.get_x11_window(window))
        except XShmUnavailable as exc:
            why = str(exc)
        else:
            why = _probe(ctx, xshm, want)
            if why is None:
                return ShmPresenter(ctx, xshm, wait_frame)
            xshm.close()
    return WsiPresenter(ctx, surface, mode, wait_frame, why)


def _shm_refusal(ctx: Context, glfw: object, want: str) -> str | None:
    """Why shared memory is not even tried; None when it may be."""
    if want == "wsi":
        return f"{PATH_VAR}=wsi"
    if glfw.get_platform() != glfw.PLATFORM_X11:
        return "not an X11 window"
    if want == "auto" and ctx.info.kind != vk.VK_PHYSICAL_DEVICE_TYPE_CPU:
        return "a GPU presents through its own driver"
    if not host_memory_supported(ctx):
        return f"the device cannot render into host memory ({HOST_MEMORY})"
    return None


def _probe(ctx: Context, xshm: XShm, want: str) -> str | None:
    """Why ``xshm`` is not used after all; None once a segment was shared."""
    if want == "auto" and xshm.has_extension("DRI3"):
        return "the X server has DRI3: the driver shares memory with it itself"
    try:
        shm_format(ctx, xshm)
        xshm.segment(4096).close()
    except XShmUnavailable as exc:
        return str(exc)
    return None


__all__ = ["OPTIONAL_EXTENSIONS", "PATH_VAR", "PRESENT_LAYOUT", "PRESENT_OK", "ShmPresenter",
           "WsiPresenter", "choose_presenter"]
