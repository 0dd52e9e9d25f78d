"""The Python API.

* ``render(path, time=0.0, size=None, ...) -> (H, W, 4) uint8``: one picture, one call.
* ``Renderer(device=None)``: a context manager that keeps the Vulkan context and the GPU
  copies of models and textures between renders (many scenes, many time samples).
* ``write_image(path, pixels)``: PNG, JPEG, BMP, TIFF, WebP or GIF by the path's extension
  (``write_png`` is the same function under its old name).
"""

from __future__ import annotations

import errno
import math
import numbers
import os
import sys
import threading
import weakref
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import EngineError, is_vulkan_error

# Extension -> Pillow format name. JPEG and BMP have no alpha channel (it is dropped: the
# engine's renders are opaque anyway); GIF gets a 256-colour palette.
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".bmp": "BMP",
                 ".tif": "TIFF", ".tiff": "TIFF", ".webp": "WEBP", ".gif": "GIF"}
_NO_ALPHA = ("JPEG", "BMP", "GIF")
# PNG at zlib level 3: a textured 512x512 render in ~25 ms instead of ~115 ms at Pillow's
# default 6, for a file ~5 % larger (a batch of renders is otherwise half PNG encoding).
_SAVE_OPTIONS = {"PNG": {"compress_level": 3}, "JPEG": {"quality": 95},
                 "WEBP": {"lossless": True}, "TIFF": {"compression": "tiff_deflate"}}
# The largest side each format can hold (its header's fields, or its encoder's limit):
# refused by ``check_image_size`` before anything is rendered or encoded.
FORMAT_LIMITS = {"WEBP": ("WebP", 16383), "GIF": ("GIF", 65535), "JPEG": ("JPEG", 65500)}
# --fps / a window's fps: its frame time 1/fps must be finite and at most this (one frame
# an hour); a frame rate of more than a million frames/s is a typo too.
MAX_FRAME_TIME = 3600.0
MAX_FPS = 1e6
SHADINGS = ("phong", "gouraud")
POLYGONS = ("fill", "line", "point")


def image_format(path: str | Path) -> str:
    """The Pillow format for ``path``'s extension; ``EngineError`` listing the supported
    extensions for any other (so no file ever holds PNG bytes under a ``.xyz`` name)."""
    ext = Path(path).suffix.lower()
    fmt = IMAGE_FORMATS.get(ext)
    if fmt is None:
        what = f"extension {ext!r}" if ext else "no extension"
        raise EngineError(f"{path}: {what} is not an image format the engine writes "
                          f"(supported: {', '.join(IMAGE_FORMATS)})")
    return fmt


def check_image_size(output: str | Path, width: int, height: int) -> None:
    """One-line ``EngineError`` unless an image of ``width`` x ``height`` fits the format of
    ``output``'s extension (WebP: 16383 a side, GIF 65535, JPEG 65500; others unlimited
    here). For before any rendering: ``vkengine -o``, ``write_image``, batch."""
    fmt = IMAGE_FORMATS.get(Path(output).suffix.lower())
    limit = FORMAT_LIMITS.get(fmt)
    if limit is not None and (width > limit[1] or height > limit[1]):
        raise EngineError(f"{output}: {limit[0]} images are at most {limit[1]} pixels a "
                          f"side; {width}x{height} asked")


def check_pixels(pixels: object, what: str = "pixels") -> np.ndarray:
    """``pixels`` as an (H, W, 3) or (H, W, 4) uint8 array, or a one-line ``EngineError``."""
    if not isinstance(pixels, np.ndarray):
        raise EngineError(f"{what}: expected a numpy array of shape (H, W, 3) or (H, W, 4), "
                          f"got {type(pixels).__name__}")
    if (pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in (3, 4)
            or pixels.shape[0] < 1 or pixels.shape[1] < 1):
        raise EngineError(f"{what}: expected shape (H, W, 3) or (H, W, 4) uint8, got "
                          f"{pixels.shape} {pixels.dtype}")
    return np.ascontiguousarray(pixels)


