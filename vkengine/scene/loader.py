"""``load_scene``: the course's XML scene format -> ``Scene``.

Conventions the loader settles (the course leaves them open):

* Element and attribute names and the light ``type`` value are matched case-insensitively.
* Defaults: window 512 x 512; camera position (0, 0, 5), lookAt (0, 0, 0), up (0, 1, 0),
  fov 60, near 1, far 1000 (any of them may be left out, also single attributes); a missing
  translate or rotate-axis component is 0, a missing scale component 1, a missing colour
  component the default colour's (diffuse 200, ambient 50, specular and emissive 0),
  shininess 0.
* Light directions are normalised; a spot light needs ``cutoff`` in (0, 180].
* Several root ``<group>``s are all drawn, in order; a world without one is an empty scene.
  Several ``<transform>``s in one group apply in the order written (with a warning).
* Instances are the ``<model>`` elements in document order.
* Unknown elements, unknown attributes and stray text are warnings (with their line), never
  errors; values that cannot be meant (non-numbers, NaN/inf, zero axis, near >= far, ...)
  are errors.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from vkengine.errors import SceneError
from vkengine.scene import transforms as tf
from vkengine.scene._xml import XmlElement, parse_xml
from vkengine.scene.curves import CatmullRom
from vkengine.scene.scene import InstanceSpec, NodeSpec, Scene
from vkengine.scene.types import Camera, Light, Material

_DEFAULT_COLOR = {
    "diffuse": (200.0, 200.0, 200.0),
    "ambient": (50.0, 50.0, 50.0),
    "specular": (0.0, 0.0, 0.0),
    "emissive": (0.0, 0.0, 0.0),
}
_LIGHT_KINDS = {"spotlight": "spot", "pointlight": "point"}
_TRUE = {"true", "1", "yes", "on"}
_FALSE = {"false", "0", "no", "off"}


def load_scene(path: str | Path, check_files: bool = True) -> Scene:
    """Read a scene file.

    ``check_files``: require every model and texture file named by the scene to exist
    (paths are relative to the XML file's folder; the scene stores them absolute).
    Raises SceneError with a one-line ``file:LINE: what is wrong`` message on any problem.
    """
    source = str(path)
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise SceneError(f"{source}: scene file not found") from None
    except IsADirectoryError:
        raise SceneError(f"{source}: is a directory, not a scene file") from None
    except OSError as err:
        raise SceneError(f"{source}: cannot read scene file: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise SceneError(
            f"{source}:{line}: not UTF-8 text (byte 0x{data[err.start]:02x})"
        ) from None
    root = parse_xml(text, source)
    return _Loader(source, p.resolve(), check_files).load(root)


class _Loader:
    def __init__(self, source: str, path: Path, check_files: bool) -> None:
        self.source = source
        self.path = path
        self.base = path.parent
        self.check_files = check_files
        self.warnings: list[str] = []
        self.nodes: list[NodeSpec] = []
        self.instances: list[InstanceSpec] = []
        self.model_index: dict[Path, int] = {}
        self.material_index: dict[Material, int] = {}
        self.paths: list[CatmullRom] = []
        self.files: dict[str, tuple[Path, bool]] = {}

    # ----------------------------------------------------------------- messages

    def error(self, el: XmlElement, message: str) -> SceneError:
        return SceneError(f"{self.source}:{el.line}: {message}")

    def warn(self, line: int, message: str) -> None:
        self.warnings.append(f"{self.source}:{line}: {message}")

    def unknown(self, el: XmlElement, parent: XmlElement) -> None:
        self.warn(el.line, f"unknown element <{el.tag}> inside <{parent.tag}> (ignored)")

    def check(self, el: XmlElement, allowed: frozenset[str] | set[str] = frozenset()) -> None:
        """Warn about attributes outside ``allowed`` and about stray text."""
        for low, (written, _value) in el.attrs.items():
            if low not in allowed:
                self.warn(el.line, f'unknown attribute "{written}" on <{el.tag}> (ignored)')
        if el.text_line:
            self.warn(el.text_line, f"unexpected text inside <{el.tag}> (ignored)")

    # ----------------------------------------------------------------- values

    def number(self, el: XmlElement, key: str, default: float | None = None) -> float:
        """Attribute ``key`` as a finite float; ``default`` None makes it required."""
        item = el.attrs.get(key)
        if item is None:
            if default is None:
                raise self.error(el, f'<{el.tag}> needs attribute "{key}"')
            return default
        written, raw = item
        try:
            value = float(raw.strip())
        except ValueError:
            raise self.error(el, f'<{el.tag}> {written}="{raw}" is not a number') from None
        if not math.isfinite(value):
            raise self.error(el, f'<{el.tag}> {written}="{raw}" is not a finite number')
        return value

    def vector(
        self, el: XmlElement, keys: tuple[str, str, str], default: tuple[float, ...] | None
    ) -> np.ndarray:
        """Three attributes as a (3,) float64; ``default`` None makes all three required."""
        if default is None:
            return np.array([self.number(el, k) for k in keys])
        return np.array([self.number(el, k, d) for k, d in zip(keys, default, strict=True)])

    def positive_time(self, el: XmlElement) -> float:
        value = self.number(el, "time")
        if value <= 0.0:
            raise self.error(el, f'<{el.tag}> time="{el.attrs["time"][1]}" must be positive')
        return value

    def file_path(self, el: XmlElement, what: str) -> Path:
        item = el.attrs.get("file")
        if item is None or not item[1].strip():
            raise self.error(el, f'<{el.tag}> needs attribute "file"')
        raw = item[1].strip()
        known = self.files.get(raw)
        if known is None:  # big scenes name the same few files thousands of times
            resolved = (self.base / raw).resolve()
            known = self.files[raw] = (resolved, self.check_files and resolved.is_file())
        if self.check_files and not known[1]:
            raise self.error(el, f"{what} file not found: {known[0]}")
        return known[0]

    # ----------------------------------------------------------------- world

    def load(self, root: XmlElement) -> Scene:
        if root.name != "world":
            raise self.error(root, f"the root element is <{root.tag}>, expected <world>")
        self.check(root)
        width = height = 512
        camera = Camera()
        lights: list[Light] = []
        seen: set[str] = set()
        for child in root.children:
            if child.name in ("window", "camera"):
                if child.name in seen:
                    self.warn(child.line, f"a second <{child.tag}> (ignored)")
                    continue
                seen.add(child.name)
                if child.name == "window":
                    width, height = self.window(child)
                else:
                    camera = self.camera(child)
            elif child.name == "lights":
                self.check(child)
                for light in child.children:
                    if light.name == "light":
                        lights.append(self.light(light))
                    else:
                        self.unknown(light, child)
            elif child.name == "group":
                self.group_tree(child)
            else:
                self.unknown(child, root)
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
            warnings=self.warnings,
            _nodes=self.nodes,
            _instances=self.instances,
        )

    def window(self, el: XmlElement) -> tuple[int, int]:
        self.check(el, {"width", "height"})
        size = []
        for key in ("width", "height"):
            value = self.number(el, key, 512.0)
            if value < 1 or not value.is_integer():
                raise self.error(
                    el, f'<{el.tag}> {key}="{el.attrs[key][1]}" must be a positive integer'
                )
            size.append(int(value))
        return size[0], size[1]

    def camera(self, el: XmlElement) -> Camera:
        self.check(el)
        d = Camera()
        values = {
            "position": d.position,
            "lookat": d.look_at,
            "up": d.up,
        }
        fov, near, far = d.fov, d.near, d.far
        seen: set[str] = set()
        projection = el
        for child in el.children:
            if child.name not in ("position", "lookat", "up", "projection"):
                self.unknown(child, el)
                continue
            if child.name in seen:
                self.warn(child.line, f"a second <{child.tag}> (ignored)")
                continue
            seen.add(child.name)
            if child.name == "projection":
                self.check(child, {"fov", "near", "far"})
                projection = child
                fov = self.number(child, "fov", fov)
                near = self.number(child, "near", near)
                far = self.number(child, "far", far)
            else:
                self.check(child, {"x", "y", "z"})
                values[child.name] = self.vector(
                    child, ("x", "y", "z"), tuple(values[child.name].tolist())
                )
        if not 0.0 < fov < 180.0:
            raise self.error(projection, f"fov {fov:g} must be between 0 and 180 degrees")
        if near <= 0.0:
            raise self.error(projection, f"near {near:g} must be positive")
        if near >= far:
            raise self.error(projection, f"near {near:g} must be less than far {far:g}")
        forward = values["lookat"] - values["position"]
        fl = float(np.linalg.norm(forward))
        if fl == 0.0:
            raise self.error(el, "the camera position and lookAt are the same point")
        ul = float(np.linalg.norm(values["up"]))
        if ul == 0.0:
            raise self.error(el, "the camera up vector is zero")
        if np.linalg.norm(np.cross(forward / fl, values["up"] / ul)) < 1e-9:
            raise self.error(el, "the camera up vector is parallel to the view direction")
        return Camera(
            position=values["position"],
            look_at=values["lookat"],
            up=values["up"],
            fov=fov,
            near=near,
            far=far,
        )

    def light(self, el: XmlElement) -> Light:
        item = el.attrs.get("type")
        if item is None:
            raise self.error(el, '<light> needs attribute "type"')
        kind = item[1].strip().lower()
        pos = ("posx", "posy", "posz")
        dirs = ("dirx", "diry", "dirz")
        rgb = ("r", "g", "b")
        needs = {
            "point": {"type", *pos, *rgb},
            "directional": {"type", *dirs, *rgb},
            "spot": {"type", *pos, *dirs, "cutoff", *rgb},
        }
        kind = _LIGHT_KINDS.get(kind, kind)
        if kind not in needs:
            raise self.error(
                el,
                f'unknown light type "{item[1]}" (expected point, directional or spot)',
            )
        for low, (written, _v) in el.attrs.items():
            if low not in needs[kind]:
                known = low in needs["spot"]
                why = f"not used by a {kind} light" if known else "unknown attribute"
                self.warn(el.line, f'{why} "{written}" on <{el.tag}> (ignored)')
        if el.text_line:
            self.warn(el.text_line, f"unexpected text inside <{el.tag}> (ignored)")
        position = self.vector(el, pos, None) if kind != "directional" else np.zeros(3)
        direction = np.zeros(3)
        cutoff = 180.0
        if kind != "point":
            direction = self.vector(el, dirs, None)
            length = float(np.linalg.norm(direction))
            if length == 0.0:
                raise self.error(el, f"the {kind} light's direction is zero")
            direction = direction / length
        if kind == "spot":
            cutoff = self.number(el, "cutoff")
            if not 0.0 < cutoff <= 180.0:
                raise self.error(el, f"spot cutoff {cutoff:g} must be in (0, 180] degrees")
        colours = {"diffuse": (255.0,) * 3, "specular": (255.0,) * 3, "ambient": (0.0,) * 3}
        if any(k in el.attrs for k in rgb):
            colours["diffuse"] = colours["specular"] = self.rgb(el, (255.0,) * 3)
        self.colour_children(el, colours)
        return Light(kind=kind, position=position, direction=direction, cutoff=cutoff,
                     **{k: np.array(v) / 255.0 for k, v in colours.items()})

    # ----------------------------------------------------------------- groups

    def group_tree(self, top: XmlElement) -> None:
        """Walk one root group with an explicit stack (no recursion limit on nesting)."""
        stack: list[tuple[Iterator[XmlElement], XmlElement, int, np.ndarray]] = []
        node, rel = self.enter_group(top, -1, np.eye(4))
        stack.append((iter(top.children), top, node, rel))
        while stack:
            children, group, node, rel = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
            elif child.name == "group":
                c_node, c_rel = self.enter_group(child, node, rel)
                stack.append((iter(child.children), child, c_node, c_rel))
            elif child.name == "models":
                self.models(child, node, rel)
            elif child.name != "transform":  # transforms were applied on entry
                self.unknown(child, group)

    def enter_group(
        self, group: XmlElement, node: int, rel: np.ndarray
    ) -> tuple[int, np.ndarray]:
        """Apply the group's transforms to the inherited (node, rel) state and return it.

        ``node`` is the nearest animated node above (-1: none) and ``rel`` the constant
        (4, 4) product since then; a static op multiplies ``rel`` on the right, an animated
        op becomes a new node whose ``pre`` is ``rel`` and restarts ``rel`` at identity.
        """
        self.check(group)
        transforms = [c for c in group.children if c.name == "transform"]
        if len(transforms) > 1:
            self.warn(
                transforms[1].line,
                "more than one <transform> in a group; they are applied in order",
            )
        # A curve node made by this group and followed at once by a timed rotate (nothing
        # static between, nothing else can use it yet) takes the rotate as its "spin": one
        # node instead of two, which halves the per-frame work of the course's usual
        # "orbit then spin" groups.
        spin_target = -1
        for transform in transforms:
            self.check(transform)
            for op in transform.children:
                if op.name in ("translate", "rotate", "scale"):
                    fusable, spin_target = spin_target, -1
                if op.name == "translate":
                    if "time" in op.attrs:
                        self.nodes.append(NodeSpec(node, rel, curve=self.curve(op)))
                        node, rel = len(self.nodes) - 1, np.eye(4)
                        spin_target = node
                        continue
                    self.check(op, {"x", "y", "z"})
                    if op.children:
                        raise self.error(op, "<translate> with <point>s needs a time")
                    rel = rel @ tf.translate(*self.vector(op, ("x", "y", "z"), (0, 0, 0)))
                elif op.name == "rotate":
                    self.check(op, {"angle", "time", "x", "y", "z"})
                    axis = self.vector(op, ("x", "y", "z"), (0, 0, 0))
                    length = float(np.linalg.norm(axis))
                    if length == 0.0:
                        raise self.error(op, "<rotate> axis (x, y, z) is zero")
                    axis = axis / length
                    if "time" in op.attrs:
                        if "angle" in op.attrs:
                            self.warn(op.line, "<rotate> has both time and angle; angle ignored")
                        rot = (axis, self.positive_time(op))
                        if fusable >= 0:
                            self.nodes[fusable].spin = rot
                        else:
                            self.nodes.append(NodeSpec(node, rel, rotate=rot))
                            node, rel = len(self.nodes) - 1, np.eye(4)
                    elif "angle" in op.attrs:
                        rel = rel @ tf.rotate(self.number(op, "angle"), axis)
                    else:
                        raise self.error(op, '<rotate> needs attribute "angle" or "time"')
                    self.no_children(op)
                elif op.name == "scale":
                    self.check(op, {"x", "y", "z"})
                    rel = rel @ tf.scale(*self.vector(op, ("x", "y", "z"), (1, 1, 1)))
                    self.no_children(op)
                else:
                    self.unknown(op, transform)
        return node, rel

    def no_children(self, el: XmlElement) -> None:
        for child in el.children:
            self.unknown(child, el)

    def curve(self, op: XmlElement) -> CatmullRom:
        self.check(op, {"time", "align", "x", "y", "z"})
        for key in ("x", "y", "z"):
            if key in op.attrs:
                self.warn(op.line, f'<{op.tag}> with time: "{op.attrs[key][0]}" ignored')
                break
        period = self.positive_time(op)
        align = False
        if "align" in op.attrs:
            written, raw = op.attrs["align"]
            word = raw.strip().lower()
            if word not in _TRUE | _FALSE:
                raise self.error(op, f'<{op.tag}> {written}="{raw}" must be true or false')
            align = word in _TRUE
        points = []
        for child in op.children:
            if child.name != "point":
                self.unknown(child, op)
                continue
            self.check(child, {"x", "y", "z"})
            self.no_children(child)
            points.append(self.vector(child, ("x", "y", "z"), (0, 0, 0)))
        if len(points) < 4:
            raise self.error(
                op, f"a Catmull-Rom <{op.tag}> needs at least 4 <point>s, found {len(points)}"
            )
        curve = CatmullRom(np.array(points), period, align, line=op.line)
        self.paths.append(curve)
        return curve

    # ----------------------------------------------------------------- models

    def models(self, models: XmlElement, node: int, rel: np.ndarray) -> None:
        self.check(models)
        for model in models.children:
            if model.name != "model":
                self.unknown(model, models)
                continue
            self.check(model, {"file"})
            file = self.file_path(model, "model")
            material = self.material(model)
            m_index = self.model_index.setdefault(file, len(self.model_index))
            t_index = self.material_index.setdefault(material, len(self.material_index))
            self.instances.append(InstanceSpec(node, rel, m_index, t_index))

    def material(self, model: XmlElement) -> Material:
        texture: Path | None = None
        colors = {k: v for k, v in _DEFAULT_COLOR.items()}
        shininess = 0.0
        seen: set[str] = set()
        for child in model.children:
            if child.name in seen:
                self.warn(child.line, f"a second <{child.tag}> (ignored)")
                continue
            if child.name == "texture":
                seen.add(child.name)
                self.check(child, {"file"})
                self.no_children(child)
                texture = self.file_path(child, "texture")
            elif child.name == "color":
                seen.add(child.name)
                self.check(child)
                shininess = self.colour_children(child, colors)
            else:
                self.unknown(child, model)
        return Material(
            diffuse=np.array(colors["diffuse"]) / 255.0,
            ambient=np.array(colors["ambient"]) / 255.0,
            specular=np.array(colors["specular"]) / 255.0,
            emissive=np.array(colors["emissive"]) / 255.0,
            shininess=shininess,
            texture=texture,
        )

    def rgb(self, el: XmlElement, default: tuple[float, ...]) -> tuple[float, ...]:
        rgb = self.vector(el, ("r", "g", "b"), default)
        bad = [v for v in rgb.tolist() if not 0.0 <= v <= 255.0]
        if bad:
            raise self.error(el, f"<{el.tag}> value {bad[0]:g} is outside 0..255")
        return tuple(rgb.tolist())

    def colour_children(self, el: XmlElement, colors: dict[str, tuple[float, ...]]) -> float:
        """Fill ``colors`` from ``el``'s colour children; returns the shininess."""
        shininess = 0.0
        seen: set[str] = set()
        for child in el.children:
            if child.name in seen:
                self.warn(child.line, f"a second <{child.tag}> (ignored)")
                continue
            if child.name in colors:
                seen.add(child.name)
                self.check(child, {"r", "g", "b"})
                self.no_children(child)
                colors[child.name] = self.rgb(child, colors[child.name])
            elif child.name == "shininess" and el.name == "color":
                seen.add(child.name)
                self.check(child, {"value"})
                self.no_children(child)
                shininess = self.number(child, "value")
                if not 0.0 <= shininess <= 128.0:
                    raise self.error(child, f"shininess {shininess:g} is outside 0..128")
            else:
                self.unknown(child, el)
        return shininess
