"""Writing pictures and animations, and the checks of output paths before any work.

* ``write_image(path, pixels)``: PNG, JPEG, BMP, TIFF, WebP or GIF by the path's extension
  (``write_png`` is the same function under its old name), written atomically.
* ``write_gif`` / ``write_video``: an animated GIF, an mp4 through ffmpeg.
* ``check_output``, ``check_image_size``, ``check_output_file``, ``check_output_folder``:
  the one-line ``EngineError`` for an output the engine cannot write, before rendering.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from .arguments import fs_path, shown_size
from .errors import EngineError
from .names import NAME_MAX, name_refusal, short_name  # noqa: F401  (importable here)

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

# Extension -> Pillow format name. JPEG and BMP have no alpha channel (it is dropped: the
# engine's renders are opaque anyway); GIF gets a 256-colour palette.
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".bmp": "BMP",
                 ".tif": "TIFF", ".tiff": "TIFF", ".webp": "WEBP", ".gif": "GIF"}
_NO_ALPHA = ("JPEG", "BMP", "GIF")
# PNG at zlib level 3: a textured 512x512 render in ~25 ms instead of ~115 ms at Pillow's
# default 6, for a file ~5 % larger (a batch of renders is otherwise half PNG encoding).
_SAVE_OPTIONS: dict[str, dict[str, int | bool | str]] = {
    "PNG": {"compress_level": 3}, "JPEG": {"quality": 95},
    "WEBP": {"lossless": True}, "TIFF": {"compression": "tiff_deflate"}}
# The largest side each format can hold (its header's fields, or its encoder's limit):
# refused by ``check_image_size`` before anything is rendered or encoded.
FORMAT_LIMITS = {"WEBP": ("WebP", 16383), "GIF": ("GIF", 65535), "JPEG": ("JPEG", 65500)}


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
    fmt = IMAGE_FORMATS.get(fs_path(output, "output").suffix.lower())
    limit = FORMAT_LIMITS.get(fmt) if fmt is not None else None
    if limit is not None and (width > limit[1] or height > limit[1]):
        raise EngineError(f"{os.fsdecode(output)}: {limit[0]} images are at most {limit[1]} "
                          f"pixels a side; {shown_size(width, height)} asked")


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


def _pil_image(pixels: np.ndarray, fmt: str) -> PILImage:
    from PIL import Image

    rgb = pixels.shape[2] == 3 or fmt in _NO_ALPHA
    return Image.fromarray(pixels[..., :3] if rgb else pixels, "RGB" if rgb else "RGBA")


def write_image(path: str | Path, pixels: np.ndarray,
                text: dict[str, str] | None = None) -> Path:
    """Write (H, W, 3) or (H, W, 4) uint8 ``pixels`` to ``path`` in the format its extension
    names (see ``IMAGE_FORMATS``), atomically: never a half-written file. ``path`` is
    what ``open()`` takes: str, bytes or ``os.PathLike``. ``text``: PNG text chunks
    (``vkengine.provenance.Look.text``: how the picture was made); other formats get none."""
    path = fs_path(path)
    fmt = image_format(path)
    pixels = check_pixels(pixels)
    check_image_size(path, pixels.shape[1], pixels.shape[0])
    return _save_as(path, fmt, _pil_image(pixels, fmt), text)


def write_picture(path: str | Path, image: PILImage) -> Path:
    """Write a Pillow RGB image as ``write_image`` writes pixels (its size checked, atomic):
    for a picture built in Pillow, which would cost a copy as an array."""
    path = fs_path(path)
    fmt = image_format(path)
    check_image_size(path, image.width, image.height)
    return _save_as(path, fmt, image)


def _save_as(path: str | Path, fmt: str, image: PILImage,
             text: dict[str, str] | None = None) -> Path:
    """``image`` written to ``path`` in Pillow's ``fmt``, with the engine's options for it
    (and ``text`` chunks in a PNG), atomically (``_save``)."""
    options: dict = dict(_SAVE_OPTIONS.get(fmt, {}))
    if text and fmt == "PNG":
        from PIL.PngImagePlugin import PngInfo

        info = PngInfo()
        for key, value in text.items():
            info.add_text(key, value)   # tEXt (Latin-1) or iTXt where it is not Latin-1
        options["pnginfo"] = info
    return _save(Path(path), lambda fh: image.save(fh, format=fmt, **options))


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
    images: list[PILImage] = []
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


def _check_name(path: str | Path, option: str) -> None:
    """A one-line, short ``EngineError`` for an output name the system refuses (too long, a
    NUL), before any ``stat`` of it could raise."""
    why = name_refusal(path)
    if why is not None:
        raise EngineError(f"{option} {short_name(path)}: {why}")


def check_output_file(path: str | Path, option: str) -> Path:
    """The command line's rule for an output FILE (``-o``, ``demo --output``, ``compare
    --out``): its folder must already exist; no folder is ever made for it (as for the
    generator's OUT). A one-line ``EngineError`` naming ``option`` and the folder otherwise.
    (The Python API's ``write_image`` still makes missing folders.)"""
    _check_name(path, option)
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
    _check_name(folder, option)
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise EngineError(f"{option} {folder}: not a directory")
    parent = folder.absolute().parent
    if not folder.exists() and not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        named = option if option.endswith("DIR") else f"{option} DIR"
        raise EngineError(f"{option} {folder}: its parent folder {parent} {what} (only the "
                          f"last folder of {named} is made: create the parent first)")
    return folder


def check_not_input(output: str | Path, inputs: Iterable[str | Path], option: str) -> None:
    """One-line ``EngineError`` when the output file ``output`` is one of ``inputs`` (the
    scene, its models and textures, a reference: compared as files, links and other names
    of them included), before anything is rendered: an output never replaces an input."""
    try:
        st = os.stat(output)
    except (OSError, ValueError):
        return   # not there yet: no input
    for path in inputs:
        try:
            other = os.stat(path)
        except (OSError, ValueError):
            continue
        if (st.st_dev, st.st_ino) == (other.st_dev, other.st_ino):
            raise EngineError(f"{option} {output}: is the input {path} (it would be written "
                              "over): write to another file")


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
            assert proc.stdin is not None   # opened with stdin=PIPE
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


def _save(path: Path, write: Callable[[BinaryIO], object]) -> Path:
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


