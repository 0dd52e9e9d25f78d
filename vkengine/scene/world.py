"""The world's settings: ``<window>``, ``<camera>`` and ``<lights>``.

Defaults: window 512 x 512; camera position (0, 0, 5), lookAt (0, 0, 0), up (0, 1, 0), fov
60, near 1, far 1000 (each may be left out); lights diffuse and specular 255, ambient 0,
directions normalised, a spot light's ``cutoff`` in [0, 180].
"""

from __future__ import annotations

import numpy as np

from generator.errors import quote
from vkengine.scene._xml import XmlElement
from vkengine.scene.colours import ColourReader
from vkengine.scene.reader import AttrValue, ElementReader, closest
from vkengine.scene.schema import LIGHT_TYPES
from vkengine.scene.types import Camera, Light

LIGHT_COLOR: dict[str, tuple[float, ...]] = {
    "diffuse": (255.0, 255.0, 255.0),
    "specular": (255.0, 255.0, 255.0),
    "ambient": (0.0, 0.0, 0.0),
}
POS, DIR = ("posx", "posy", "posz"), ("dirx", "diry", "dirz")
# The attributes each light type needs.
LIGHT_NEEDS = {"point": POS, "directional": DIR, "spot": (*POS, *DIR, "cutoff")}
# OpenGL's attenuation factors and their defaults (no attenuation).
FADING = (("constant", 1.0), ("linear", 0.0), ("quadratic", 0.0))
# The attributes only some light types use: a light of another type warns that it is unused.
ALL_NEEDS = (*LIGHT_NEEDS["spot"], "exponent", *(k for k, _ in FADING))
LIGHT_USES = {"point": (*POS, *(k for k, _ in FADING)), "directional": DIR,
              "spot": ALL_NEEDS}
# Beyond this far / near ratio a float32 depth buffer loses most of its precision (the far
# plane itself lands on depth 1.0): a warning, since OpenGL engines draw such scenes too.
DEPTH_RATIO = 1e7
#: The most lights the engine draws (the shaders' uniform block: 512 lights take 40 KB of
#: the 64 KB lavapipe and desktop GPUs offer; a device offering less gets fewer, checked
#: when the scene is drawn). Known here so that ``vkengine check`` refuses what rendering
#: would.
MAX_LIGHTS = 512


def sensible_up(forward: np.ndarray) -> np.ndarray:
    """An up vector for a camera whose up lies along unit ``forward``: the course's
    (0, 1, 0) where it is not along the view, else the one that puts the world's X axis to
    the right of the picture (looking down: (0, 0, -1), the map view; looking up: (0, 0, 1))."""
    default = np.array([0.0, 1.0, 0.0])
    if np.linalg.norm(np.cross(forward, default)) >= 1e-6:
        return default
    right = np.array([1.0, 0.0, 0.0])
    right = right - forward * float(forward @ right)
    up = np.cross(right / np.linalg.norm(right), forward)
    up = up / np.linalg.norm(up)
    return np.where(up == 0.0, 0.0, up)   # no -0 in messages


def _vec_text(v: np.ndarray) -> str:
    return ", ".join(f"{x:.6g}" for x in v.tolist())


