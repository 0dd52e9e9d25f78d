"""The notebook widget: a ``jupyter_rfb.RemoteFrameBuffer`` showing a ``ViewSession``'s
frames, with a time slider, a play/pause button, the frame rate and an error line
(ipywidgets). Needs the ``notebook`` extra; ``vkengine.notebook.view`` imports this."""

from __future__ import annotations

import asyncio
import base64
import time
import weakref
from collections import deque
from typing import Any

import ipywidgets as widgets
import numpy as np
from jupyter_rfb import RemoteFrameBuffer
from traitlets import Dict

from ..api import Renderer
from ..errors import EngineError
from . import shared
from .session import WATCH_INTERVAL, ViewSession
from .still import png_bytes

#: jupyter_rfb's mouse buttons (1 left, 2 right, 3 middle) as the camera rig names them.
BUTTONS = {1: "left", 2: "right", 3: "middle"}
#: The status line and the slider follow the clock at most this often (seconds).
STATUS_EVERY = 0.5
#: A browser's wheel notch is about 100 pixels of deltaY; the window's is one step.
WHEEL_PIXELS = 100.0


def slider_time(t: float, length: float) -> float:
    """Where the slider shows scene time ``t``: as is within [0, length], else where the
    animation's loop is then."""
    return t if 0.0 <= t <= length else t % length


#: Frames sent before the browser has shown one (jupyter_rfb's ``max_buffered_frames``,
#: default 2). Each frame waits on a round trip through the Jupyter server and the
#: browser: with 2 in flight that round trip, not the render, set the rate. Measured with
#: ``benchmarks/bench_notebook.py`` (solar system, 798x498, JupyterLab in headless
#: Chromium on this 2-core machine, other work running, load 2-3): 2 in flight 12.4
#: frames/s dragging and 17.3 playing, 4 in flight 19.3 and 28.4, the drag-to-frame
#: latency the same (106-109 ms median).
FRAMES_AHEAD = 4
#: While the pointer is down (a drag: orbit, pan, zoom), frames are drawn at this part of
#: the cell's size (the browser scales them up) and sent at the view's ``moving_quality``
#: (default its ``quality``: a view of quality 100 sends lossless frames still); the frame
#: drawn when the button is released is at full size and the view's ``quality``, and the
#: lossless PNG that follows it is the picture at rest, as before. Measured with
#: ``benchmarks/bench_notebook.py`` (docs/notebook.md): see there for the figures.
MOVING_SCALE = 0.5


