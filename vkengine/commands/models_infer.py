"""How ``vkengine models`` knows which generator command makes a model: the
``<!-- generator ... -->`` comment on the line of its ``<model>``, a ``FILE generator ARGS``
row of a table in a comment, the file name (``generator.infer_command``), or the course's
usual parameters for a bare course name; other groups' and years' forms read where their
meaning is clear (the rules: ``vkengine.commands.models``'s docstring). No command is run here.
"""

from __future__ import annotations

import os
import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .models_guard import Tree

from .models_comments import COMMENT, scene_comments  # noqa: F401  (public here too)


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


#: The generator's options: how a model is written, not which model it is.
_OPTIONS = ("--ascii",)


def without_options(args: list[str]) -> tuple[list[str], bool]:
    """(generator arguments without its options, whether ``--ascii`` was among them)."""
    kept = [a for a in args if a not in _OPTIONS]
    return kept, len(kept) != len(args)


def is_ascii_ply(path: Path) -> bool:
    """Whether ``path`` is a PLY file in the text encoding (``format ascii``)."""
    head = _head(path)
    return head.startswith(b"ply") and b"\nformat ascii " in head.split(b"end_header")[0]


def _head(path: Path) -> bytes:
    """The first 64 KiB of a model file; b"" when it cannot be read (or is no regular
    file: a FIFO is not opened)."""
    from generator.inputs import open_input

    try:
        with open_input(path, "model") as f:
            return f.read(65536)
    except (OSError, ValueError):
        return b""


def recorded_command(path: Path) -> list[str] | None:
    """The generator arguments a model file records: its PLY ``comment generator ...``
    header line or an OBJ's first ``# generator ...`` line; None if it records none."""
    head = _head(path)
    ext = path.suffix.lower()
    if head.startswith(b"ply") and ext != ".obj":
        lines = head.split(b"end_header")[0].split(b"\n")
        texts = [ln[len(b"comment "):] for ln in lines if ln.startswith(b"comment ")]
    elif ext == ".obj":
        texts = [ln.lstrip(b"#") for ln in head.split(b"\n")[:2] if ln.startswith(b"#")]
    else:   # a .3d that is not PLY: another format, whatever its first line says
        return None
    for raw in texts:
        match = COMMENT.match(raw.decode("utf-8", "replace"))
        if match:
            try:
                return shlex.split(match.group(1))
            except ValueError:
                return None
    return None


def same_command(a: list[str], b: list[str]) -> bool:
    """Whether two generator argument lists make the same model: same shape, numbers
    equal by value ("2" and "2.0"), files by name; the output path and the options
    (``--ascii``: how the file is written) are not compared."""
    a, b = without_options(a)[0], without_options(b)[0]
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


def shown_path(path: Path) -> str:
    """``path`` as the user would type it from the current folder."""
    try:
        rel = os.path.relpath(path)
    except ValueError:  # another drive (Windows)
        return str(path)
    rel = rel if not rel.startswith(os.pardir + os.sep + os.pardir) else str(path)
    # A folder named "-grupo1" must never read as an option of the generator.
    return os.curdir + os.sep + rel if rel.startswith("-") else rel


# Bare model names the course uses, with the parameters of its own test scenes
# (../shared/reference/phase1/ to phase4/, test_N_M.xml): the sphere
# of test_1_3/test_1_5, the box of test_1_4, the cone of test_1_1, the plane of test_1_5,
# and the Bezier teapot of test_3_x at tessellation 10 (also the solar system's comet).
_USUAL: dict[str, list[str]] = {
    "sphere": ["sphere", "1", "10", "10"],
    "box": ["box", "2", "3"],
    "cone": ["cone", "1", "2", "4", "3"],
    "plane": ["plane", "2", "3"],
    "teapot": ["patch", "teapot.patch", "10"],
    "bezier": ["patch", "teapot.patch", "10"],
    "patch": ["patch", "teapot.patch", "10"],
    "comet": ["patch", "teapot.patch", "10"],
    "cometa": ["patch", "teapot.patch", "10"],
}
#: Where a command of the course's usual parameters comes from (``Wanted.source``).
USUAL_SOURCE = "the course's usual parameters (default)"
#: Patch files a comet is made from before the teapot's.
_COMET_PATCHES = ("comet.patch", "cometa.patch")


@dataclass(frozen=True)
class _Named:
    """What a model's file name says: ``argv`` (None: no complete command, ``why``),
    ``shape`` the generator command it names ("" none), ``specific`` whether the name
    carries the parameters (``sphere_1_8_8``) rather than taking the course's usual ones,
    and where the command came from (``source``) with a remark (``note``)."""

    argv: list[str] | None
    shape: str
    specific: bool
    source: str = ""
    note: str = ""
    why: str = ""


