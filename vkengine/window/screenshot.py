"""Screenshots of the window: where S saves them (``ScreenshotFolder``), and the read-back
of a swapchain image into numpy (``record_copy`` in the frame, ``read_copy`` after it)."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.image import barrier, copy_to_buffer
from ..gpu.memory import Buffer, create_buffer, host_read_barrier, record_host_read
from ..gpu.vk import vk
from .handles import CData
from .present import PresentImages

# (shift, largest value) of red, green and blue in a 16-bit 5-6-5 pixel.
RGB_565 = ((11, 31), (5, 63), (0, 31))


class ScreenshotFolder:
    """Where S saves: ``screenshot_<scene>_<NNN>.png``, NNN the first number not taken
    there (screenshots of earlier runs are kept); ``saved`` lists this run's."""

    def __init__(self, folder: Path | str) -> None:
        self.folder = Path(folder).expanduser().resolve()
        self.saved: list[Path] = []

    def save(self, px: np.ndarray, scene_name: str) -> Path | None:
        """Write (H, W, 4) uint8 ``px``; prints the path (or the one-line error)."""
        from ..io import write_png

        stem = Path(scene_name).stem
        n = len(self.saved) + 1
        while (path := self.folder / f"screenshot_{stem}_{n:03d}.png").exists():
            n += 1
        try:
            if self.folder.exists() and not self.folder.is_dir():
                raise EngineError(f"{self.folder} is not a folder (--screenshots DIR)")
            # Made if missing, its parent never (checked before the window opened):
            # the rule for output folders, see vkengine.commands.cli.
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


@dataclass
class Capture:
    """A frame's pixels asked for: ``save`` also writes them to a PNG (the S key);
    ``buffer`` is the copy the frame recorded (``record_copy``), ``pixels`` what ``read``
    made of it once the frame was done."""

    save: bool = False
    buffer: Buffer | None = None
    pixels: np.ndarray | None = None

    def read(self, sc: PresentImages) -> None:
        """The recorded copy into ``pixels`` (its frame is done); the buffer is freed."""
        if self.buffer is None:
            raise EngineError("no copy of the frame was recorded to read")
        self.pixels = read_copy(self.buffer, sc)
        self.buffer = None


def record_copy(ctx: Context, cmd: CData, sc: PresentImages, image: int,
                layout: int) -> Buffer:
    """Record a copy of swapchain image ``image`` (in ``layout``, left so) into a new
    host buffer; returns the buffer (read it with ``read_copy`` once the frame is done)."""
    buf = create_buffer(ctx, sc.width * sc.height * 4, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                        use="readback")
    img = sc.images[image]
    T = vk.VK_PIPELINE_STAGE_TRANSFER_BIT
    barrier(cmd, img, layout, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, vk.VK_ACCESS_TRANSFER_READ_BIT,
            vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, T)
    copy_to_buffer(cmd, img, buf.handle, sc.width, sc.height)
    barrier(cmd, img, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, layout,
            vk.VK_ACCESS_TRANSFER_READ_BIT, 0, T, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)
    host_read = host_read_barrier(buf)
    record_host_read(cmd, host_read)   # the copy, before read_copy reads it on the host
    return buf


def unpack_565(words: np.ndarray) -> np.ndarray:
    """(H, W, 4) uint8 RGB from (H, W) uint16 5-6-5 pixels (a 16-bit X display's), each
    channel scaled to 0..255 with rounding; the alpha byte is left for the caller."""
    px = np.empty((*words.shape, 4), np.uint8)
    for i, (shift, top) in enumerate(RGB_565):
        px[..., i] = ((words >> shift & top).astype(np.uint32) * 255 + top // 2) // top
    return px


def read_copy(buf: Buffer, sc: PresentImages) -> np.ndarray:
    """(H, W, 4) uint8 RGBA, opaque, from a ``record_copy`` buffer (then destroyed)."""
    if sc.format == vk.VK_FORMAT_R5G6B5_UNORM_PACK16:   # a 16-bit X display's pixels
        px = unpack_565(buf.view(np.uint16)[:sc.height * sc.width].reshape(sc.height,
                                                                            sc.width))
    else:
        px = buf.view(np.uint8).reshape(sc.height, sc.width, 4).copy()
        if sc.format == vk.VK_FORMAT_B8G8R8A8_UNORM:
            px = px[..., [2, 1, 0, 3]]
    buf.destroy()
    px[..., 3] = 255
    return px


__all__ = ["RGB_565", "Capture", "ScreenshotFolder", "read_copy", "record_copy", "unpack_565"]