def _check_quality(name: str, value: object) -> None:
    """A JPEG quality as jupyter_rfb takes it (an int from 1 to 100), else one line."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 100:
        raise EngineError(f"{name} {value!r}: expected a whole number from 1 to 100 (the "
                          "JPEG quality of the frames sent)")


class SceneCanvas(RemoteFrameBuffer):
    """The frame buffer: events go to the viewer, frames come from its session."""

    #: The page's acknowledgement of each frame, not echoed back to the page (ipywidgets 8
    #: echoes every change a page makes; this one is only for the kernel's flow control).
    _frame_feedback = Dict({}).tag(sync=True, echo_update=False)

    def __init__(self, viewer: Viewer, **kwargs: Any) -> None:
        self._viewer = weakref.ref(viewer)
        self.frame_bytes: deque[int] = deque(maxlen=60)
        kwargs.setdefault("max_buffered_frames", FRAMES_AHEAD)
        super().__init__(**kwargs)

    def handle_event(self, event: dict) -> None:
        viewer = self._viewer()
        if viewer is not None:
            viewer.on_event(event)

    def get_frame(self) -> np.ndarray | None:
        viewer = self._viewer()
        return None if viewer is None else viewer.next_frame()

    def send(self, content: dict, buffers: list | None = None) -> None:
        # Each frame's compressed image, for the bytes per frame the status line shows.
        if isinstance(content, dict) and content.get("type") == "framebufferdata" and buffers:
            self.frame_bytes.append(len(buffers[0]))
        super().send(content, buffers)


class Viewer(widgets.VBox):
    """``vkengine.notebook.view(scene)``: the scene in the cell, interactive.

    ``session`` is the ``ViewSession`` (camera, clock, options); ``update(scene)`` shows
    another scene (a path, a string of XML, a ``Scene``) keeping the camera; ``close()``
    destroys the view's Vulkan objects. The saved notebook keeps a picture of the first
    frame (image/png) for readers without a kernel.
    """

    def __init__(self, scene: object, size: tuple[int, int] | None = None, *,
                 play: bool = False, quality: int = 80, moving_scale: float = MOVING_SCALE,
                 moving_quality: int | None = None, renderer: Renderer | None = None,
                 device: str | int | None = None, **kwargs: Any) -> None:
        if not (isinstance(moving_scale, int | float) and 0.05 <= moving_scale <= 1.0):
            raise EngineError(f"moving_scale {moving_scale!r}: expected a number from 0.05 "
                              "to 1 (the part of the cell's size drawn while dragging)")
        # Both JPEG qualities before anything is made: a wrong one is a line, not a
        # half-made view (jupyter_rfb's own check comes only once the canvas exists, and
        # the drag's quality only at the first drag).
        _check_quality("quality", quality)
        if moving_quality is not None:
            _check_quality("moving_quality", moving_quality)
        if renderer is None and device is None:
            renderer = shared.shared_renderer()
        self.session = ViewSession(scene, size, renderer=renderer, device=device, **kwargs)
        try:   # past here a failure frees the session (the shared Renderer's target)
            s = self.session
            s.clock.paused = not play
            first = s.frame()
            w, h = s.size
            self.canvas = SceneCanvas(self, css_width=f"{w}px", css_height=f"{h}px",
                                      quality=quality)
            self.play = widgets.ToggleButton(value=play, icon="pause" if play else "play",
                                             tooltip="play / pause (Space)",
                                             layout=widgets.Layout(width="3em"))
            self.slider = widgets.FloatSlider(value=slider_time(s.clock.time, s.length), min=0.0,
                                              max=s.length, step=1.0 / s.clock.fps,
                                              description="time", readout_format=".2f",
                                              continuous_update=True,
                                              layout=widgets.Layout(width="45%"))
            self.status = widgets.Label(value="")
            self.error = widgets.Label(value="", style={"text_color": "#c00000"})
            super().__init__([self.canvas, widgets.HBox([self.play, self.slider, self.status]),
                              self.error])
            for part, name in ((self, "view"), (self.play, "play"), (self.slider, "time"),
                            (self.status, "status"), (self.error, "error")):
                part.add_class(f"vkengine-{name}")   # for the page's tests and style sheets
            self._snapshot = png_bytes(first)
            self._drawn: deque[float] = deque(maxlen=120)
            self._status_at = 0.0
            self._syncing = False
            self._press: tuple[float, float, str] | None = None
            self.quality, self.moving_scale, self.moving_quality = \
                quality, float(moving_scale), quality if moving_quality is None else moving_quality
            self._reduced = False   # the last frame drawn was a smaller one of a drag
            self.input_at: float | None = None
            self.latencies: deque[float] = deque(maxlen=120)
            self.play.observe(self._on_play, names="value")
            self.slider.observe(self._on_slider, names="value")
            shared.opened(self)
            self._poll_handle: asyncio.TimerHandle | None = None
            self._schedule_poll()
        except BaseException:
            self.session.close()
            raise

    # -- output that stays in the saved notebook -------------------------------------------

    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        bundle = super()._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        if isinstance(data, dict):
            data["image/png"] = base64.b64encode(self._snapshot).decode("ascii")
        return bundle

    def snapshot(self) -> bytes:
        """The picture shown now, as PNG bytes."""
        last = self.session.last
        return png_bytes(last) if last is not None else self._snapshot

    # -- frames -----------------------------------------------------------------------------

    def next_frame(self) -> np.ndarray | None:
        s = self.session
        if s.closed:
            return None
        moving = self._press is not None
        # While the pointer is down: a smaller frame, and the lossy quality of a drag.
        self.canvas.quality = self.moving_quality if moving else self.quality
        frame = s.frame(self.moving_scale if moving else 1.0)
        self._reduced = moving and self.moving_scale < 1.0
        now = time.perf_counter()
        self._drawn.append(now)
        if self.input_at is not None:
            self.latencies.append(now - self.input_at)
            self.input_at = None
        if not s.clock.paused:
            self.canvas.request_draw()   # the next frame as soon as the browser takes it
        # The status line at most every STATUS_EVERY while moving (each change is a message
        # the page lays out), and on the frame that ends a move.
        if now - self._status_at >= STATUS_EVERY or (s.clock.paused and not moving):
            self._status_at = now
            self._show_status()
        return frame

    def fps(self) -> float:
        """Frames drawn per second over the last two seconds (0 when idle)."""
        now = time.perf_counter()
        recent = [t for t in self._drawn if now - t <= 2.0]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(recent[-1] - recent[0], 1e-6)

    def bytes_per_frame(self) -> float:
        sent = self.canvas.frame_bytes
        return sum(sent) / len(sent) if sent else 0.0

    def _show_status(self) -> None:
        s = self.session
        w, h = s.size
        fps = self.fps()
        parts = [f"{fps:.1f} frames/s" if fps else "idle", f"{w}x{h}",
                 f"{self.bytes_per_frame() / 1000:.0f} kB/frame", f"t {s.clock.time:.2f} s"]
        if s.message:
            parts.append(s.message)
        self.status.value = "  ·  ".join(parts)
        self.error.value = s.error or ""
        self._syncing = True
        try:
            self.slider.value = slider_time(s.clock.time, s.length)
            self.play.value = not s.clock.paused
            self.play.icon = "play" if s.clock.paused else "pause"
        finally:
            self._syncing = False

    # -- input ------------------------------------------------------------------------------

    def on_event(self, event: dict) -> None:
        kind = event.get("type") or event.get("event_type")
        s = self.session
        if kind == "close" or s.closed:   # the widget's model closed (in the kernel or page)
            self.close()
            return
        if kind == "resize":
            s.resize(event["width"], event["height"])
        elif kind == "pointer_down":
            name = BUTTONS.get(event.get("button", 0))
            if name == "left" and "Shift" in event.get("modifiers", ()):
                name = "middle"   # shift-drag pans, for touchpads without a middle button
            self._press = (event["x"], event["y"], name) if name else None
            return
        elif kind == "pointer_up":
            self._press = None
            if self._reduced:   # the picture at rest: the full size, the view's quality
                self.canvas.request_draw()
            return
        elif kind == "pointer_move":
            if self._press is None:
                return
            x0, y0, name = self._press
            self._press = (event["x"], event["y"], name)
            s.drag(name, event["x"] - x0, event["y"] - y0)
        elif kind == "wheel":
            s.scroll(-float(event.get("dy", 0.0)) / WHEEL_PIXELS)
        elif kind == "key_down":
            if not s.key(str(event.get("key", ""))):
                return
            self._show_status()
        else:
            return
        if self.input_at is None:
            self.input_at = time.perf_counter()
        self.canvas.request_draw()

    def _on_play(self, change: dict) -> None:
        if self._syncing:
            return
        s = self.session
        s.clock.paused = not change["new"]
        s.message = "running" if change["new"] else "paused"
        self.play.icon = "pause" if change["new"] else "play"
        self.canvas.request_draw()

    def _on_slider(self, change: dict) -> None:
        if self._syncing:
            return
        self.session.set_time(float(change["new"]))
        if self.input_at is None:
            self.input_at = time.perf_counter()
        self.canvas.request_draw()

    # -- live editing -----------------------------------------------------------------------

    def _schedule_poll(self) -> None:
        if self.session.watch is None or self.session.closed:
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:   # not in a kernel: poll() by hand
            return
        self._poll_handle = loop.call_later(WATCH_INTERVAL, self._poll_tick)

    def _poll_tick(self) -> None:
        self.poll()
        self._schedule_poll()

    def poll(self) -> bool:
        """Reload the scene file if it changed; True when it was looked at anew."""
        if self.session.poll():
            self._after_load()
            return True
        return False

    def update(self, scene: object) -> bool:
        """Show ``scene`` (a path, a string of XML, a ``Scene``) instead, keeping the
        camera, clock and toggles; on an error the last picture stays and the error line
        says why (False then)."""
        ok = self.session.reload(scene)
        self._after_load()
        return ok

    def _after_load(self) -> None:
        s = self.session
        self._syncing = True   # a shorter slider moves its value: not a user's change
        try:
            self.slider.max = s.length
            self.slider.value = slider_time(s.clock.time, s.length)
        finally:
            self._syncing = False
        self.error.value = s.error or ""
        self.canvas.request_draw()

    # -- the end ----------------------------------------------------------------------------

    def close(self) -> None:
        """Close the widget and destroy its Vulkan objects (idempotent)."""
        # Refused before its session was made, or failed after (__init__ closed it then).
        if "session" not in self.__dict__ or self.session.closed:
            return
        if self._poll_handle is not None:
            self._poll_handle.cancel()
            self._poll_handle = None
        shared.closed(self)
        self.session.close()
        for w in (self.canvas, self.play, self.slider, self.status, self.error):
            w.close()
        super().close()


__all__ = ["SceneCanvas", "Viewer", "slider_time"]
