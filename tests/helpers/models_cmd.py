"""What the tests of ``vkengine models`` on submissions share
(tests/commands/test_models_guard.py, tests/commands/test_models_other_layouts.py): a patch
file, a secret that must never be printed, a scene of models, the command run in-process,
and a listing of every file under a folder."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from vkengine.commands import models as cmd

PATCH = """1
0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15
16
""" + "".join(f"{x}, {y}, 0\n" for y in range(4) for x in range(4))
SECRET = "SECRET-TOKEN-4f2a9c"
#: What a terminal would act on: the C0/C1 controls but the newline ending each line.
CONTROL = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def write_scene(folder: Path, models: str, name: str = "scene.xml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text('<world>\n<window width="64" height="64"/>\n<camera><position x="0" y="0" '
                    'z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection '
                    f'fov="60" near="1" far="100"/></camera>\n<group>\n<models>\n{models}'
                    "</models>\n</group>\n</world>\n")
    return path


def run(scene: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str, str]:
    code = cmd.main([str(scene), *extra])
    out = capsys.readouterr()
    return code, out.out, out.err


def every_file(root: Path) -> dict[str, tuple[int, int]]:
    """Every entry under ``root`` (links not followed): relative path -> (size, mtime_ns)."""
    found = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder, name)
            st = path.lstat()
            found[str(path.relative_to(root))] = (st.st_size, st.st_mtime_ns)
    return found
