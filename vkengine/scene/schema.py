"""The scene format as a table: every element, its attributes and children.

The loader reads attributes through this table (their type, default and accepted
spellings), suggests the nearest name for a misspelt one, and ``docs/scene-format.md`` is
tested against it (tests/scene/test_scene_doc.py), so the format, the loader and the documentation
cannot drift apart. Names are matched case-insensitively; the table holds them lower-case.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from vkengine.scene.types import LightKind

NUMBER, INTEGER, BOOL, TEXT, FILE, CHOICE = (
    "number", "integer", "boolean", "text", "file name", "choice",
)  # fmt: skip

# The spellings of <light type="...">, lower-case -> the kind the engine uses.
LIGHT_TYPES: dict[str, LightKind] = {
    "point": "point", "pointlight": "point",
    "directional": "directional", "directionallight": "directional", "dir": "directional",
    "spot": "spot", "spotlight": "spot",
}  # fmt: skip
# <translate align="..."> (and any other boolean)
BOOLEANS = {"true": True, "1": True, "yes": True, "on": True,
            "false": False, "0": False, "no": False, "off": False}
# |value| beyond this is refused: the GPU works in float32 (max ~3.4e38) and squares
# distances, so coordinates and composed matrices must stay well inside sqrt(3.4e38).
MAGNITUDE_LIMIT = 1e18


@dataclass(frozen=True)
class Attr:
    """One attribute; ``default`` None: no fixed default (required, or set by the context:
    ``note`` says which)."""

    name: str
    kind: str
    default: float | str | None
    unit: str = ""
    note: str = ""
    values: tuple[str, ...] = ()
    """The accepted spellings of a CHOICE (case-insensitive)."""


@dataclass(frozen=True)
class Element:
    name: str
    """Lower-case; the documentation writes the course's spelling (``lookAt``)."""
    attrs: tuple[Attr, ...]
    children: tuple[str, ...]
    note: str
    example: str


def _xyz(defaults: tuple[float, float, float], unit: str = "", note: str = "") -> tuple[Attr, ...]:
    return tuple(Attr(k, NUMBER, d, unit, note) for k, d in zip("xyz", defaults, strict=True))


def _rgb(default: str) -> tuple[Attr, ...]:
    return tuple(Attr(k, NUMBER, None, "0..255", default) for k in "rgb")


_MATERIAL_RGB = "default: diffuse 200, ambient 50, specular and emissive 0 (per component)"
_GLCOLOR = ("the glColor form: all three <= 1 are read on the 0..1 scale, else 0..255 "
            "(clamped); a missing one is 0. Sets the diffuse colour; in a scene without "
            "lights the flat colour the model is drawn in")
_LIGHT_RGB = "default: a light's diffuse and specular 255, its ambient 0 (per component)"

