"""``ElementReader``: where a scene element is, what is wrong with it, and its attributes.

Handed to each of the loader's readers (world.py, groups.py, models.py, colours.py,
files.py), which hold it rather than inherit it: problems are reported at an element or
one of its attributes through ``Diagnostics`` (an error inside an unknown element is a
warning), unknown and misplaced elements are warned about with a suggestion and still
checked inside, and attributes are read through the table in schema.py (type, default,
accepted spellings).
"""

from __future__ import annotations

import difflib
import math

from generator.errors import quote
from vkengine.scene._xml import XmlDocument, XmlElement
from vkengine.scene.atof import leading_number, plain
from vkengine.scene.diagnostics import Diagnostics
from vkengine.scene.schema import (
    BOOL,
    BOOLEANS,
    CHOICE,
    ELEMENTS,
    INTEGER,
    MAGNITUDE_LIMIT,
    NUMBER,
    SPELLING,
    Attr,
)

#: A value ``ElementReader.attrs`` reads: a number, a boolean, or text (a choice lower-case).
AttrValue = float | bool | str
#: Element name -> attribute name -> its row of the schema.
ATTRS = {name: {a.name: a for a in el.attrs} for name, el in ELEMENTS.items()}


class ElementReader:
    """Messages about the elements of ``doc`` and their attributes' values."""

    def __init__(self, doc: XmlDocument, diag: Diagnostics) -> None:
        self.doc = doc
        self.diag = diag
        self.ignoring: list[str] = []
        """Tags of the unknown elements being walked: problems inside are warnings."""

    # ----------------------------------------------------------------- messages

    def at(self, el: XmlElement, attr: str | None) -> tuple[int, int]:
        item = el.attrs.get(attr) if attr is not None else None
        return self.doc.position(el, item[0] if item is not None else None)

    def error(self, el: XmlElement, message: str, attr: str | None = None,
              kind: str = "") -> None:
        """An error at ``el`` (or its attribute ``attr``, lower-case): raises when loading
        for rendering; inside an unknown element it is a warning."""
        if self.ignoring:
            ignored = quote(self.ignoring[0], quoted=False)
            self.warn(el, f"{message} (inside the ignored <{ignored}>)", attr, kind)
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
            text = (f"<{quote(el.tag, quoted=False)}> does not belong inside "
                    f"<{quote(parent.tag, quoted=False)}> "
                    f"(ignored); {belongs(el.name)}")
        else:
            guess = closest(el.name, allowed) or closest(el.name, tuple(ELEMENTS))
            kind = "unknown element"
            tip = f"; did you mean <{guess}>?" if guess else ""
            if guess and guess not in allowed:
                tip += f" ({belongs(guess)})"
            text = (f"unknown element <{quote(el.tag, quoted=False)}> inside "
                    f"<{quote(parent.tag, quoted=False)}> (ignored){tip}")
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

    def attrs(self, el: XmlElement, name: str | None = None) -> dict[str, AttrValue]:
        """``el``'s attributes read through the table (as element ``name``, default its own):
        lower-case name -> float / bool / str, only those written with a usable value.

        Unknown attributes and empty values are warnings (an empty value means the
        default); a value of the wrong type is an error (and left out)."""
        spec = ATTRS.get(name or el.name, {})
        out: dict[str, AttrValue] = {}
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
                self.warn(el, f'<{quote(el.tag, quoted=False)}> {written}="" is empty ({use})', low,
                          kind="empty attribute value")
                continue
            if a.kind == NUMBER or a.kind == INTEGER:
                try:  # the fast path; NaN fails the range test and goes the slow one
                    number = float(value)
                    ok = -MAGNITUDE_LIMIT <= number <= MAGNITUDE_LIMIT and plain(value)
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
                    self.error(el, f'<{quote(el.tag, quoted=False)}> '
                               f'{written}="{quote(raw, quoted=False)}" must be true or false',
                               low)
                else:
                    out[low] = word
            elif a.kind == CHOICE:
                out[low] = value.lower()
            else:
                out[low] = value
        if el.text_line:
            self.diag.warning(el.text_line, el.text_col,
                              f"unexpected text inside <{quote(el.tag, quoted=False)}> (ignored)",
                              "unexpected text")
        return out

    def unknown_attr(self, el: XmlElement, low: str, written: str,
                     spec: dict[str, Attr]) -> None:
        kind = "unknown attribute"
        if not self.diag.wants("warning", kind):  # 200,000 of them cost a count each
            self.diag.count("warning", kind)
            return
        guess = closest(low, tuple(spec))
        tip = f'; did you mean "{guess}"?' if guess else ""
        self.warn(el, f'unknown attribute "{quote(written, quoted=False)}" on '
                  f"<{quote(el.tag, quoted=False)}> (ignored){tip}", low, kind)


    def number(self, el: XmlElement, low: str, written: str, value: str) -> float | None:
        """``value`` as a usable number, or None after reporting why it is not.

        A value with a leading number and more after it (``1/1.39``, ``150'``, ``1,5``) is
        that number, as C's atof reads it (the students' engines did), with a warning."""
        tag, shown = quote(el.tag, quoted=False), quote(value, quoted=False)
        try:
            if not plain(value):
                raise ValueError(value)
            number = float(value)
        except ValueError:
            lead = leading_number(value)
            if lead is None:
                self.error(el, f'<{tag}> {written}="{shown}" is not a number', low)
                return None
            text, number = lead
            if text != value:  # else a whole number Python does not read (0x1p3)
                self.warn(el, f"<{tag}> {written}: took {text} from "
                          f"'{shown}', as C's atof reads it (ignored: "
                          f'"{quote(value[len(text):], quoted=False)}")', low,
                          kind="leading number")
        if not math.isfinite(number):
            self.error(el, f'<{tag}> {written}="{shown}" is not a finite number', low)
            return None
        if abs(number) > MAGNITUDE_LIMIT:
            self.error(el, f'<{tag}> {written}="{shown}" is too large: the '
                       f"engine's range is +-{MAGNITUDE_LIMIT:g} (the GPU computes in float32)",
                       low)
            return None
        return number

    @staticmethod
    def absent(el: XmlElement, key: str) -> bool:
        """Attribute ``key`` not written or empty (a bad value is written: reported)."""
        item = el.attrs.get(key)
        return item is None or not item[1].strip()

    def required(self, el: XmlElement, values: dict[str, AttrValue], key: str,
                 fallback: float = 0.0) -> float:
        value = values.get(key)
        if value is None:
            if self.absent(el, key):  # else its bad value was reported already
                self.error(el, f'<{quote(el.tag, quoted=False)}> needs attribute "{key}"',
                           kind="missing attribute")
            return fallback
        return float(value)

    @staticmethod
    def vec(values: dict[str, AttrValue], keys: tuple[str, str, str],
            default: tuple[float, ...]) -> tuple[float, float, float]:
        get = values.get
        return (float(get(keys[0], default[0])), float(get(keys[1], default[1])),
                float(get(keys[2], default[2])))


def belongs(name: str) -> str:
    """Where element ``name`` may stand, for a message."""
    parents = [f"<{SPELLING.get(p, p)}>" for p, e in ELEMENTS.items() if name in e.children]
    if not parents:
        return f"<{name}> is the root element" if name == "world" else "it belongs nowhere"
    where = parents[0] if len(parents) == 1 else ", ".join(parents[:-1]) + " or " + parents[-1]
    return f"<{SPELLING.get(name, name)}> belongs inside {where}"


def closest(name: str, candidates: tuple[str, ...] | list[str]) -> str | None:
    """The candidate nearest to a misspelt ``name``, if one is near enough."""
    if len(name) > 40 or not candidates:
        return None
    found = difflib.get_close_matches(name, candidates, n=1, cutoff=0.75)
    return found[0] if found else None
