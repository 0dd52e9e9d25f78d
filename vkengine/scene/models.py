"""``<models>`` and ``<model>``: the scene's instances, one a ``<model>`` in document order,
each with its model file, its texture and its material.

A ``<texture>`` or ``<color>`` written after a ``<model .../>`` as its sibling belongs to that
model (with a warning), except a glColor ``<color r g b/>``: that is the current colour.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from generator.errors import quote
from vkengine.scene._xml import XmlElement
from vkengine.scene.colours import Colour, ColourReader, glcolor, make_material
from vkengine.scene.files import FileReader
from vkengine.scene.program import InstanceSpec
from vkengine.scene.reader import ElementReader
from vkengine.scene.state import LoadState

if TYPE_CHECKING:
    from vkengine.scene.groups import GroupWalk


def has_models(el: XmlElement) -> bool:
    """A ``<models>`` with a ``<model>`` in it."""
    return el.name == "models" and any(c.name == "model" for c in el.children)


class ModelReader:
    """``<models>`` and ``<model>``: fills ``state.instances``, ``state.model_index``,
    ``state.material_index`` and ``state.pending`` (a glColor's models); their files are
    read by ``files``, their colours by ``colours``."""

    def __init__(self, read: ElementReader, state: LoadState, files: FileReader,
                 colours: ColourReader) -> None:
        self.read = read
        self.state = state
        self.files = files
        self.colours = colours

    def models(self, models: XmlElement, g: GroupWalk) -> None:
        self.read.attrs(models)
        children = models.children
        if has_models(models):
            g.drew(models)
        i = 0
        while i < len(children):
            model = children[i]
            i += 1
            if model.name == "color":  # before the models, or a glColor between them
                g.colour = self.colours.outside_colour(model)
                continue
            if model.name != "model":
                self.read.unknown(model, models)
                continue
            extra = self.siblings(model, children, i)
            i += len(extra)
            self.model(model, model.children + extra, g)

    def siblings(self, model: XmlElement, children: list[XmlElement], i: int
                 ) -> list[XmlElement]:
        """The ``<texture>``/``<color>`` from ``children[i]`` on, written after a
        self-closed ``<model .../>`` as its siblings: meant for that model (a
        ``<color r g b/>``, glColor, is the current colour instead)."""
        extra: list[XmlElement] = []
        while i < len(children) and children[i].name in ("texture", "color") \
                and not glcolor(children[i]):
            sib = children[i]
            file = model.attrs.get("file", ("file", "..."))[1]
            shown = quote(file, quoted=False)
            self.read.warn(sib, f"<{sib.tag}> after <{model.tag} file=\"{shown}\"/> "
                      f"(line {model.line}) is taken as that model's; write it inside: "
                      f'<model file="{quote(file, quoted=False)}"><{sib.tag} .../></model>',
                      kind="sibling of a model")
            extra.append(sib)
            i += 1
        return extra

    def model(self, model: XmlElement, children: list[XmlElement], g: GroupWalk) -> None:
        """One ``<model>`` (``children``: its own and its siblings'): an instance, drawn with
        the group's state, unless its file or texture is unusable."""
        values = self.read.attrs(model)
        file_path = self.files.file_path(model, values, "model")
        texture, own, ok = self.material(model, children)
        colour = own if own is not None else g.colour
        if colour is not None and colour.outside:
            shown = quote(str(values.get('file', '?')), quoted=False)
            colour.took.append(f"{shown} (line {model.line})")
        if file_path is None or not ok:
            return
        m_index = self.state.model_index.setdefault(file_path, len(self.state.model_index))
        node, rel = g.state[0], g.state[1]
        if colour is None or (colour.flat is None and not colour.outside):
            material = make_material(colour, texture)
            t_index = self.state.material_index.setdefault(material, len(self.state.material_index))
        else:  # lit or flat: known once every light is read (load)
            t_index = -1
            self.state.pending.append((len(self.state.instances), colour, texture))
        self.state.instances.append(InstanceSpec(node, rel, m_index, t_index))

    def material(self, model: XmlElement, children: list[XmlElement]
                 ) -> tuple[Path | None, Colour | None, bool]:
        """A model's texture, its own ``<color>``, and whether its texture is usable."""
        texture: Path | None = None
        own: Colour | None = None
        seen: set[str] = set()
        ok = True
        for child in children:
            if child.name not in ("texture", "color"):
                self.read.unknown(child, model)
            elif not self.read.first(child, seen):
                continue
            elif child.name == "texture":
                values = self.read.attrs(child)
                self.read.no_children(child)
                texture = self.files.file_path(child, values, "texture")
                ok = ok and texture is not None
            else:
                own = self.colours.colour(child, outside=False)
        return texture, own, ok