class WorldReader:
    """The children of ``<world>`` other than the groups: each method returns what it
    read (the window's size, the camera, the lights); the lights' colours are read by
    ``colours``."""

    def __init__(self, read: ElementReader, colours: ColourReader) -> None:
        self.read = read
        self.colours = colours

    def window(self, el: XmlElement) -> tuple[int, int]:
        values = self.read.attrs(el)
        self.read.no_children(el)
        size = []
        for key in ("width", "height"):
            value = float(values.get(key, 512.0))
            if value < 1 or not value.is_integer():
                self.read.error(el, f'<{el.tag}> {key}="{quote(el.attrs[key][1], quoted=False)}" '
                           "must be a positive integer", key)
                value = 512.0
            size.append(int(value))
        return size[0], size[1]

    def camera(self, el: XmlElement) -> Camera:
        self.read.attrs(el)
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
                self.read.unknown(child, el)
                continue
            if not self.read.first(child, seen):
                continue
            values = self.read.attrs(child)
            self.read.no_children(child)
            if child.name == "projection":
                projection = child
                fov = float(values.get("fov", fov))
                near = float(values.get("near", near))
                far = float(values.get("far", far))
            else:
                vectors[child.name] = self.read.vec(values, ("x", "y", "z"), vectors[child.name])
        self.check_projection(projection, fov, near, far)
        if not 0.0 < fov < 180.0:
            fov = d.fov
        position, look_at, up = (np.array(vectors[k]) for k in ("position", "lookat", "up"))
        up = self.check_view(el, position, look_at, up)
        if self.read.diag.errors:
            return d
        return Camera(position=position, look_at=look_at, up=up, fov=fov, near=near, far=far)

    def check_projection(self, projection: XmlElement, fov: float, near: float,
                         far: float) -> None:
        """Report a field of view outside (0, 180), near <= 0 or >= far, far / near too big."""
        if not 0.0 < fov < 180.0:
            self.read.error(projection, f"fov {fov:g} must be between 0 and 180 degrees", "fov")
        if near <= 0.0:
            self.read.error(projection, f"near {near:g} must be positive", "near")
        elif near >= far:
            self.read.error(projection, f"near {near:g} must be less than far {far:g}", "far")
        elif far / near > DEPTH_RATIO:
            self.read.warn(projection, f"far / near = {far / near:.3g} is over {DEPTH_RATIO:g}: "
                      "distant surfaces may fight in the depth buffer (raise near)", "far")

    def check_view(self, el: XmlElement, position: np.ndarray, look_at: np.ndarray,
                   up: np.ndarray) -> np.ndarray:
        """The up vector to use: report a camera that looks nowhere or whose up vector is
        zero; one along the view (a camera looking straight down with up 0 1 0) is replaced
        by the nearest sensible up, with a warning (``sensible_up``)."""
        forward = look_at - position
        fl = float(np.linalg.norm(forward))
        ul = float(np.linalg.norm(up))
        if fl == 0.0:
            self.read.error(el, "the camera position and lookAt are the same point")
        elif ul == 0.0:
            self.read.error(el, "the camera up vector is zero")
        elif np.linalg.norm(np.cross(forward / fl, up / ul)) < 1e-9:
            chosen = sensible_up(forward / fl)
            vertical = abs(forward[1]) / fl > 0.5
            view = (" (looking straight " + ("down" if forward[1] < 0 else "up") + ")"
                    if vertical else "")
            how = ", a top view with X to the right" if vertical else ""
            self.read.warn(el, f"the camera up vector is parallel to the view direction{view}: "
                      f"up taken as ({_vec_text(chosen)}){how}, as their engines drew it "
                      "(write another <up> to choose)", kind="camera up")
            return chosen
        return up

    def lights(self, el: XmlElement, before: int = 0) -> list[Light]:
        """The usable ``<light>``s of ``<lights>`` (``before``: those of earlier ``<lights>``
        elements; the one past ``MAX_LIGHTS`` in all is kept in ``first_extra_light``)."""
        self.read.attrs(el)
        lights: list[Light] = []
        for light in el.children:
            if light.name == "light":
                made = self.light(light)
                if made is not None:
                    lights.append(made)
                    if before + len(lights) == MAX_LIGHTS + 1:
                        self.first_extra_light = light
            else:
                self.read.unknown(light, el)
        return lights

    def check_light_count(self, lights: list[Light]) -> None:
        """More than ``MAX_LIGHTS``: an error at the first light past it (rendering would
        refuse the scene; ``vkengine check`` says so first)."""
        extra = getattr(self, "first_extra_light", None)
        if len(lights) > MAX_LIGHTS and extra is not None:
            self.read.error(extra, f"{len(lights)} lights; the engine draws at most {MAX_LIGHTS}")

    def light(self, el: XmlElement) -> Light | None:
        values = self.read.attrs(el)
        written = values.get("type")
        if written is None:
            if self.read.absent(el, "type"):
                self.read.error(el, '<light> needs attribute "type"', kind="missing attribute")
            return None
        assert isinstance(written, str)
        kind = LIGHT_TYPES.get(written)
        if kind is None:
            guess = closest(written, tuple(LIGHT_TYPES))
            tip = f'; did you mean "{guess}"?' if guess else ""
            self.read.error(el, f'unknown light type "{quote(el.attrs["type"][1], quoted=False)}" '
                       f"(expected point, directional or spot){tip}", "type")
            return None
        for low in el.attrs:
            if low in ALL_NEEDS and low not in LIGHT_USES[kind]:
                self.read.warn(el, f'not used by a {kind} light "{el.attrs[low][0]}" on '
                          f"<{el.tag}> (ignored)", low, kind="attribute not used")
        position, direction, cutoff = self.light_placement(el, values, kind)
        colors = dict(LIGHT_COLOR)
        written_rgb: list[float] = []
        if any(k in values for k in "rgb"):
            rgb = self.colours.rgb(el, values, colors["diffuse"], written_rgb)
            colors["diffuse"] = colors["specular"] = rgb
        self.colours.color_children(el, colors, written_rgb)
        for child in el.children:   # a <color> in a light: its colours, as if written in it
            if child.name == "color":
                own = self.read.attrs(child)
                if any(k in own for k in "rgb"):
                    rgb = self.colours.rgb(child, own, colors["diffuse"], written_rgb)
                    colors["diffuse"] = colors["specular"] = rgb
                self.colours.color_children(child, colors, written_rgb)
        self.colours.small_scale(el, written_rgb, "light")
        attenuation, exponent = self.light_fading(el, values, kind)
        return Light(kind=kind, position=position, direction=direction, cutoff=cutoff,
                     attenuation=attenuation, exponent=exponent,
                     **{k: np.array(v) / 255.0 for k, v in colors.items()})

    def light_fading(self, el: XmlElement, values: dict[str, AttrValue], kind: str
                     ) -> tuple[np.ndarray, float]:
        """A light's OpenGL attenuation (constant, linear, quadratic) and spot exponent."""
        att = np.array([float(values.get(k, d)) for k, d in FADING])
        if (att < 0.0).any():
            key = FADING[int(np.argmax(att < 0.0))][0]
            self.read.error(el, f"<{el.tag}> {el.attrs[key][0]}={values[key]:g}: attenuation "
                       "must not be negative (OpenGL refuses it)", key)
            att = np.array([1.0, 0.0, 0.0])
        elif not att.any():
            self.read.error(el, f"<{el.tag}> constant, linear and quadratic attenuation are all "
                       "0: the light would be infinitely bright", "constant")
            att = np.array([1.0, 0.0, 0.0])
        exponent = float(values.get("exponent", 0.0))
        if exponent < 0.0:
            self.read.error(el, f"spot exponent {exponent:g} must not be negative (OpenGL refuses "
                       "it)", "exponent")
            exponent = 0.0
        elif exponent > 128.0:
            self.read.warn(el, f"spot exponent {exponent:g} is outside 0..128, which OpenGL "
                      "refuses: drawn as written", "exponent", kind="spot exponent")
        if kind == "directional":   # OpenGL: a directional light never fades
            att = np.array([1.0, 0.0, 0.0])
        return att, exponent if kind == "spot" else 0.0

    def light_placement(self, el: XmlElement, values: dict[str, AttrValue], kind: str
                        ) -> tuple[np.ndarray, np.ndarray, float]:
        """A light's position, unit direction and spot cutoff (those its kind has)."""
        position = np.zeros(3)
        direction = np.zeros(3)
        cutoff = 180.0
        if kind != "directional":
            position = np.array([self.read.required(el, values, k) for k in POS])
        if kind != "point":
            direction = np.array([self.read.required(el, values, k) for k in DIR])
            length = float(np.linalg.norm(direction))
            if length == 0.0:
                self.read.error(el, f"the {kind} light's direction is zero")
                direction = np.array([0.0, 0.0, 1.0])
            else:
                direction = direction / length
        if kind == "spot":
            cutoff = self.read.required(el, values, "cutoff", 180.0)
            if not 0.0 <= cutoff <= 180.0:
                self.read.error(el, f"spot cutoff {cutoff:g} must be in [0, 180] degrees (the "
                           "cone's half-angle)", "cutoff")
                cutoff = 180.0
            elif cutoff == 0.0:
                self.read.warn(el, "spot cutoff 0 lights only the exact axis of the spot, as in "
                          "OpenGL: nothing this light lights will show", "cutoff",
                          kind="spot cutoff")
            elif 90.0 < cutoff < 180.0:
                self.read.warn(el, f"spot cutoff {cutoff:g}: OpenGL refuses cutoffs between 90 "
                          "and 180 (an OpenGL engine keeps 180 and lights all around); drawn "
                          f"as a cone of {cutoff:g} degrees about the axis", "cutoff",
                          kind="spot cutoff")
        return position, direction, cutoff