def _pil_image(pixels: np.ndarray, fmt: str) -> object:
    from PIL import Image

    rgb = pixels.shape[2] == 3 or fmt in _NO_ALPHA
    return Image.fromarray(pixels[..., :3] if rgb else pixels, "RGB" if rgb else "RGBA")


def write_image(path: str | Path, pixels: np.ndarray) -> Path:
    """Write (H, W, 3) or (H, W, 4) uint8 ``pixels`` to ``path`` in the format its extension
    names (see ``IMAGE_FORMATS``), atomically: never a half-written file."""
    fmt = image_format(path)
    pixels = check_pixels(pixels)
    check_image_size(path, pixels.shape[1], pixels.shape[0])
    return _save(Path(path), lambda fh: _pil_image(pixels, fmt).save(
        fh, format=fmt, **_SAVE_OPTIONS.get(fmt, {})))


write_png = write_image   # the name of the first API (it always wrote PNG only)


def gif_durations(frames: int, fps: float) -> list[int]:
    """Per-frame display times in ms for a GIF at ``fps``: GIF counts in 1/100 s, so the
    frames get 30 or 40 ms (at 30 fps) such that frame k ends at round(k / fps) in 1/100 s."""
    ends = [round((k + 1) * 100 / fps) for k in range(frames)]
    return [10 * max(e - s, 1) for s, e in zip([0, *ends[:-1]], ends, strict=True)]


