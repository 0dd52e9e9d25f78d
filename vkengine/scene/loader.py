"""``load_scene``: the course's XML scene format -> ``Scene``; ``check_scene``: every problem.

One implementation serves both: the loader reports through a ``Diagnostics`` object that
raises at the first error when loading for rendering and collects every error and warning
for ``vkengine check``. Attributes are read through the table in schema.py (type, default,
accepted spellings), which docs/scene-format.md is tested against.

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

import difflib
import errno
import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from generator.inputs import InputError, read_input, resolve
from generator.inputs import check as check_input
from vkengine.errors import EngineError, SceneError
from vkengine.scene import transforms as tf
from vkengine.scene._xml import XmlDocument, XmlElement, parse_xml, quote
from vkengine.scene.curves import CatmullRom
from vkengine.scene.diagnostics import Diagnostics
from vkengine.scene.scene import InstanceSpec, NodeSpec, Scene
from vkengine.scene.schema import (
    BOOL,
    BOOLEANS,
    CHOICE,
    ELEMENTS,
    INTEGER,
    LIGHT_TYPES,
    MAGNITUDE_LIMIT,
    NUMBER,
    SPELLING,
    Attr,
)
from vkengine.scene.types import Camera, Light, Material

_DEFAULT_COLOR = {
    "diffuse": (200.0, 200.0, 200.0),
    "ambient": (50.0, 50.0, 50.0),
    "specular": (0.0, 0.0, 0.0),
    "emissive": (0.0, 0.0, 0.0),
}
_LIGHT_COLOR = {
    "diffuse": (255.0, 255.0, 255.0),
    "specular": (255.0, 255.0, 255.0),
    "ambient": (0.0, 0.0, 0.0),
}
_POS, _DIR = ("posx", "posy", "posz"), ("dirx", "diry", "dirz")
# The attributes each light type needs.
_LIGHT_NEEDS = {"point": _POS, "directional": _DIR, "spot": (*_POS, *_DIR, "cutoff")}
# Shorter periods make t / period overflow for times a window reaches in days.
_MIN_PERIOD = 1e-3
# Beyond this far / near ratio a float32 depth buffer loses most of its precision (the far
# plane itself lands on depth 1.0): a warning, since OpenGL engines draw such scenes too.
_DEPTH_RATIO = 1e7
# Catmull-Rom weights sum to at most 1.25 in absolute value: |curve(t)| <= 1.25 max |p|.
_CR_OVERSHOOT = 1.25
# A warning about a <color> outside a model names this many of the models that took it.
_NAMED = 5
T = TypeVar("T")
_ATTRS = {name: {a.name: a for a in el.attrs} for name, el in ELEMENTS.items()}


@dataclass(eq=False)
class _Colour:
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


@dataclass(eq=False)
class _Group:
    """A group being walked, in document order: ``state`` (node, rel, lin, tr) is what
    its next model or group is drawn with: the nearest animated node above (-1: none),
    the constant (4, 4) product since then, and bounds on the world matrix's 3x3 part
    (spectral norm) and translation (length), to refuse transforms the GPU's float32
    cannot hold before they overflow anywhere. ``colour``: the current glColor;
    ``sequential``: its transforms are applied where they stand (``_sequential``); ``spin``:
    the curve node a timed rotate may still be fused into (-1: none); ``drawn``: the line
    of its first models or group (0: none yet); ``transforms``: how many it has had."""

    el: XmlElement
    children: Iterator[XmlElement]
    state: tuple
    colour: _Colour | None
    sequential: bool = False
    spin: int = -1
    drawn: int = 0
    transforms: int = 0

    def drew(self, el: XmlElement) -> None:
        """Models or a group drawn with the state as it is: no curve can take a spin now."""
        self.drawn = self.drawn or el.line
        self.spin = -1


def _has_models(el: XmlElement) -> bool:
    return el.name == "models" and any(c.name == "model" for c in el.children)


def _sequential(group: XmlElement) -> bool:
    """Whether ``group`` has ``<models>`` both before and after a ``<transform>``: only a
    sequential engine draws such a group as meant (some models moved, some not)."""
    models_before = transform_after = False
    for child in group.children:
        if _has_models(child):
            if transform_after:
                return True
            models_before = True
        elif child.name == "transform" and models_before:
            transform_after = True
    return False


def _glcolor(el: XmlElement) -> bool:
    """A ``<color>`` in the glColor form: r, g or b written on it."""
    return el.name == "color" and any(k in el.attrs for k in "rgb")


def _material(colour: _Colour | None, texture: Path | None) -> Material:
    colors = colour.colors if colour is not None else _DEFAULT_COLOR
    return Material(
        diffuse=np.array(colors["diffuse"]) / 255.0,
        ambient=np.array(colors["ambient"]) / 255.0,
        specular=np.array(colors["specular"]) / 255.0,
        emissive=np.array(colors["emissive"]) / 255.0,
        shininess=colour.shininess if colour is not None else 0.0,
        texture=texture,
    )


def load_scene(path: str | Path, check_files: bool = True) -> Scene:
    """Read a scene file.

    ``check_files``: require every model and texture file named by the scene to exist
    (paths are relative to the XML file's folder; the scene stores them absolute).
    Raises SceneError with a one-line ``file:LINE: what is wrong`` message on the first
    error; warnings are in ``Scene.warnings``.
    """
    diag = Diagnostics(str(path), collect=False)
    scene = _read(path, diag, check_files)
    assert scene is not None  # without collecting, any error raised
    return scene


def check_scene(path: str | Path, open_files: bool = True) -> Diagnostics:
    """Every error and warning of a scene file (``vkengine check``).

    ``open_files``: also read every model and texture file the scene names, reporting a
    file that cannot be used at the first scene line naming it.
    """
    diag = Diagnostics(str(path), collect=True)
    try:
        loader = _read(path, diag, True, keep_loader=True)
    except SceneError as err:  # the file cannot be parsed at all: one error
        line, col, text = _split_located(err, str(path))
        diag.error(line, col, text)
        return diag
    if open_files and isinstance(loader, _Loader):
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
    col = getattr(err, "column", 0)
    head, sep, rest = text.partition(": ")
    if head.startswith(source + ":") and sep:
        tail = head[len(source) + 1:]
        if tail.isdigit():
            return int(tail), col, rest
    if head == source and sep:
        return 0, 0, rest
    return 0, 0, text


def _read(
    path: str | Path, diag: Diagnostics, check_files: bool, keep_loader: bool = False
) -> Scene | _Loader | None:
    source = str(path)
    p = Path(path)
    try:
        # A regular file of at most inputs.LIMITS["scene"] bytes: a FIFO or /dev/zero is
        # refused before it is opened.
        data = read_input(p, "scene")
        resolved = resolve(p)
    except FileNotFoundError:
        raise SceneError(f"{source}: scene file not found") from None
    except OSError as err:
        if err.errno == errno.EISDIR:
            raise SceneError(f"{source}: is a directory, not a scene file") from None
        raise SceneError(f"{source}: cannot read scene file: {_os_reason(err, source)}") from None
    except ValueError:
        raise SceneError(f"{quote(source)}: the file name contains a NUL byte") from None
    except MemoryError:
        raise SceneError(f"{source}: not enough memory to read the scene file") from None
    doc = parse_xml(data, source)
    loader = _Loader(doc, resolved, diag, check_files)
    scene = loader.load()
    return loader if keep_loader else scene


def _os_reason(err: OSError, name: str) -> str:
    if err.errno == errno.ENAMETOOLONG:
        return f"the name is too long for the system ({len(name):,} characters)"
    return err.strerror or str(err)


class _Loader:
    def __init__(self, doc: XmlDocument, path: Path, diag: Diagnostics, check_files: bool) -> None:
        self.doc = doc
        self.path = path
        self.base = path.parent
        self.diag = diag
        self.check_files = check_files
        self.ignoring: list[str] = []
        """Tags of the unknown elements being walked: problems inside are warnings."""
        self.nodes: list[NodeSpec] = []
        self.instances: list[InstanceSpec] = []
        self.model_index: dict[Path, int] = {}
        self.material_index: dict[Material, int] = {}
        self.paths: list[CatmullRom] = []
        self.files: dict[str, Path | None] = {}
        self.file_lines: dict[Path, int] = {}
        self.file_kind: dict[Path, tuple[str, int]] = {}
        """File -> (model or texture, column of the element first naming it)."""
        self.pending: list[tuple[int, _Colour, Path | None]] = []
        """Instances whose material is a glColor's: (instance, colour, texture)."""
        self.outside: list[_Colour] = []
        """The ``<color>``s outside a ``<model>``, in document order."""

    # ----------------------------------------------------------------- messages

    def at(self, el: XmlElement, attr: str | None) -> tuple[int, int]:
        item = el.attrs.get(attr) if attr is not None else None
        return self.doc.position(el, item[0] if item is not None else None)

    def error(self, el: XmlElement, message: str, attr: str | None = None,
              kind: str = "") -> None:
        """An error at ``el`` (or its attribute ``attr``, lower-case): raises when loading
        for rendering; inside an unknown element it is a warning."""
        if self.ignoring:
            self.warn(el, f"{message} (inside the ignored <{quote(self.ignoring[0])}>)",
                      attr, kind)
            return
        line, col = self.at(el, attr)
        self.diag.error(line, col, message, kind)

    def warn(self, el: XmlElement, message: str, attr: str | None = None,
             kind: str = "") -> None:
        line, col = self.at(el, attr)
        self.diag.warning(line, col, message, kind)

    def unknown(self, el: XmlElement, parent: XmlElement, hint: str = "") -> None:
        """Warn about an unknown element (suggesting a known one) or a known one in the
        wrong place (saying where it belongs), and check inside it."""
        allowed = ELEMENTS[parent.name].children if parent.name in ELEMENTS else ()
        if el.name in ELEMENTS:  # known, in the wrong place: never "did you mean" itself
            guess: str | None = el.name
            kind = "misplaced element"
            text = (f"<{quote(el.tag)}> does not belong inside <{quote(parent.tag)}> "
                    f"(ignored); {_belongs(el.name)}")
        else:
            guess = _closest(el.name, allowed) or _closest(el.name, tuple(ELEMENTS))
            kind = "unknown element"
            tip = f"; did you mean <{guess}>?" if guess else ""
            if guess and guess not in allowed:
                tip += f" ({_belongs(guess)})"
            text = f"unknown element <{quote(el.tag)}> inside <{quote(parent.tag)}> (ignored){tip}"
        if self.diag.wants("warning", kind):
            self.warn(el, text + hint, kind=kind)
        else:
            self.diag.count("warning", kind)
        self.ignoring.append(el.tag)
        try:
            self.walk_ignored(el, guess)
        finally:
            self.ignoring.pop()

    def walk_ignored(self, top: XmlElement, guess: str | None) -> None:
        """Check the attributes of everything inside an ignored element (as warnings)."""
        stack: list[tuple[XmlElement, str | None]] = [(top, guess)]
        while stack:
            el, name = stack.pop()
            if name is not None:
                self.attrs(el, name)
            for child in reversed(el.children):
                known = child.name in ELEMENTS
                stack.append((child, child.name if known else None))

    def first(self, child: XmlElement, seen: set[str]) -> bool:
        """Whether ``child`` is the first of its name (recorded in ``seen``); a later one
        is warned about and ignored."""
        if child.name in seen:
            self.warn(child, f"a second <{child.tag}> (ignored)")
            return False
        seen.add(child.name)
        return True

    def no_children(self, el: XmlElement) -> None:
        for child in el.children:
            self.unknown(child, el)

    # ----------------------------------------------------------------- values

    def attrs(self, el: XmlElement, name: str | None = None) -> dict[str, object]:
        """``el``'s attributes read through the table (as element ``name``, default its own):
        lower-case name -> float / bool / str, only those written with a usable value.

        Unknown attributes and empty values are warnings (an empty value means the
        default); a value of the wrong type is an error (and left out)."""
        spec = _ATTRS.get(name or el.name, {})
        out: dict[str, object] = {}
        for low, (written, raw) in el.attrs.items():
            a = spec.get(low)
            if a is None:
                self.unknown_attr(el, low, written, spec)
                continue
            value = raw.strip()
            if not value:
                if a.default is not None:
                    use = f"the default, {a.default}, is used"
                else:
                    use = "taken as not written"
                self.warn(el, f'<{quote(el.tag)}> {written}="" is empty ({use})', low,
                          kind="empty attribute value")
                continue
            if a.kind == NUMBER or a.kind == INTEGER:
                try:  # the fast path; NaN fails the range test and goes the slow one
                    number = float(value)
                    ok = -MAGNITUDE_LIMIT <= number <= MAGNITUDE_LIMIT and _plain(value)
                except ValueError:
                    ok = False
                if ok:
                    out[low] = number
                else:
                    slow = self.number(el, low, written, value)  # reports why
                    if slow is not None:
                        out[low] = slow
            elif a.kind == BOOL:
                word = BOOLEANS.get(value.lower())
                if word is None:
                    self.error(el, f'<{quote(el.tag)}> {written}="{quote(raw)}" must be true or '
                               "false", low)
                else:
                    out[low] = word
            elif a.kind == CHOICE:
                out[low] = value.lower()
            else:
                out[low] = value
        if el.text_line:
            self.diag.warning(el.text_line, el.text_col,
                              f"unexpected text inside <{quote(el.tag)}> (ignored)",
                              "unexpected text")
        return out

    def unknown_attr(self, el: XmlElement, low: str, written: str,
                     spec: dict[str, Attr]) -> None:
        kind = "unknown attribute"
        if not self.diag.wants("warning", kind):  # 200,000 of them cost a count each
            self.diag.count("warning", kind)
            return
        guess = _closest(low, tuple(spec))
        tip = f'; did you mean "{guess}"?' if guess else ""
        self.warn(el, f'unknown attribute "{quote(written)}" on <{quote(el.tag)}> '
                  f"(ignored){tip}", low, kind)

    def number(self, el: XmlElement, low: str, written: str, value: str) -> float | None:
        """``value`` as a usable number, or None after reporting why it is not.

        A value with a leading number and more after it (``1/1.39``, ``150'``, ``1,5``) is
        that number, as C's atof reads it (the students' engines did), with a warning."""
        try:
            if not _plain(value):
                raise ValueError(value)
            number = float(value)
        except ValueError:
            lead = _leading_number(value)
            if lead is None:
                self.error(el, f'<{quote(el.tag)}> {written}="{quote(value)}" is not a number',
                           low)
                return None
            text, number = lead
            if text != value:  # else a whole number Python does not read (0x1p3)
                self.warn(el, f"<{quote(el.tag)}> {written}: took {text} from "
                          f"'{quote(value)}', as C's atof reads it (ignored: "
                          f'"{quote(value[len(text):])}")', low, kind="leading number")
        if not math.isfinite(number):
            self.error(el, f'<{quote(el.tag)}> {written}="{quote(value)}" is not a finite '
                       "number", low)
            return None
        if abs(number) > MAGNITUDE_LIMIT:
            self.error(el, f'<{quote(el.tag)}> {written}="{quote(value)}" is too large: the '
                       f"engine's range is +-{MAGNITUDE_LIMIT:g} (the GPU computes in float32)",
                       low)
            return None
        return number

    @staticmethod
    def absent(el: XmlElement, key: str) -> bool:
        """Attribute ``key`` not written or empty (a bad value is written: reported)."""
        item = el.attrs.get(key)
        return item is None or not item[1].strip()

    def required(self, el: XmlElement, values: dict[str, object], key: str,
                 fallback: float = 0.0) -> float:
        value = values.get(key)
        if value is None:
            if self.absent(el, key):  # else its bad value was reported already
                self.error(el, f'<{quote(el.tag)}> needs attribute "{key}"',
                           kind="missing attribute")
            return fallback
        return float(value)  # type: ignore[arg-type]

    @staticmethod
    def vec(values: dict[str, object], keys: tuple[str, str, str],
            default: tuple[float, ...]) -> tuple[float, float, float]:
        get = values.get
        return (float(get(keys[0], default[0])), float(get(keys[1], default[1])),  # type: ignore[arg-type]
                float(get(keys[2], default[2])))  # type: ignore[arg-type]

    def file_path(self, el: XmlElement, values: dict[str, object], what: str) -> Path | None:
        raw = values.get("file")
        if raw is None:
            if self.absent(el, "file"):
                self.error(el, f'<{quote(el.tag)}> needs attribute "file"',
                           kind="missing attribute")
            return None
        assert isinstance(raw, str)
        if raw in self.files:  # big scenes name the same few files thousands of times
            return self.files[raw]
        resolved: Path | None = None
        problem = ""
        try:
            resolved = resolve(self.base / raw)
            if self.check_files:
                check_input(resolved)
        except FileNotFoundError:
            problem = f"{what} file not found: {quote(str(resolved), 300)}"
        except InputError as err:
            # A folder, a FIFO, a device, a loop of symbolic links: said as what it is.
            shown = quote(str(resolved or self.base / raw), 300)
            problem = (f"{what} file not found: {shown} (it is a folder)"
                       if err.errno == errno.EISDIR else f"{what} file {shown}: {err.strerror}")
            resolved = None
        except OSError as err:
            resolved = None
            problem = f'{what} file name "{quote(raw)}" cannot be used: {_os_reason(err, raw)}'
        except ValueError:
            resolved = None
            problem = f'{what} file name "{quote(raw)}" contains a NUL byte'
        if problem:
            self.error(el, problem, "file", kind=f"{what} file")
            resolved = None
        self.files[raw] = resolved
        if resolved is not None:
            self.file_lines.setdefault(resolved, el.line)
            self.file_kind.setdefault(resolved, (what, self.doc.column(el.offset)))
        return resolved

    def open_files(self) -> None:
        """Read every model and texture the scene names (check mode): a file that cannot be
        used is an error at the first line naming it."""
        from generator import ModelError, read_model
        from vkengine.scene.images import read_image

        for path, line in self.file_lines.items():
            kind, col = self.file_kind[path]
            try:
                if kind == "model":
                    read_model(path)
                else:
                    read_image(path)
            except (ModelError, EngineError) as err:
                self.diag.error(line, col, f"cannot use the {kind} file: {err}")
            except (OSError, ValueError, MemoryError) as err:
                self.diag.error(line, col, f"cannot read the {kind} file {quote(str(path), 300)}: "
                                f"{err.strerror if isinstance(err, OSError) else err}")

    # ----------------------------------------------------------------- world

    def load(self) -> Scene | None:
        """The scene; None when collecting and there were errors."""
        root = self.doc.root
        if root.name != "world":
            self.error(root, f"the root element is <{quote(root.tag)}>, expected <world>")
            return None
        self.attrs(root)
        width = height = 512
        camera = Camera()
        lights: list[Light] = []
        seen: set[str] = set()
        window_line = 0
        for child in root.children:
            if child.name in ("window", "camera"):
                if not self.first(child, seen):
                    continue
                if child.name == "window":
                    width, height = self.window(child)
                    window_line = child.line
                else:
                    camera = self.camera(child)
            elif child.name == "lights":
                self.attrs(child)
                for light in child.children:
                    if light.name == "light":
                        made = self.light(light)
                        if made is not None:
                            lights.append(made)
                    else:
                        self.unknown(light, child)
            elif child.name == "group":
                self.group_tree(child)
            else:
                self.unknown(child, root)
        self.resolve_colours(bool(lights))
        if self.diag.errors:
            return None
        return Scene(
            path=self.path,
            name=self.path.name,
            width=width,
            height=height,
            camera=camera,
            lights=lights,
            model_files=list(self.model_index),
            materials=list(self.material_index),
            instance_model=np.array([i.model for i in self.instances], dtype=np.int32),
            instance_material=np.array([i.material for i in self.instances], dtype=np.int32),
            paths=self.paths,
            warnings=self.diag.warning_lines(),
            file_lines=self.file_lines,
            window_line=window_line,
            _nodes=self.nodes,
            _instances=self.instances,
        )

    def window(self, el: XmlElement) -> tuple[int, int]:
        values = self.attrs(el)
        self.no_children(el)
        size = []
        for key in ("width", "height"):
            value = float(values.get(key, 512.0))  # type: ignore[arg-type]
            if value < 1 or not value.is_integer():
                self.error(el, f'<{el.tag}> {key}="{quote(el.attrs[key][1])}" must be a '
                           "positive integer", key)
                value = 512.0
            size.append(int(value))
        return size[0], size[1]

    def camera(self, el: XmlElement) -> Camera:
        self.attrs(el)
        d = Camera()
        vectors = {
            "position": tuple(d.position.tolist()),
            "lookat": tuple(d.look_at.tolist()),
            "up": tuple(d.up.tolist()),
        }
        fov, near, far = d.fov, d.near, d.far
        seen: set[str] = set()
        projection = el
        for child in el.children:
            if child.name not in ("position", "lookat", "up", "projection"):
                self.unknown(child, el)
                continue
            if not self.first(child, seen):
                continue
            values = self.attrs(child)
            self.no_children(child)
            if child.name == "projection":
                projection = child
                fov = float(values.get("fov", fov))  # type: ignore[arg-type]
                near = float(values.get("near", near))  # type: ignore[arg-type]
                far = float(values.get("far", far))  # type: ignore[arg-type]
            else:
                vectors[child.name] = self.vec(values, ("x", "y", "z"), vectors[child.name])
        if not 0.0 < fov < 180.0:
            self.error(projection, f"fov {fov:g} must be between 0 and 180 degrees", "fov")
            fov = d.fov
        if near <= 0.0:
            self.error(projection, f"near {near:g} must be positive", "near")
        elif near >= far:
            self.error(projection, f"near {near:g} must be less than far {far:g}", "far")
        elif far / near > _DEPTH_RATIO:
            self.warn(projection, f"far / near = {far / near:.3g} is over {_DEPTH_RATIO:g}: "
                      "distant surfaces may fight in the depth buffer (raise near)", "far")
        position, look_at, up = (np.array(vectors[k]) for k in ("position", "lookat", "up"))
        forward = look_at - position
        fl = float(np.linalg.norm(forward))
        ul = float(np.linalg.norm(up))
        if fl == 0.0:
            self.error(el, "the camera position and lookAt are the same point")
        elif ul == 0.0:
            self.error(el, "the camera up vector is zero")
        elif np.linalg.norm(np.cross(forward / fl, up / ul)) < 1e-9:
            self.error(el, "the camera up vector is parallel to the view direction")
        if self.diag.errors:
            return d
        return Camera(position=position, look_at=look_at, up=up, fov=fov, near=near, far=far)

    def light(self, el: XmlElement) -> Light | None:
        values = self.attrs(el)
        written = values.get("type")
        if written is None:
            if self.absent(el, "type"):
                self.error(el, '<light> needs attribute "type"', kind="missing attribute")
            return None
        assert isinstance(written, str)
        kind = LIGHT_TYPES.get(written)
        if kind is None:
            guess = _closest(written, tuple(LIGHT_TYPES))
            tip = f'; did you mean "{guess}"?' if guess else ""
            self.error(el, f'unknown light type "{quote(el.attrs["type"][1])}" (expected point, '
                       f"directional or spot){tip}", "type")
            return None
        needs = _LIGHT_NEEDS[kind]
        for low in el.attrs:
            if low in _LIGHT_NEEDS["spot"] and low not in needs:
                self.warn(el, f'not used by a {kind} light "{el.attrs[low][0]}" on '
                          f"<{el.tag}> (ignored)", low, kind="attribute not used")
        position = np.zeros(3)
        direction = np.zeros(3)
        cutoff = 180.0
        if kind != "directional":
            position = np.array([self.required(el, values, k) for k in _POS])
        if kind != "point":
            direction = np.array([self.required(el, values, k) for k in _DIR])
            length = float(np.linalg.norm(direction))
            if length == 0.0:
                self.error(el, f"the {kind} light's direction is zero")
                direction = np.array([0.0, 0.0, 1.0])
            else:
                direction = direction / length
        if kind == "spot":
            cutoff = self.required(el, values, "cutoff", 180.0)
            if not 0.0 <= cutoff <= 180.0:
                self.error(el, f"spot cutoff {cutoff:g} must be in [0, 180] degrees (the "
                           "cone's half-angle)", "cutoff")
                cutoff = 180.0
            elif cutoff == 0.0:
                self.warn(el, "spot cutoff 0 lights only the exact axis of the spot, as in "
                          "OpenGL: nothing this light lights will show", "cutoff",
                          kind="spot cutoff")
            elif 90.0 < cutoff < 180.0:
                self.warn(el, f"spot cutoff {cutoff:g}: OpenGL refuses cutoffs between 90 "
                          "and 180 (an OpenGL engine keeps 180 and lights all around); drawn "
                          f"as a cone of {cutoff:g} degrees about the axis", "cutoff",
                          kind="spot cutoff")
        colors = dict(_LIGHT_COLOR)
        written_rgb: list[float] = []
        if any(k in values for k in "rgb"):
            rgb = self.rgb(el, values, colors["diffuse"], written_rgb)
            colors["diffuse"] = colors["specular"] = rgb
        self.color_children(el, colors, written_rgb)
        self.small_scale(el, written_rgb, "light")
        return Light(kind=kind, position=position, direction=direction, cutoff=cutoff,
                     **{k: np.array(v) / 255.0 for k, v in colors.items()})

    # ----------------------------------------------------------------- groups

    def group_tree(self, top: XmlElement) -> None:
        """Walk one root group with an explicit stack (no recursion limit on nesting).

        A group's children are read in document order, as the students' sequential OpenGL
        engines drew them: a ``<color>`` outside a ``<model>`` sets the colour of the models
        after it, and in a group with models on both sides of a ``<transform>`` the transform
        moves only the models and groups after it (``open_group``).
        """
        stack = [self.open_group(top, (-1, np.eye(4), 1.0, 0.0), None)]
        while stack:
            g = stack[-1]
            child = next(g.children, None)
            if child is None:
                stack.pop()
            elif child.name == "group":
                g.drew(child)
                stack.append(self.open_group(child, g.state, g.colour))
            elif child.name == "models":
                self.models(child, g)
            elif child.name == "transform":
                self.transform(child, g)
            elif child.name == "color":
                g.colour = self.outside_colour(child)
            else:
                self.unknown(child, g.el)

    def open_group(self, group: XmlElement, state: tuple, colour: _Colour | None) -> _Group:
        """The group's walk state. A group with ``<models>`` both before and after a
        ``<transform>`` is read in document order (``sequential``, as the students' engines
        drew it); in any other its transforms apply to all of it, wherever they stand (the
        course's reading), and are applied here."""
        self.attrs(group)
        g = _Group(group, iter(group.children), state, colour, sequential=_sequential(group))
        if g.sequential:
            return g
        transforms = [c for c in group.children if c.name == "transform"]
        if len(transforms) > 1:
            self.warn(transforms[1], "more than one <transform> in a group; they are applied "
                      "in order", kind="several transforms")
        drawn = 0
        for child in group.children:
            if child.name == "transform":
                if drawn:
                    self.warn(child, f"<{child.tag}> after models of its group (line {drawn}): "
                              "applied to the whole group, as if written first (an engine "
                              "that draws in document order would not move what comes before "
                              "it; write the <transform> first)", kind="transform after models")
                self.transform_ops(child, g)
            elif not drawn and (child.name == "group" or _has_models(child)):
                drawn = child.line
        return g

    def transform(self, transform: XmlElement, g: _Group) -> None:
        """A ``<transform>`` met in the walk: its ops now in a sequential group (applied on
        entry in any other), its ``<color>``s now in any group."""
        if g.sequential:
            g.transforms += 1
            if g.transforms == 2:
                self.warn(transform, "more than one <transform> in a group; they are applied "
                          "in order", kind="several transforms")
            if g.drawn:
                self.warn(transform, f"<{transform.tag}> after models of its group (line "
                          f"{g.drawn}): the picture depends on the order: as models follow it "
                          "too, the group is read in document order, as the students' OpenGL "
                          "engines drew it: the models and groups before it are drawn without "
                          "it, those after it with it (write the <transform> first to move "
                          "them all)", kind="transform after models")
            self.transform_ops(transform, g)
        for op in transform.children:
            if op.name == "color":
                g.colour = self.outside_colour(op)

    def transform_ops(self, transform: XmlElement, g: _Group) -> None:
        """Apply a ``<transform>``'s ops to the group's state (``_Group``).

        A static op multiplies ``rel`` on the right, an animated op becomes a new node
        whose ``pre`` is ``rel`` and restarts ``rel`` at identity.
        """
        node, rel, lin, tr = g.state
        self.attrs(transform)
        # A curve node made by this group and followed at once by a timed rotate (nothing
        # static between, nothing else can use it yet) takes the rotate as its "spin": one
        # node instead of two, which halves the per-frame work of the course's usual
        # "orbit then spin" groups.
        spin_target = g.spin
        for op in transform.children:
            name = op.name
            if name == "color":  # read where the walk meets the transform
                continue
            if name not in ("translate", "rotate", "scale"):
                self.unknown(op, transform)
                continue
            fusable, spin_target = spin_target, -1
            values = self.attrs(op)
            if name == "translate" and not self.absent(op, "time"):
                made = self.curve(op, values)
                if made is None:
                    continue
                curve, extent = made
                grown = tr + lin * extent
                if self.too_large(op, lin, grown):
                    continue
                tr = grown
                self.nodes.append(NodeSpec(node, rel, curve=curve))
                node, rel = len(self.nodes) - 1, np.eye(4)
                spin_target = node
                continue
            if name == "translate":
                if op.children:
                    self.error(op, "<translate> with <point>s needs a time")
                    continue
                v = self.vec(values, ("x", "y", "z"), (0.0, 0.0, 0.0))
                grown = tr + lin * math.hypot(*v)
                if not self.too_large(op, lin, grown):
                    tr = grown
                    rel = rel @ tf.translate(*v)
            elif name == "scale":
                self.no_children(op)
                v = self.vec(values, ("x", "y", "z"), (1.0, 1.0, 1.0))
                grown = lin * max(abs(v[0]), abs(v[1]), abs(v[2]))
                if not self.too_large(op, grown, tr):
                    lin = grown
                    rel = rel @ tf.scale(*v)
            else:
                self.no_children(op)
                made_rot = self.rotation(op, values)
                if made_rot is None:
                    continue
                axis, period, angle = made_rot
                if period is not None:
                    rot = (axis, period)
                    if fusable >= 0:
                        self.nodes[fusable].spin = rot
                    else:
                        self.nodes.append(NodeSpec(node, rel, rotate=rot))
                        node, rel = len(self.nodes) - 1, np.eye(4)
                else:
                    rel = rel @ tf.rotate(angle, axis)
        g.state = (node, rel, lin, tr)
        g.spin = spin_target

    def too_large(self, op: XmlElement, lin: float, tr: float) -> bool:
        if max(lin, tr) <= MAGNITUDE_LIMIT:
            return False
        self.error(op, f"with this <{op.tag}> the model's transform exceeds the engine's "
                   f"range of +-{MAGNITUDE_LIMIT:g} (the GPU computes in float32)")
        return True

    def rotation(self, op: XmlElement, values: dict[str, object]
                 ) -> tuple[np.ndarray, float | None, float] | None:
        """(unit axis, period or None, angle) of a ``<rotate>``; None: no rotation."""
        timed = "time" in values
        if not timed and "angle" not in values:
            if self.absent(op, "time") and self.absent(op, "angle"):
                self.error(op, '<rotate> needs attribute "angle" or "time"',
                           kind="missing attribute")
            return None
        if timed and "angle" in values:
            self.warn(op, "<rotate> has both time and angle; angle ignored", "angle")
        axis = np.array(self.vec(values, ("x", "y", "z"), (0.0, 0.0, 0.0)))
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            self.warn(op, "<rotate> axis (x, y, z) is zero: no rotation", kind="zero axis")
            return None
        axis = axis / length
        if not timed:
            return axis, None, float(values["angle"])  # type: ignore[arg-type]
        period = float(values["time"])  # type: ignore[arg-type]
        if period == 0.0:
            self.error(op, '<rotate> time="0" must not be zero (a negative time spins the '
                       "other way)", "time")
            return None
        if abs(period) < _MIN_PERIOD:
            self.error(op, f"<rotate> time {period:g} is too short (at least {_MIN_PERIOD:g} "
                       "seconds a turn)", "time")
            return None
        # A negative period turns the other way: about the opposite axis.
        return (axis if period > 0 else -axis), abs(period), 0.0

    def curve(self, op: XmlElement, values: dict[str, object]
              ) -> tuple[CatmullRom, float] | None:
        """The Catmull-Rom curve of a timed translate and a bound on its distance from the
        origin; None after an error."""
        for key in ("x", "y", "z"):
            if key in op.attrs:
                self.warn(op, f'<{op.tag}> with time: "{op.attrs[key][0]}" ignored', key)
                break
        period = values.get("time")
        ok = True
        if period is None:
            ok = False  # an unusable value, reported already
        elif not float(period) > 0.0:  # type: ignore[arg-type]
            self.error(op, f'<{op.tag}> time="{quote(op.attrs["time"][1])}" must be positive',
                       "time")
            ok = False
        elif float(period) < _MIN_PERIOD:  # type: ignore[arg-type]
            self.error(op, f"<{op.tag}> time {period:g} is too short (at least "
                       f"{_MIN_PERIOD:g} seconds a loop)", "time")
            ok = False
        align = bool(values.get("align", False))
        points = []
        for child in op.children:
            if child.name != "point":
                self.unknown(child, op)
                continue
            p = self.attrs(child)
            self.no_children(child)
            points.append(self.vec(p, ("x", "y", "z"), (0.0, 0.0, 0.0)))
        if len(points) < 4:
            self.error(op, f"a Catmull-Rom <{op.tag}> needs at least 4 <point>s, found "
                       f"{len(points)}")
            return None
        if not ok:
            return None
        pts = np.array(points)
        curve = CatmullRom(pts, float(period), align, line=op.line)  # type: ignore[arg-type]
        self.paths.append(curve)
        return curve, _CR_OVERSHOOT * float(np.sqrt((pts * pts).sum(axis=1).max()))

    # ----------------------------------------------------------------- models

    def models(self, models: XmlElement, g: _Group) -> None:
        self.attrs(models)
        children = models.children
        if _has_models(models):
            g.drew(models)
        i = 0
        while i < len(children):
            model = children[i]
            i += 1
            if model.name == "color":  # before the models, or a glColor between them
                g.colour = self.outside_colour(model)
                continue
            if model.name != "model":
                self.unknown(model, models)
                continue
            # <texture>/<color> written after a self-closed <model .../> as its siblings
            # are meant for that model; a <color r g b/> (glColor) is the current colour.
            extra: list[XmlElement] = []
            while i < len(children) and children[i].name in ("texture", "color") \
                    and not _glcolor(children[i]):
                sib = children[i]
                file = model.attrs.get("file", ("file", "..."))[1]
                self.warn(sib, f"<{sib.tag}> after <{model.tag} file=\"{quote(file)}\"/> "
                          f"(line {model.line}) is taken as that model's; write it inside: "
                          f'<model file="{quote(file)}"><{sib.tag} .../></model>',
                          kind="sibling of a model")
                extra.append(sib)
                i += 1
            values = self.attrs(model)
            file_path = self.file_path(model, values, "model")
            texture, own, ok = self.material(model, model.children + extra)
            colour = own if own is not None else g.colour
            if colour is not None and colour.outside:
                colour.took.append(f"{quote(str(values.get('file', '?')))} (line {model.line})")
            if file_path is None or not ok:
                continue
            m_index = self.model_index.setdefault(file_path, len(self.model_index))
            node, rel = g.state[0], g.state[1]
            if colour is None or (colour.flat is None and not colour.outside):
                material = _material(colour, texture)
                t_index = self.material_index.setdefault(material, len(self.material_index))
            else:  # lit or flat: known once every light is read (load)
                t_index = -1
                self.pending.append((len(self.instances), colour, texture))
            self.instances.append(InstanceSpec(node, rel, m_index, t_index))

    def material(self, model: XmlElement, children: list[XmlElement]
                 ) -> tuple[Path | None, _Colour | None, bool]:
        """A model's texture, its own ``<color>``, and whether its texture is usable."""
        texture: Path | None = None
        own: _Colour | None = None
        seen: set[str] = set()
        ok = True
        for child in children:
            if child.name not in ("texture", "color"):
                self.unknown(child, model)
            elif not self.first(child, seen):
                continue
            elif child.name == "texture":
                values = self.attrs(child)
                self.no_children(child)
                texture = self.file_path(child, values, "texture")
                ok = ok and texture is not None
            else:
                own = self.colour(child, outside=False)
        return texture, own, ok

    def colour(self, el: XmlElement, outside: bool) -> _Colour:
        """A ``<color>``: its material over the default, and its flat colour (for scenes
        without lights) where it is a glColor: r g b written, or outside a model."""
        values = self.attrs(el)
        colors = dict(_DEFAULT_COLOR)
        flat: tuple[float, ...] | None = None
        if any(k in values for k in "rgb"):
            colors["diffuse"] = flat = self.glcolor_rgb(el, values)
        written: list[float] = []
        shininess = self.color_children(el, colors, written)
        self.small_scale(el, written, "color")
        if (flat is not None or outside) and any(c.name == "diffuse" for c in el.children):
            flat = colors["diffuse"]
        return _Colour(el, colors, shininess, flat, outside)

    def outside_colour(self, el: XmlElement) -> _Colour:
        """A ``<color>`` outside a ``<model>``: the current colour from here on."""
        made = self.colour(el, outside=True)
        self.outside.append(made)
        return made

    def glcolor_rgb(self, el: XmlElement, values: dict[str, object]) -> tuple[float, ...]:
        """r g b attributes of a ``<color>`` (glColor): all <= 1 on the 0..1 scale
        (glColor3f), else 0..255 (glColor3ub); a missing one 0; clamped, as glColor."""
        rgb = [float(values.get(k, 0.0)) for k in "rgb"]  # type: ignore[arg-type]
        scale = 255.0 if max(rgb) <= 1.0 else 1.0
        out = []
        for key, v in zip("rgb", rgb, strict=True):
            top = 255.0 / scale
            if not 0.0 <= v <= top and key in values:
                self.warn(el, f"<{el.tag}> {el.attrs[key][0]}={v:g} is outside 0..{top:g}: "
                          f"taken as {min(max(v, 0.0), top):g}, as glColor clamps it", key,
                          kind="colour range")
            out.append(min(max(v, 0.0), top) * scale)
        return tuple(out)

    def resolve_colours(self, lit: bool) -> None:
        """The materials of the models that took a glColor, now that it is known whether
        the scene is lit; and the warning of each ``<color>`` outside a model."""
        for index, colour, texture in self.pending:
            if lit or colour.flat is None:
                material = _material(colour, texture)
            else:  # unlit: the flat colour alone, as glColor drew without lighting
                black = np.zeros(3)
                material = Material(diffuse=black, ambient=black, specular=black,
                                    emissive=np.array(colour.flat) / 255.0, texture=texture,
                                    flat=True)
            self.instances[index].material = self.material_index.setdefault(
                material, len(self.material_index))
        for colour in self.outside:
            el = colour.el
            if not colour.took:
                self.warn(el, f"<{el.tag}> outside a <model> colours no model: none after it "
                          "in its group takes it (a model's own <color> wins)",
                          kind="colour outside a model")
                continue
            shown = ", ".join(colour.took[:_NAMED])
            more = len(colour.took) - _NAMED
            if more > 0:
                shown += f" and {more:,} more"
            if colour.flat is not None and not lit:
                how = ("drawn in the flat colour (" + ", ".join(f"{v:g}" for v in colour.flat)
                       + ") of 0..255, as glColor without lights")
            elif _glcolor(el):
                how = "as their diffuse colour"
            else:
                how = "as their material"
            self.warn(el, f"<{el.tag}> outside a <model> is the current colour, as glColor: "
                      f"the models after it take it ({how}): {shown}",
                      kind="colour outside a model")

    def rgb(self, el: XmlElement, values: dict[str, object], default: tuple[float, ...],
            written: list[float]) -> tuple[float, ...]:
        """r g b of ``el`` (0..255) over ``default``; appends the written ones to
        ``written``."""
        rgb = self.vec(values, ("r", "g", "b"), default)
        for key, v in zip("rgb", rgb, strict=True):
            if key in values:
                written.append(v)
                if not 0.0 <= v <= 255.0:
                    self.warn(el, f"<{el.tag}> value {v:g} is outside 0..255: drawn as "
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
            if child.name not in colors and not shine:
                self.unknown(child, el)
            elif not self.first(child, seen):
                continue
            elif child.name in colors:
                values = self.attrs(child)
                self.no_children(child)
                colors[child.name] = self.rgb(child, values, colors[child.name], written)
            else:
                values = self.attrs(child)
                self.no_children(child)
                shininess = float(values.get("value", 0.0))  # type: ignore[arg-type]
                if shininess < 0.0:
                    self.error(child, f"shininess {shininess:g} is outside 0..128 (a "
                               "negative exponent cannot be drawn)", "value")
                    shininess = 0.0
                elif shininess > 128.0:
                    self.warn(child, f"shininess {shininess:g} is outside 0..128, which "
                              "OpenGL refuses (an OpenGL engine keeps its previous "
                              "shininess): drawn as written", "value", kind="shininess range")
        return shininess

    def small_scale(self, el: XmlElement, written: list[float], what: str) -> None:
        """Warn when every colour component written is <= 1 and some is > 0."""
        if written and max(written) <= 1.0 and max(written) > 0.0:
            self.warn(el, f"the <{el.tag}> components are all between 0 and 1, but colours "
                      "are on a 0..255 scale: drawn as written (nearly black); for a 0..1 "
                      "colour multiply by 255 (0.8 -> 204)", kind=f"0..1 {what}")


def _plain(value: str) -> bool:
    """Whether Python's float reads ``value`` as C's atof does: it also takes digit
    separators (``1_000``) and other scripts' digits, which atof stops at."""
    return value.isascii() and "_" not in value


# What C's atof reads at the start of a string (after the blanks stripped already): a
# hexadecimal or decimal floating-point number, or inf / infinity / nan.
_LEADING = re.compile(
    r"[+-]?(?:0x(?:[0-9a-f]+\.?[0-9a-f]*|\.[0-9a-f]+)(?:p[+-]?[0-9]+)?"
    r"|(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:e[+-]?[0-9]+)?|inf(?:inity)?|nan)", re.IGNORECASE)


def _leading_number(value: str) -> tuple[str, float] | None:
    """(the text read, its value) of the number C's atof reads at the start of ``value``;
    None when it reads none (atof would give 0 without saying so)."""
    found = _LEADING.match(value)
    if found is None:
        return None
    text = found.group(0)
    try:
        number = float.fromhex(text) if "x" in text.lower() else float(text)
    except (ValueError, OverflowError):  # a hexadecimal beyond float: as atof, infinite
        number = math.copysign(math.inf, -1.0 if text.startswith("-") else 1.0)
    return text, number


def _belongs(name: str) -> str:
    """Where element ``name`` may stand, for a message."""
    parents = [f"<{SPELLING.get(p, p)}>" for p, e in ELEMENTS.items() if name in e.children]
    if not parents:
        return f"<{name}> is the root element" if name == "world" else "it belongs nowhere"
    where = parents[0] if len(parents) == 1 else ", ".join(parents[:-1]) + " or " + parents[-1]
    return f"<{SPELLING.get(name, name)}> belongs inside {where}"


def _closest(name: str, candidates: tuple[str, ...] | list[str]) -> str | None:
    """The candidate nearest to a misspelt ``name``, if one is near enough."""
    if len(name) > 40 or not candidates:
        return None
    found = difflib.get_close_matches(name, candidates, n=1, cutoff=0.75)
    return found[0] if found else None
