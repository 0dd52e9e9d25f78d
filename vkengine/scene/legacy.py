"""The course's earlier scene syntax, rewritten into today's before the loader reads it.

The statements of 2017/18 to 2019/20 (the same text each year; groups of 2020/21 still
wrote it) describe a ``<scene>`` root without camera or window, transforms written directly
in a ``<group>`` (``<translate X Y Z>``, ``<rotate angle axisX axisY axisZ>``, ``<scale X Y
Z>``, ``<translate time>`` with ``<point X Y Z>``, ``<rotate time axisX ...>``), phase 1's
``<model>``s directly in ``<scene>``, and phase 4's colours and texture as attributes of
``<model>`` (``diffR="0.8"`` ..., on a 0..1 scale, ``specR``, ``emisR``, ``ambR``, ``shin``,
``texture="earth.jpg"``) and of ``<light>``. ``read_dialect`` rewrites such a tree in place
into the ``<world>`` the loader reads (new elements keep the line of what they replace, and
attributes keep the name as written, so messages still point into the file). The
``axisX``/``axisY``/``axisZ`` spelling of a rotation axis and the ``align`` spellings
(``alignAxis``, ``aligned``...) are read in every year's syntax.
"""

from __future__ import annotations

import re

from vkengine.scene._xml import XmlDocument, XmlElement

#: The roots of the course's years: the year range and whether it is read.
ROOTS = {"world": "2020/21 to 2024/25", "scene": "2017/18 to 2019/20"}
_OPS = ("translate", "rotate", "scale")
_COLOUR = re.compile(r"^(diff|diffuse|spec|specular|emis|emiss|emissive|emit|emi|amb|ambi|ambient)"
                     r"(r|g|b)$")
_HEX = re.compile(r"^\s*#([0-9a-fA-F]{8}|[0-9a-fA-F]{6}|[0-9a-fA-F]{3})\s*$")
_HEX_KIND = {"color": "diffuse", "colour": "diffuse", "diff": "diffuse", "diffuse": "diffuse",
             "spec": "specular", "specular": "specular", "emis": "emissive",
             "emiss": "emissive", "emissive": "emissive", "amb": "ambient", "ambi": "ambient",
             "ambient": "ambient"}
_KIND = {"diff": "diffuse", "spec": "specular", "emi": "emissive", "amb": "ambient"}


def read_dialect(doc: XmlDocument) -> str:
    """Rewrite ``doc``'s tree into today's syntax; the note to warn with ("" when the file
    is today's ``<world>``)."""
    root = doc.root
    old = root.name == "scene"
    stack = [root]
    while stack:
        el = stack.pop()
        _axis_and_align(el)
        if old:
            if el.name == "group":
                _wrap_transforms(el)
            elif el.name in ("model", "light"):
                _colour_attributes(el)
                if el.name == "light":
                    _old_light(el)
        if el.name == "model":
            _hex_colours(el)
        stack.extend(el.children)
    if not old:
        return ""
    root.name = "world"
    _wrap_root_models(root)
    return (f"<{root.tag}>: the course's syntax of 2017/18 to 2019/20, read as its statement "
            "describes it (transforms directly in <group>, rotate axisX axisY axisZ, colours "
            "as diffR ... on the 0..1 scale and texture as attributes of <model>); without a "
            "<camera>, it is seen from (1, 1, 1), as the 2020/21 statement's (10, 10, 10), far "
            "enough to hold the whole scene")


def _axis_and_align(el: XmlElement) -> None:
    """``<rotate axisX= ...>`` as ``x``... (also ``<scale scaleX=>``, ``<translate
    translateX=>``, ``<point pointX=>``); ``<translate alignAxis= ...>`` as ``align``."""
    if el.name in ("rotate", "scale", "translate", "point"):
        for axis in "xyz":
            for prefix in ("axis", el.name):
                item = el.attrs.get(f"{prefix}{axis}")
                if item is not None and axis not in el.attrs:
                    del el.attrs[f"{prefix}{axis}"]
                    el.attrs[axis] = item
    if el.name == "light":   # a spot's direction as dX dY dZ (2016/17)
        for axis in "xyz":
            item = el.attrs.get(f"d{axis}")
            if item is not None and f"dir{axis}" not in el.attrs:
                el.attrs[f"dir{axis}"] = el.attrs.pop(f"d{axis}")
    if el.name in ("global_lights", "static_lights"):   # Seriyin's 2016/17 <lights>
        el.name = "lights"
    if el.name == "translate" and "align" not in el.attrs:
        spelt = next((k for k in el.attrs if k.startswith("align")), None)
        if spelt is not None:
            el.attrs["align"] = el.attrs.pop(spelt)


