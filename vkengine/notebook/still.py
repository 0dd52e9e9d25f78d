"""Pictures for notebooks that are read, not run: ``show(scene, time=...)`` is one PNG, or
an animated GIF (or an mp4 video, with ffmpeg) of a stretch of scene time. The object it
returns displays itself (``_repr_mimebundle_``), so it needs no Jupyter package."""

from __future__ import annotations

import base64
import io
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..api import Renderer, check_size, check_time
from ..errors import EngineError
from ..io import write_gif, write_video

#: The animation formats: mimetype of the output each one makes.
ANIMATIONS = {"gif": "image/gif", "mp4": "video/mp4"}
#: At most this many frames in one animation (an hour at 30 frames/s would fill the page).
MAX_FRAMES = 1000


def png_bytes(pixels: np.ndarray) -> bytes:
    """(H, W, 3|4) uint8 pixels as PNG bytes (alpha dropped: the engine's frames are
    opaque)."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels[..., :3])).save(out, format="PNG")
    return out.getvalue()


class Picture:
    """What ``show`` returns: displayed by the notebook (PNG, GIF, or an HTML ``<video>``);
    ``data`` is the file's bytes, ``mimetype`` its type, ``save(path)`` writes it."""

    def __init__(self, data: bytes, mimetype: str, size: tuple[int, int], frames: int) -> None:
        self.data, self.mimetype, self.size, self.frames = data, mimetype, size, frames

    def __repr__(self) -> str:
        kind = self.mimetype.split("/")[1]
        return (f"<vkengine picture {self.size[0]}x{self.size[1]} {kind}"
                + (f", {self.frames} frames>" if self.frames > 1 else ">"))

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, str]:
        b64 = base64.b64encode(self.data).decode("ascii")
        w, h = self.size
        src = f"data:{self.mimetype};base64,{b64}"
        if self.mimetype.startswith("video/"):
            html = (f'<video width="{w}" height="{h}" controls autoplay loop muted '
                    f'src="{src}"></video>')
            return {"text/html": html, "text/plain": repr(self)}
        bundle = {self.mimetype: b64, "text/plain": repr(self)}
        if self.mimetype == "image/gif":   # nbconvert's HTML shows no image/gif: an <img>
            bundle["text/html"] = f'<img width="{w}" height="{h}" src="{src}"/>'
        return bundle

    def save(self, path: str | Path) -> Path:
        p = Path(path)
        p.write_bytes(self.data)
        return p


def show(scene: object, time: float = 0.0, size: tuple[int, int] | None = None, *,
         duration: float | None = None, fps: float = 15.0, format: str = "gif",
         renderer: Renderer | None = None, device: str | int | None = None,
         **options: Any) -> Picture:
    """``scene`` (a path, a string of XML or a ``Scene``) at scene time ``time``, as a
    picture the notebook shows (and keeps in the saved file). ``duration`` seconds of
    scene time make an animation of ``fps`` frames a second instead: ``format`` "gif"
    (any front-end plays it) or "mp4" (needs ffmpeg). ``size`` defaults to the scene's
    window made smaller to fit 800x500; ``options`` are those of ``vkengine.render``."""
    from .session import checked_options, fit_size, load_source

    checked_options(options)
    t0 = check_time(time)
    loaded = load_source(scene)
    size = check_size(size) or fit_size(loaded.width, loaded.height)
    if renderer is None and device is None:
        from .shared import shared_renderer

        renderer = shared_renderer()
    own = renderer is None
    r = Renderer(device) if renderer is None else renderer
    try:
        if duration is None:
            return Picture(png_bytes(r.render(loaded, t0, size, **options)), "image/png",
                           size, 1)
        times = _times(t0, duration, fps)
        if format not in ANIMATIONS:
            raise EngineError(f"format {format!r}: expected one of {', '.join(ANIMATIONS)}")
        frames = r.frames(loaded, times, size, **options)
        try:
            data = _encode(frames, fps, format)
        finally:
            frames.close()
        return Picture(data, ANIMATIONS[format], size, len(times))
    finally:
        if own:
            r.close()


def _times(start: float, duration: object, fps: object) -> list[float]:
    d, f = check_time(duration), check_time(fps)
    if d <= 0 or f <= 0:
        raise EngineError(f"duration {d:g} s at {f:g} frames/s: both must be positive")
    n = max(round(d * f), 1)
    if n > MAX_FRAMES:
        raise EngineError(f"duration {d:g} s at {f:g} frames/s is {n} frames; at most "
                          f"{MAX_FRAMES} (shorten it or lower fps)")
    return [start + k / f for k in range(n)]


def _encode(frames: Any, fps: float, format: str) -> bytes:
    """The frames as one GIF or mp4 file's bytes (the writers of ``vkengine.io``)."""
    with tempfile.TemporaryDirectory(prefix="vkengine-show-") as tmp:
        path = Path(tmp) / f"animation.{format}"
        (write_gif if format == "gif" else write_video)(path, frames, fps)
        return path.read_bytes()


__all__ = ["ANIMATIONS", "MAX_FRAMES", "Picture", "png_bytes", "show"]
