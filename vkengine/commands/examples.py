"""``vkengine examples [DIR]``: copy the example scenes somewhere to play with them.

    vkengine examples [DIR] [--make-models]

Copies the engine's examples (the scenes, their textures, the teapot's .patch file and the
scripts that write them; not the generated models) into DIR, by default
``./vkengine-examples``, and prints what to run next. DIR may exist only if it is empty:
otherwise nothing is copied and one line on stderr says why. ``--make-models`` also runs
``vkengine models`` for every scene, so that each renders at once.

The examples are found through ``vkengine.data.data_dir("examples")``: the checkout's
top-level ``examples/`` folder, or the copy a built wheel carries in the package.
Exit status: 0 done, 1 DIR not empty, a copy failed or a model could not be made, 2 a
usage error.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import io
import re
import shlex
import shutil
import sys
from pathlib import Path
from typing import NoReturn

from ..errors import EngineError

PROG = "vkengine examples"
DEFAULT_DIR = "vkengine-examples"
#: Files the examples' models are generated into (made by ``vkengine models``, not shipped).
MODEL_SUFFIXES = frozenset({".3d", ".ply", ".obj", ".stl", ".off", ".glb", ".gltf"})
#: What is never copied: caches and editor droppings.
SKIPPED_NAMES = frozenset({"__pycache__", ".DS_Store", ".ipynb_checkpoints", "notebook_work"})
_TITLE = re.compile(r"Example\s+\d+:\s*(.+?)\s*$", re.MULTILINE)


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line on stderr (exit 2), not argparse's usage block."""

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())
        print(f"{self.prog}: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(2)


def examples_dir() -> Path:
    """The folder the examples are copied from."""
    from ..data import data_dir

    return data_dir("examples")


def shipped_files(source: Path) -> list[Path]:
    """The files of ``source`` to copy, relative to it, sorted: everything but generated
    models (model files directly in a ``models`` folder) and caches."""
    files = []
    for path in sorted(source.rglob("*")):
        rel = path.relative_to(source)
        if any(part in SKIPPED_NAMES or part.endswith(".pyc") for part in rel.parts):
            continue
        if not path.is_file():
            continue
        if rel.parent.name == "models" and path.suffix.lower() in MODEL_SUFFIXES:
            continue
        files.append(rel)
    return files


def scenes(folder: Path) -> list[Path]:
    """The example scenes in ``folder``, in name order."""
    return sorted(p for p in folder.glob("*.xml") if p.is_file())


def scene_title(scene: Path) -> str:
    """The "Example N: what it shows" line of a scene's first comment, or ""."""
    try:
        head = scene.read_text(encoding="utf-8", errors="replace")[:4000]
    except OSError:
        return ""
    match = _TITLE.search(head)
    return match.group(1).rstrip(".") if match else ""


def check_destination(dest: Path) -> str | None:
    """Why ``dest`` cannot receive the examples (one line), or None when it can."""
    from .batch_plan import check_name

    try:   # too long, a NUL: one short line
        check_name(dest, "DIR")
    except EngineError as exc:
        return str(exc)
    if dest.is_symlink() and not dest.exists():
        return f"{dest} is a broken symbolic link"
    if not dest.exists():
        from ..io import check_output_folder

        try:   # the command line's rule for an output folder: made, but not its parents
            check_output_folder(dest, "DIR")
        except EngineError as exc:
            return str(exc)
        return None
    if not dest.is_dir():
        return f"{dest} exists and is not a folder"
    try:
        if any(dest.iterdir()):
            return (f"{dest} exists and is not empty; name a new or empty folder "
                    f"(e.g. '{PROG} {DEFAULT_DIR}-2')")
    except OSError as exc:
        return f"{dest}: cannot read it: {exc.strerror or exc}"
    return None


def copy_examples(dest: Path, source: Path | None = None) -> list[Path]:
    """Copy the examples into ``dest`` (made if missing; it should be empty); returns the
    copied files' paths. Each file is written atomically (a temporary file renamed: never
    a truncated one), and a copy that fails (a full disk, ``ulimit -f``, Ctrl-C) removes
    every file and folder it made before the one-line ``EngineError`` (or the interrupt),
    so the folder is as it was and a second run finds it empty."""
    from generator import atomic_writer

    source = examples_dir() if source is None else source
    copied: list[Path] = []
    made: list[Path] = []   # the folders this copy made, outermost first
    rel = Path()
    try:
        for rel in shipped_files(source):
            target = dest / rel
            for folder in reversed(target.parents[:len(rel.parts)]):
                if not folder.exists():
                    folder.mkdir()
                    made.append(folder)
            with open(source / rel, "rb") as src, atomic_writer(target) as fh:
                shutil.copyfileobj(src, fh)
            copied.append(target)
    except BaseException as exc:
        _undo(copied, made)
        if isinstance(exc, OSError):
            why = ("the file size limit (ulimit -f) was reached" if exc.errno == errno.EFBIG
                   else exc.strerror or str(exc))
            raise EngineError(f"cannot copy {rel} into {dest}: {why} (nothing was left "
                              "there)") from None
        raise
    return copied


def _undo(files: list[Path], folders: list[Path]) -> None:
    """Remove what a failed copy made: its files, then its folders, innermost first."""
    for path in reversed(files):
        with contextlib.suppress(OSError):
            path.unlink()
    for folder in reversed(folders):
        with contextlib.suppress(OSError):
            folder.rmdir()


def make_models(folder: Path) -> list[str]:
    """Run ``vkengine models`` for every scene in ``folder``; returns one line per scene
    whose models could not all be made (with the generator's messages), empty if none."""
    from . import models

    problems = []
    for scene in scenes(folder):
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                status = models.run(scene)
        except EngineError as exc:
            problems.append(f"{scene.name}: {exc}")
            continue
        if status != 0:
            detail = " ".join(err.getvalue().split()) or "see 'vkengine models' on it"
            problems.append(f"{scene.name}: {detail}")
    return problems


def next_steps(dest: Path, names: list[Path], made: bool) -> list[str]:
    """What to print once the examples are in ``dest``."""
    lines = [f"{PROG}: copied {len(names)} example scenes into {dest}"]
    width = max((len(p.name) for p in names), default=0)
    for scene in names:
        title = scene_title(scene)
        lines.append(f"  {scene.name:<{width}}  {title}" if title else f"  {scene.name}")
    first = names[0].name if names else "SCENE.xml"
    lines.append("next:")
    lines.append(f"  cd {shlex.quote(str(dest))}")
    if made:
        lines.append(f"  vkengine {first}          (the models are made already)")
    else:
        lines.append(f"  vkengine models {first} && vkengine {first}")
    lines.append("Each scene's comments explain it; 'vkengine SCENE.xml -o SCENE.png' "
                 "renders a picture without a window.")
    return lines


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Copy the example scenes (with their textures; "
                "not the generated models) into DIR and say what to run next.")
    p.add_argument("dir", nargs="?", default=DEFAULT_DIR, metavar="DIR",
                   help=f"where to put them: a new or empty folder (default: {DEFAULT_DIR} in "
                   "the current folder)")
    p.add_argument("--make-models", action="store_true",
                   help="also make every scene's models ('vkengine models' on each scene)")
    return p


def main(argv: list[str] | None = None) -> int:
    """``vkengine examples [DIR] [--make-models]``; returns the exit status."""
    from .common import guarded

    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    dest = Path(args.dir)
    why = (f"DIR {args.dir!r}: an empty name (it would be the current folder); name a new "
           f"folder, e.g. '{PROG} {DEFAULT_DIR}'" if not args.dir.strip()
           else check_destination(dest))
    if why is not None:
        print(f"{PROG}: {why}", file=sys.stderr)
        return 1

    def copy() -> int:
        copy_examples(dest)
        return 0

    status = guarded(PROG, copy)
    if status:
        return status
    names = scenes(dest)
    status = 0
    if args.make_models:
        problems = make_models(dest)
        for line in problems:
            print(f"{PROG}: {line}", file=sys.stderr)
        status = 1 if problems else 0
    for line in next_steps(dest, names, args.make_models and status == 0):
        print(line)
    return status


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["DEFAULT_DIR", "check_destination", "copy_examples", "examples_dir", "main",
           "make_models", "scenes", "shipped_files"]
