"""How a picture was made, in its PNG text chunks: what ``vkengine compare`` and
``vkengine batch --compare`` need to render the same picture again.

Every PNG the engine writes from a scene (``vkengine -o``, ``batch``, ``demo -o``) carries
``Software`` ("vkengine 0.1.0") and ``vkengine.*`` keys (tEXt chunks, before the pixels, so
reading them decodes nothing):

    vkengine.scene    the scene's file name (``01_primitives.xml``)
    vkengine.time     the scene time in seconds (``repr`` of the float)
    vkengine.size     ``WIDTHxHEIGHT``
    vkengine.shading  ``phong`` | ``gouraud``
    vkengine.polygon  ``fill`` | ``line`` | ``point`` | ``auto`` (fill when lit, else line)
    vkengine.axes, vkengine.paths, vkengine.normals, vkengine.lod   ``0`` | ``1``
    vkengine.objects  (references only) where each top-level group is: JSON, see OBJECTS_KEY
    vkengine.msaa     the MSAA samples used (a count; ``auto``, 4 on a GPU and 1 on a CPU,
                      only from the Python API's ``look_of`` without a count)

A course screenshot has none of them: ``read_look`` gives None and the reference is compared
in the course's look, as before.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import EngineError
from .modes import POLYGON_MODES, SHADINGS, PolygonMode, Shading, choice

if TYPE_CHECKING:
    from .api import RenderArgs

PREFIX = "vkengine."
#: A reference's objects (``vkengine batch --references``): JSON, a list of
#: {"label", "box": [x0, y0, x1, y1], "pixels"}, one per top-level group's region.
OBJECTS_KEY = PREFIX + "objects"
KEYS = ("scene", "time", "size", "shading", "polygon", "axes", "paths", "normals", "lod",
        "msaa")


def version() -> str:
    """The installed package's version ("0.1.0"), or "unknown"."""
    from importlib import metadata

    try:
        return metadata.version("vkengine")
    except metadata.PackageNotFoundError:
        return "unknown"


@dataclass(frozen=True)
class Look:
    """What changes a picture's pixels besides the scene: its time, size and options."""

    scene: str                 # the scene's file name
    time: float
    size: tuple[int, int]
    shading: Shading = "phong"
    polygon: PolygonMode | None = None
    axes: bool = False
    paths: bool = False
    normals: bool = False
    lod: bool = True
    msaa: int | None = None
    software: str = field(default="", compare=False)   # who made it: not part of the look

    def options(self) -> RenderArgs:
        """The ``Renderer.render`` keywords of this look (size and time apart)."""
        return {"shading": self.shading, "polygon": self.polygon, "axes": self.axes,
                "paths": self.paths, "normals": self.normals, "lod": self.lod,
                "samples": self.msaa}

    def same_options(self, other: RenderArgs) -> bool:
        """Whether ``other`` (``Renderer.render`` keywords) draws in this look."""
        mine = self.options()
        defaults: RenderArgs = {"shading": "phong", "polygon": None, "axes": False,
                                "paths": False, "normals": False, "lod": True,
                                "samples": None}
        return all(other.get(k, defaults[k]) == v for k, v in mine.items())  # type: ignore

    def text(self) -> dict[str, str]:
        """The PNG text chunks of this look."""
        flag = {True: "1", False: "0"}
        return {"Software": self.software or f"vkengine {version()}",
                PREFIX + "scene": self.scene, PREFIX + "time": repr(float(self.time)),
                PREFIX + "size": f"{self.size[0]}x{self.size[1]}",
                PREFIX + "shading": self.shading,
                PREFIX + "polygon": self.polygon or "auto",
                PREFIX + "axes": flag[self.axes], PREFIX + "paths": flag[self.paths],
                PREFIX + "normals": flag[self.normals], PREFIX + "lod": flag[self.lod],
                PREFIX + "msaa": "auto" if self.msaa is None else str(self.msaa)}

    def describe(self) -> str:
        """One line: ``t=1 s, 256x192, phong, axes``."""
        opts = [self.shading] + [n for n in ("axes", "paths", "normals") if getattr(self, n)]
        if self.polygon:
            opts.append(self.polygon)
        if self.msaa is not None:
            opts.append(f"MSAA {self.msaa}")
        if not self.lod:
            opts.append("no LOD")
        return f"{self.scene} at t={self.time:g} s, {self.size[0]}x{self.size[1]}, " + \
            ", ".join(opts)


def scene_name(scene: str | Path) -> str:
    """``scene``'s file name as a text chunk holds it: a name that is not UTF-8 (bytes kept
    by ``surrogateescape``) with those bytes written ``\\xNN``, which PNG text can hold."""
    return os.fsencode(Path(scene).name).decode("utf-8", "backslashreplace")


