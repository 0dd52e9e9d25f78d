"""``vkengine models SCENE.xml``: make every model the scene names that is missing or stale.

    vkengine models SCENE.xml [--dry-run]

Which command makes a model: the ``<!-- generator ... -->`` comment written on the line of
its ``<model>`` element (the course's habit: ``<model file="box_2_3.3d"/> <!-- generator
box 2 3 box_2_3.3d -->``; a comment without the shape name, ``generator 2 3 box_2_3.3d``,
takes the shape from the file name), else a ``FILE generator ARGS`` row of a table in
any comment (this project's scenes/solar_system.xml), else the file name itself
(``sphere_1_10_10.3d``, ``generator.infer_command``). Paths in a comment are relative to
the scene's folder.

A model is made when it is missing, cannot be read, or records (in its ``comment
generator ...`` header line) another command than the one wanted. The generator runs
in-process (``generator.cli.main``): the same checks, messages and atomic writes as on
the command line. Prints each command it ran and each model it could not make; exit
status 0 when every model is now present and readable, 1 otherwise, 2 for a usage error.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shlex
import sys
import xml.parsers.expat
from dataclasses import dataclass
from pathlib import Path

from .errors import EngineError

PROG = "vkengine models"

#: A generator command in a comment: "generator ARGS", the program maybe given as a path.
_COMMENT = re.compile(r"^\s*(?:\S*/)?generator(?:\.exe|\.py)?\s+(.+?)\s*$", re.DOTALL)
#: A row of a table of models in a comment: "models/moon.3d  generator sphere 1 12 8 ...".
_TABLE_ROW = re.compile(r"^\s*(\S+\.(?:3d|ply|obj))\s+generator\s+(.+?)\s*$")


@dataclass(frozen=True)
class Wanted:
    """How to make one model: ``argv`` for ``generator.cli.main`` (paths as seen from
    the current folder), where it came from (``source``: "scene.xml:12" or "its file
    name") and a remark for the user (``note``, may be empty)."""

    argv: list[str]
    source: str
    note: str = ""

    @property
    def shown(self) -> str:
        return "generator " + shlex.join(self.argv)


def scene_comments(path: Path) -> dict[Path, tuple[int, str]]:
    """``<!-- generator ... -->`` comments on the line of a ``<model>`` element, and
    ``FILE generator ARGS`` rows of tables in other comments.

    Returns {resolved model path: (line, the command after "generator")}. A separate
    expat pass over the file (the scene loader keeps no comments): only whitespace may
    stand between an element and its comment, on the same line.
    """
    found: dict[Path, tuple[int, str]] = {}
    parser = xml.parsers.expat.ParserCreate()
    pending: list[tuple[str, int] | None] = [None]

    def start(name: str, attrs: dict[str, str]) -> None:
        pending[0] = None
        if name.lower() == "model":
            file = next((v for k, v in attrs.items() if k.lower() == "file"), None)
            if file:
                pending[0] = (file, parser.CurrentLineNumber)

    def text(data: str) -> None:
        if data.strip():
            pending[0] = None

    def comment(data: str) -> None:
        if pending[0] is not None and parser.CurrentLineNumber == pending[0][1]:
            match = _COMMENT.match(data)
            if match:
                file, line = pending[0]
                found[(path.parent / file).resolve()] = (line, match.group(1))
        else:
            # A table of "FILE  generator ARGS" lines (this project's scenes): weaker than
            # a comment on the model's own line, so never replaces one.
            first = parser.CurrentLineNumber
            for i, row in enumerate(data.split("\n")):
                match = _TABLE_ROW.match(row)
                if match:
                    found.setdefault((path.parent / match.group(1)).resolve(),
                                     (first + i, match.group(2)))
        pending[0] = None

    parser.StartElementHandler = start
    parser.CharacterDataHandler = text
    parser.CommentHandler = comment
    # load_scene read the file already; on a late error what was parsed is kept.
    with contextlib.suppress(xml.parsers.expat.ExpatError, OSError, ValueError):
        parser.Parse(path.read_bytes(), True)
    return found


def recorded_command(path: Path) -> list[str] | None:
    """The generator arguments a model file records: its PLY ``comment generator ...``
    header line or an OBJ's first ``# generator ...`` line; None if it records none."""
    try:
        with open(path, "rb") as f:
            head = f.read(65536)
    except OSError:
        return None
    if head.startswith(b"ply"):
        lines = head.split(b"end_header")[0].split(b"\n")
        texts = [ln[len(b"comment "):] for ln in lines if ln.startswith(b"comment ")]
    else:
        texts = [ln.lstrip(b"#") for ln in head.split(b"\n")[:2] if ln.startswith(b"#")]
    for raw in texts:
        match = _COMMENT.match(raw.decode("utf-8", "replace"))
        if match:
            try:
                return shlex.split(match.group(1))
            except ValueError:
                return None
    return None


def same_command(a: list[str], b: list[str]) -> bool:
    """Whether two generator argument lists make the same model: same shape, numbers
    equal by value ("2" and "2.0"), files by name; the output path is not compared."""
    if len(a) != len(b) or not a or a[0] != b[0]:
        return False
    for x, y in zip(a[1:-1], b[1:-1], strict=True):
        try:
            if float(x) != float(y):
                return False
        except ValueError:
            if os.path.basename(x) != os.path.basename(y):
                return False
    return True


def _shown_path(path: Path) -> str:
    """``path`` as the user would type it from the current folder."""
    try:
        rel = os.path.relpath(path)
    except ValueError:  # another drive (Windows)
        return str(path)
    return rel if not rel.startswith(os.pardir + os.sep + os.pardir) else str(path)


def wanted_command(model: Path, comment: tuple[int, str] | None, scene: Path
                   ) -> tuple[Wanted | None, str]:
    """The command that makes ``model`` (resolved path), or None and why not."""
    from generator import MODEL_EXTENSIONS, infer_command
    from generator.cli import SHAPES

    out = _shown_path(model)
    by_name = infer_command(out)
    if comment is not None:
        line, text = comment
        where = f"{scene.name}:{line}"
        try:
            args = shlex.split(text)
        except ValueError:
            args = []
        note = ""
        if args and args[0] not in SHAPES and by_name.argv is not None:
            # "generator 2 3 box_2_3.3d": the course's comments sometimes drop the shape.
            args = [by_name.argv[0], *args]
            note = f"the comment names no shape: {args[0]} from the file name"
        if args and args[0] in SHAPES:
            # The model's own path replaces the comment's output name (often the same).
            last = args[-1] if len(args) > 1 else ""
            params = args[1:-1] if os.path.splitext(last)[1].lower() in MODEL_EXTENSIONS \
                else args[1:]
            kinds = [k for _, k, _ in SHAPES[args[0]][1]]
            fixed = [args[0]]
            for i, value in enumerate(params):
                # A file argument is relative to the scene's folder, like the model.
                is_path = i < len(kinds) and kinds[i] == "path"
                fixed.append(_shown_path((scene.parent / value).resolve()) if is_path
                             else value)
            return Wanted([*fixed, out], where, note), ""
        return None, f"the comment at {where} is not a generator command: {text!r}"
    if by_name.argv is not None:
        return Wanted(by_name.argv, "its file name"), ""
    if by_name.shown is not None:
        return None, f"its name says {by_name.shown}, but {by_name.note}"
    return None, (f"no '<!-- generator ... -->' comment beside its <model> and "
                  f"{by_name.note}")


def _state(model: Path) -> tuple[str, str]:
    """("ok" | "missing" | "unreadable", detail) for a model file."""
    from generator import ModelError, read_model

    if not model.exists():
        return "missing", "missing"
    try:
        read_model(model)
    except ModelError as exc:
        return "unreadable", str(exc)
    return "ok", ""


def run(scene_path: Path, dry_run: bool = False) -> int:
    """Make the scene's missing and stale models; return the exit status (0 or 1)."""
    from generator.cli import main as generator_main

    from .scene import load_scene

    scene = load_scene(scene_path, check_files=False)
    comments = scene_comments(scene.path)
    made = kept = failed = 0
    for model in scene.model_files:
        model = Path(model).resolve()
        shown = _shown_path(model)
        wanted, why = wanted_command(model, comments.get(model), scene.path)
        state, detail = _state(model)
        # The reader's message without the path (shown already) and its own hint.
        detail = detail.split(": ", 1)[-1].split("; make it with")[0]
        reason = {"missing": "missing", "unreadable": f"unreadable: {detail}"}.get(state, "")
        if state == "ok":
            recorded = recorded_command(model)
            if wanted is None or recorded is None or same_command(recorded, wanted.argv):
                kept += 1
                continue
            reason = f"stale: it was made by 'generator {shlex.join(recorded)}'"
        if wanted is None:
            print(f"{PROG}: {shown}: {reason}; cannot tell how to make it: {why}",
                  file=sys.stderr)
            failed += 1
            continue
        note = f"; {wanted.note}" if wanted.note else ""
        if dry_run:
            print(f"would run: {wanted.shown}  ({reason}; from {wanted.source}{note})")
            failed += 1  # still missing or stale
            continue
        print(f"running: {wanted.shown}  ({reason}; from {wanted.source}{note})")
        try:
            model.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            print(f"{PROG}: {shown}: cannot create its folder: {exc.strerror or exc}",
                  file=sys.stderr)
            failed += 1
            continue
        if generator_main(wanted.argv) != 0 or _state(model)[0] != "ok":
            print(f"{PROG}: {shown}: not made (the generator's message is above)",
                  file=sys.stderr)
            failed += 1
            continue
        made += 1
    verb = "to make" if dry_run else "could not be made"
    print(f"{PROG}: {scene_path}: {len(scene.model_files)} models, {made} made, "
          f"{kept} present, {failed} {verb}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """``vkengine models SCENE.xml [--dry-run]``; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Make every model a scene names that is missing or stale, from the "
        "'<!-- generator ... -->' comment beside its <model> or from its file name "
        "(sphere_1_10_10.3d: generator sphere 1 10 10 sphere_1_10_10.3d).",
    )
    parser.add_argument("scene", metavar="SCENE.xml", help="the scene file")
    parser.add_argument("-n", "--dry-run", action="store_true",
                        help="print the commands without running them")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return run(Path(args.scene), args.dry_run)
    except EngineError as exc:
        print(f"vkengine: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
