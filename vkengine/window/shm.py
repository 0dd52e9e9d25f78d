"""The shared-memory present: frames rendered into memory the X server maps, put into the
window with one small request (``ShmPresenter``, over ``gpu/xshm.py``).

X11 only: ``choose.choose_presenter`` imports this module when the window is an X11 one
that may use it, so a window elsewhere (Wayland, another platform) never loads the X
shared-memory code.
"""

from __future__ import annotations

import contextlib

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.swapchain import ShmSwapchain, create_shm_swapchain, image_count, shm_format
from ..gpu.vk import ffi, lib, vk
from ..gpu.xshm import XShm, XShmError, XShmUnavailable
from ..rendering.frame import FrameData
from .handles import CData
from .present import PATH_VAR, PresentImages, wait_rendered

SHM_IMAGES = 3   # one drawn, one waiting for the X server's copy, one spare


class ShmPresenter:
    """Presents by asking the X server to copy shared-memory images (``present.py``).

    No thread: a frame is put into the window when the next one has been submitted
    (``present``), by then mostly rendered, so its rendering overlaps the recording of
    the next frame as with a present thread, without two Python threads taking turns
    with the interpreter lock on every call. The window shows a frame one frame later;
    ``drain`` puts the last one at once.
    """

    final_layout = vk.VK_IMAGE_LAYOUT_GENERAL
    semaphores = False
    swapchain_array: CData | None = None
    description = "X shared memory (MIT-SHM)"

    def __init__(self, ctx: Context, xshm: XShm) -> None:
        self.ctx, self.xshm = ctx, xshm
        self.format = shm_format(ctx, xshm)   # the window's pixels (probe checked it)
        # Nothing else uses the queue: the frame loop's submit needs no lock.
        self.queue_lock = contextlib.nullcontext()
        self._pending: dict[int, tuple] = {}    # image -> cookies of its last put
        self._sc: ShmSwapchain | None = None    # the current images
        self._barriers: list[CData] = []        # per image: VkImageMemoryBarrier*
        self._next = 0
        self._last: tuple[FrameData, int] | None = None   # submitted, not yet put

    def swapchain(self, width: int, height: int,
                  old: PresentImages | None) -> ShmSwapchain:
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

    def acquire(self, frame: FrameData, sc: PresentImages) -> int:
        """The next image in turn, once the X server has copied it out of its last put."""
        image = self._next
        self._next = (image + 1) % len(sc.images)
        cookies = self._pending.pop(image, None)
        if cookies is not None:
            self._wait(cookies)
        return image

    def record_end(self, cmd: CData, sc: PresentImages, image: int) -> None:
        """Make the frame's pixels visible to the host (the X server reads them)."""
        lib.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                                 vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 0, ffi.NULL, 0, ffi.NULL,
                                 1, self._barriers[image])

    def before_submit(self, frame: FrameData, done: CData | None) -> None:
        """Nothing to set up: no semaphores, no present info."""

    def present(self, frame: FrameData, image: int) -> bool:
        """Put the frame submitted before this one; this one waits for the next call."""
        self.drain()
        self._last = (frame, image)
        return False

    def drain(self) -> int:
        """Put the last frame submitted, once it is rendered."""
        if self._last is not None:
            (frame, image), self._last = self._last, None
            wait_rendered(frame)
            sc = self._sc
            assert sc is not None   # a frame was drawn into its images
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


def host_read_barrier(image: CData, layout: int) -> CData:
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


def open_shm_presenter(ctx: Context, x11_window: int, want: str) -> ShmPresenter | str:
    """A ``ShmPresenter`` for X window ``x11_window``, or why shared memory is not used
    (``want``: ``VKENGINE_PRESENT``, ``auto`` or ``shm``)."""
    try:
        xshm = XShm(x11_window)
    except XShmUnavailable as exc:
        return str(exc)
    why = _probe(ctx, xshm, want)
    if why is None:
        return ShmPresenter(ctx, xshm)
    xshm.close()
    return why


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


__all__ = ["SHM_IMAGES", "ShmPresenter", "host_read_barrier", "open_shm_presenter",
           "shm_image_count"]
