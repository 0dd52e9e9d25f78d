"""The per-object regions of ``vkengine compare --objects`` (and ``vkengine batch
--objects``): the scene copied with each top-level group in a flat colour of its own (every
other model black, materials and textures removed), rendered, and read back as one screen
mask per group, dilated like the drawn masks.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import EngineError
from ..scene.files import normalise_file_name
from .compare_measures import DILATE, max_filter

if TYPE_CHECKING:
    from ..api import Renderer
    from ..scene import XmlElement


@dataclass
class Region:
    """A top-level group of the scene: its label and (H, W) bool screen mask (dilated)."""

    label: str
    mask: np.ndarray


def _id_color(k: int) -> tuple[int, int, int]:
    """Colour number ``k`` (1..215) of a 6-level-per-channel cube (black is 0)."""
    return (k // 36 % 6 * 51, k // 6 % 6 * 51, k % 6 * 51)


MAX_REGIONS = 215


def _xml(el: XmlElement, inner: dict[int, str]) -> str:
    """``el`` as XML text; ``inner[id(e)]`` is put first inside element ``e``."""
    attrs = "".join(f" {name}={quoteattr(value)}" for name, value in el.attrs.values())
    body = inner.get(id(el), "") + "".join(_xml(c, inner) for c in el.children)
    return f"<{el.tag}{attrs}>{body}</{el.tag}>"


def _top_groups(world: XmlElement) -> list[tuple[XmlElement, list[XmlElement]]]:
    """(group, elements) per region: the groups at the first level with more than one,
    going through wrapper groups (one group holding all); a wrapper's own models (beside
    its groups) are a region of their own."""
    node = world
    while True:
        groups = [c for c in node.children if c.name == "group"]
        if len(groups) != 1:
            return [(g, [g]) for g in groups]
        g = groups[0]
        sub = [c for c in g.children if c.name == "group"]
        own = [c for c in g.children if c.name == "models"]
        if not sub:
            return [(g, [g])]
        if own:
            return [(g, own)] + [(s, [s]) for s in sub]
        node = g


def _models(el: XmlElement) -> list[XmlElement]:
    out: list[XmlElement] = []
    stack = [el]
    while stack:
        e = stack.pop()
        if e.name == "model":
            out.append(e)
        stack.extend(reversed(e.children))
    return out


def _id_color_xml(rgb: tuple[int, int, int]) -> str:
    black = ' R="0" G="0" B="0"'
    r, g, b = rgb
    return (f"<color><diffuse{black}/><ambient{black}/><specular{black}/>"
            f'<emissive R="{r}" G="{g}" B="{b}"/><shininess value="0"/></color>')


def _strip_materials(el: XmlElement, base: Path) -> None:
    """Every ``<texture>`` and ``<color>`` under ``el`` removed (those inside a model, those
    written after it as siblings, a glColor), and every model's file made absolute."""
    stack = [el]
    while stack:
        e = stack.pop()
        if e.name == "model" and "file" in e.attrs:
            name, file = e.attrs["file"]
            e.attrs["file"] = (name, str((base / normalise_file_name(file)).resolve()))
        e.children = [c for c in e.children if c.name not in ("texture", "color")]
        stack.extend(e.children)


def id_scenes(scene_path: Path) -> tuple[list[str], list[str]]:
    """The scene's XML, once per ``MAX_REGIONS`` regions, with every model of region k of
    that pass in flat colour ``_id_color(k)`` and every other model black (lit by nothing:
    emissive only; textures and colours removed; model paths absolute), and the labels of
    all the regions."""
    from ..scene import parse_xml

    world = parse_xml(scene_path.read_bytes(), str(scene_path)).root
    regions = _top_groups(world)
    _strip_materials(world, scene_path.parent)
    labels: list[str] = []
    region_models: list[list[XmlElement]] = []
    for group, elements in regions:
        models = [m for e in elements for m in _models(e)]
        names = [Path(m.attrs.get("file", ("", "?"))[1]).name for m in models]
        shown = ", ".join(dict.fromkeys(names[:3]))
        more = f" +{len(names) - 3}" if len(names) > 3 else ""
        own = " (own models)" if elements[0] is not group else ""
        labels.append(f"group at line {group.line}{own}: {shown or 'no models'}{more}")
        region_models.append(models)
    all_models = _models(world)
    texts = []
    for first in range(0, max(len(regions), 1), MAX_REGIONS):
        black = _id_color_xml((0, 0, 0))
        inner = {id(m): black for m in all_models}   # occludes, but is no region
        for k, models in enumerate(region_models[first:first + MAX_REGIONS], start=1):
            colour = _id_color_xml(_id_color(k))
            for m in models:
                inner[id(m)] = colour
        if not any(c.name == "lights" for c in world.children):
            # A scene without lights is drawn white: one light makes the materials count.
            inner[id(world)] = ('<lights><light type="directional" dirx="0" diry="0" '
                                'dirz="1"/></lights>')
        texts.append(_xml(world, inner))
    return texts, labels


def id_scene(scene_path: Path) -> tuple[str, list[str]]:
    """The first of ``id_scenes``: the XML of the first ``MAX_REGIONS`` regions' colours, and
    the labels of those regions."""
    texts, labels = id_scenes(scene_path)
    return texts[0], labels[:MAX_REGIONS]


def object_regions(scene_path: Path, width: int, height: int, time: float,
                   renderer: Renderer) -> list[Region]:
    """One ``Region`` per top-level group: where it is drawn (filled, in front of the
    others) in a ``width`` x ``height`` render at ``time``, dilated like the masks. Over
    ``MAX_REGIONS`` groups the scene is drawn once per ``MAX_REGIONS`` of them."""
    texts, labels = id_scenes(scene_path)
    out: list[Region] = []
    with tempfile.TemporaryDirectory(prefix="vkengine-compare-") as tmp:
        xml = Path(tmp) / "ids.xml"
        for n, text in enumerate(texts):
            xml.write_text(text, encoding="utf-8")
            try:
                ids = renderer.render(xml, time, (width, height), polygon="fill",
                                      shading="gouraud", samples=1)[..., :3]
            except EngineError as exc:   # the copy's path and lines mean nothing to the user
                why = str(exc).replace(f"{xml}:", "").replace(str(xml), "").strip(" :")
                raise EngineError(f"{scene_path}: cannot render its objects' regions "
                                  f"({why})") from None
            # Nearest level per channel (51 apart): exact colours survive the UNORM trip.
            level = (ids.astype(np.int16) + 25) // 51
            k = level[..., 0] * 36 + level[..., 1] * 6 + level[..., 2]
            first = n * MAX_REGIONS
            for i, label in enumerate(labels[first:first + MAX_REGIONS], 1):
                out.append(Region(label, _dilated(k == i)))
    return out


def _dilated(mask: np.ndarray) -> np.ndarray:
    """``max_filter(mask, DILATE)``, computed within the mask's bounding box (and its
    margin): the same pixels, at the cost of the object's size, not the image's."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    out = np.zeros_like(mask)
    if not len(rows):
        return out
    r = DILATE // 2
    y0, y1 = max(rows[0] - r, 0), min(rows[-1] + r + 1, mask.shape[0])
    x0, x1 = max(cols[0] - r, 0), min(cols[-1] + r + 1, mask.shape[1])
    out[y0:y1, x0:x1] = max_filter(mask[y0:y1, x0:x1], DILATE)
    return out
