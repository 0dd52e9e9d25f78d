"""How the window's frames reach the screen.

Two presenters, both a ``Presenter`` (the protocol below), picked once per window by
``choose.choose_presenter``:

* ``WsiPresenter``: the Vulkan swapchain (VK_KHR_swapchain), on every device and display;
* ``ShmPresenter`` (``shm.py``): for a software device (lavapipe) on an X server without
  DRI3, such as Xvfb or a VNC server. Mesa's WSI there writes each frame into the X socket;
  this one renders into shared memory the server maps and presents with one small request
  (``gpu/xshm.py``). 1900x900: 0.7 ms a present instead of 4 ms here. The X server has no
  vertical blank to wait for, so every present mode shows each frame at once, as
  Mesa's WSI does on these servers. It and ``gpu/xshm.py`` are imported only when the
  window is an X11 one that may use them.

``VKENGINE_PRESENT=wsi`` always takes the swapchain, ``shm`` asks for shared memory on any
device and X server that allow it (``auto``, the default: where it is the faster).

The window's frame loop drives a presenter: it acquires an image (``acquire``), records
the frame and then ``record_end``, submits the frame itself (``before_submit``, then
``FrameLoop.submit`` holding ``queue_lock``) and hands it over (``present``). Either way a
frame is presented while the main thread prepares the next one: the WSI's from a thread
of its own (``_PresentThread``; ``queue_lock`` guards the Vulkan queue and the swapchain,
which it shares with the main thread), shared memory's one frame later. A presenter waits
for a frame's fence itself before it shows the frame; it never calls the frame loop.
"""

from __future__ import annotations

import queue
import threading
import time
from contextlib import AbstractContextManager
from typing import Protocol, cast

from ..gpu.context import Context
from ..gpu.swapchain import (
    HOST_MEMORY,
    Swapchain,
    SwapchainFns,
    create_swapchain,
    surface_format,
)
from ..gpu.sync import Semaphore
from ..gpu.vk import VkImage, VkImageView, check, ffi, vk
from ..modes import PresentMode
from ..rendering.frame import FrameData
from .handles import CData

PRESENT_LAYOUT = vk.VK_IMAGE_LAYOUT_PRESENT_SRC_KHR
# Results of acquire and present that are no error: an out-of-date or suboptimal
# swapchain is rebuilt.
PRESENT_OK = (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR, vk.VK_ERROR_OUT_OF_DATE_KHR)
PATH_VAR = "VKENGINE_PRESENT"
PATHS = ("auto", "wsi", "shm")
# Device extensions a window asks for where the device has them.
OPTIONAL_EXTENSIONS = (HOST_MEMORY,)


class PresentImages(Protocol):
    """The images a presenter's ``swapchain`` makes for the frames to be drawn into: the
    fields of ``gpu.swapchain.Swapchain`` and ``ShmSwapchain`` that the window reads."""

    format: int
    width: int
    height: int
    images: list[VkImage]
    views: list[VkImageView]

    def destroy(self) -> None: ...


class Presenter(Protocol):
    """One way of putting the window's frames on the screen (module docs).

    The frame loop calls, per frame: ``acquire``, ``record_end`` (last in the command
    buffer), ``before_submit``, its own submit under ``queue_lock``, then ``present``.
    """

    @property
    def description(self) -> str:
        """How frames are presented, for ``--frames``'s summary."""

    @property
    def format(self) -> int:
        """The ``VkFormat`` of the images a frame is drawn into."""

    @property
    def final_layout(self) -> int:
        """The layout a frame's render passes leave its image in."""

    @property
    def semaphores(self) -> bool:
        """Whether frames wait for an image semaphore and signal one per image (and so
        whether the frame loop builds the present info)."""

    @property
    def swapchain_array(self) -> CData | None:
        """The ``VkSwapchainKHR[1]`` the frames' present info names; None without one."""

    @property
    def queue_lock(self) -> AbstractContextManager[object]:
        """Held around the frame loop's queue submit: the present may use the queue."""

    def swapchain(self, width: int, height: int,
                  old: PresentImages | None) -> PresentImages:
        """Images of ``width`` x ``height`` to draw into; ``old`` (if any) is destroyed."""

    def acquire(self, frame: FrameData, sc: PresentImages) -> int | None:
        """The index of the image to draw ``frame`` into; None when the images are out of
        date (the window rebuilds them)."""

    def record_end(self, cmd: CData, sc: PresentImages, image: int) -> None:
        """Record what the frame needs after its render passes, before it is submitted."""

    def before_submit(self, frame: FrameData, done: CData | None) -> None:
        """Set up ``frame``'s submit and present for image semaphore ``done`` (the
        ``VkSemaphore[1]`` of the image, None when ``semaphores`` is False)."""

    def present(self, frame: FrameData, image: int) -> bool:
        """Hand the submitted ``frame`` over for showing; True when the images should be
        rebuilt."""

    def drain(self) -> int:
        """Show every frame handed over; the last present's ``VkResult``."""

    def stop(self) -> None:
        """Present nothing more (the objects the frames use are destroyed next)."""

    def close(self) -> None:
        """Free what the presenter holds (after ``stop``; idempotent)."""


