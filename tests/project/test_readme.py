"""The README a newcomer reads: short, its quick start works, its links lead somewhere.

* README.md is at most ``MAX_LINES`` lines;
* the quick start (the README's one ```sh block) runs from an empty folder with the
  project's commands on PATH, every line but the one that opens a window, and leaves a
  ``scene.png`` that is not one flat colour;
* every relative link in README.md and docs/*.md names a file that exists (and, for a
  Markdown file, a heading that exists when the link has an ``#anchor``).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from PIL import Image

pytestmark = pytest.mark.cpu

README = ROOT / "README.md"
MAX_LINES = 250

_FENCE = re.compile(r"^```[^\n]*\n.*?^```[ \t]*$", re.M | re.S)
_LINK = re.compile(r"!?\[[^\]\n]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_HEADING = re.compile(r"^#{1,6}[ \t]+(.+?)[ \t]*#*[ \t]*$", re.M)


def quick_start() -> str:
    """The README's quick start: its only fenced block marked ``sh``."""
    blocks = re.findall(r"^```sh[ \t]*\n(.*?)^```[ \t]*$", README.read_text(), re.M | re.S)
    assert len(blocks) == 1, f"README.md should have one ```sh block, has {len(blocks)}"
    return blocks[0]


def opens_window(line: str) -> bool:
    """Whether a shell line is ``vkengine SCENE.xml [options]`` without an output file."""
    try:
        argv = shlex.split(line)
    except ValueError:
        return False
    return (len(argv) >= 2 and argv[0] == "vkengine" and argv[1].endswith(".xml")
            and not any(a in ("-o", "--output") or a.startswith("--output=")
                        for a in argv[2:]))


def without_window(script: str) -> tuple[str, list[str]]:
    """``script`` less its window lines (outside here-documents), and those lines."""
    kept, dropped, heredoc_end = [], [], None
    for line in script.splitlines():
        if heredoc_end is not None:
            kept.append(line)
            if line.strip() == heredoc_end:
                heredoc_end = None
            continue
        match = re.search(r"<<-?\s*(['\"]?)(\w+)\1", line)
        if match:
            heredoc_end = match.group(2)
        if opens_window(line):
            dropped.append(line)
        else:
            kept.append(line)
    return "\n".join(kept) + "\n", dropped


def test_readme_is_short() -> None:
    lines = README.read_text().count("\n")
    assert lines <= MAX_LINES, f"README.md has {lines} lines; at most {MAX_LINES}"


def test_the_quick_start_has_a_window_line() -> None:
    _, dropped = without_window(quick_start())
    assert len(dropped) == 1, f"expected one line that opens a window, found {dropped}"


@pytest.mark.vulkan
def test_the_quick_start_runs(tmp_path: Path) -> None:
    script, _ = without_window(quick_start())
    (tmp_path / "quick_start.sh").write_text(script)
    work = tmp_path / "empty"
    work.mkdir()
    bins = [str(ROOT / ".venv" / "bin"), str(Path(sys.executable).parent)]
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PATH"] = os.pathsep.join([*bins, env.get("PATH", "")])
    proc = subprocess.run(["bash", "-e", str(tmp_path / "quick_start.sh")], cwd=work,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr
    png = work / "scene.png"
    assert png.is_file(), f"the quick start wrote no scene.png:\n{proc.stdout}{proc.stderr}"
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    background = rgb[0, 0]
    differs = np.abs(rgb - background).sum(axis=2) > 30
    assert differs.mean() > 0.05, f"scene.png is nearly blank ({differs.mean():.1%} drawn)"
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50, "scene.png looks unlit"


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = _FENCE.sub("", path.read_text())
    found: set[str] = set()
    for heading in _HEADING.findall(text):
        base = slug(heading)
        name, n = base, 0
        while name in found:   # GitHub numbers repeated headings
            n += 1
            name = f"{base}-{n}"
        found.add(name)
    return found


def relative_links(path: Path) -> list[str]:
    text = _FENCE.sub("", path.read_text())
    text = re.sub(r"`[^`\n]*`", "", text)   # inline code is not a link
    return [t for t in _LINK.findall(text)
            if not re.match(r"^[a-z][a-z0-9+.-]*:", t, re.I)]   # http:, mailto: ...


DOCUMENTS = [README, *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_lead_to_files(doc: Path) -> None:
    broken = []
    for target in relative_links(doc):
        file, _, anchor = target.partition("#")
        dest = (doc.parent / file).resolve() if file else doc
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not broken, f"{doc.relative_to(ROOT)}: " + "; ".join(broken)


def test_docs_index_lists_every_document() -> None:
    index = (ROOT / "docs" / "README.md").read_text()
    listed = set(relative_links(ROOT / "docs" / "README.md"))
    for doc in sorted((ROOT / "docs").glob("*.md")):
        if doc.name != "README.md":
            assert doc.name in listed, f"docs/README.md does not list {doc.name}"
    assert "scene-format.md" in index
