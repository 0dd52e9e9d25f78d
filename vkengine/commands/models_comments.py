"""The generator commands a scene records for its models (``vkengine models``): a
``<!-- generator ... -->`` comment on the line of a ``<model>`` or first inside it, a
``<generator argv="..."/>`` element inside it (a 2021/22 group's own form), and
``FILE generator ARGS`` rows of tables in other comments. No command is run here.
"""

from __future__ import annotations

import contextlib
import re
import xml.parsers.expat
from pathlib import Path

#: A generator command in a comment: "generator ARGS", the program maybe given as a path.
COMMENT = re.compile(r"^\s*(?:\S*/)?generator(?:\.exe|\.py)?\s+(.+?)\s*$", re.DOTALL)
#: A row of a table of models in a comment: "models/moon.3d  generator sphere 1 12 8 ...".
_TABLE_ROW = re.compile(r"^\s*(\S+\.(?:3d|ply|obj))\s+generator\s+(.+?)\s*$")


def scene_comments(path: Path) -> dict[Path, tuple[int, str]]:
    """``<!-- generator ... -->`` comments on the line of a ``<model>`` element or first
    inside it (before any child element), ``<generator argv="ARGS"/>`` elements inside a
    ``<model>``, and ``FILE generator ARGS`` rows of tables in other comments.

    Returns {resolved model path: (line, the command after "generator")}. A separate
    expat pass over the file (the scene loader keeps no comments): only whitespace may
    stand between an element and its comment (on the same line, unless it is the
    model's first child).
    """
    from ..scene.files import normalise_file_name

    found: dict[Path, tuple[int, str]] = {}
    parser = xml.parsers.expat.ParserCreate()
    pending: list[tuple[str, int] | None] = [None]
    inside = [False]   # within a <model>, before its first child element or text
    model: list[str | None] = [None]   # the file of the <model> being read

    def start(name: str, attrs: dict[str, str]) -> None:
        pending[0] = None
        inside[0] = False
        if name.lower() == "model":
            file = next((v for k, v in attrs.items() if k.lower() == "file"), None)
            model[0] = file
            if file:
                pending[0] = (file, parser.CurrentLineNumber)
                inside[0] = True
        elif name.lower() == "generator" and model[0]:
            # a 2021/22 group's <generator argv="bezier teapot.patch 10 teapot.3d"/>
            argv = next((v for k, v in attrs.items() if k.lower() == "argv"), "").strip()
            match = COMMENT.match(argv)
            if argv:
                key = (path.parent / normalise_file_name(model[0])).resolve()
                found[key] = (parser.CurrentLineNumber, match.group(1) if match else argv)

    def end(name: str) -> None:
        inside[0] = False   # a comment after </model> or <model/> counts on its line only
        if name.lower() == "model":
            model[0] = None

    def text(data: str) -> None:
        if data.strip():
            pending[0] = None

    def comment(data: str) -> None:
        if pending[0] is not None and (inside[0]
                                       or parser.CurrentLineNumber == pending[0][1]):
            match = COMMENT.match(data)
            if match:
                file, line = pending[0]
                found[(path.parent / normalise_file_name(file)).resolve()] = (line, match.group(1))
        else:
            # A table of "FILE  generator ARGS" lines (this project's scenes): weaker than
            # a comment on the model's own line, so never replaces one.
            first = parser.CurrentLineNumber
            for i, row in enumerate(data.split("\n")):
                match = _TABLE_ROW.match(row)
                if match:
                    found.setdefault((path.parent / normalise_file_name(match.group(1))).resolve(),
                                     (first + i, match.group(2)))
        pending[0] = None

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    parser.CommentHandler = comment
    # load_scene read the file already; on a late error what was parsed is kept.
    from generator.inputs import read_input

    with contextlib.suppress(xml.parsers.expat.ExpatError, OSError, ValueError):
        parser.Parse(read_input(path, "scene"), True)
    return found