ELEMENTS: dict[str, Element] = {e.name: e for e in (
    Element("world", (), ("window", "camera", "lights", "group"),
            "The root element. Several root <group>s are all drawn, in order.",
            "<world> ... </world>"),
    Element("window", (Attr("width", INTEGER, 512, "pixels"),
                       Attr("height", INTEGER, 512, "pixels")), (),
            "The window (and default image) size; positive integers.",
            '<window width="800" height="600"/>'),
    Element("camera", (), ("position", "lookat", "up", "projection"),
            "gluLookAt and gluPerspective. Every child and attribute may be left out.",
            '<camera>\n  <position x="10" y="5" z="10"/>\n  <lookAt x="0" y="0" z="0"/>\n'
            '  <up x="0" y="1" z="0"/>\n  <projection fov="60" near="1" far="1000"/>\n'
            "</camera>"),
    Element("position", _xyz((0, 0, 5), "scene units"), (),
            "The camera's eye point.", '<position x="10" y="5" z="10"/>'),
    Element("lookat", _xyz((0, 0, 0), "scene units"), (),
            "The point the camera looks at; it must differ from the position.",
            '<lookAt x="0" y="0" z="0"/>'),
    Element("up", _xyz((0, 1, 0)), (),
            "The camera's up direction; not zero, not parallel to the view direction.",
            '<up x="0" y="1" z="0"/>'),
    Element("projection", (Attr("fov", NUMBER, 60, "degrees", "vertical, 0 < fov < 180"),
                           Attr("near", NUMBER, 1, "scene units", "> 0"),
                           Attr("far", NUMBER, 1000, "scene units",
                                "> near; far / near over 1e7 is a warning (depth precision)")), (),
            "The perspective projection.", '<projection fov="60" near="1" far="1000"/>'),
    Element("lights", (), ("light",),
            "Up to 512 lights (one more is an error). A scene with <lights> is drawn filled "
            "and lit; without, as white wireframe.", "<lights> ... </lights>"),
    Element("light", (
        Attr("type", CHOICE, None, "", "required: point, directional or spot",
             tuple(LIGHT_TYPES)),
        *(Attr(f"pos{k}", NUMBER, None, "scene units", "required for point and spot lights")
          for k in "xyz"),
        *(Attr(f"dir{k}", NUMBER, None, "", "required for directional lights (towards the "
               "light) and spot lights (the cone's axis); normalised") for k in "xyz"),
        Attr("cutoff", NUMBER, None, "degrees", "required for spot lights: the cone's "
             "half-angle, 0 <= cutoff <= 180 (0 lights only the exact axis; OpenGL refuses "
             "90 < cutoff < 180: drawn as written, with a warning)"),
        Attr("r", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
        Attr("g", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
        Attr("b", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
        Attr("constant", NUMBER, 1, "", "point and spot lights: GL_CONSTANT_ATTENUATION, "
             ">= 0"),
        Attr("linear", NUMBER, 0, "1 / scene unit", "point and spot lights: "
             "GL_LINEAR_ATTENUATION, >= 0"),
        Attr("quadratic", NUMBER, 0, "1 / scene unit²", "point and spot lights: "
             "GL_QUADRATIC_ATTENUATION, >= 0; the light's terms are divided by constant + "
             "linear d + quadratic d² (d: the distance to the light; not all three 0)"),
        Attr("exponent", NUMBER, 0, "0..128", "spot lights: GL_SPOT_EXPONENT, the light "
             "falls off as cos(angle from the axis)^exponent inside the cone; above 128 "
             "(which OpenGL refuses) drawn as written, with a warning"),
    ), ("diffuse", "specular", "ambient", "color"),
        "One light. Its colour: r g b on the light set the diffuse and specular colour; "
        "<diffuse>, <specular>, <ambient> children set one each, also inside a <color> in "
        "the light (whose r g b set the diffuse and specular colour). Attenuation and the "
        "spot exponent are OpenGL's; the defaults (1, 0, 0 and 0) light as the course does.",
        '<light type="point" posX="0" posY="10" posZ="0"/>\n'
        '<light type="directional" dirX="1" dirY="1" dirZ="1" R="255" G="240" B="200"/>\n'
        '<light type="spotlight" posX="0" posY="5" posZ="0" dirX="0" dirY="-1" dirZ="0"\n'
        '       cutoff="30">\n  <diffuse R="255" G="0" B="0"/>\n</light>'),
    Element("group", (), ("transform", "models", "group", "color"),
            "A node of the scene tree: its transform applies to its models and to the "
            "groups inside it, wherever it stands (one after models is a warning), except in "
            "a group with <models> both before and after a <transform>: that group is read "
            "in document order, as a sequential OpenGL engine draws it, and the transform "
            "moves only the models and groups after it (a warning). A <color> outside a "
            "<model> colours the models after it (a warning).",
            "<group>\n  <transform> ... </transform>\n"
            "  <models> ... </models>\n  <group> ... </group>\n</group>"),
    Element("transform", (), ("translate", "rotate", "scale", "color"),
            "The group's transformations, applied in the order written (OpenGL order: the "
            "last one written is applied to the model first). Several <transform>s in one "
            "group are applied one after the other (with a warning). A <color> here sets "
            "the colour of the group's models after it.",
            '<transform>\n  <translate x="5" y="0" z="0"/>\n  <rotate angle="45" x="0" y="1" '
            'z="0"/>\n  <scale x="2" y="2" z="2"/>\n</transform>'),
    Element("translate", (
        *_xyz((0, 0, 0), "scene units", "without time"),
        Attr("time", NUMBER, None, "seconds", "with <point>s: one loop of the Catmull-Rom "
             "curve through them; negative runs it backwards (from the first point towards "
             "the last); not 0"),
        Attr("align", BOOL, "false", "", "with time: turn the model's X axis along the "
             "curve", tuple(BOOLEANS)),
    ), ("point",),
        "A translation, or with time and at least four <point>s a closed Catmull-Rom "
        "curve followed in time seconds.",
        '<translate x="1" y="2" z="3"/>\n<translate time="10" align="true">\n'
        '  <point x="5" y="0" z="0"/> <point x="0" y="0" z="5"/>\n'
        '  <point x="-5" y="0" z="0"/> <point x="0" y="0" z="-5"/>\n</translate>'),
    Element("point", _xyz((0, 0, 0), "scene units"), (),
            "A control point of a timed <translate>.", '<point x="5" y="0" z="0"/>'),
    Element("rotate", (
        Attr("angle", NUMBER, None, "degrees", "a fixed rotation; angle or time is required; "
             "with time, the angle the turn starts at"),
        Attr("time", NUMBER, None, "seconds", "a full turn every |time| seconds; negative "
             "spins the other way; not 0"),
        *_xyz((0, 0, 0), "", "the axis; a zero axis is a warning and no rotation"),
    ), (),
        "A rotation about the axis (x, y, z), by angle degrees or a full turn every time "
        "seconds (right-handed, as glRotate).",
        '<rotate angle="90" x="0" y="1" z="0"/>\n<rotate time="-20" x="0" y="1" z="0"/>'),
    Element("scale", _xyz((1, 1, 1)), (),
            "A scale; a negative factor mirrors the model (its inside then faces the "
            "camera).", '<scale x="2" y="2" z="2"/>'),
    Element("models", (), ("model", "color"),
            "The models drawn with the group's transform. A <texture> or <color> written "
            "right after a <model .../> here belongs to that model (with a warning), except "
            "a <color r g b/>, which, like a <color> before the models, colours the models "
            "after it.",
            '<models>\n  <model file="sphere.3d"/>\n</models>'),
    Element("model", (Attr("file", FILE, None, "", "required; relative to the scene file's "
                           "folder"),),
            ("texture", "color"),
            "A model file (the generator's .3d; other formats as the model reader accepts), "
            "with its texture and colour.",
            '<model file="sphere.3d">\n  <texture file="earth.jpg"/>\n'
            '  <color> ... </color>\n</model>'),
    Element("texture", (Attr("file", FILE, None, "", "required; relative to the scene "
                             "file's folder"),),
            (), "An image modulating the whole lit colour.", '<texture file="earth.jpg"/>'),
    Element("color", tuple(Attr(k, NUMBER, None, "0..1 or 0..255", _GLCOLOR) for k in "rgb"),
            ("diffuse", "ambient", "specular", "emissive", "shininess"),
            "The model's material; every child may be left out. Outside a <model> (in a "
            "<group>, <transform> or <models>) it is the current colour, as glColor: the "
            "models after it in document order take it, in that group and the groups inside "
            "it, until another <color>; a model's own <color> wins.",
            '<color>\n  <diffuse R="200" G="200" B="200"/>\n  <ambient R="50" G="50" B="50"/>'
            '\n  <specular R="255" G="255" B="255"/>\n  <emissive R="0" G="0" B="0"/>\n'
            '  <shininess value="64"/>\n</color>'),
    Element("diffuse", _rgb(_MATERIAL_RGB + "; " + _LIGHT_RGB), (),
            "Diffuse colour of a material or a light.", '<diffuse R="200" G="120" B="40"/>'),
    Element("ambient", _rgb(_MATERIAL_RGB + "; " + _LIGHT_RGB), (),
            "Ambient colour of a material (lit by the global ambient, 1) or a light.",
            '<ambient R="50" G="50" B="50"/>'),
    Element("specular", _rgb(_MATERIAL_RGB + "; " + _LIGHT_RGB), (),
            "Specular colour of a material or a light.", '<specular R="255" G="255" B="255"/>'),
    Element("emissive", _rgb(_MATERIAL_RGB), (),
            "Emissive colour of a material (lit by no light).",
            '<emissive R="255" G="200" B="0"/>'),
    Element("shininess", (Attr("value", NUMBER, 0, "0..128", "the Blinn exponent, >= 0; "
                               "above 128 (which OpenGL refuses) drawn as written, with a "
                               "warning"),), (),
            "Specular exponent.", '<shininess value="64"/>'),
)}


# The variants of the format other groups and course years write, and how each is read:
# (written, read as), Markdown. docs/scene-format.md's dialect table is generated from it.
DIALECTS: tuple[tuple[str, str], ...] = (
    ('`type="spotlight"`, `"SPOT"`, `"pointlight"`, `"PointLight"`, `"directionalLight"`',
     "spot, point, directional lights (case-insensitive)"),
    ('`<rotate time="-10" .../>`', "a turn every 10 s in the other direction (retrograde)"),
    ('`<rotate x="0" y="0" z="0" .../>` (timed or not)', "a warning and no rotation"),
    ('`y=""`, `R=""`', "a warning and the default"),
    ('`x="1/1.39"`, `angle="150\'"`, `x="1,5"`',
     "the leading number, as C's `atof` reads it (1, 150, 1), with a warning naming what was "
     'ignored; a value with no leading number (`x="abc"`) is an error'),
    ('`<model file="a.3d"/><texture file="a.png"/>` (siblings in `<models>`)',
     "the texture (or `<color>`) of that model, with a warning saying how to nest it"),
    ('`<color r="1" g="0.7" b="0"/>` (or `R G B` 0..255, or a `<color>` with `<diffuse>` ...) '
     "in a `<group>`, in a `<transform>`, or in `<models>` before the models",
     "the current colour, as glColor: the models after it in document order take it, in that "
     "group and the groups inside it, until another `<color>`; it ends with its group; a "
     "model's own `<color>` wins. r g b set the diffuse colour; in a scene without lights "
     "the models are drawn in that flat colour (also a `<color r g b/>` inside a `<model>`). "
     "A warning names the models that took it"),
    ("`<models>` ... `<transform>` ... `<models>` in one group",
     "in document order, as a sequential engine draws them: the models (and groups) before "
     "the transform keep the matrix in force before it, those after it move; a warning says "
     "the picture depends on the order. A `<transform>` after the group's only `<models>` "
     "(or after its groups) still applies to the whole group, with a warning"),
    ("several `<transform>`s in one group", "applied in order, with a warning"),
    ('`cutoff="0"` on a spot light',
     "accepted, as OpenGL does: it lights only the exact axis, so nothing of it shows "
     "(a warning); 90 < cutoff < 180, which OpenGL refuses, is drawn as written with a "
     "warning; below 0 or above 180 is an error"),
    ('`<diffuse R="300" .../>`, `R="-20"` (materials and lights)',
     "drawn as written, with a warning (OpenGL does not clamp material or light colours)"),
    ('`<shininess value="200"/>`',
     "drawn as written, with a warning (glMaterial refuses above 128); below 0 is an error"),
    ('`<light ... R="255" G="200" B="150"/>`, `<light ...><diffuse R= G= B=/></light>`',
     "the light's colours"),
    ('`<diffuse R="0.8" G="0.2" B="0.2"/>`', "as written (0..255 scale), with a warning"),
    ('`<?xml ... encoding="ISO-8859-1"?>` with accented comments', "decoded as declared"),
    ("accented comments in Windows-1252 or Latin-1 without a declaration; a byte-order mark; "
     "CRLF line ends", "read as Windows-1252 (Latin-1 where a byte is undefined in it), with "
     "a warning at the first such byte; the mark and the line ends as they are"),
    ('`file="models\\gumbo_15.3d"`', "a backslash is a folder separator (`models/gumbo_15.3d`)"),
    ('`file="Earth.JPG"` for `earth.jpg` on disk',
     "the file whose name differs only in case, as Windows and macOS find it, with a warning "
     "naming both"),
    ('`<up x="0" y="1" z="0"/>` on a camera looking straight down',
     "up (0, 0, -1), a top view with X to the right (looking up: (0, 0, 1); along any other "
     "direction (0, 1, 0)), with a warning"),
    ("no `<lights>`, models with `<texture>` or `<color>`",
     "filled and unlit, textures at full brightness and colours flat (models without either "
     "white), with one warning; a scene with neither is the course's white wireframe"),
    ('`<light ... constant="1" linear="0.1" quadratic="0.01"/>`, `<light type="spot" ... '
     'exponent="20"/>`', "OpenGL's attenuation and spot exponent (GL_*_ATTENUATION, "
     "GL_SPOT_EXPONENT)"),
    ('`<light ...><color><diffuse R= G= B=/></color></light>`, `<light ...><color R= G= B=/>'
     "</light>`", "the light's colours, as if written in the `<light>`"),
    ('`<translate time="-10">` with points', "the loop run backwards, from the first point "
     "towards the last (aligned along the way it moves)"),
    ('`<rotate angle="45" time="10" .../>`', "a turn every 10 s starting at 45 degrees"),
    ('`<scene>` root (2017/18 to 2019/20): `<translate X= Y= Z=/>` directly in `<group>`, '
     '`<model file="a.3d" diffR="0.8" texture="t.jpg"/>`, `<model>` directly in `<scene>`',
     "the syntax of its year, rewritten into today's (the table of years above), with one "
     "warning"),
    ("`<point X=-10 Y=10 Z=-10 />` (values without quotes, as the 2020/21 statement wrote "
     "them), `file=”sphere.3d”` (the typographic quotes of the statements' PDFs)",
     "read as TinyXML reads them, the quotes added (instead of the typographic ones), with "
     "one warning; a file that is not XML for another reason is the syntax error it is"),
    ('`<rotate angle="90" axisX="0" axisY="1" axisZ="0"/>`, `<translate time="10" '
     'alignAxis="true">`, `<scale scaleX="2" .../>`', "the axis `x y z`; `align`; the "
     "factors `x y z` (any year)"),
    ('`<group><model file="a.3d"/></group>` (no `<models>`); `<models>` directly in '
     "`<world>` or `<scene>`", "as if inside `<models>`; as a group of its own (a warning "
     "each); a scene none of whose `<model>`s is drawn says so"),
    ("`<lights>` (or a bare `<light>`) inside a `<group>`",
     "placed by the group's transform, as OpenGL's "
     "modelview placed them (at time 0 in an animated group), with a warning"),
    ('`type="DIR" posX= posY= posZ=`, a spot\'s `dX dY dZ`, `<global_lights>` (2016/17, '
     '`<scene>` root)',
     "a directional light towards (posX, posY, posZ) (OpenGL's w = 0 position); the spot's "
     "direction; `<lights>`"),
    ('`<model file="a.3d" color="#FDB813" diff="#FFFFFF" emis="#222222"/>` (also `colour`, '
     "`spec`, `amb`, `#RGB`, `#RRGGBBAA`)", "the model's colours on the 0..255 scale, as a "
     "`<color>` with `<diffuse>` ... (`color` is the diffuse where no `diff` is written; "
     "the alpha is not drawn)"),
    ('`<rotate angle="45" time="0" .../>`', "a static rotate by the angle (their engines "
     "took time 0 as no animation), with a warning"),
    ('`file="C:\\Users\\me\\gerador\\sphere.3d"`, `file="/home/me/cg/models/box.3d"` '
     "missing", "its trailing names in the scene's folder, the longest first "
     "(`gerador/sphere.3d`), with a warning naming the file used"),
    ('`file="sphere.3d"` or `file="textures/earth.jpg"` with the file in `../3d/`, '
     "`../../models/`, `texturas/` (the group's engine prefixed its folder)",
     "the nearest single file of that last name in an asset folder of the scene's folder or "
     "up to 3 above (not past a `.git` root), with a warning naming it; equally near "
     "candidates: the not-found error, naming them"),
    ("unknown elements and attributes",
     "warnings (with suggestions), never fatal; a known element in the wrong place (a "
     "`<color>` in `<world>`) is a warning saying where it belongs"),
)

# The course's spelling of names the table holds lower-case (for the documentation).
SPELLING = {"lookat": "lookAt"}


def _code(text: str) -> str:
    """Element names in ``text`` as Markdown code (a bare <name> would be read as HTML)."""
    return re.sub(r"<[A-Za-z][^<>]*>", lambda m: f"`{m.group(0)}`", text)


def reference_markdown() -> str:
    """The element reference of docs/scene-format.md, generated from the table (a test
    checks the document holds exactly this text; to regenerate it run
    ``python -m vkengine.scene.doc``)."""
    out: list[str] = []
    for name, e in ELEMENTS.items():
        out += [f"### `<{SPELLING.get(name, name)}>`", "", _code(e.note), ""]
        if e.children:
            kids = ", ".join(f"`<{SPELLING.get(c, c)}>`" for c in e.children)
            out += [f"Children: {kids}.", ""]
        if e.attrs:
            out += ["| attribute | type | unit | default | notes |", "|---|---|---|---|---|"]
            for a in e.attrs:
                default = "—" if a.default is None else f"`{a.default}`"
                notes = a.note
                if a.values:
                    notes += ("; " if notes else "") + "spellings: " + ", ".join(
                        f"`{v}`" for v in a.values)
                out.append(f"| `{a.name}` | {a.kind} | {a.unit or '—'} | {default} | "
                           f"{_code(notes) or '—'} |")
            out.append("")
        out += ["```xml", e.example, "```", ""]
    return "\n".join(out)


def dialects_markdown() -> str:
    """The dialect table of docs/scene-format.md, generated from ``DIALECTS`` (to
    regenerate the document: ``python -m vkengine.scene.doc``)."""
    rows = ["| written | read as |", "|---|---|"]
    rows += [f"| {written} | {read} |" for written, read in DIALECTS]
    return "\n".join(rows) + "\n\n"

