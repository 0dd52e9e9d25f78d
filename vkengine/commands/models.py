"""``vkengine models SCENE.xml``: make every model the scene names that is missing or stale.

    vkengine models SCENE.xml [--dry-run] [--allow-dir DIR]... [--max-vertices N]
                              [--max-bytes N] [--max-seconds S]

A scene touches only its own tree (``models_guard``): models are made, and the files its
comments name are read, only inside the scene's folder tree (``--allow-dir`` adds one on
purpose); only files this generator wrote are replaced; one run makes at most a total
budget; every name printed has its control characters escaped.

Which command makes a model: the ``<!-- generator ... -->`` comment written on the line of
its ``<model>`` element or first inside it (the course's habit: ``<model
file="box_2_3.3d"/> <!-- generator box 2 3 box_2_3.3d -->``; a comment without the shape
name, ``generator 2 3 box_2_3.3d``, takes the shape from the file name), else a ``FILE
generator ARGS`` row of a table in any comment (this project's scenes/solar_system.xml),
else the file name itself (``sphere_1_10_10.3d``, ``generator.infer_command``), or for a
bare course name (``sphere.3d``, ``teapot.3d``, ``comet.3d``) the course's usual
parameters (sphere 1 10 10, the teapot patch at tessellation 10, ...), said so, unless a
file of that name exists and reads. Paths in a comment are relative to the scene's folder
(and, with folders in them, to its parents within the tree); a patch file not there is
looked for in the usual places within the tree (the model's folder, models/ and patches/
of the scene's folder and of its parents within the tree).

Scenes from other groups and years: a comment whose command the file name contradicts
(``sphere 3 14 14`` beside ``sphere_1_8_8.3d``, a cone beside ``teapot.3d``) is stale: the
name is taken, with a remark, or nothing is made and one line says why. Forms this
generator refuses as written are read where their meaning is clear (the 2021/22 ``sphere
SLICES STACKS RADIUS`` and ``plane SIZE``, another group's ``cylinder RADIUS HEIGHT
SLICES``); otherwise the line names the argument that is wrong and, where raising a count
to its minimum makes a valid one, the command to run instead. ``--dry-run`` prints every
command it would run and where it came from (the comment, the file name, the default).

A model is made when it is missing, cannot be read, or records (in its ``comment
generator ...`` header line) another command than the one wanted. The generator runs
in-process (``generator.cli.main``): the same checks, messages and atomic writes as on
the command line. Prints each command it ran and each model it could not make; exit
status 0 when every model is now present and readable, 1 otherwise, 2 for a usage error.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

from ..errors import printable
from .models_guard import HINT, Budget, Tree, make_folder, replace_refusal
from .models_infer import (  # noqa: F401  (the public names, importable from here too)
    USUAL_SOURCE,
    Wanted,
    is_ascii_ply,
    recorded_command,
    same_command,
    scene_comments,
    shown_path,
    wanted_command,
    without_options,
)

PROG = "vkengine models"


def _state(model: Path) -> tuple[str, str]:
    """("ok" | "missing" | "unreadable" | "refused", detail) for a model file; "refused":
    something no model is written over (a FIFO, a device, a folder, a loop of symbolic
    links: the generator would write into a FIFO or a device, and wait for a reader)."""
    import errno

    from generator import ModelError, read_model
    from generator.inputs import InputError
    from generator.inputs import check as check_input

    try:
        check_input(model)
    except FileNotFoundError:
        return "missing", "missing"
    except InputError as exc:
        if exc.errno != errno.EFBIG:
            return "refused", f"{model}: {exc.strerror}"
    except OSError:
        pass  # unreadable: read_model says why
    try:
        read_model(model)
    except ModelError as exc:
        return "unreadable", str(exc)
    return "ok", ""


@dataclass
class _Tally:
    made: int = 0
    kept: int = 0
    failed: int = 0
    to_make: int = 0


def _say(line: str, err: bool = False) -> None:
    """Print one line, every control character escaped (names come from the scene)."""
    print(printable(line), file=sys.stderr if err else sys.stdout)


def run(scene_path: Path, dry_run: bool = False, allow: list[str] | None = None,
        budget: Budget | None = None) -> int:
    """Make the scene's missing and stale models; return the exit status (0 or 1).
    ``allow``: folders a model may be made in (and an input read from) besides the
    scene's folder tree (``--allow-dir``); ``budget``: the run's totals."""
    from generator.inputs import InputError, resolve

    from ..scene import load_scene

    scene = load_scene(scene_path, check_files=False)
    tree = Tree.of(scene_path, allow)
    budget = budget or Budget()
    comments = scene_comments(scene.path)
    tally = _Tally()
    files = list(scene.model_files)
    for model in files:
        try:
            model = resolve(model)
        except (InputError, OSError) as exc:
            _say(f"{PROG}: {shown_path(model)}: {exc.strerror or exc}; not made", err=True)
            tally.failed += 1
            continue
        _one(model, scene.path, comments, tree, budget, dry_run, tally)
    if dry_run:
        _say(f"{PROG}: {scene_path}: {len(files)} models, {tally.kept} present, "
             f"{tally.to_make} to make, {tally.failed} cannot be made")
    else:
        _say(f"{PROG}: {scene_path}: {len(files)} models, {tally.made} made, "
             f"{tally.kept} present, {tally.failed} could not be made")
    return 1 if tally.failed or tally.to_make else 0


def _one(model: Path, scene: Path, comments: dict[Path, tuple[int, str]], tree: Tree,
         budget: Budget, dry_run: bool, tally: _Tally) -> None:
    """Decide, and make, one model (``model`` resolved)."""
    shown = shown_path(model)
    if not tree.holds(model):
        _say(f"{PROG}: {shown}: refused: it is {tree.outside(model)}; not made ({HINT})",
             err=True)
        tally.failed += 1
        return
    wanted, why = wanted_command(model, comments.get(model), scene, tree)
    state, detail = _state(model)
    # The reader's message without the path (shown already) and its own hint.
    detail = detail.split(": ", 1)[-1].split("; make it with")[0]
    reason = {"missing": "missing", "unreadable": f"unreadable: {detail}"}.get(state, "")
    refusal = (f"{detail}; not made (remove it, then run again)" if state == "refused"
               else replace_refusal(model, state) if state != "missing" else None)
    if refusal is not None:
        _say(f"{PROG}: {shown}: {refusal}", err=True)
        tally.failed += 1
        return
    if state == "ok":
        recorded = recorded_command(model)
        # A readable file this generator did not write (another format, another tool's)
        # is never stale; nor is one where only the course's usual parameters are known.
        if (wanted is None or recorded is None or same_command(recorded, wanted.argv)
                or wanted.source == USUAL_SOURCE):
            tally.kept += 1
            return
        reason = f"stale: it was made by 'generator {shlex.join(recorded)}'"
    if wanted is None:
        _say(f"{PROG}: {shown}: {reason}; cannot tell how to make it: {why}", err=True)
        tally.failed += 1
        return
    if state != "missing" and "--ascii" not in wanted.argv and is_ascii_ply(model):
        # An ascii model stays ascii when it is remade.
        wanted = Wanted([*wanted.argv, "--ascii"], wanted.source, wanted.note)
    note = f"; {wanted.note}" if wanted.note else ""
    if dry_run:
        _say(f"would run: {wanted.shown}  ({reason}; from {wanted.source}{note})")
        tally.to_make += 1  # still missing or stale
        return
    if budget.stopped or _spent(budget, scene):
        tally.failed += 1   # said once, when the total was reached
        return
    _say(f"running: {wanted.shown}  ({reason}; from {wanted.source}{note})")
    if _make(model, wanted, tree, budget, scene):
        tally.made += 1
    else:
        tally.failed += 1


def _spent(budget: Budget, scene: Path) -> bool:
    """Whether the run's budget is spent; said in one line the first time."""
    line = budget.hit()
    if line is not None:
        _say(f"{PROG}: {shown_path(scene)}: {line}", err=True)
        budget.stopped = True
    return budget.stopped


