"""Regenerate the generated parts of docs/scene-format.md from the loader's table.

    python -m vkengine.scene.doc            # rewrite them (the dialects and the reference)
    python -m vkengine.scene.doc --check    # exit 1 when they are out of date, write nothing

Each part lies between a start marker's line and its end marker; the text between is
replaced by what ``vkengine.scene.schema`` and ``years`` make of their tables
(tests/scene/test_scene_doc.py and tests/scene/test_opengl_habits.py check that the document holds
exactly that text).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from vkengine.scene.schema import dialects_markdown, reference_markdown
from vkengine.scene.years import years_markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "scene-format.md"
# (start marker, end marker, the text between)
PARTS: tuple[tuple[str, str, Callable[[], str]], ...] = (
    ("<!-- dialects: generated from vkengine/scene/schema.py", "<!-- end of dialects -->",
     dialects_markdown),
    ("<!-- years: generated from vkengine/scene/years.py", "<!-- end of years -->",
     years_markdown),
    ("<!-- reference: generated from vkengine/scene/schema.py", "<!-- end of reference -->",
     reference_markdown),
)


def part(text: str, start: str, end: str) -> str:
    """The generated text of ``text`` after the line of ``start`` and before ``end``
    (the blank line after the start marker left out)."""
    i = text.index(start)
    body = text[text.index("\n", i) + 1:text.index(end, i)]
    return body.lstrip("\n")


def regenerate(text: str) -> str:
    """``text`` with each generated part replaced by its current text."""
    for start, end, make in PARTS:
        i = text.index(start)
        head_end = text.index("\n", i) + 1
        j = text.index(end, head_end)
        text = text[:head_end] + "\n" + make() + text[j:]
    return text


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    check = "--check" in args
    paths = [a for a in args if a != "--check"]
    doc = Path(paths[0]) if paths else DOC
    try:
        text = doc.read_text(encoding="utf-8")
        new = regenerate(text)
    except (OSError, ValueError) as err:  # no file, or a marker missing
        print(f"{doc}: cannot regenerate: {err}", file=sys.stderr)
        return 1
    if new == text:
        print(f"{doc}: up to date")
        return 0
    if check:
        print(f"{doc}: out of date: run 'python -m vkengine.scene.doc'")
        return 1
    from generator import atomic_writer

    with atomic_writer(doc) as fh:   # never a half-written page
        fh.write(new.encode("utf-8"))
    print(f"{doc}: regenerated")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