def _find(name: str, scene: Path, model: Path, tree: Tree | None, search: bool = True
          ) -> tuple[Path | None, str]:
    """A file named in a comment, found within the scene's tree (``models_guard``)."""
    from .models_guard import Tree, find_input

    return find_input(name, scene, model, tree or Tree((scene.parent,)), search)


def _patch_for(stem: str, scene: Path, model: Path, tree: Tree | None
               ) -> tuple[Path | None, str]:
    """The patch file a patch model named ``stem`` is made from: comet.patch for a comet,
    else teapot.patch, looked for in the usual places, then by a search of the allowed
    tree (``models_guard.search_patch``); with none, a remark (one found outside the
    scene's tree is named, not read)."""
    from .models_guard import Tree, search_patch

    names = (*(_COMET_PATCHES if stem in ("comet", "cometa") else ()), "teapot.patch")
    remark = ""
    for name in names:
        path, why = _find(name, scene, model, tree, search=False)
        if path is not None:
            return path, ""
        if "not read" in why and not remark:
            remark = f"; {why}"
    path, searched = search_patch((model.stem + ".patch", *names), scene.parent,
                                  tree or Tree((scene.parent,)))
    if path is not None:
        return path, f"none in the usual places: {searched}"
    return None, f"; {searched}{remark}"


def _from_name(model: Path, scene: Path, tree: Tree | None) -> _Named:
    """The command ``model``'s file name says: its parameters (``sphere_1_8_8.3d``,
    ``bezier_10.3d``) or, for a bare course name (``sphere.3d``, ``teapot.3d``,
    ``comet.3d``), the course's usual ones."""
    from generator import infer_command

    out = shown_path(model)
    inferred = infer_command(out)
    stem = os.path.splitext(model.name)[0].lower()
    words = re.split(r"[_-]", stem)
    head = words[0]
    if inferred.argv is not None:
        argv = list(inferred.argv)
        if argv[0] == "patch":
            from .models_guard import Tree

            within = tree or Tree((scene.parent,))
            beside = Path(argv[1]).resolve()
            if not within.holds(beside):   # a link beside the model, to elsewhere
                return _Named(None, "patch", True, why=f"its name says {inferred.shown}, but "
                              f"{argv[1]} is {within.outside(beside)}: not read")
            argv[1] = shown_path(beside)
        return _Named(argv, argv[0], True, "its file name")
    if head in ("bezier", "patch", "teapot") and len(words) == 2 and words[1].isdigit():
        # bezier_10.3d without a .patch beside it: the teapot in the usual places
        patch, remark = _patch_for(head, scene, model, tree)
        if patch is None:
            return _Named(None, "patch", True, why=f"its name says {inferred.shown}, but "
                          f"{inferred.note}, nor a teapot.patch in the usual places of the "
                          f"scene's tree{remark}")
        argv = ["patch", shown_path(patch), words[1], out]
        return _Named(argv, "patch", True, "its file name",
                      f"PATCHFILE: {shown_path(patch)}, the course's teapot"
                      + (f" ({remark})" if remark else ""))
    usual = _USUAL.get(stem)
    if usual is None:
        from generator.cli import SHAPES

        shape = head if head in SHAPES else ""
        why = inferred.note
        if inferred.shown is not None:
            why = f"its name says {inferred.shown}, but {inferred.note}"
        if len(words) == 1:   # torus.3d, sol.3d: a bare name, no parameters
            why = _bare_hint(model.name, stem)
        return _Named(None, shape, False, why=why)
    remark = ""
    if usual[0] == "patch":
        patch, remark = _patch_for(stem, scene, model, tree)
        if patch is None:
            return _Named(None, "patch", False, why=(
                f"{model.name} is the course's Bezier {'comet' if 'comet' in stem else 'teapot'}"
                " (generator patch teapot.patch 10), but no teapot.patch is in the model's "
                f"folder, nor in the scene's, its models/ or patches/ (within its tree){remark}"))
        argv = ["patch", shown_path(patch), *usual[2:], out]
    else:
        argv = [*usual, out]
    shown = " ".join(usual)
    return _Named(argv, argv[0], False, USUAL_SOURCE,
                  f"{model.name} names no parameters: the course's usual {shown}"
                  + (f"; {remark}" if usual[0] == "patch" and remark else ""))


#: Parameters to suggest for a bare shape name the course has no usual ones for (an
#: example to adapt, never used to make a model).
_EXAMPLE = {"torus": "1 0.25 32 16", "cylinder": "1 2 16 1", "ring": "1.5 2.5 32",
            "stars": "500 100"}


