"""The Python API.

* ``render(path, time=0.0, size=None, ...) -> (H, W, 4) uint8``: one picture, one call.
* ``Renderer(device=None)``: a context manager that keeps the Vulkan context and the GPU
  copies of models and textures between renders (many scenes, many time samples).
* ``write_image(path, pixels)``: PNG, JPEG, BMP, TIFF, WebP or GIF by the path's extension
  (``write_png`` is the same function under its old name); it and the other writers live
  in ``vkengine.io`` and are re-exported here.
"""

from __future__ import annotations

import math
import numbers
import os
import threading
import weakref
from collections.abc import Generator, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypedDict, Unpack

import numpy as np

from . import modes
from .arguments import SHOWN, fs_path, shown, shown_size
from .errors import EngineError, SceneError, vulkan_errors
from .interrupts import uninterrupted
from .io import (
    IMAGE_FORMATS,
    check_image_size,
    check_output,
    check_output_file,
    check_output_folder,
    check_pixels,
    gif_durations,
    image_format,
    make_output_folder,
    write_gif,
    write_image,
    write_png,
    write_video,
)
from .modes import PolygonMode, Shading

if TYPE_CHECKING:
    from .gpu.context import Context
    from .rendering.caches import ReloadingMeshCache, ReloadingTextureCache
    from .rendering.offscreen import OffscreenRenderer
    from .rendering.renderer import RenderOptions
    from .scene import Scene

SHADINGS = modes.SHADINGS
#: A path as ``open()`` takes it.
PathArg = str | bytes | os.PathLike[str] | os.PathLike[bytes]
POLYGONS = modes.POLYGON_MODES

# The writers and output checks (``vkengine.io``) are re-exported: ``vkengine.api.write_image``
# and ``check_image_size`` are documented under this name.
__all__ = ["IMAGE_FORMATS", "POLYGONS", "SHADINGS", "CacheInfo", "RenderArgs", "Renderer",
           "check_image_size",
           "check_output", "check_output_file", "check_output_folder", "check_pixels",
           "check_size", "check_time", "gif_durations", "image_format", "make_output_folder",
           "render", "render_options", "write_gif", "write_image", "write_png",
           "write_video"]


# -- the checks of the API's arguments ----------------------------------------------------

def check_size(size: object) -> tuple[int, int] | None:
    """``size`` as (width, height) of positive ints, or None; one-line ``EngineError``."""
    if size is None:
        return None
    if (not isinstance(size, Sequence | np.ndarray) or isinstance(size, str)
            or len(size) != 2
            or not all(isinstance(v, numbers.Integral) and not isinstance(v, bool)
                       for v in size)):
        raise EngineError(f"size must be (width, height), two integers; got {size!r}")
    w, h = int(size[0]), int(size[1])
    if w < 1 or h < 1:
        raise EngineError(f"size {shown_size(w, h)}: width and height must be at least 1")
    if max(w, h) >= 10**SHOWN:   # too long to quote: the device's check names the rest
        raise EngineError(f"size {shown_size(w, h)}: larger than any device renders")
    return w, h


def check_time(t: object) -> float:
    """``t`` as float seconds; one-line ``EngineError`` unless a finite real number (an
    int too large for a float, 10**400, included)."""
    if isinstance(t, numbers.Real) and not isinstance(t, bool):
        try:
            seconds = float(t)
        except (OverflowError, ValueError, TypeError):
            seconds = math.inf
        if math.isfinite(seconds):
            return seconds
    raise EngineError(f"time must be a finite number of seconds, got {shown(t)}")


class RenderArgs(TypedDict, total=False):
    """The keyword options of ``Renderer.frames`` (those of ``render_options``)."""

    axes: bool
    paths: bool
    normals: bool
    shading: Shading
    polygon: PolygonMode | None
    samples: int | None
    lod: bool


def render_options(*, axes: bool = False, paths: bool = False, normals: bool = False,
                   shading: Shading = "phong", polygon: PolygonMode | None = None,
                   samples: int | None = None, lod: bool = True) -> RenderOptions:
    """A checked ``RenderOptions``; unknown values are one-line ``EngineError``s."""
    from .rendering.renderer import RenderOptions

    shading = modes.choice(shading, SHADINGS,
                           f"shading {shading!r}: expected one of {', '.join(SHADINGS)}")
    if polygon is not None:
        polygon = modes.choice(polygon, POLYGONS,
                               f"polygon {polygon!r}: expected one of {', '.join(POLYGONS)} "
                               "(or None: fill when lit, line when unlit)")
    if samples is not None and (not isinstance(samples, numbers.Integral)
                                or isinstance(samples, bool) or not 1 <= samples <= 64):
        raise EngineError(f"samples {shown(samples)}: expected a positive integer (at most "
                          "64, Vulkan's largest count) or None")
    if not isinstance(lod, bool):
        raise EngineError(f"lod {lod!r}: expected True or False")
    return RenderOptions(shading=shading, axes=bool(axes), paths=bool(paths),
                         normals=bool(normals), polygon=polygon,
                         samples=None if samples is None else int(samples), lod=lod)