def write_gif(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> tuple[Path, int]:
    """An animated GIF (looping) of ``frames`` (each (H, W, 3|4) uint8) at ``fps``.

    Returns (path, frame count). Frames are palettised one by one as they come.
    """
    images = []
    for f in frames:
        f = check_pixels(f, "frame")
        if not images:
            check_image_size(path, f.shape[1], f.shape[0])
        images.append(_pil_image(f, "GIF").quantize(256))
    if not images:
        raise EngineError(f"{path}: no frames to write")
    durations = gif_durations(len(images), fps)
    out = _save(Path(path), lambda fh: images[0].save(
        fh, format="GIF", save_all=True, append_images=images[1:], duration=durations,
        loop=0, disposal=1))
    return out, len(images)


VIDEO_FORMATS = (".mp4",)


def check_output(path: str | Path) -> str:
    """What ``path``'s extension asks for: ``"gif"`` (animated GIF), ``"video"`` (mp4,
    through ffmpeg, which must be installed) or ``"image"`` (still images, see
    ``IMAGE_FORMATS``); a one-line ``EngineError`` before any work for anything else."""
    ext = Path(path).suffix.lower()
    if ext == ".gif":
        return "gif"
    if ext in VIDEO_FORMATS:
        find_ffmpeg(path)
        return "video"
    try:
        image_format(path)
    except EngineError:
        raise EngineError(f"{path}: {ext or 'no extension'} is not a format the engine "
                          f"writes (images: {', '.join(IMAGE_FORMATS)}; animations: .gif, "
                          f"{', '.join(VIDEO_FORMATS)})") from None
    return "image"


def check_output_file(path: str | Path, option: str) -> Path:
    """The command line's rule for an output FILE (``-o``, ``demo --output``, ``compare
    --out``): its folder must already exist; no folder is ever made for it (as for the
    generator's OUT). A one-line ``EngineError`` naming ``option`` and the folder otherwise.
    (The Python API's ``write_image`` still makes missing folders.)"""
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise EngineError(f"{option} {path}: is a folder, not a file")
    if not folder.is_dir():
        if folder.exists():
            raise EngineError(f"{option} {path}: {folder} is not a folder")
        raise EngineError(f"{option} {path}: the folder {folder} does not exist (no folder "
                          f"is made for {option}: create it first)")
    return path


def check_output_folder(folder: str | Path, option: str) -> Path:
    """The command line's rule for an output FOLDER (``batch --out DIR``, the window's
    ``--screenshots DIR``): like ``mkdir`` without ``-p``, a missing DIR is made (by
    ``make_output_folder``, when something is written) but its parent must exist. A
    one-line ``EngineError`` naming ``option`` otherwise."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EngineError(f"{option} {folder}: not a directory")
    parent = folder.absolute().parent
    if not folder.exists() and not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise EngineError(f"{option} {folder}: its parent folder {parent} {what} (only the "
                          f"last folder of {option} DIR is made: create the parent first)")
    return folder


def make_output_folder(folder: str | Path, option: str) -> Path:
    """``check_output_folder``, then make the folder if it is missing (never its parents)."""
    folder = check_output_folder(folder, option)
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise EngineError(f"{option} {folder}: cannot create it ({exc.strerror or exc})"
                          ) from None
    return folder


def find_ffmpeg(path: str | Path) -> str:
    import shutil

    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise EngineError(f"{path}: writing {Path(path).suffix} needs ffmpeg, which is not "
                          "installed (e.g. 'apt-get install ffmpeg'); -o OUT.gif writes an "
                          "animated GIF without it, -o OUT.png numbered PNG frames")
    return ffmpeg


def write_video(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> tuple[Path, int]:
    """An mp4 of ``frames`` (each (H, W, 3|4) uint8, all one size) at ``fps`` through
    ffmpeg (H.264 where ffmpeg has it, yuv420p, odd sizes padded by a pixel).

    Frames are piped to ffmpeg as they come (no frame files, bounded memory). The video is
    written to a temporary file beside ``path`` and renamed when ffmpeg succeeds; on any
    failure it is removed. Returns (path, frame count).
    """
    import secrets
    import subprocess

    path = Path(path)
    ffmpeg = find_ffmpeg(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    proc = None
    count = 0
    try:
        for frame in frames:
            frame = check_pixels(frame, "frame")
            h, w, c = frame.shape
            if proc is None:
                size = (w, h, c)
                proc = subprocess.Popen(
                    [ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
                     "-f", "rawvideo", "-pix_fmt", "rgba" if c == 4 else "rgb24",
                     "-s", f"{w}x{h}", "-framerate", f"{fps:g}", "-i", "pipe:0",
                     "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
                     "-f", "mp4", str(tmp)],
                    stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            elif (w, h, c) != size:
                raise EngineError(f"{path}: frame {count} is {w}x{h}x{c}, the first was "
                                  f"{size[0]}x{size[1]}x{size[2]}")
            try:
                proc.stdin.write(frame.tobytes())
            except BrokenPipeError:
                break   # ffmpeg stopped: its message is read below
            count += 1
        if proc is None:
            raise EngineError(f"{path}: no frames to write")
        _, err = proc.communicate()
        if proc.returncode != 0:
            lines = err.decode("utf-8", "replace").strip().splitlines() or ["no message"]
            raise EngineError(f"{path}: ffmpeg failed (exit {proc.returncode}): {lines[-1]}")
        os.replace(tmp, path)
    except OSError as exc:
        raise EngineError(f"{path}: cannot write video ({exc.strerror or exc})") from None
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        if tmp.exists():
            tmp.unlink()
    return path, count


def _save(path: Path, write: object) -> Path:
    from generator import atomic_writer

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise EngineError(f"{path}: {path.parent} is not a directory") from None
    except OSError as exc:
        raise EngineError(f"{path}: cannot create {path.parent} ({exc.strerror or exc})"
                          ) from None
    try:
        with atomic_writer(path) as fh:
            write(fh)
    except OSError as exc:
        if exc.errno == errno.EFBIG:   # RLIMIT_FSIZE (Python ignores SIGXFSZ)
            raise EngineError(f"{path}: the file size limit (ulimit -f) was reached"
                              ) from None
        raise EngineError(f"{path}: cannot write image ({exc.strerror or exc})") from None
    return path


def progress(items: Iterable, total: int, label: str = "") -> Iterator:
    """``items`` unchanged, with a progress bar on stderr when stderr is a terminal."""
    show = sys.stderr.isatty()
    for k, item in enumerate(items):
        yield item
        if show:
            done = (k + 1) * 30 // max(total, 1)
            print(f"\r[{'#' * done}{'.' * (30 - done)}] {k + 1}/{total} {label}", end="",
                  file=sys.stderr, flush=True)
    if show:
        print(file=sys.stderr)


# -- validation shared by the API and the CLIs ------------------------------------------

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
        raise EngineError(f"size {w}x{h}: width and height must be at least 1")
    return w, h


def check_fps(fps: object, what: str = "fps") -> float:
    """``fps`` as a float whose frame time 1/fps is finite and at most ``MAX_FRAME_TIME``
    (denormal rates make it infinite), and at most ``MAX_FPS``; one-line ``EngineError``."""
    if not isinstance(fps, numbers.Real) or isinstance(fps, bool) or not math.isfinite(fps):
        raise EngineError(f"{what} {fps!r}: expected a finite number of frames per second")
    fps = float(fps)
    if fps <= 0:
        raise EngineError(f"{what} {fps:g}: must be more than 0")
    frame_time = 1.0 / fps   # inf for a denormal fps such as 5e-324
    if not frame_time <= MAX_FRAME_TIME:
        raise EngineError(f"{what} {fps:g}: its frame time 1/{what} is {frame_time:g} s; "
                          f"at most {MAX_FRAME_TIME:g} s (an {what} of at least "
                          f"{1 / MAX_FRAME_TIME:.6g}) is allowed")
    if fps > MAX_FPS:
        raise EngineError(f"{what} {fps:g}: at most {MAX_FPS:g} frames per second")
    return fps


def check_time(t: object) -> float:
    if not isinstance(t, numbers.Real) or isinstance(t, bool) or not math.isfinite(t):
        raise EngineError(f"time must be a finite number of seconds, got {t!r}")
    return float(t)


def render_options(axes: bool = False, paths: bool = False, normals: bool = False,
                   shading: str = "phong", polygon: str | None = None,
                   samples: int | None = None, lod: bool = True) -> object:
    """A checked ``RenderOptions``; unknown values are one-line ``EngineError``s."""
    from .rendering.renderer import RenderOptions

    if shading not in SHADINGS:
        raise EngineError(f"shading {shading!r}: expected one of {', '.join(SHADINGS)}")
    if polygon is not None and polygon not in POLYGONS:
        raise EngineError(f"polygon {polygon!r}: expected one of {', '.join(POLYGONS)} "
                          "(or None: fill when lit, line when unlit)")
    if samples is not None and (not isinstance(samples, numbers.Integral)
                                or isinstance(samples, bool) or samples < 1):
        raise EngineError(f"samples {samples!r}: expected a positive integer or None")
    if not isinstance(lod, bool):
        raise EngineError(f"lod {lod!r}: expected True or False")
    return RenderOptions(shading=shading, axes=bool(axes), paths=bool(paths),
                         normals=bool(normals), polygon=polygon,
                         samples=None if samples is None else int(samples), lod=lod)


# -- the persistent renderer ----------------------------------------------------------------

def file_signature(path: Path) -> tuple[int, int] | None:
    """(modification time in ns, size) of a file, or None when it cannot be stat()ed: what
    the Renderer and the window compare to see that a file changed."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size


def _shared_caches(ctx: object) -> tuple[object, object]:
    """Mesh and texture caches that count uploads and reload files changed on disk."""
    from .rendering.resources import MeshCache, ModelPrefetch, TextureCache

    class SharedMeshes(MeshCache):
        def __init__(self) -> None:
            super().__init__(ctx)
            self.uploads = 0
            self.signatures: dict[Path, object] = {}

        def _load(self, path: Path) -> object:
            self.signatures[path] = file_signature(path)
            mesh = super()._load(path)
            self.uploads += 1
            return mesh

        def refresh(self, paths: Iterable[Path]) -> None:
            """Drop meshes whose file changed since upload; read missing ones meanwhile
            on a worker thread (no render may be using this cache)."""
            missing = []
            for p in {Path(p).resolve() for p in paths}:
                if p in self._meshes and self.signatures.get(p) != file_signature(p):
                    ctx.wait_idle()
                    self._meshes.pop(p).destroy()
                if p not in self._meshes:
                    missing.append(p)
            if self._prefetch is not None:
                self._prefetch.cancel()
            self._prefetch = ModelPrefetch(missing) if missing else None

    class SharedTextures(TextureCache):
        def __init__(self) -> None:
            super().__init__(ctx)
            self.uploads = 0
            self.signatures: dict[Path | None, object] = {}

        def get(self, path: Path | None) -> object:
            key = None if path is None else Path(path).resolve()
            if key not in self._textures:
                self.signatures[key] = None if key is None else file_signature(key)
                self.uploads += 1
            return super().get(path)

        def refresh(self, paths: Iterable[Path | None]) -> None:
            for p in {Path(p).resolve() for p in paths if p is not None}:
                if p in self._textures and self.signatures.get(p) != file_signature(p):
                    ctx.wait_idle()
                    self._textures.pop(p).destroy()

    return SharedMeshes(), SharedTextures()


@dataclass
class CacheInfo:
    """What a ``Renderer`` holds on the GPU, and how many uploads it has done so far."""

    meshes: int
    mesh_uploads: int
    textures: int        # including the 1x1 white texture of untextured models
    texture_uploads: int


class Renderer:
    """A Vulkan context kept between renders, with shared mesh and texture caches.

    ::

        with vkengine.Renderer() as r:
            for t in (0.0, 0.5, 1.0):
                rgba = r.render("scene.xml", time=t, size=(640, 480))  # (H, W, 4) uint8

    Scenes that name the same model file share one GPU mesh (and one texture per image
    file); a file changed on disk since its upload is read again. ``device`` is an index
    or part of a device name (default: ``VKENGINE_DEVICE``, else a GPU, else lavapipe).
    The context is created on the first render.
    """

    def __init__(self, device: str | int | None = None) -> None:
        self.device = None if device is None else str(device)
        self._ctx = None
        self._meshes = self._textures = None
        self._live = 0
        # The thread rule: every use of the context (render, each step of a frames()
        # iterator, close, cache_info) holds this lock, so threads sharing one Renderer
        # take turns; Vulkan's queue and pools must not be used by two threads at once.
        self._lock = threading.RLock()
        self._iterators: weakref.WeakSet[_Frames] = weakref.WeakSet()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the open ``frames()`` iterators (their render targets destroyed; a later
        ``next()`` raises ``EngineError``), then destroy the caches and the context
        (idempotent; a later render creates a new context)."""
        with self._lock:
            for it in list(self._iterators):
                it._end("the Renderer was closed while this frames() iterator was open")
            if self._live:
                raise EngineError("Renderer.close(): a target() block is still open; close "
                                  "the Renderer after it")
            if self._ctx is None:
                return
            self._ctx.wait_idle()
            self._textures.destroy()
            self._meshes.destroy()
            self._ctx.destroy()
            self._ctx = self._meshes = self._textures = None

    @property
    def context(self) -> object:
        """The ``vkengine.gpu.context.Context``, created on first use."""
        with self._lock:
            if self._ctx is None:
                from .gpu.context import create_context

                self._ctx, _ = create_context(device=self.device)
                self._meshes, self._textures = _shared_caches(self._ctx)
            return self._ctx

    @property
    def device_name(self) -> str:
        return self.context.device_name

    def cache_info(self) -> CacheInfo:
        with self._lock:
            if self._ctx is None:
                return CacheInfo(0, 0, 0, 0)
            return CacheInfo(len(self._meshes), self._meshes.uploads, len(self._textures),
                             self._textures.uploads)

    @staticmethod
    def load(scene: object) -> object:
        """A ``Scene`` from a path (loaded) or a ``Scene`` (as is)."""
        from .scene import Scene, load_scene

        if isinstance(scene, Scene):
            return scene
        if not isinstance(scene, str | os.PathLike):
            raise EngineError(f"scene must be a path or a vkengine.scene.Scene, got "
                              f"{type(scene).__name__}")
        return load_scene(scene)

    @contextmanager
    def target(self, scene: object, size: tuple[int, int] | None = None,
               options: object = None) -> Iterator[object]:
        """An ``OffscreenRenderer`` for ``scene`` (a ``Scene``) at ``size`` (default the
        scene's window) sharing this renderer's caches; destroyed when the block ends."""
        from .rendering.offscreen import OffscreenRenderer

        size = check_size(size) or (scene.width, scene.height)
        # Set-up and tear-down hold the lock, the block itself does not: the target
        # belongs to the thread that made it (a frames() iterator takes the lock per step).
        with self._lock:
            ctx = self.context   # OffscreenRenderer checks the size against the device
            if self._live == 0:   # no draw in flight may still use a mesh being replaced
                self._meshes.refresh(scene.model_files)
                self._textures.refresh(m.texture for m in scene.materials)
            with _vulkan_errors(scene, size):
                off = OffscreenRenderer(ctx, scene, *size, options, meshes=self._meshes,
                                        textures=self._textures)
            self._live += 1
        try:
            with _vulkan_errors(scene, size):
                yield off
        finally:
            with self._lock:
                self._live -= 1
                off.destroy()

    def render(self, scene: str | os.PathLike | object, time: float = 0.0,
               size: tuple[int, int] | None = None, *, axes: bool = False,
               paths: bool = False, normals: bool = False, shading: str = "phong",
               polygon: str | None = None, samples: int | None = None,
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

    def frames(self, scene: str | os.PathLike | object, times: Iterable[float],
               size: tuple[int, int] | None = None, **options: object
               ) -> Iterator[np.ndarray]:
        """(H, W, 4) uint8 renders of ``scene`` at each of ``times``, one GPU set-up for
        all; ``options`` as for ``render``. The arguments are checked and the scene loaded
        now; the target is made at the first ``next()``. ``close()`` on the iterator, or
        on the Renderer, destroys it; after the Renderer's, ``next()`` raises
        ``EngineError``."""
        times = [check_time(t) for t in times]
        size = check_size(size)
        opts = render_options(**options)
        scene = self.load(scene)
        it = _Frames(self._lock, self._frames(scene, times, size, opts))
        with self._lock:
            self._iterators.add(it)
        return it

    def _frames(self, scene: object, times: list[float], size: tuple[int, int] | None,
                opts: object) -> Iterator[np.ndarray]:
        with self.target(scene, size, opts) as off:
            for t in times:   # target() makes a Vulkan error here one line too
                yield off.draw(t, read=True)


class _Frames:
    """The iterator ``Renderer.frames`` returns: each step holds the Renderer's lock, and
    ``Renderer.close()`` ends it (``_end``), its render target destroyed at once."""

    def __init__(self, lock: threading.RLock, gen: Iterator[np.ndarray]) -> None:
        self._lock, self._gen = lock, gen
        self._ended: str | None = None
        self._done = False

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
        with self._lock:
            self._done = True
            self._gen.close()

    def _end(self, why: str) -> None:
        if not self._done:
            self._ended = why
        self.close()

    def __del__(self) -> None:
        self.close()   # under the lock: never beside another thread's render


@contextmanager
def _vulkan_errors(scene: object, size: tuple[int, int]) -> Iterator[None]:
    """The binding raises one class per VkResult: make it one line naming the request."""
    try:
        yield
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        raise EngineError(f"{scene.path}: Vulkan error {type(exc).__name__} rendering "
                          f"{size[0]}x{size[1]}") from None


def render(path: str | os.PathLike, time: float = 0.0, size: tuple[int, int] | None = None,
           *, axes: bool = False, paths: bool = False, normals: bool = False,
           shading: str = "phong", polygon: str | None = None, samples: int | None = None,
           lod: bool = True, device: str | int | None = None) -> np.ndarray:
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