def _bare_hint(file: str, stem: str) -> str:
    """Why a model named only ``stem`` (``torus.3d``, ``sol.3d``) cannot be made, and what
    to write: the shape's parameters in a comment or the file name, or, for a name that is
    no shape, which name it is and the comment that would make it."""
    from generator.cli import SHAPES

    if stem in SHAPES:
        names = " ".join(name for name, _, _ in SHAPES[stem][1])
        example = _EXAMPLE.get(stem, names)
        ext = os.path.splitext(file)[1]
        return (f"{file} names a {stem} without its parameters ({stem} {names}), and the "
                f"course has no usual ones: write them in a comment beside its <model>, e.g. "
                f"<!-- generator {stem} {example} {file} -->, or name the file "
                f"{stem}_{names.replace(' ', '_')}{ext} ({stem}_{example.replace(' ', '_')}{ext})")
    return (f"'{stem}' is not a shape of this generator ({', '.join(SHAPES)}): write the "
            f"command that makes it in a comment beside its <model>, e.g. "
            f"<!-- generator sphere 1 32 16 {file} -->")


def _problem(argv: list[str]) -> tuple[str, list[str] | None]:
    """Why the generator would refuse ``argv`` (shape, parameters, OUT): "" if it would
    not; with the command to run instead where raising a count to its minimum makes one."""
    from generator import check_count, check_length
    from generator.cli import SHAPES
    from generator.errors import UsageError

    shape, params = argv[0], argv[1:-1]
    spec = SHAPES[shape][1]
    if len(params) != len(spec):
        names = " ".join(name for name, _, _ in spec)
        return (f"{shape} takes {len(spec)} arguments, {names} (got {len(params)}: "
                f"{' '.join(params) or 'none'})"), None
    for i, ((name, kind, _), text) in enumerate(zip(spec, params, strict=True)):
        try:
            if kind == "len":
                check_length(name, text)
            elif kind != "path":
                check_count(name, text, int(kind))
        except UsageError as exc:
            instead = None
            if kind not in ("len", "path"):
                try:
                    low = float(text) < int(kind)
                except ValueError:
                    low = False
                if low:
                    instead = [*argv[:1 + i], str(kind), *argv[2 + i:]]
                    if _problem(instead)[0]:
                        instead = None
            return str(exc), instead
    return _pair_problem(shape, params)


#: Shapes whose two lengths must be ordered: (index of the smaller, of the larger, names).
_ORDERED = {"torus": (1, 0, "MINOR_RADIUS", "MAJOR_RADIUS"),
            "ring": (0, 1, "INNER_RADIUS", "OUTER_RADIUS")}


def _pair_problem(shape: str, params: list[str]) -> tuple[str, list[str] | None]:
    """Why two valid lengths of ``shape`` do not fit together (a torus's tube as large as
    its ring, a ring's inner edge outside its outer one): "" if they do."""
    if shape not in _ORDERED:
        return "", None
    small, big, small_name, big_name = _ORDERED[shape]
    if float(params[small]) < float(params[big]):
        return "", None
    return (f"{small_name} {params[small]} must be smaller than {big_name} "
            f"{params[big]}"), None


def _ring_with_width(params: list[str], out: str) -> tuple[list[str], str] | None:
    """Another group's ``ring OUTER_RADIUS SLICES WIDTH`` in this generator's form
    (``ring INNER OUTER SLICES``), None when it does not read as one either."""
    try:
        outer, width = float(params[0]), float(params[2])
    except ValueError:
        return None
    inner = outer - width
    if not (0 < width < outer and inner > 0):
        return None
    turned = ["ring", f"{inner:g}", params[0], params[1], out]
    if _problem(turned)[0]:
        return None
    return turned, (f"read as another group's ring OUTER_RADIUS SLICES WIDTH: ring "
                    f"{inner:g} {params[0]} {params[1]}")


def _read_form(argv: list[str]) -> tuple[list[str], str]:
    """``argv`` in this generator's form: other groups' and years' forms that it refuses
    as written are rewritten (with a remark), the rest left as they are."""
    if not _problem(argv)[0]:
        return argv, ""
    shape, params, out = argv[0], argv[1:-1], argv[-1]
    if shape == "sphere" and len(params) == 3:
        # 2021/22: sphere SLICES STACKS RADIUS
        turned = ["sphere", params[2], params[0], params[1], out]
        if not _problem(turned)[0]:
            return turned, (f"read as the 2021/22 sphere SLICES STACKS RADIUS: sphere "
                            f"{params[2]} {params[0]} {params[1]}")
    if shape in ("cylinder", "cone") and len(params) == 3:
        # another group's RADIUS HEIGHT SLICES: one stack
        longer = [shape, *params, "1", out]
        if not _problem(longer)[0]:
            return longer, f"{shape} RADIUS HEIGHT SLICES (another group's form): STACKS 1 added"
    if shape == "torus" and len(params) == 4 and not _problem(
            ["torus", params[1], params[0], *params[2:], out])[0]:
        # another group's (and glutSolidTorus's) torus INNER_RADIUS OUTER_RADIUS: the
        # tube's radius first, then the distance to its centre line
        return (["torus", params[1], params[0], *params[2:], out],
                f"read as another group's torus TUBE_RADIUS RADIUS (glutSolidTorus's order): "
                f"torus {params[1]} {params[0]} {' '.join(params[2:])}")
    if shape == "ring" and len(params) == 3:
        ring = _ring_with_width(params, out)
        if ring is not None:
            return ring
    if shape == "plane" and len(params) == 1:
        # 2021/22: plane SIZE, two triangles
        longer = ["plane", params[0], "1", out]
        if not _problem(longer)[0]:
            return longer, "read as the 2021/22 plane SIZE (two triangles): DIVISIONS 1 added"
    return argv, ""