# -- the persistent renderer ----------------------------------------------------------------

@dataclass
class CacheInfo:
    """What a ``Renderer`` holds on the GPU, and how many uploads it has done so far."""

    meshes: int
    mesh_uploads: int
    textures: int        # including the 1x1 white texture of untextured models
    texture_uploads: int


class _Held:
    """What a ``Renderer`` holds: its context and caches (made on first use), the render
    targets of its open ``target()`` blocks, its open ``frames()`` iterators and its lock.
    Nothing here refers to the ``Renderer``, so that its finalizer can free this once it
    is gone."""

    def __init__(self) -> None:
        self.ctx: Context | None = None
        self.meshes: ReloadingMeshCache | None = None
        self.textures: ReloadingTextureCache | None = None
        # The render targets of target() blocks, by key: (a weak reference to the block's
        # token, the target). A block destroys its own at its end; one whose end was cut
        # short (a Ctrl-C at its first bytecode) is destroyed when its token dies.
        self.targets: dict[int, tuple[weakref.ref[object], OffscreenRenderer]] = {}
        # The thread rule: every use of the context (render, each step of a frames()
        # iterator, close, cache_info) holds this lock, so threads sharing one Renderer
        # take turns; Vulkan's queue and pools must not be used by two threads at once.
        self.lock = threading.RLock()
        self.iterators: weakref.WeakSet[_Frames] = weakref.WeakSet()

    @property
    def live(self) -> int:
        """The target() blocks open now."""
        return sum(1 for ref, _ in self.targets.values() if ref() is not None)

    def drop(self, key: int) -> None:
        """Destroy the target of block ``key`` if it is still there."""
        with uninterrupted(), self.lock:
            entry = self.targets.pop(key, None)
            if entry is not None:
                entry[1].destroy()

    def sweep(self) -> None:
        """Destroy the targets of blocks that ended without doing it."""
        with uninterrupted(), self.lock:
            for key, (ref, _) in list(self.targets.items()):
                if ref() is None:
                    self.drop(key)

    def close(self) -> None:
        """``Renderer.close``: a Ctrl-C meanwhile is raised once all is destroyed."""
        with uninterrupted(), self.lock:
            for it in list(self.iterators):
                it._end("the Renderer was closed while this frames() iterator was open")
            self.sweep()
            if self.live:
                raise EngineError("Renderer.close(): a target() block is still open; close "
                                  "the Renderer after it")
            if self.ctx is None:
                return
            ctx, meshes, textures = self.ctx, self.meshes, self.textures
            self.ctx = self.meshes = self.textures = None
            assert meshes is not None and textures is not None  # made with the context
            try:
                ctx.wait_idle()
                textures.destroy()
                meshes.destroy()
            finally:
                ctx.destroy()


class _Block:
    """The token of one ``Renderer.target`` block (see ``_Held.targets``)."""


def _release(held: _Held) -> None:
    """The finalizer of a ``Renderer`` (``weakref.finalize``: when it is collected without
    ``close()``, or at the interpreter's exit): its context and caches are destroyed. An
    open ``target()`` block (at exit, in another thread) keeps them: nothing is freed
    under a render."""
    with held.lock:
        if held.live == 0:
            held.close()


