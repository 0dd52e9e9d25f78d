"""The course's reference scenes (``../shared/reference``): which are compared with the
course's screenshots and how closely (``SCENES``), and ``prepare_scene``, which copies one
and generates the models it names."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from conftest import REFERENCE

from generator.cli import main as generator_main

# scene -> (max MAE, min IoU); lit untextured 3 / 0.98, textured 6 / 0.98, wireframe 0.9.
LIT, TEXTURED, WIRE = (3.0, 0.98), (6.0, 0.98), (None, 0.9)
SCENES = {
    "phase1/test_1_1": WIRE, "phase1/test_1_3": WIRE, "phase1/test_1_4": WIRE,
    "phase1/test_1_5": WIRE, "phase2/test_2_1": WIRE, "phase2/test_2_2": WIRE,
    "phase2/test_2_4": WIRE, "phase3/test_3_2": WIRE, "phase4/test_4_1": LIT,
    "phase4/test_4_2": LIT, "phase4/test_4_3": LIT, "phase4/test_4_4": LIT,
    "phase4/test_4_6": TEXTURED,
}
COMMAND = re.compile(r"<!--\s*generator\s+([^>]*?)\s*-->")


def prepare_scene(xml: Path, workdir: Path, replace: tuple[str, str] | None = None) -> Path:
    """Copy ``xml`` (and its textures) to ``workdir`` and generate the models it names."""
    workdir.mkdir(parents=True, exist_ok=True)
    text = xml.read_text()
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace)
    for f in xml.parent.iterdir():
        if f.suffix.lower() in (".jpg", ".png") and f.stem != xml.stem:
            shutil.copy(f, workdir / f.name)
    shutil.copy(REFERENCE / "teapot.patch", workdir / "teapot.patch")
    for cmd in COMMAND.findall(text):
        argv = cmd.split()
        if argv[0].replace(".", "").isdigit():   # "generator 2 3 box_2_3.3d": the box
            argv = ["box", *argv]
        if argv[0] == "patch":
            argv[1] = str(workdir / Path(argv[1]).name)
        argv[-1] = str(workdir / argv[-1])
        if not Path(argv[-1]).exists():
            assert generator_main(argv) == 0, argv
    out = workdir / xml.name
    out.write_text(text)
    return out
