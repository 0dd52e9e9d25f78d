"""The kernel's side of a notebook view, without Jupyter: the scene (a file, a string of
XML or a ``Scene``), its render target at the cell's size, the window's camera rig, clock
and toggles (``vkengine.controls``), and live reload of a file. ``widget.py`` wires it to
the browser; tests and ``benchmarks/bench_notebook.py`` drive it directly."""

from __future__ import annotations

import os
import time
from contextlib import ExitStack
from typing import TYPE_CHECKING

import numpy as np

from ..api import Renderer, check_size, check_time, render_options
from ..controls import CameraRig, SceneClock, cycle_polygon, step_clock
from ..errors import EngineError
from ..scene import Scene, load_scene, load_scene_text
from ..window.reload import WATCH_INTERVAL, ReloadWatcher, scene_files

if TYPE_CHECKING:
    from ..modes import PolygonMode
    from ..rendering.renderer import RenderOptions

#: Sizes in the cell are kept within this (a huge browser window renders no 8K frames).
MAX_SIZE = (3840, 2160)
#: How long the time slider runs when the scene does not say (no animation).
STILL_LENGTH = 10.0
#: The slider runs at most this long (a rotation of a day would make it useless).
MAX_LENGTH = 600.0


def is_xml_text(source: object) -> bool:
    """A string that is the scene itself rather than a path: it starts with ``<``."""
    return isinstance(source, str) and source.lstrip().startswith("<")


def load_source(source: object) -> Scene:
    """A ``Scene`` from a path, a string of XML (paths relative to the working folder) or
    a ``Scene``; ``EngineError`` (one line) otherwise."""
    if isinstance(source, Scene):
        return source
    if is_xml_text(source):
        assert isinstance(source, str)
        scene = load_scene_text(source)
    elif isinstance(source, str | os.PathLike):
        scene = load_scene(source)
    else:
        raise EngineError(f"scene must be a path, a string of XML or a vkengine.scene.Scene, "
                          f"got {type(source).__name__}")
    scene.log_warnings()   # on the vkengine logger, as render() and the window do
    return scene


def animation_length(scene: Scene) -> float:
    """The length of the time slider: the longest period of the scene's rotations and
    curves (everything loops by then, or the slowest loop has turned once)."""
    prog = scene.program
    periods = [float(p) for table in (prog.rotations, prog.curves) for p in table["period"]]
    longest = max(periods, default=0.0)
    if not scene.animated or not longest > 0:
        return STILL_LENGTH
    return min(longest, MAX_LENGTH)


OPTIONS = ("axes", "paths", "normals", "shading", "polygon", "samples", "lod")


def checked_options(options: dict[str, object]) -> RenderOptions:
    """The render options of ``vkengine.render`` as ``RenderOptions``; a keyword that is
    none of them is a one-line ``EngineError``."""
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise EngineError(f"unknown option {unknown[0]!r}; the render options are "
                          f"{', '.join(OPTIONS)}")
    return render_options(**options)   # type: ignore[arg-type]


def fit_size(width: int, height: int, box: tuple[int, int] = (800, 500)) -> tuple[int, int]:
    """``width`` x ``height`` made smaller to fit ``box`` (the default cell size)."""
    k = min(1.0, box[0] / width, box[1] / height)
    return max(int(width * k), 1), max(int(height * k), 1)


