"""``load_scene``: the course's XML scene format -> ``Scene``; ``check_scene``: every problem.

One implementation serves both: the loader reports through a ``Diagnostics`` object that
raises at the first error when loading for rendering and collects every error and warning
for ``vkengine check``. Attributes are read through the table in schema.py (type, default,
accepted spellings), which docs/scene-format.md is tested against.

The loader is put together from one reader object an element family, one a module, each
handed what it uses: reader.py's ``ElementReader`` (messages and attribute values, atof.py
for numbers as C reads them), state.py's ``LoadState`` (the tables being built) and the
readers it calls: files.py (the scene file and the files it names), world.py (window,
camera, lights), groups.py (groups and transforms), models.py (models and instances) and
colours.py (colours and materials). This module makes them and drives them:
``load_scene``, ``check_scene`` and ``read_named``.

Conventions the loader settles (the course leaves them open):

* Element and attribute names and the light ``type`` value are matched case-insensitively;
  ``type`` also accepts ``spotlight``, ``pointlight`` and ``directionallight``.
* Defaults: window 512 x 512; camera position (0, 0, 5), lookAt (0, 0, 0), up (0, 1, 0),
  fov 60, near 1, far 1000 (any of them may be left out, also single attributes); a missing
  translate or rotate-axis component is 0, a missing scale component 1, a missing colour
  component the default colour's (diffuse 200, ambient 50, specular and emissive 0; lights
  diffuse and specular 255, ambient 0), shininess 0. An empty value (``y=""``) is a warning
  and the default.
* Light directions are normalised; a spot light needs ``cutoff`` in [0, 180] (0, which
  lights only the axis, and 90..180, which OpenGL refuses, with a warning). A light's
  ``r g b`` set its diffuse and specular colour; ``<diffuse>``, ``<specular>`` and
  ``<ambient>`` children set one each. Colours outside 0..255 and a shininess above 128 are
  drawn as written, with a warning (OpenGL does not clamp colours); a negative shininess is
  an error.
* A timed rotate with a negative time spins the other way (period |time|). A zero rotation
  axis is a warning and no rotation.
* Several root ``<group>``s are all drawn, in order; a world without one is an empty scene.
* A group's transforms apply to all of it, wherever they stand (one written after models is
  a warning), several in the order written (with a warning), except in a group with
  ``<models>`` both before and after a ``<transform>``: that group is read in document
  order, as the students' sequential OpenGL engines drew it (the models and groups before a
  transform keep the matrix in force before it; a warning). A ``<color>`` outside a
  ``<model>`` (in the group, a ``<transform>`` or ``<models>``) is the current
  colour, glColor, of the models after it, inherited by nested groups and ended with its
  group; a model's own ``<color>`` wins. Without lights such models (and those with a
  ``<color r g b/>``) are drawn in that flat colour (``Material.flat``).
* Instances are the ``<model>`` elements in document order. A ``<texture>`` or ``<color>``
  written after a ``<model .../>`` as its sibling belongs to that model (with a warning),
  except a glColor ``<color r g b/>``.
* Colours are on the course's 0..255 scale; a ``<color>`` (or a light) whose components are
  all <= 1 (some > 0) is drawn as written, with a warning that 0..1 was probably meant.
* Unknown elements, unknown attributes and stray text are warnings (with their line and a
  suggestion for a misspelt name), never errors, and what is inside an unknown element is
  still checked (as warnings); a known element in the wrong place says where it belongs.
  A number followed by more (``1/1.39``) is its leading number, as C's atof reads it, with a
  warning. Values that cannot be meant (non-numbers, NaN/inf, numbers beyond +-1e18, a zero
  time, near >= far, ...) are errors.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from generator.errors import quote
from vkengine.errors import EngineError, SceneError
from vkengine.scene._xml import XmlDocument, XmlElement, parse_xml
from vkengine.scene.colours import ColourReader
from vkengine.scene.diagnostics import Diagnostics
from vkengine.scene.files import FileReader, read_scene_file
from vkengine.scene.groups import GroupReader
from vkengine.scene.legacy import ROOTS, read_dialect
from vkengine.scene.models import ModelReader
from vkengine.scene.reader import ElementReader
from vkengine.scene.scene import Scene
from vkengine.scene.state import LoadState
from vkengine.scene.types import Camera, Light
from vkengine.scene.world import WorldReader

T = TypeVar("T")
# An XML declaration naming an encoding, which a Python string no longer has.
_DECLARED_ENCODING = re.compile(rb"^\s*<\?xml[^>]*\?>")

__all__ = ["check_scene", "load_scene", "load_scene_text", "read_named"]


def load_scene(path: str | os.PathLike[str], check_files: bool = True) -> Scene:
    """Read a scene file.

    ``check_files``: require every model and texture file named by the scene to exist
    (paths are relative to the XML file's folder; the scene stores them absolute).
    Raises SceneError with a one-line ``file:LINE: what is wrong`` message on the first
    error; warnings are in ``Scene.warnings``.
    """
    diag = Diagnostics(str(path), collect=False)
    scene = _loader(path, diag, check_files).load()
    assert scene is not None  # without collecting, any error raised
    return scene


def load_scene_text(text: str, folder: str | os.PathLike[str] = ".",
                    name: str = "<xml string>") -> Scene:
    """A scene from the XML ``text`` itself (a notebook's string), its model and texture
    paths relative to ``folder``; messages name it ``name`` (``<xml string>:LINE: ...``)."""
    if not isinstance(text, str):
        raise SceneError(f"{name}: the scene must be a string of XML, got "
                         f"{type(text).__name__}")
    data = text.encode("utf-8")
    if _DECLARED_ENCODING.match(data):   # a str is Unicode already: not re-decoded
        data = _DECLARED_ENCODING.sub(b"", data, count=1)
    doc = parse_xml(data, name)
    diag = Diagnostics(name, collect=False)
    scene = _Loader(doc, Path(folder).resolve() / name, diag, True).load()
    assert scene is not None  # without collecting, any error raised
    return scene


def check_scene(path: str | Path, open_files: bool = True) -> Diagnostics:
    """Every error and warning of a scene file (``vkengine check``).

    ``open_files``: also read every model and texture file the scene names, reporting a
    file that cannot be used at the first scene line naming it.
    """
    diag = Diagnostics(str(path), collect=True)
    try:
        loader = _loader(path, diag, True)
        loader.load()
    except SceneError as err:  # the file cannot be parsed at all: one error
        line, col, text = _split_located(err, str(path))
        diag.error(line, col, text)
        return diag
    if open_files:
        loader.open_files()
    return diag


def read_named(scene: Scene, read: Callable[[Any], T], path: Path | None) -> T:
    """``read(path)`` for a model or texture file of ``scene``; its EngineError comes back
    prefixed with the scene line that names the file: ``scene.xml:LINE: path: what``."""
    try:
        return read(path)
    except EngineError as err:
        line = getattr(scene, "file_lines", {}).get(path)
        where = f"{scene.path}:{line}" if line else f"{scene.path}"
        raise SceneError(f"{where}: {err}") from None


def _split_located(err: SceneError, source: str) -> tuple[int, int, str]:
    text = str(err)
    col = err.column
    head, sep, rest = text.partition(": ")
    if head.startswith(source + ":") and sep:
        tail = head[len(source) + 1:]
        if tail.isdigit():
            return int(tail), col, rest
    if head == source and sep:
        return 0, 0, rest
    return 0, 0, text


def _loader(path: str | os.PathLike[str], diag: Diagnostics, check_files: bool) -> _Loader:
    """The loader of the scene file ``path``, parsed but not yet loaded."""
    data, resolved = read_scene_file(path)
    doc = parse_xml(data, str(path))
    loader = _Loader(doc, resolved, diag, check_files)
    loader.state.dialect = read_dialect(doc)   # earlier years' syntax, rewritten into today's
    return loader


class _Loader:
    """One scene file read into the scene's tables: ``state`` (a ``LoadState``), filled by
    one reader an element family, each handed the ``ElementReader`` (messages, attribute
    values) and the state and readers it uses."""

    def __init__(self, doc: XmlDocument, path: Path, diag: Diagnostics, check_files: bool) -> None:
        self.read = ElementReader(doc, diag)
        self.state = LoadState(path, check_files)
        self.colours = ColourReader(self.read, self.state)
        self.files = FileReader(self.read, self.state)
        self.world = WorldReader(self.read, self.colours)
        models = ModelReader(self.read, self.state, self.files, self.colours)
        self.groups = GroupReader(self.read, self.state, models, self.colours, self.world)

    def load(self) -> Scene | None:
        """The scene; None when collecting and there were errors."""
        read, state = self.read, self.state
        root = read.doc.root
        warn_guessed_encoding(read.doc, read.diag)
        if root.name != "world":
            years = " or ".join(f"<{k}> ({v})" for k, v in ROOTS.items())
            read.error(root, f"the root element is <{quote(root.tag, quoted=False)}>, not one "
                       f"of the course's: expected {years}")
            return None
        if state.dialect:
            read.warn(root, state.dialect, kind="earlier syntax")
        read.attrs(root)
        width, height, camera, lights, window_line = self.world_children(root)
        self.colours.resolve_colours(bool(lights))
        filled = not lights and self.colours.fill_unlit(root)
        if read.diag.errors:
            return None
        return Scene(
            path=state.path,
            name=state.path.name,
            width=width,
            height=height,
            camera=camera,
            lights=lights,
            model_files=list(state.model_index),
            materials=list(state.material_index),
            instance_model=np.array([i.model for i in state.instances], dtype=np.int32),
            instance_material=np.array([i.material for i in state.instances], dtype=np.int32),
            paths=state.paths,
            warnings=read.diag.warning_lines(),
            file_lines=state.file_lines,
            window_line=window_line,
            filled_unlit=filled,
            camera_written=not state.dialect or any(c.name == "camera" for c in root.children),
            _nodes=state.nodes,
            _instances=state.instances,
        )

    def open_files(self) -> None:
        """Read every model and texture the scene names (check mode)."""
        self.files.open_files()

    def world_children(self, root: XmlElement) -> tuple[int, int, Camera, list[Light], int]:
        """Read ``<world>``'s children: (width, height, camera, lights, line of <window>)."""
        read, world = self.read, self.world
        width = height = 512
        camera = Camera()
        lights: list[Light] = []
        seen: set[str] = set()
        window_line = 0
        for child in root.children:
            if child.name in ("window", "camera"):
                if not read.first(child, seen):
                    continue
                if child.name == "window":
                    width, height = world.window(child)
                    window_line = child.line
                else:
                    camera = world.camera(child)
            elif child.name == "lights":
                lights += world.lights(child, len(lights))
            elif child.name == "group":
                self.groups.group_tree(child)
            elif child.name in ("models", "model"):
                read.warn(child, f"<{child.tag}> directly in <{root.tag}>, outside any "
                          "<group>: drawn as a group of its own", kind="models outside group")
                self.groups.group_tree(XmlElement("group", "group", {}, child.line,
                                                  child.offset, [child]))
            else:
                read.unknown(child, root)
        lights += self.state.group_lights
        world.check_light_count(lights)
        none_drawn(read, self.state, root)
        return width, height, camera, lights, window_line


def none_drawn(read: ElementReader, state: LoadState, root: XmlElement) -> None:
    """A warning where the scene has ``<model>``s but none of them is drawn: the picture
    would be empty without a word (each ignored element has its own warning)."""
    if state.instances:
        return
    stack, first, count = [root], None, 0
    while stack:
        el = stack.pop()
        if el.name == "model":
            count += 1
            first = el if first is None or el.line < first.line else first
        stack.extend(el.children)
    if first is not None and not read.diag.errors:
        read.warn(first, f"none of the scene's {count} <model>s is drawn (see the "
                  "warnings above): the picture is empty", kind="nothing drawn")


def warn_guessed_encoding(doc: XmlDocument, diag: Diagnostics) -> None:
    """One warning where the file declared no encoding and was not UTF-8, one where
    attribute values had no quotes."""
    if doc.unquoted:
        diag.warning(doc.unquoted, 1, "attribute values without quotes "
                     "(x=10): not XML, read as TinyXML reads them, with the quotes "
                     'added; write x="10"', "unquoted values")
    if doc.guessed is None:
        return
    codec, offset = doc.guessed
    data = doc.data
    name = "Windows-1252" if codec == "windows-1252" else "Latin-1 (ISO-8859-1)"
    diag.warning(data.count(b"\n", 0, offset) + 1, doc.column(offset),
                 f"not UTF-8 text (byte 0x{data[offset]:02x}) and no encoding "
                 f"declared: read as {name}, as Windows editors save it; declare "
                 f'it: <?xml version="1.0" encoding="{codec}"?>',
                 "encoding guessed")