#: Other groups' names of this generator's shapes, in a comment's command.
_ALIASES = {"bezier": "patch"}


def wanted_command(model: Path, comment: tuple[int, str] | None, scene: Path,
                   tree: Tree | None = None) -> tuple[Wanted | None, str]:
    """The command that makes ``model`` (resolved path), or None and why not."""
    from generator import MODEL_EXTENSIONS
    from generator.cli import SHAPES

    out = shown_path(model)
    named = _from_name(model, scene, tree)
    if comment is None:
        if named.argv is not None:
            return Wanted(named.argv, named.source, named.note), ""
        return None, (f"no '<!-- generator ... -->' comment beside its <model> and "
                      f"{named.why}")
    line, text = comment
    where = f"{scene.name}:{line}"
    try:
        args = shlex.split(text)
    except ValueError:
        args = []
    notes: list[str] = []
    if args and args[0].lower() in _ALIASES:
        # 2021/22: "generator bezier teapot.patch 10 bezier.3d"
        notes.append(f"'{args[0]}' read as this generator's {_ALIASES[args[0].lower()]}")
        args = [_ALIASES[args[0].lower()], *args[1:]]
    if args and args[0] not in SHAPES and named.shape:
        # "generator 2 3 box_2_3.3d": the course's comments sometimes drop the shape.
        args = [named.shape, *args]
        notes.append(f"the comment names no shape: {args[0]} from the file name")
    if not args or args[0] not in SHAPES:
        if named.argv is not None:
            return Wanted(named.argv, named.source, f"the comment at {where} is not a generator "
                          f"command ({text!r}); {named.note or 'made as its name says'}"), ""
        return None, f"the comment at {where} is not a generator command: {text!r}"
    written = "generator " + " ".join(text.split())
    # The model's own path replaces the comment's output name (often the same).
    last = args[-1] if len(args) > 1 else ""
    params = args[1:-1] if os.path.splitext(last)[1].lower() in MODEL_EXTENSIONS else args[1:]
    if len(params) < len(args) - 1 and os.path.basename(last) != model.name:
        notes.append(f"the comment's output name {last} is not the model's: made as "
                     f"{model.name}, the name the scene reads")
    argv, form = _read_form([args[0], *params, out])
    if form:
        notes.append(form)
    kinds = [k for _, k, _ in SHAPES[argv[0]][1]]
    missing_file = ""
    for i, value in enumerate(argv[1:-1]):
        if i < len(kinds) and kinds[i] == "path":
            # A file argument is relative to the scene's folder, like the model.
            path, remark = _find(value, scene, model, tree)
            if path is None:
                missing_file = f"the comment at {where} ('{written}') names {remark}"
            else:
                argv[1 + i] = shown_path(path)
                if remark:
                    notes.append(remark)
    disagree = named.argv is not None and (
        named.shape != argv[0] or (named.specific and not same_command(argv, named.argv)))
    if disagree:
        assert named.argv is not None
        said = " ".join(named.argv[:-1])
        notes = [f"the comment at {where} says '{written}', but the file name "
                 f"says {said}: made as the name says"]
        if named.note:
            notes.append(named.note)
        return Wanted(named.argv, named.source, "; ".join(notes)), ""
    if named.argv is None and named.shape and named.shape != argv[0]:
        return None, (f"the comment at {where} says '{written}', but the file name says a "
                      f"{named.shape} ({named.why}): made nothing, fix the comment or the name")
    if missing_file:
        return None, missing_file
    problem, instead = _problem(argv)
    if problem:
        run = f"; run instead: generator {shlex.join(instead)}" if instead else ""
        return None, (f"the comment at {where} ('{written}') is refused by this generator: "
                      f"{problem}{run}")
    return Wanted(argv, f"the comment at {where}", "; ".join(notes)), ""

