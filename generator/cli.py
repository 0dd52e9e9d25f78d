"""Command line: ``generator <shape> ARGS... OUT`` (course syntax), ``generator info FILE``.

Exit status: 0 on success, 2 for usage errors (nothing is written), 1 when a
file cannot be read or written. Errors are one line on stderr,
``generator: error: ...``, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

import numpy as np

from . import MODEL_EXTENSIONS, primitives
from ._grid import check_count, check_length
from .errors import ModelError, UsageError, flush_stdout, printable, quote
from .inputs import open_input
from .mesh import Mesh

PROG = "generator"


class _Parser(argparse.ArgumentParser):
    """ArgumentParser that raises UsageError instead of printing usage and exiting,
    so main() reports every usage problem the same way (one line, exit 2)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


# --- argument conversion: errors name the argument as the help spells it ---------------
# Lengths and counts go through the primitives' own checks (generator._grid), so the
# command line and the library accept and refuse the same values with the same words.


def _out(text: str) -> str:
    ext = os.path.splitext(text)[1].lower()
    if ext not in MODEL_EXTENSIONS:
        raise UsageError(f"OUT must end in .3d, .ply or .obj (got {quote(text, 4096)})")
    if os.path.isdir(text):
        raise UsageError(f"OUT {quote(text, 4096)} is a directory")
    return text


# --- the subcommands -----------------------------------------------------------------------

# name -> (description, [(ARG, kind, help)], builder); kind is "len", a minimum
# count (int) or "path".
_Spec = tuple[str, list[tuple[str, str | int, str]], Callable[..., Mesh]]

SHAPES: dict[str, _Spec] = {
    "plane": (
        "A square on the XZ plane, centred at the origin, facing +Y.",
        [
            ("LENGTH", "len", "side length (a positive real number)"),
            ("DIVISIONS", 1, "squares per side (integer >= 1)"),
        ],
        primitives.plane,
    ),
    "box": (
        "An axis-aligned cube centred at the origin; each face is a DIVISIONS x DIVISIONS grid.",
        [
            ("LENGTH", "len", "edge length (a positive real number)"),
            ("DIVISIONS", 1, "grid squares per face side (integer >= 1)"),
        ],
        primitives.box,
    ),
    "sphere": (
        "A sphere centred at the origin, Y the polar axis, triangle fans at the poles.",
        [
            ("RADIUS", "len", "radius (a positive real number)"),
            ("SLICES", 3, "divisions around the Y axis (integer >= 3)"),
            ("STACKS", 2, "divisions from the bottom pole to the top pole (integer >= 2)"),
        ],
        primitives.sphere,
    ),
    "cone": (
        "A cone with its base on y = 0 and its apex at y = HEIGHT.",
        [
            ("RADIUS", "len", "base radius (a positive real number)"),
            ("HEIGHT", "len", "height along +Y (a positive real number)"),
            ("SLICES", 3, "divisions around the Y axis (integer >= 3)"),
            ("STACKS", 1, "divisions of the side from base to apex (integer >= 1)"),
        ],
        primitives.cone,
    ),
    "patch": (
        "Bicubic Bezier patches read from a course .patch file (e.g. the Utah teapot); "
        "each patch becomes a (T+1) x (T+1) grid of vertices.",
        [
            (
                "PATCHFILE",
                "path",
                "the .patch file (patch count, 16 indices per patch, "
                "point count, one 'x, y, z' per point)",
            ),
            ("TESSELLATION", 1, "divisions per patch side, T (integer >= 1)"),
        ],
        lambda path, t: _patch(path, t),
    ),
    "cylinder": (
        "A cylinder with its bottom cap on y = 0 and its top cap on y = HEIGHT.",
        [
            ("RADIUS", "len", "radius (a positive real number)"),
            ("HEIGHT", "len", "height along +Y (a positive real number)"),
            ("SLICES", 3, "divisions around the Y axis (integer >= 3)"),
            ("STACKS", 1, "divisions of the side from bottom to top (integer >= 1)"),
        ],
        primitives.cylinder,
    ),
    "torus": (
        "A torus around the Y axis, centred at the origin.",
        [
            ("MAJOR_RADIUS", "len", "distance from the centre to the tube's centre line"),
            ("MINOR_RADIUS", "len", "radius of the tube (smaller than MAJOR_RADIUS)"),
            ("SLICES", 3, "divisions around the Y axis (integer >= 3)"),
            ("STACKS", 3, "divisions around the tube (integer >= 3)"),
        ],
        primitives.torus,
    ),
    "ring": (
        "A flat annulus in the XZ plane, visible from both sides (for planetary rings); "
        "texture s runs from the inner edge (0) to the outer edge (1), t around.",
        [
            ("INNER_RADIUS", "len", "inner radius (a positive real number)"),
            ("OUTER_RADIUS", "len", "outer radius (greater than INNER_RADIUS)"),
            ("SLICES", 3, "divisions around the Y axis (integer >= 3)"),
        ],
        primitives.ring,
    ),
    "stars": (
        "A star field for a sky: COUNT small triangles on a sphere of RADIUS, facing its "
        "centre (a fixed seed, so always the same sky); texture s is the star's brightness "
        "and t its colour temperature, to be drawn with an emissive material and a ramp "
        "texture.",
        [
            ("COUNT", 1, "number of stars (integer >= 1)"),
            ("RADIUS", "len", "radius of the sky sphere (a positive real number)"),
        ],
        primitives.stars,
    ),
}


