"""docs/scene-format.md against the loader's table: nothing the loader accepts is missing."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import ROOT

from vkengine.scene import load_scene
from vkengine.scene.schema import ELEMENTS, LIGHT_TYPES, SPELLING, reference_markdown

pytestmark = pytest.mark.cpu

DOC = ROOT / "docs" / "scene-format.md"
START = "<!-- reference: generated from vkengine/scene/schema.py"
END = "<!-- end of reference -->"


def sections(text: str) -> dict[str, str]:
    """Element name (lower-case) -> the text of its ``### `<name>` `` section."""
    parts = re.split(r"^### `<([A-Za-z]+)>`$", text, flags=re.M)
    return {parts[i].lower(): parts[i + 1] for i in range(1, len(parts), 2)}


def test_reference_section_is_the_generated_one() -> None:
    text = DOC.read_text()
    body = text[text.index(START):text.index(END)]
    body = body[body.index("\n") + 1:].lstrip("\n")
    assert body == reference_markdown(), (
        "docs/scene-format.md is out of date: replace its reference section with "
        "vkengine.scene.schema.reference_markdown()")


def test_every_element_and_attribute_the_loader_accepts_is_documented() -> None:
    found = sections(DOC.read_text())
    for name, element in ELEMENTS.items():
        assert name in found, f"<{name}> has no section"
        section = found[name]
        rows = {m.group(1): m.group(0) for m in
                re.finditer(r"^\| `([a-z]+)` \|.*$", section, flags=re.M)}
        for attr in element.attrs:
            assert attr.name in rows, f"<{name}> {attr.name} is not documented"
            row = rows[attr.name]
            assert f"| {attr.kind} |" in row
            if attr.default is not None:
                assert f"`{attr.default}`" in row, row
            for spelling in attr.values:
                assert f"`{spelling}`" in row
        for child in element.children:
            assert f"`<{SPELLING.get(child, child)}>`" in section, (name, child)
    assert set(LIGHT_TYPES) <= set(re.findall(r"`([a-z]+)`", found["light"]))


def test_the_example_loads_without_warnings(tmp_path: Path) -> None:
    text = DOC.read_text()
    example = re.search(r"## An example\n\n```xml\n(.*?)```", text, flags=re.S)
    assert example is not None
    path = tmp_path / "example.xml"
    path.write_text(example.group(1))
    scene = load_scene(path, check_files=False)
    assert scene.warnings == []
    assert scene.instance_count == 2 and len(scene.paths) == 1 and scene.has_lights


def test_readme_links_the_document() -> None:
    assert "docs/scene-format.md" in (ROOT / "README.md").read_text()