class Renderer:
    """A Vulkan context kept between renders, with shared mesh and texture caches.

    ::

        with vkengine.Renderer() as r:
            for t in (0.0, 0.5, 1.0):
                rgba = r.render("scene.xml", time=t, size=(640, 480))  # (H, W, 4) uint8

    Scenes that name the same model file share one GPU mesh (and one texture per image
    file); a file changed on disk since its upload is read again. ``device`` is an index
    or part of a device name (default: ``VKENGINE_DEVICE``, else a GPU, else lavapipe).
    The context is created on the first render. A Renderer dropped without ``close()``
    is closed when it is collected (or at exit).
    """

    def __init__(self, device: str | int | None = None) -> None:
        if device is not None and (not isinstance(device, str | numbers.Integral)
                                   or isinstance(device, bool)):
            raise EngineError("device must be an index (vkengine --list-devices) or part of "
                              f"a device name, got {type(device).__name__}")
        if isinstance(device, numbers.Integral) and abs(int(device)) >= 2**31:
            raise EngineError(f"device {shown(device)}: no such device index (see "
                              "vkengine --list-devices)")
        self.device = None if device is None else str(device)
        self._held = _Held()
        self._lock = self._held.lock
        weakref.finalize(self, _release, self._held)

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the open ``frames()`` iterators (their render targets destroyed; a later
        ``next()`` raises ``EngineError``), then destroy the caches and the context
        (idempotent; a later render creates a new context)."""
        self._held.close()

    @property
    def context(self) -> Context:
        """The ``vkengine.gpu.context.Context``, created on first use."""
        held = self._held
        with held.lock:
            if held.ctx is None:
                from .gpu.context import create_context
                from .rendering.caches import ReloadingMeshCache, ReloadingTextureCache

                with uninterrupted():   # no Ctrl-C between an object made and its owner
                    ctx, _ = create_context(device=self.device)
                    held.ctx = ctx
                    held.meshes = ReloadingMeshCache(ctx)
                    held.textures = ReloadingTextureCache(ctx)
            return held.ctx

    def _caches(self) -> tuple[Context, ReloadingMeshCache, ReloadingTextureCache]:
        """The context and its mesh and texture caches, created on first use."""
        ctx = self.context
        held = self._held
        assert held.meshes is not None and held.textures is not None  # made with ctx
        return ctx, held.meshes, held.textures

    @property
    def device_name(self) -> str:
        return self.context.device_name

    def cache_info(self) -> CacheInfo:
        held = self._held
        with held.lock:
            if held.ctx is None:
                return CacheInfo(0, 0, 0, 0)
            assert held.meshes is not None and held.textures is not None  # made with it
            return CacheInfo(len(held.meshes), held.meshes.uploads, len(held.textures),
                             held.textures.uploads)

    @staticmethod
    def load(scene: PathArg | Scene) -> Scene:
        """A ``Scene`` from a path (loaded) or a ``Scene`` (as is)."""
        from .scene import Scene, load_scene

        if isinstance(scene, Scene):
            return scene
        if not isinstance(scene, str | bytes | os.PathLike):
            raise EngineError(f"scene must be a path or a vkengine.scene.Scene, got "
                              f"{type(scene).__name__}")
        path = fs_path(scene, "scene", nul_ok=True)   # as open() takes it
        if "\0" in str(path):   # a SceneError, as load_scene's; the name escaped
            raise SceneError(f"{shown(str(path))}: the file name contains a NUL byte")
        return load_scene(path)

    @contextmanager
    def target(self, scene: Scene, size: tuple[int, int] | None = None,
               options: RenderOptions | None = None) -> Iterator[OffscreenRenderer]:
        """An ``OffscreenRenderer`` for ``scene`` (a ``Scene``) at ``size`` (default the
        scene's window) sharing this renderer's caches; destroyed when the block ends.

        A Ctrl-C while it is made or destroyed is raised once that is done (the target
        then destroyed): nothing is left half made or freed while the GPU uses it."""
        from .rendering.offscreen import OffscreenRenderer

        size = check_size(size) or (scene.width, scene.height)
        held = self._held
        token = _Block()   # alive as long as this block's frame
        key = id(token)
        try:
            # Set-up and tear-down hold the lock, the block itself does not: the target
            # belongs to the thread that made it (a frames() iterator takes the lock per
            # step).
            with uninterrupted(), held.lock:
                held.sweep()
                # OffscreenRenderer checks the size against the device
                ctx, meshes, textures = self._caches()
                if not held.targets:   # no draw in flight may use a mesh being replaced
                    meshes.refresh(scene.model_files)
                    textures.refresh(m.texture for m in scene.materials)
                with _vulkan_errors(scene, size):
                    off = OffscreenRenderer(ctx, scene, *size, options, meshes=meshes,
                                            textures=textures)
                held.targets[key] = (weakref.ref(token, lambda _: held.drop(key)), off)
            with _vulkan_errors(scene, size):
                yield off
        finally:
            held.drop(key)

    def render(self, scene: PathArg | Scene, time: float = 0.0,
               size: tuple[int, int] | None = None, *, axes: bool = False,
               paths: bool = False, normals: bool = False, shading: Shading = "phong",
               polygon: PolygonMode | None = None, samples: int | None = None,
               lod: bool = True) -> np.ndarray:
        """Render ``scene`` (path or ``Scene``) at scene time ``time`` (seconds).

        ``size`` is (width, height), default the scene's window; ``lod`` False draws every
        model in full (see ``--lod``). Returns (H, W, 4) uint8 RGBA. Raises ``EngineError``
        (one line) for bad arguments, scenes, models, devices.
        """
        with self._lock:
            frames = self.frames(scene, [time], size, axes=axes, paths=paths,
                                 normals=normals, shading=shading, polygon=polygon,
                                 samples=samples, lod=lod)
            try:
                return next(frames)
            finally:
                frames.close()   # destroys the render target now, not when collected

    def frames(self, scene: PathArg | Scene, times: Iterable[float],
               size: tuple[int, int] | None = None, **options: Unpack[RenderArgs]
               ) -> _Frames:
        """(H, W, 4) uint8 renders of ``scene`` at each of ``times``, one GPU set-up for
        all; ``options`` as for ``render``. The arguments are checked and the scene loaded
        now (a scene read from a path logs its warnings: vkengine/log.py); the target is
        made at the first ``next()``. ``close()`` on the iterator, or
        on the Renderer, destroys it; after the Renderer's, ``next()`` raises
        ``EngineError``. A ``KeyboardInterrupt`` (Ctrl-C) while a frame is drawn or
        waited for ends the iterator, its target destroyed once the GPU is done."""
        if not isinstance(times, Iterable):
            raise EngineError("times must be an iterable of numbers (seconds), got "
                              f"{type(times).__name__}")
        unknown = sorted(set(options) - set(RenderArgs.__annotations__))
        if unknown:
            raise EngineError(f"Renderer.frames(): unknown option {shown(unknown[0])} "
                              f"(options: {', '.join(RenderArgs.__annotations__)})")
        checked = [check_time(t) for t in times]
        size = check_size(size)
        opts = render_options(**options)
        loaded = self.load(scene)
        if loaded is not scene:   # read here: its warnings told (logged, vkengine/log.py)
            loaded.log_warnings()
        it = _Frames(self._lock, self._frames(loaded, checked, size, opts))
        with self._lock:
            self._held.iterators.add(it)
        return it

    def _frames(self, scene: Scene, times: list[float], size: tuple[int, int] | None,
                opts: RenderOptions) -> Generator[np.ndarray, None, None]:
        with self.target(scene, size, opts) as off:
            for t in times:   # target() makes a Vulkan error here one line too
                yield off.draw(t, read=True)


def _close_frames(lock: threading.RLock, gen: Generator[np.ndarray, None, None]) -> None:
    """Close a ``frames()`` generator (its target destroyed), under the Renderer's lock:
    never beside another thread's render."""
    with uninterrupted(), lock:
        gen.close()


class _Frames:
    """The iterator ``Renderer.frames`` returns: each step holds the Renderer's lock, and
    ``Renderer.close()`` ends it (``_end``), its render target destroyed at once. One
    dropped unfinished is closed by its finalizer (``weakref.finalize``)."""

    def __init__(self, lock: threading.RLock, gen: Generator[np.ndarray, None, None]
                 ) -> None:
        self._lock, self._gen = lock, gen
        self._ended: str | None = None
        self._done = False
        self._close = weakref.finalize(self, _close_frames, lock, gen)

    def __iter__(self) -> _Frames:
        return self

    def __next__(self) -> np.ndarray:
        with self._lock:
            if self._ended is not None:
                raise EngineError(f"Renderer.frames(): {self._ended}")
            try:
                return next(self._gen)
            except BaseException:
                self._done = True   # exhausted or failed: the generator is finished
                raise

    def close(self) -> None:
        """Destroy the render target now (the iterator then stops)."""
        self._done = True
        self._close()   # once: a later call does nothing

    def _end(self, why: str) -> None:
        if not self._done:
            self._ended = why
        self.close()


@contextmanager
def _vulkan_errors(scene: Scene, size: tuple[int, int]) -> Iterator[None]:
    """The binding raises one class per VkResult: make it one line naming the request."""
    with vulkan_errors(lambda exc: EngineError(
            f"{scene.path}: Vulkan error {type(exc).__name__} rendering {size[0]}x{size[1]}")):
        yield


def render(path: PathArg, time: float = 0.0,
           size: tuple[int, int] | None = None,
           *, axes: bool = False, paths: bool = False, normals: bool = False,
           shading: Shading = "phong", polygon: PolygonMode | None = None,
           samples: int | None = None, lod: bool = True,
           device: str | int | None = None) -> np.ndarray:
    """Render the scene file at ``path`` for scene time ``time`` (seconds), once.

    ``size`` is (width, height); default the scene's window. ``samples`` is the MSAA count
    (default 4 on a GPU, 1 on lavapipe). Returns (H, W, 4) uint8 RGBA. Raises
    ``EngineError`` (one-line message) for bad arguments, scenes, models or devices.
    Rendering many pictures? ``Renderer`` keeps the context and the models between them.
    """
    # Renderer.frames checks the arguments and loads the scene before it creates the
    # context: a mistake costs no Vulkan.
    with Renderer(device) as r:
        return r.render(path, time, size, axes=axes, paths=paths, normals=normals,
                        shading=shading, polygon=polygon, samples=samples, lod=lod)