def _make(model: Path, wanted: Wanted, tree: Tree, budget: Budget, scene: Path) -> bool:
    """Run the generator for ``model``, confined to ``tree``; whether it is made."""
    from generator import confined, vertex_allowance
    from generator.cli import main as generator_main

    shown = shown_path(model)
    try:
        make_folder(tree, model.parent)
    except OSError as exc:
        _say(f"{PROG}: {shown}: cannot create its folder: {exc.strerror or exc}", err=True)
        return False
    with confined(tree.strs), vertex_allowance(budget.left()) as allowance:
        status = generator_main(wanted.argv)
    if allowance.refused:   # it would pass the run's total: the run makes no more
        budget.refused = allowance.refused
        _spent(budget, scene)
        return False
    if status != 0 or _state(model)[0] != "ok":
        _say(f"{PROG}: {shown}: not made (the generator's message is above)", err=True)
        return False
    budget.spend(model)
    return True


def build_parser() -> argparse.ArgumentParser:
    from .common import (  # usage errors in one line, as every command's
        Parser,
        positive_float,
        positive_int,
    )

    parser = Parser(
        prog=PROG,
        description="Make every model a scene names that is missing or stale, from the "
        "'<!-- generator ... -->' comment beside its <model> or from its file name "
        "(sphere_1_10_10.3d: generator sphere 1 10 10 sphere_1_10_10.3d).",
    )
    parser.add_argument("scene", metavar="SCENE.xml", help="the scene file")
    parser.add_argument("-n", "--dry-run", action="store_true",
                        help="print the commands without running them")
    parser.add_argument("--allow-dir", action="append", metavar="DIR", default=[],
                        help="also make models in DIR's folder tree, and read the files "
                        "comments name from it (repeatable; by default only the scene's "
                        "folder tree)")
    budget = Budget()
    parser.add_argument("--max-vertices", type=positive_int, default=budget.vertices,
                        metavar="N", help="the most vertices one run makes in all (default "
                        f"{budget.vertices:,})")
    parser.add_argument("--max-bytes", type=positive_int, default=budget.bytes, metavar="N",
                        help=f"the most bytes one run writes in all (default {budget.bytes:,})")
    parser.add_argument("--max-seconds", type=positive_float, default=budget.seconds,
                        metavar="S", help="no model is started after S seconds (default "
                        f"{budget.seconds:g})")
    return parser


def main(argv: list[str] | None = None) -> int:
    """``vkengine models SCENE.xml [--dry-run]``; returns the exit status."""
    from .common import guarded

    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    budget = Budget(args.max_vertices, args.max_bytes, args.max_seconds)
    return guarded(PROG, lambda: run(Path(args.scene), args.dry_run, args.allow_dir, budget))
