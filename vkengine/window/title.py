"""What the window says about itself: the title bar (frames/s, the last reload error), the
overlay's text, and the timings ``--frames`` prints (``LoopStats``)."""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING

import numpy as np

from ..controls import CAMERA_MODES
from ..keys import OVERLAY_KEYS
from ..rendering import overlay as text
from .handles import Glfw, GlfwWindow

if TYPE_CHECKING:
    from ..controls import CameraRig, SceneClock

# run() records the resident memory after these frames (a leak check for --frames).
RSS_FRAMES = (100, 600)


def resident_mb() -> float:
    """This process's resident memory in MB (Linux /proc; 0.0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


class TitleBar:
    """The window title: scene name, frames/s and ms (twice a second), and the last
    reload error until a reload succeeds."""

    def __init__(self, glfw: Glfw, window: GlfwWindow, name: str) -> None:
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


def overlay_lines(titlebar: TitleBar, clock: SceneClock, camera: CameraRig
                  ) -> list[tuple[str, tuple]]:
    """The overlay's text, (line, rgba) pairs: rate, clock, camera, error, short key list."""
    fps = titlebar.fps   # measured over half a second: none in the first one
    rate = f"{fps:.0f} frames/s  {1000.0 / fps:.2f} ms" if fps else "measuring frames/s"
    lines = [(rate, text.TEXT), (clock.status(), text.TEXT),
             (f"camera {CAMERA_MODES[camera.mode]}", text.TEXT)]
    if titlebar.error:
        lines.append((f"reload failed: {titlebar.error}", text.ERROR))
    lines.append(("", text.TEXT))
    lines += [(line, text.TEXT) for line in OVERLAY_KEYS.splitlines()]
    return lines


__all__ = ["RSS_FRAMES", "LoopStats", "OverlayText", "TitleBar", "overlay_lines",
           "resident_mb"]