def look_of(scene: str | Path, time: float, size: tuple[int, int],
            options: RenderArgs) -> Look:
    """The ``Look`` of a render of ``scene`` (a path: its file name is kept) at ``time``,
    ``size`` with ``Renderer.render`` keywords ``options``."""
    return Look(scene_name(scene), float(time), (int(size[0]), int(size[1])),
                shading=options.get("shading") or "phong", polygon=options.get("polygon"),
                axes=bool(options.get("axes")), paths=bool(options.get("paths")),
                normals=bool(options.get("normals")), lod=options.get("lod", True),
                msaa=options.get("samples"))


def look_of_renderer(scene: str | Path, time: float, size: tuple[int, int],
                     opts: object, samples: int | None = None) -> Look:
    """``look_of`` for a ``RenderOptions`` (``vkengine -o``, ``demo -o``); ``samples``: the
    MSAA count the renderer used (recorded in place of the one asked for)."""
    names = ("shading", "polygon", "axes", "paths", "normals", "lod", "samples")
    options = {n: getattr(opts, n) for n in names}
    if samples is not None:
        options["samples"] = samples
    return look_of(scene, time, size, options)  # type: ignore[arg-type]


def _flag(text: str, key: str) -> bool:
    if text not in ("0", "1"):
        raise ValueError(f"{PREFIX}{key} {text!r}: expected 0 or 1")
    return text == "1"


def parse_look(text: dict[str, str], where: str) -> Look | None:
    """The ``Look`` of a PNG's text chunks; None without ``vkengine.*`` keys (a course
    screenshot, any other picture). A one-line ``EngineError`` for keys that do not read."""
    import math

    if not any(k.startswith(PREFIX) for k in text):
        return None
    missing = [k for k in KEYS if PREFIX + k not in text]
    if missing:
        raise EngineError(f"{where}: its vkengine text chunks lack {', '.join(missing)} "
                          "(not a picture this engine wrote whole)")
    v = {k: text[PREFIX + k] for k in KEYS}
    try:
        time = float(v["time"])
        w, _, h = v["size"].partition("x")
        size = (int(w), int(h))
        if not math.isfinite(time) or time < 0 or min(size) < 1:
            raise ValueError(f"time {v['time']!r} or size {v['size']!r} out of range")
        shading = choice(v["shading"], SHADINGS, f"{PREFIX}shading {v['shading']!r}",
                         ValueError)
        polygon = None if v["polygon"] == "auto" else choice(
            v["polygon"], POLYGON_MODES, f"{PREFIX}polygon {v['polygon']!r}", ValueError)
        msaa = None if v["msaa"] == "auto" else int(v["msaa"])
        if msaa is not None and not 1 <= msaa <= 64:
            raise ValueError(f"{PREFIX}msaa {v['msaa']!r}")
        return Look(v["scene"], time, size, shading=shading, polygon=polygon,
                    axes=_flag(v["axes"], "axes"), paths=_flag(v["paths"], "paths"),
                    normals=_flag(v["normals"], "normals"), lod=_flag(v["lod"], "lod"),
                    msaa=msaa, software=text.get("Software", ""))
    except ValueError as exc:
        raise EngineError(f"{where}: its vkengine text chunks do not read ({exc})") from None


def read_look(path: Path) -> Look | None:
    """The ``Look`` a PNG at ``path`` was made in (None: not made by this engine, or not a
    PNG). Only the chunks before the pixels are read. ``EngineError`` for chunks that do
    not read; an unreadable file gives None (``read_image`` names its problem)."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            if im.format != "PNG":
                return None
            # ``info``: the chunks read before the pixels (``text`` would decode them all)
            text = {str(k): v for k, v in im.info.items() if isinstance(v, str)}
    except (OSError, ValueError, SyntaxError, EOFError):
        return None
    return parse_look(text, str(path))


def read_objects(path: Path) -> list[dict]:
    """The objects a reference recorded (``OBJECTS_KEY``), each {"label", "box",
    "pixels"}; [] where it has none or they do not read."""
    import json

    from PIL import Image

    try:
        with Image.open(path) as im:
            text = im.info.get(OBJECTS_KEY)
        found = json.loads(text) if isinstance(text, str) else []
    except (OSError, ValueError, SyntaxError, EOFError):
        return []
    if not isinstance(found, list):
        return []
    return [o for o in found if isinstance(o, dict) and isinstance(o.get("label"), str)
            and isinstance(o.get("box"), list) and len(o["box"]) == 4
            and all(isinstance(v, int) for v in o["box"])]