def _patch(path: str, tessellation: int) -> Mesh:
    from .patch import patch  # only the patch command needs it

    notes: list[str] = []
    mesh = patch(path, tessellation, notes)
    for note in notes:   # what was read as the students' own readers read it
        print(f"{PROG}: warning: {note}", file=sys.stderr)
    return mesh


_EPILOG = """\
OUT ending in .3d or .ply writes the model format (PLY 1.0, binary little
endian unless --ascii); .obj writes Wavefront OBJ. Files are replaced
atomically. 'generator info FILE' describes a model. Exit status: 0 ok,
2 usage error (nothing written), 1 file error."""


def _build_parser() -> _Parser:
    parser = _Parser(
        prog=PROG,
        description="Generate the course's models (.3d PLY or .obj) and inspect them.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (description, args, _) in SHAPES.items():
        p = sub.add_parser(
            name,
            help=description.split(";")[0],
            description=description,
            epilog=_EPILOG,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        for arg, _kind, text in args:
            p.add_argument(arg, help=text)
        p.add_argument("OUT", help="output file: .3d or .ply (model format) or .obj")
        p.add_argument("--ascii", action="store_true", help="write PLY as text instead of binary")
    info = sub.add_parser(
        "info",
        help="print vertex/triangle counts, bounds and attribute ranges of a model",
        description="Print the format read, vertex and triangle counts, bounds and attribute "
        "ranges of a model file (.3d/.ply, other groups' .3d formats, or .obj, .stl, .off, "
        ".glb/.gltf through trimesh).",
    )
    info.add_argument("FILE", help="a model file: .3d, .ply, .obj, .stl, .off, .glb or .gltf")
    return parser


def _info(path: str) -> str:
    from . import identify_model

    mesh, read_as = identify_model(path)
    comments = []
    try:
        with open_input(path, "model") as f:
            head = f.read(4096)
        lines = head.split(b"end_header")[0].decode("ascii", "replace").splitlines()
        for line in lines if head.startswith(b"ply") else []:
            if line.startswith(("format ", "comment ")):
                comments.append(line.strip())
    except OSError:  # read_model just succeeded; a race here only loses the comments
        pass

    def rng(a: np.ndarray) -> str:
        if a.size == 0:
            return "(none)"
        lo, hi = a.min(axis=0), a.max(axis=0)
        return (
            "min ("
            + ", ".join(f"{x:.6g}" for x in lo)
            + ")  max ("
            + ", ".join(f"{x:.6g}" for x in hi)
            + ")"
        )

    lengths = np.linalg.norm(mesh.normals, axis=1)
    # The file's name and its header's comments are the file author's: escaped, one line each.
    out = [printable(f"{path}:"), f"  read as:   {read_as}"]
    out += [printable(f"  {c}") for c in comments]
    out += [
        f"  vertices:  {mesh.vertex_count}",
        f"  triangles: {mesh.triangle_count}",
        f"  bounds:    {rng(mesh.positions)}",
        f"  normals:   {rng(mesh.normals)}",
        "  |normal|:  "
        + (f"{lengths.min():.6g} .. {lengths.max():.6g}" if lengths.size else "(none)"),
        f"  s, t:      {rng(mesh.uvs) if mesh.has_uvs else '(none in the file: zero)'}",
    ]
    if mesh.triangle_count:
        used = np.unique(mesh.indices).size
        out.append(f"  used vertices: {used} of {mesh.vertex_count}")
    return "\n".join(out)


def _check_count(argv: list[str]) -> None:
    """A ``UsageError`` naming the extra values when a shape's command has more than its
    numbers and OUT (``sphere 1 32 16 8 s.3d``: argparse would call OUT the extra one)."""
    if not argv or argv[0] not in SHAPES or any(a in ("-h", "--help") for a in argv):
        return
    names = [arg for arg, _kind, _text in SHAPES[argv[0]][1]]
    given = [a for a in argv[1:] if not a.startswith("--")]
    extra = given[len(names):-1]
    if len(given) <= len(names) + 1 or not extra:
        return
    if not given[-1].lower().endswith(MODEL_EXTENSIONS) and any(
            a.lower().endswith(MODEL_EXTENSIONS) for a in extra):
        return   # values after OUT (``plane 2 3 p.3d extra``): argparse names them
    after = f"{names[-1]} {quote(given[len(names) - 1], 20)}" if names else argv[0]
    shown = " ".join(quote(a, 20, quoted=False) for a in extra[:5])
    raise UsageError(
        f"{argv[0]} takes {' '.join(names)} OUT: {len(extra)} value"
        f"{'s' if len(extra) > 1 else ''} too many after {after}: {shown}"
        f"{' ...' if len(extra) > 5 else ''} (OUT {quote(given[-1], 40)} is the last; "
        f"see '{PROG} {argv[0]} --help')"
    )


def _run(argv: list[str]) -> int:
    parser = _build_parser()
    if not argv:
        raise UsageError(
            f"a command is required: {', '.join([*SHAPES, 'info'])} (see '{PROG} --help')"
        )
    _check_count(argv)
    ns = parser.parse_args(argv)
    if ns.command == "info":
        sys.stdout.write(_info(ns.FILE) + "\n")
        return 0
    _description, args, build = SHAPES[ns.command]
    values: list[object] = []
    for arg, kind, _ in args:
        text = getattr(ns, arg)
        if kind == "len":
            values.append(check_length(arg, text))
        elif kind == "path":
            values.append(text)
        else:
            values.append(check_count(arg, text, int(kind)))
    out = _out(ns.OUT)
    mesh = build(*values)

    from . import write_model

    write_model(out, mesh, comment=f"{PROG} {shlex.join(argv)}", ascii=ns.ascii)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default sys.argv[1:]); return the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        return _main(args)
    finally:
        flush_stdout()


def _main(args: list[str]) -> int:
    try:
        return _run(args)
    except BrokenPipeError as exc:
        if exc.filename is None:  # stdout's reader went away (a model file names itself)
            return 0
        return _file_error(exc)
    except UsageError as exc:
        print(printable(f"{PROG}: error: {exc}"), file=sys.stderr)
        return 2
    except ModelError as exc:
        print(printable(f"{PROG}: error: {exc}"), file=sys.stderr)
        return 1
    except OSError as exc:
        return _file_error(exc)
    except MemoryError:
        print(f"{PROG}: error: out of memory; use fewer divisions", file=sys.stderr)
        return 1
    except SystemExit as exc:  # --help / --version from argparse
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    except KeyboardInterrupt:
        print(f"{PROG}: error: interrupted", file=sys.stderr)
        return 130


def _file_error(exc: OSError) -> int:
    """Report a failed write in one line naming the file (the writer names the user's
    path, never its temporary file); exit status 1."""
    # Paths are quoted whole up to PATH_MAX (4096); only a longer one, which the
    # system refused anyway, is cut.
    where = f" {quote(os.fsdecode(exc.filename), 4096)}" if exc.filename else ""
    print(printable(f"{PROG}: error: cannot write{where}: {exc.strerror or exc}"),
          file=sys.stderr)
    return 1
