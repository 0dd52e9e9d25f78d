"""The scene format as a table: every element, its attributes and children.

The loader reads attributes through this table (their type, default and accepted
spellings), suggests the nearest name for a misspelt one, and ``docs/scene-format.md`` is
tested against it (tests/test_scene_doc.py), so the format, the loader and the documentation
cannot drift apart. Names are matched case-insensitively; the table holds them lower-case.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

NUMBER, INTEGER, BOOL, TEXT, FILE, CHOICE = (
    "number", "integer", "boolean", "text", "file name", "choice",
)  # fmt: skip

# The spellings of <light type="...">, lower-case -> the kind the engine uses.
LIGHT_TYPES = {
    "point": "point", "pointlight": "point",
    "directional": "directional", "directionallight": "directional",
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
            "Any number of lights (up to 512 drawn). A scene with <lights> is drawn filled "
            "and lit; without, as white wireframe.", "<lights> ... </lights>"),
    Element("light", (
        Attr("type", CHOICE, None, "", "required: point, directional or spot",
             tuple(LIGHT_TYPES)),
        *(Attr(f"pos{k}", NUMBER, None, "scene units", "required for point and spot lights")
          for k in "xyz"),
        *(Attr(f"dir{k}", NUMBER, None, "", "required for directional lights (towards the "
               "light) and spot lights (the cone's axis); normalised") for k in "xyz"),
        Attr("cutoff", NUMBER, None, "degrees", "required for spot lights: the cone's "
             "half-angle, 0 < cutoff <= 180"),
        Attr("r", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
        Attr("g", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
        Attr("b", NUMBER, 255, "0..255", "the light's colour: diffuse and specular"),
    ), ("diffuse", "specular", "ambient"),
        "One light. Its colour: r g b on the light set the diffuse and specular colour; "
        "<diffuse>, <specular>, <ambient> children set one each.",
        '<light type="point" posX="0" posY="10" posZ="0"/>\n'
        '<light type="directional" dirX="1" dirY="1" dirZ="1" R="255" G="240" B="200"/>\n'
        '<light type="spotlight" posX="0" posY="5" posZ="0" dirX="0" dirY="-1" dirZ="0"\n'
        '       cutoff="30">\n  <diffuse R="255" G="0" B="0"/>\n</light>'),
    Element("group", (), ("transform", "models", "group"),
            "A node of the scene tree: its transform applies to its models and to the "
            "groups inside it.", "<group>\n  <transform> ... </transform>\n"
            "  <models> ... </models>\n  <group> ... </group>\n</group>"),
    Element("transform", (), ("translate", "rotate", "scale"),
            "The group's transformations, applied in the order written (OpenGL order: the "
            "last one written is applied to the model first). Several <transform>s in one "
            "group are applied one after the other (with a warning).",
            '<transform>\n  <translate x="5" y="0" z="0"/>\n  <rotate angle="45" x="0" y="1" '
            'z="0"/>\n  <scale x="2" y="2" z="2"/>\n</transform>'),
    Element("translate", (
        *_xyz((0, 0, 0), "scene units", "without time"),
        Attr("time", NUMBER, None, "seconds", "with <point>s: one loop of the Catmull-Rom "
             "curve through them; > 0"),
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
        Attr("angle", NUMBER, None, "degrees", "a fixed rotation; angle or time is required"),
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
    Element("models", (), ("model",),
            "The models drawn with the group's transform. A <texture> or <color> written "
            "right after a <model .../> here belongs to that model (with a warning).",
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
    Element("color", (), ("diffuse", "ambient", "specular", "emissive", "shininess"),
            "The model's material; every child may be left out.",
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
    Element("shininess", (Attr("value", NUMBER, 0, "0..128", "the Blinn exponent"),), (),
            "Specular exponent.", '<shininess value="64"/>'),
)}


# The course's spelling of names the table holds lower-case (for the documentation).
SPELLING = {"lookat": "lookAt"}


def _code(text: str) -> str:
    """Element names in ``text`` as Markdown code (a bare <name> would be read as HTML)."""
    return re.sub(r"<[A-Za-z][^<>]*>", lambda m: f"`{m.group(0)}`", text)


def reference_markdown() -> str:
    """The element reference of docs/scene-format.md, generated from the table (a test
    checks the document holds exactly this text; to regenerate it print
    ``vkengine.scene.schema.reference_markdown()``)."""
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