def wait_rendered(frame: FrameData) -> None:
    """Wait until ``frame``'s last submission has been rendered (its fence); a presenter
    calls it before it shows the frame. ``VulkanError`` on a timeout or a lost device."""
    frame.fence.wait(frame.waiting)


class _PresentThread:
    """The thread that waits for each frame's fence, then presents it (``_present``)."""

    description = ""

    def __init__(self) -> None:
        self.queue_lock = threading.Lock()
        self._jobs: queue.Queue = queue.Queue()
        self._result = vk.VK_SUCCESS
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="vkengine-present",
                                        daemon=True)
        self._thread.start()

    def _present(self, frame: FrameData, image: int) -> int:
        raise NotImplementedError

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            try:
                if job is None:
                    return
                wait_rendered(job[0])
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

    def _queue(self, frame: FrameData, image: int) -> int:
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
    meanwhile (the course's test_4_6, textured models on a grass plane at 512x512,
    ../shared/reference/phase4/: 4.2 ms a frame when presenting inline, of which 3.0 ms
    waiting).
    """

    final_layout = PRESENT_LAYOUT
    semaphores = True   # each frame waits for its image and signals its end

    def __init__(self, ctx: Context, surface: CData, mode: PresentMode, why: str) -> None:
        self.ctx, self.surface, self.mode = ctx, surface, mode
        self.fns = SwapchainFns.load(ctx)
        # The raw entry points the frame loop calls.
        self._acquire_image: CData = self.fns.acquire
        self._queue_present: CData = self.fns.present
        self.format = surface_format(ctx, surface)
        self.swapchain_array: CData = ffi.new("VkSwapchainKHR[1]")
        self.description = f"the Vulkan swapchain ({why})"
        super().__init__()

    def swapchain(self, width: int, height: int, old: PresentImages | None) -> Swapchain:
        previous = cast("Swapchain | None", old)   # the images this presenter made
        sc = create_swapchain(self.ctx, self.fns, self.surface, self.format, width, height,
                              self.mode, previous)
        if previous is not None:
            previous.destroy()
        self.swapchain_array[0] = sc.handle
        return sc

    def acquire(self, frame: FrameData, sc: PresentImages) -> int | None:
        """The image to draw ``frame`` into; None when the swapchain must be rebuilt.

        Polls with a zero timeout (a blocking acquire under the lock would keep the present
        that frees an image from running); between polls it waits for that present.
        """
        handle = cast(Swapchain, sc).handle
        ready = cast(Semaphore, frame.image_ready).handle
        index: CData = frame.image_index
        deadline = time.monotonic() + 10.0
        while True:
            with self.queue_lock:
                res = self._acquire_image(self.ctx.device, handle, 0, ready, ffi.NULL, index)
            if res not in (vk.VK_NOT_READY, vk.VK_TIMEOUT) or time.monotonic() > deadline:
                break
            if self._jobs.unfinished_tasks:
                self._jobs.join()   # the present in flight frees an image: wait, do not poll
            else:
                time.sleep(0.0002)
        if res == vk.VK_ERROR_OUT_OF_DATE_KHR:
            return None
        check(res, "vkAcquireNextImageKHR", (vk.VK_SUCCESS, vk.VK_SUBOPTIMAL_KHR))
        return index[0]

    def record_end(self, cmd: CData, sc: PresentImages, image: int) -> None:
        """Nothing to add: the render pass leaves the image ready to present."""

    def before_submit(self, frame: FrameData, done: CData | None) -> None:
        """The submit signals ``done`` (its image's semaphore); the present waits for it."""
        cast(CData, frame.submit).pSignalSemaphores = done
        cast(CData, frame.present).pWaitSemaphores = done

    def present(self, frame: FrameData, image: int) -> bool:
        """Queue ``frame`` for presenting; True when the swapchain should be rebuilt."""
        return self._queue(frame, image) in (vk.VK_ERROR_OUT_OF_DATE_KHR,
                                             vk.VK_SUBOPTIMAL_KHR)

    def _present(self, frame: FrameData, image: int) -> int:
        with self.queue_lock:
            return self._queue_present(self.ctx.queue, frame.present)

    def close(self) -> None:
        """The thread only: the swapchain goes with the window's targets."""
        self.stop()


__all__ = ["OPTIONAL_EXTENSIONS", "PATHS", "PATH_VAR", "PRESENT_LAYOUT", "PRESENT_OK",
           "PresentImages", "Presenter", "WsiPresenter", "wait_rendered"]
