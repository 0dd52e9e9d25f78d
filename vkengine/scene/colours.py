"""Colours and materials: ``<color>`` (in a model, or outside one as the current colour,
glColor), a light's and a material's ``<diffuse>``/``<ambient>``/``<specular>``/``<emissive>``
and ``<shininess>``, on the course's 0..255 scale.

A model whose colour is a glColor gets its material only once every light is read
(``resolve_colours``): lit, it is the colour's material; unlit, its flat colour.

A scene without lights that names a texture or a colour is drawn filled and unlit, as the
students' engines drew it (``fill_unlit``): every material becomes flat, textures at full
brightness, colours flat, the models without either white. A scene with neither keeps the
course's white wireframe.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vkengine.scene._xml import XmlElement
from vkengine.scene.reader import AttrValue, ElementReader
from vkengine.scene.state import LoadState
from vkengine.scene.types import Material

DEFAULT_COLOR: dict[str, tuple[float, ...]] = {
    "diffuse": (200.0, 200.0, 200.0),
    "ambient": (50.0, 50.0, 50.0),
    "specular": (0.0, 0.0, 0.0),
    "emissive": (0.0, 0.0, 0.0),
}
# A warning about a <color> outside a model names this many of the models that took it.
NAMED = 5


@dataclass(eq=False)
class Colour:
    """A ``<color>``: ``colors`` (0..255, over the default material) and ``shininess`` for
    lit scenes; ``flat`` (0..255) the colour a model is drawn in without lights, where the
    ``<color>`` is a glColor (None: drawn as the course draws unlit scenes, white);
    ``outside`` a ``<model>``: then ``took`` lists the models that took it."""

    el: XmlElement
    colors: dict[str, tuple[float, ...]]
    shininess: float
    flat: tuple[float, ...] | None
    outside: bool
    took: list[str] = field(default_factory=list)


def glcolor(el: XmlElement) -> bool:
    """A ``<color>`` in the glColor form: r, g or b written on it."""
    return el.name == "color" and any(k in el.attrs for k in "rgb")


def make_material(colour: Colour | None, texture: Path | None) -> Material:
    """The material of a model drawn in ``colour`` (None: the default) and ``texture``."""
    colors = colour.colors if colour is not None else DEFAULT_COLOR
    return Material(
        diffuse=np.array(colors["diffuse"]) / 255.0,
        ambient=np.array(colors["ambient"]) / 255.0,
        specular=np.array(colors["specular"]) / 255.0,
        emissive=np.array(colors["emissive"]) / 255.0,
        shininess=colour.shininess if colour is not None else 0.0,
        texture=texture,
    )


def _default_colours(m: Material) -> bool:
    """``m`` has the default colours (no ``<color>``, or one that writes the defaults)."""
    d = make_material(None, m.texture)
    return not m.flat and m == d


def flat_material(m: Material) -> Material:
    """``m`` drawn without lights, as glColor draws: a flat material already is; else its
    emissive colour where it has one, its diffuse where it has a colour, white where it
    has none (a texture then shows at full brightness)."""
    if m.flat:
        return m
    if m.emissive.any():
        colour = m.emissive
    elif _default_colours(m):
        colour = np.ones(3)
    else:
        colour = m.diffuse
    black = np.zeros(3)
    return Material(diffuse=black, ambient=black, specular=black, emissive=colour,
                    texture=m.texture, flat=True)


class ColourReader:
    """``<color>`` and the colour children of lights and colours: appends to
    ``state.outside`` the ``<color>``s outside a model; ``resolve_colours`` and
    ``fill_unlit`` set the materials of ``state.instances`` (``state.pending``,
    ``state.material_index``) once the lights are known."""

    def __init__(self, read: ElementReader, state: LoadState) -> None:
        self.read = read
        self.state = state

    def colour(self, el: XmlElement, outside: bool) -> Colour:
        """A ``<color>``: its material over the default, and its flat colour (for scenes
        without lights) where it is a glColor: r g b written, or outside a model."""
        values = self.read.attrs(el)
        colors = dict(DEFAULT_COLOR)
        flat: tuple[float, ...] | None = None
        if any(k in values for k in "rgb"):
            colors["diffuse"] = flat = self.glcolor_rgb(el, values)
        written: list[float] = []
        shininess = self.color_children(el, colors, written)
        self.small_scale(el, written, "color")
        if (flat is not None or outside) and any(c.name == "diffuse" for c in el.children):
            flat = colors["diffuse"]
        return Colour(el, colors, shininess, flat, outside)

    def outside_colour(self, el: XmlElement) -> Colour:
        """A ``<color>`` outside a ``<model>``: the current colour from here on."""
        made = self.colour(el, outside=True)
        self.state.outside.append(made)
        return made

    def glcolor_rgb(self, el: XmlElement, values: dict[str, AttrValue]) -> tuple[float, ...]:
        """r g b attributes of a ``<color>`` (glColor): all <= 1 on the 0..1 scale
        (glColor3f), else 0..255 (glColor3ub); a missing one 0; clamped, as glColor."""
        rgb = [float(values.get(k, 0.0)) for k in "rgb"]
        scale = 255.0 if max(rgb) <= 1.0 else 1.0
        out = []
        for key, v in zip("rgb", rgb, strict=True):
            top = 255.0 / scale
            if not 0.0 <= v <= top and key in values:
                self.read.warn(el, f"<{el.tag}> {el.attrs[key][0]}={v:g} is outside 0..{top:g}: "
                          f"taken as {min(max(v, 0.0), top):g}, as glColor clamps it", key,
                          kind="colour range")
            out.append(min(max(v, 0.0), top) * scale)
        return tuple(out)

    def resolve_colours(self, lit: bool) -> None:
        """The materials of the models that took a glColor, now that it is known whether
        the scene is lit; and the warning of each ``<color>`` outside a model."""
        self.pending_materials(lit)
        for colour in self.state.outside:
            self.warn_outside(colour, lit)

    def pending_materials(self, lit: bool) -> None:
        """The material of each model that took a glColor (``pending``)."""
        for index, colour, texture in self.state.pending:
            if lit or colour.flat is None:
                material = make_material(colour, texture)
            else:  # unlit: the flat colour alone, as glColor drew without lighting
                black = np.zeros(3)
                material = Material(diffuse=black, ambient=black, specular=black,
                                    emissive=np.array(colour.flat) / 255.0, texture=texture,
                                    flat=True)
            self.state.instances[index].material = self.state.material_index.setdefault(
                material, len(self.state.material_index))

    def fill_unlit(self, world: XmlElement) -> bool:
        """In a scene without lights: when some model has a texture or a colour, make every
        material flat (drawn filled and unlit) and say so in one warning; True then."""
        materials = list(self.state.material_index)
        used = {i.material for i in self.state.instances}
        if not any(materials[k].texture is not None or materials[k].flat
                   or not _default_colours(materials[k]) for k in used):
            return False
        index: dict[Material, int] = {}
        self.state.material_index = index
        remap = [index.setdefault(flat_material(m), len(index)) for m in materials]
        for inst in self.state.instances:
            inst.material = remap[inst.material]
        self.read.warn(world, "no <lights>, but textures or colours: drawn filled and unlit "
                  "(textures at full brightness, colours flat, models without either white), "
                  "as the students' engines drew such scenes; add <lights> to light them",
                  kind="filled without lights")
        return True

    def warn_outside(self, colour: Colour, lit: bool) -> None:
        """The warning of a ``<color>`` outside a model: which models took it, and how."""
        el = colour.el
        if not colour.took:
            self.read.warn(el, f"<{el.tag}> outside a <model> colours no model: none after it "
                      "in its group takes it (a model's own <color> wins)",
                      kind="colour outside a model")
            return
        shown = ", ".join(colour.took[:NAMED])
        more = len(colour.took) - NAMED
        if more > 0:
            shown += f" and {more:,} more"
        if colour.flat is not None and not lit:
            how = ("drawn in the flat colour (" + ", ".join(f"{v:g}" for v in colour.flat)
                   + ") of 0..255, as glColor without lights")
        elif glcolor(el):
            how = "as their diffuse colour"
        else:
            how = "as their material"
        self.read.warn(el, f"<{el.tag}> outside a <model> is the current colour, as glColor: "
                  f"the models after it take it ({how}): {shown}",
                  kind="colour outside a model")

    def rgb(self, el: XmlElement, values: dict[str, AttrValue], default: tuple[float, ...],
            written: list[float]) -> tuple[float, ...]:
        """r g b of ``el`` (0..255) over ``default``; appends the written ones to
        ``written``."""
        rgb = self.read.vec(values, ("r", "g", "b"), default)
        for key, v in zip("rgb", rgb, strict=True):
            if key in values:
                written.append(v)
                if not 0.0 <= v <= 255.0:
                    self.read.warn(el, f"<{el.tag}> value {v:g} is outside 0..255: drawn as "
                              "written, as OpenGL does (it does not clamp material and light "
                              "colours)", key, kind="colour range")
        return tuple(rgb)

    def color_children(self, el: XmlElement, colors: dict[str, tuple[float, ...]],
                        written: list[float]) -> float:
        """Fill ``colors`` from ``el``'s colour children; returns the shininess."""
        shininess = 0.0
        seen: set[str] = set()
        for child in el.children:
            shine = child.name == "shininess" and el.name == "color"
            if child.name == "color" and el.name == "light":
                continue   # the light reads it (world.py)
            if child.name not in colors and not shine:
                self.read.unknown(child, el)
            elif not self.read.first(child, seen):
                continue
            elif child.name in colors:
                values = self.read.attrs(child)
                self.read.no_children(child)
                colors[child.name] = self.rgb(child, values, colors[child.name], written)
            else:
                values = self.read.attrs(child)
                self.read.no_children(child)
                shininess = float(values.get("value", 0.0))
                if shininess < 0.0:
                    self.read.error(child, f"shininess {shininess:g} is outside 0..128 (a "
                               "negative exponent cannot be drawn)", "value")
                    shininess = 0.0
                elif shininess > 128.0:
                    self.read.warn(child, f"shininess {shininess:g} is outside 0..128, which "
                              "OpenGL refuses (an OpenGL engine keeps its previous "
                              "shininess): drawn as written", "value", kind="shininess range")
        return shininess

    def small_scale(self, el: XmlElement, written: list[float], what: str) -> None:
        """Warn when every colour component written is <= 1 and some is > 0."""
        if written and max(written) <= 1.0 and max(written) > 0.0:
            self.read.warn(el, f"the <{el.tag}> components are all between 0 and 1, but colours "
                      "are on a 0..255 scale: drawn as written (nearly black); for a 0..1 "
                      "colour multiply by 255 (0.8 -> 204)", kind=f"0..1 {what}")