class ViewSession:
    """One view of a scene: ``frame()`` is the next picture, ``drag``/``scroll``/``key``
    move the camera, the clock and the toggles as the window's mouse and keys do.

    ``renderer``: a ``vkengine.Renderer`` shared with other views (not closed here); None
    makes one of its own on ``device``, closed with the view.
    """

    def __init__(self, scene: object, size: tuple[int, int] | None = None, *,
                 time: float = 0.0, fps: float = 30.0, watch: bool = True,
                 renderer: Renderer | None = None, device: str | int | None = None,
                 **options: object) -> None:
        self.options = checked_options(options)
        self.source = scene
        self.scene = load_source(scene)
        self.size = check_size(size) or fit_size(self.scene.width, self.scene.height)
        self.clock = SceneClock(check_time(time), fps)
        self.camera = CameraRig(self.scene.camera)
        self.own = renderer is None
        self.renderer = Renderer(device) if renderer is None else renderer
        self.error: str | None = None
        self.message = ""
        self.last: np.ndarray | None = None
        # Render targets by size: the cell's and the smaller one drawn while the pointer
        # is down (a drag switches between them each time: made once, kept until the
        # scene or the cell's size changes).
        self._targets: dict[tuple[int, int], tuple[ExitStack, object]] = {}
        self._built: Scene | None = None
        path = self.source if isinstance(self.source, str | os.PathLike) and not \
            is_xml_text(self.source) else None
        self.watch = ReloadWatcher(scene_files(self.scene)) if watch and path else None
        self._clock_at = _now()
        self.closed = False

    # -- the picture ------------------------------------------------------------------------

    @property
    def length(self) -> float:
        return animation_length(self.scene)

    def resize(self, width: float, height: float) -> None:
        """The cell's new size in pixels (kept within ``MAX_SIZE`` and the device's)."""
        most = self.renderer.context.max_target_size
        w, h = min(MAX_SIZE[0], most[0]), min(MAX_SIZE[1], most[1])
        self.size = (min(max(int(width), 1), w), min(max(int(height), 1), h))

    def scaled(self, scale: float) -> tuple[int, int]:
        """``size`` times ``scale`` (at least 1x1; ``size`` itself at 1)."""
        w, h = self.size
        if scale >= 1.0:
            return w, h
        return max(round(w * scale), 1), max(round(h * scale), 1)

    def _target_for(self, size: tuple[int, int] | None = None) -> object:
        size = size or self.size
        if self._built is not self.scene:
            self._release()
        if size not in self._targets:
            for old in [s for s in self._targets if s != self.size]:   # at most two
                self._targets.pop(old)[0].close()
            stack = ExitStack()
            off = stack.enter_context(self.renderer.target(self.scene, size, self.options))
            self._targets[size] = (stack, off)
            self._built = self.scene
        return self._targets[size][1]

    def frame(self, scale: float = 1.0) -> np.ndarray:
        """The scene now, as (H, W, 4) uint8, at ``size`` (times ``scale``, for the frames
        drawn while the pointer is down); the clock advances while it runs. A view that
        cannot draw (its scene's files broken since) gives the last picture."""
        if self.closed:
            raise EngineError("this view was closed")
        now = _now()
        self.clock.advance(now - self._clock_at)
        self._clock_at = now
        try:
            off = self._target_for(self.scaled(scale))
        except EngineError as exc:
            self._release()
            self.error = str(exc)
            if self.last is None:
                raise
            return self.last
        off.view = self.camera.view(self.scene.camera)   # type: ignore[attr-defined]
        picture = off.draw(self.clock.time, read=True)   # type: ignore[attr-defined]
        if scale >= 1.0:
            self.last = picture   # the picture at rest (snapshot(), and after an error)
        return picture

    # -- the controls ---------------------------------------------------------------------

    def drag(self, button: str, dx: float, dy: float) -> None:
        """A mouse move of (dx, dy) pixels with ``button`` ("left", "right", "middle")."""
        self.camera.drag(button, dx, dy)

    def scroll(self, steps: float) -> None:
        """The wheel: positive steps zoom in (as the window's wheel up)."""
        self.camera.scroll(steps)

    def set_time(self, t: float) -> None:
        self.clock.time = check_time(t)

    def key(self, name: str) -> bool:
        """A key of the window's (``keys.KEYS``) by its character; False when the
        notebook has no such key. What it did is in ``message``."""
        opts, clock = self.options, self.clock
        k = name.lower() if len(name) == 1 else name
        if k in ("a", "p", "n"):
            attr = {"a": "axes", "p": "paths", "n": "normals"}[k]
            setattr(opts, attr, not getattr(opts, attr))
            self.message = f"{attr} {'on' if getattr(opts, attr) else 'off'}"
        elif k == "f":
            self.message = cycle_polygon(opts, self._polygon(), self._polygon_modes(),
                                         self.renderer.device_name)
        elif k == " ":
            clock.paused = not clock.paused
            self.message = "paused" if clock.paused else "running"
        elif k == "r":
            self.camera.reset(self.scene.camera)
            self.message = "the scene's camera"
        elif k in ("+", "=", "-"):
            clock.speed *= 0.5 if k == "-" else 2.0
            self.message = f"time speed x{clock.speed:g}"
        elif k in ("[", "]"):
            self.message = step_clock(clock, -1 if k == "[" else 1)
        else:
            return False
        return True

    def _polygon(self) -> PolygonMode:
        if self.options.polygon:
            return self.options.polygon
        return "fill" if self.scene.has_lights else "line"

    def _polygon_modes(self) -> list[PolygonMode]:
        from ..gpu.choices import polygon_modes

        return list(polygon_modes(self.renderer.context.limits))

    # -- live editing -----------------------------------------------------------------------

    def poll(self, now: float | None = None) -> bool:
        """Reload a scene file that changed (``WATCH_INTERVAL`` polling); True when the
        picture or the error line changed."""
        if self.watch is None or self.closed:
            return False
        if not self.watch.poll(_now() if now is None else now):
            return False
        self.reload()
        return True

    def reload(self, source: object | None = None) -> bool:
        """Load the scene again (from ``source`` when given: a new path, string or
        ``Scene``) and draw it from now on, keeping the camera unless it was never moved,
        the clock and the toggles. On any error the last good scene stays and ``error``
        says why; False then."""
        src = self.source if source is None else source
        scene = None
        try:
            scene = load_source(src)
            self._show(scene)
        except EngineError as exc:
            if self.watch is not None:   # a scene that loaded names the files to fix
                self.watch.watch(scene_files(scene or self.scene))
            self.error = str(exc)
            return False
        self.source = src
        self.camera.adopt(scene.camera)
        if self.watch is not None:
            self.watch.watch(scene_files(scene))
        self.error = None
        return True

    def _show(self, scene: Scene) -> None:
        """Draw ``scene`` from now on; where its target cannot be made (a model or texture
        file that cannot be used), the scene before stays and the error is raised."""
        old = self.scene
        self._release()   # the caches refresh changed files only with no target open
        self.scene = scene
        try:
            self._target_for()
        except EngineError:
            self._release()
            self.scene = old
            raise

    # -- the end ----------------------------------------------------------------------------

    def _release(self) -> None:
        while self._targets:
            self._targets.popitem()[1][0].close()
        self._built = None

    def close(self) -> None:
        """Destroy the render target (and the Renderer where the view made its own);
        idempotent."""
        if self.closed:
            return
        self.closed = True
        self._release()
        if self.own:
            self.renderer.close()


def _now() -> float:
    return time.perf_counter()


__all__ = ["MAX_SIZE", "STILL_LENGTH", "WATCH_INTERVAL", "ViewSession", "animation_length",
           "fit_size", "is_xml_text", "load_source"]