def _old_light(el: XmlElement) -> None:
    """A light as the 2017/18 statement's readers took it: ``X Y Z`` are its position,
    ``angle`` is a spot's cutoff, a coordinate not written is 0, and a direction or cutoff
    not written at all OpenGL's default (a spot's (0, 0, -1) and 180, a directional
    light's (0, 0, 1))."""
    kind = el.attrs.get("type", ("type", ""))[1].strip().lower()
    for axis in "xyz":   # <light type="POINT" X= Y= Z=/> of some groups
        item = el.attrs.get(axis)
        if item is not None and f"pos{axis}" not in el.attrs:
            del el.attrs[axis]
            el.attrs[f"pos{axis}"] = item
    if kind in ("dir", "directional", "directionallight") \
            and not any(f"dir{axis}" in el.attrs for axis in "xyz"):
        for axis in "xyz":   # OpenGL's GL_POSITION (x, y, z, 0): towards the light
            item = el.attrs.pop(f"pos{axis}", None)
            if item is not None:
                el.attrs[f"dir{axis}"] = item
    if "angle" in el.attrs and "cutoff" not in el.attrs:
        el.attrs["cutoff"] = el.attrs.pop("angle")
    if kind in ("point", "spot", "pointlight", "spotlight"):
        for axis in "xyz":
            el.attrs.setdefault(f"pos{axis}", (f"pos{axis.upper()}", "0"))
    if "spot" in kind:   # OpenGL's GL_SPOT_CUTOFF default: no cone
        el.attrs.setdefault("cutoff", ("cutoff", "180"))
    if kind in ("spot", "directional", "spotlight", "directionallight", "dir"):
        written = any(f"dir{axis}" in el.attrs for axis in "xyz")
        for axis in "xyz":
            default = "0" if written or axis != "z" else "-1" if "spot" in kind else "1"
            el.attrs.setdefault(f"dir{axis}", (f"dir{axis.upper()}", default))


def _element(tag: str, at: XmlElement, attrs: dict[str, tuple[str, str]] | None = None,
             children: list[XmlElement] | None = None) -> XmlElement:
    """A new element standing where ``at`` stands in the file."""
    return XmlElement(tag, tag, attrs or {}, at.line, at.offset, children or [])


def _wrap_transforms(group: XmlElement) -> None:
    """A group's transforms written directly in it, as one ``<transform>`` where the first
    stood (the statement: they apply to all of the group, in the order written)."""
    ops = [c for c in group.children if c.name in _OPS]
    if not ops or any(c.name == "transform" for c in group.children):
        return
    first = group.children.index(ops[0])
    rest = [c for c in group.children if c.name not in _OPS]
    rest.insert(first, _element("transform", ops[0], children=ops))
    group.children = rest


def _wrap_root_models(root: XmlElement) -> None:
    """Phase 1's ``<model>``s written directly in ``<scene>``: one group of them."""
    models = [c for c in root.children if c.name == "model"]
    if not models:
        return
    first = root.children.index(models[0])
    rest = [c for c in root.children if c.name != "model"]
    wrapped = _element("models", models[0], children=models)
    rest.insert(first, _element("group", models[0], children=[wrapped]))
    root.children = rest


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _colour_attributes(el: XmlElement) -> None:
    """``diffR="0.8"`` ..., ``shin``, ``texture`` on a model (colours also on a light) as
    the ``<color>`` and ``<texture>`` children they stand for; 0..1 values, the
    statement's scale, are scaled to 0..255 (all of them, when every one is <= 1)."""
    found: dict[str, dict[str, tuple[str, str]]] = {}
    for low in list(el.attrs):
        m = _COLOUR.match(low)
        if m is not None:
            kind = _KIND.get(m.group(1)[:4], _KIND.get(m.group(1)[:3], "diffuse"))
            found.setdefault(kind, {})[m.group(2)] = el.attrs.pop(low)
    shine = next((k for k in ("shin", "shine", "shininess") if k in el.attrs), None)
    children: list[XmlElement] = []
    if found:
        values = [_number(v) for parts in found.values() for _, v in parts.values()]
        unit = all(v is not None and v <= 1.0 for v in values)
        for kind, parts in found.items():
            attrs: dict[str, tuple[str, str]] = {}
            for key in "rgb":
                written, value = parts.get(key, (key.upper(), "0"))
                number = _number(value)
                if unit and number is not None:
                    value = f"{number * 255:.6g}"
                attrs[key] = (written, value)
            children.append(_element(kind, el, attrs))
    if shine is not None and el.name == "model":
        children.append(_element("shininess", el, {"value": el.attrs.pop(shine)}))
    if el.name == "light":
        el.children += children
    elif children:
        el.children.append(_element("color", el, children=children))
    texture = el.attrs.get("texture")
    if texture is not None and el.name == "model":
        del el.attrs["texture"]
        el.children.insert(0, _element("texture", el, {"file": ("texture", texture[1])}))


def _hex_colours(model: XmlElement) -> None:
    """``<model color="#FDB813" diff="#FFFFFF" emis="#222222">`` (2019/20, 2025/26): the
    hexadecimal colours as the ``<color>`` they stand for (``color`` is the diffuse colour
    where no ``diff`` is written; ``#RGB`` is ``#RRGGBB``; the alpha of ``#RRGGBBAA`` is
    not drawn), each channel 0..255, as the old syntax's ``diffR`` ... attributes. Joined to
    the model's ``<color>`` when it has one."""
    parts: list[XmlElement] = []
    hexed = {low for low in model.attrs
             if low in _HEX_KIND and _HEX.match(model.attrs[low][1])}
    for low in sorted(hexed, key=lambda k: k in ("diff", "diffuse")):
        kind = _HEX_KIND[low]
        m = _HEX.match(model.attrs[low][1])
        assert m is not None
        if kind == "diffuse" and low in ("color", "colour") and hexed & {"diff", "diffuse"}:
            continue   # the glColor of an unlit engine; diff is the diffuse
        written = model.attrs.pop(low)[0]
        digits = m.group(1)[:6]
        if len(digits) == 3:
            digits = "".join(c * 2 for c in digits)
        attrs = {k: (written, str(int(digits[2 * i:2 * i + 2], 16))) for i, k in enumerate("rgb")}
        parts.append(_element(kind, model, attrs))
    if not parts:
        return
    own = next((c for c in model.children if c.name == "color"), None)
    if own is None:
        model.children.append(_element("color", model, children=parts))
    else:
        own.children += parts
