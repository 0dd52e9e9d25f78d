"""Numbers as C's ``atof`` reads them, for attribute values the students' engines took.

``plain(value)``: whether Python's ``float`` reads ``value`` as atof does;
``leading_number(value)``: the number atof reads at the start of ``value`` (``1/1.39`` -> 1).
"""

from __future__ import annotations

import math
import re


def plain(value: str) -> bool:
    """Whether Python's float reads ``value`` as C's atof does: it also takes digit
    separators (``1_000``) and other scripts' digits, which atof stops at."""
    return value.isascii() and "_" not in value


# What C's atof reads at the start of a string (after the blanks stripped already): a
# hexadecimal or decimal floating-point number, or inf / infinity / nan.
LEADING = re.compile(
    r"[+-]?(?:0x(?:[0-9a-f]+\.?[0-9a-f]*|\.[0-9a-f]+)(?:p[+-]?[0-9]+)?"
    r"|(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:e[+-]?[0-9]+)?|inf(?:inity)?|nan)", re.IGNORECASE)


def leading_number(value: str) -> tuple[str, float] | None:
    """(the text read, its value) of the number C's atof reads at the start of ``value``;
    None when it reads none (atof would give 0 without saying so)."""
    found = LEADING.match(value)
    if found is None:
        return None
    text = found.group(0)
    try:
        number = float.fromhex(text) if "x" in text.lower() else float(text)
    except (ValueError, OverflowError):  # a hexadecimal beyond float: as atof, infinite
        number = math.copysign(math.inf, -1.0 if text.startswith("-") else 1.0)
    return text, number
