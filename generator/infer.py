"""Which generator command makes a model file of a given name, and the reader's error for
a file that is not this project's format.

``infer_command`` turns a course-style file name (``sphere_1_10_10.3d``) into the
``generator`` command line that makes it; the reader's error for a foreign ``.3d`` file
(``not_ply_message``) and ``vkengine models`` both use it.
"""

from __future__ import annotations

import math
import os
import re
import shlex
from dataclasses import dataclass


@dataclass(frozen=True)
class Inference:
    """What a model file's name says about the command that makes it.

    ``argv``: the complete ``generator`` arguments (without the program name), paths
    as given, or None when the name does not say (or, for a patch, no single .patch
    file is beside the model). ``shown``: the command to print, with a placeholder
    such as PATCHFILE where ``argv`` is None but the shape is known; ``note``: why
    the command is incomplete or absent ("" when ``argv`` is complete).
    """

    argv: list[str] | None
    shown: str | None
    note: str = ""


#: Names students give the patch command's output.
_PATCH_NAMES = ("bezier", "patch", "teapot")
_NUMBER = re.compile(r"^\d+(\.\d*)?$|^\.\d+$")


def infer_command(path: str | os.PathLike[str]) -> Inference:
    """The generator command that makes ``path``, from the course's naming habit.

    ``sphere_1_10_10.3d`` -> ``sphere 1 10 10 sphere_1_10_10.3d``; the parameters
    follow the shape in the generator's argument order, separated by ``_`` (or ``-``).
    ``bezier_10.3d`` (also ``patch_10``, ``teapot_10``) -> ``patch PATCHFILE 10 ...``,
    PATCHFILE being the one .patch file in the model's folder (teapot.patch preferred
    for a ``teapot_`` name); with none or several, ``argv`` is None and ``note`` says so.
    """
    from . import MODEL_EXTENSIONS
    from .cli import SHAPES  # the CLI's own table: the same arguments, in the same order

    out = os.fspath(path)
    stem, ext = os.path.splitext(os.path.basename(out))
    if ext.lower() not in MODEL_EXTENSIONS:
        return Inference(None, None, f"the generator does not write {ext or 'extensionless'} "
                         "files")
    words = re.split(r"[_-]", stem)
    shape = words[0].lower()
    values = words[1:]
    if shape in _PATCH_NAMES:
        return _infer_patch(out, shape, values)
    spec = SHAPES.get(shape)
    if spec is None or shape == "patch":
        return Inference(None, None, f"the name {stem!r} does not start with a shape "
                         f"({', '.join(SHAPES)})")
    params = spec[1]
    if len(values) != len(params) or not all(_fits(v, kind) for v, (_, kind, _) in
                                             zip(values, params, strict=False)):
        wanted = "_".join([shape, *(p[0] for p in params)])
        return Inference(None, None, f"the name {stem!r} is not {wanted}{ext}")
    argv = [shape, *values, out]
    return Inference(argv, "generator " + shlex.join(argv))


def _fits(text: str, kind: str | int) -> bool:
    """Whether ``text`` is a valid value of a generator argument of ``kind``."""
    if not _NUMBER.match(text):
        return False
    if kind == "len":
        value = float(text)
        return math.isfinite(value) and value > 0
    return isinstance(kind, int) and text.isdigit() and int(text) >= kind


def _infer_patch(out: str, shape: str, values: list[str]) -> Inference:
    if len(values) != 1 or not _fits(values[0], 1):
        return Inference(None, None, f"a patch model's name is {shape}_TESSELLATION"
                         f"{os.path.splitext(out)[1]}")
    folder = os.path.dirname(out)
    try:
        found = sorted(f for f in os.listdir(folder or ".") if f.lower().endswith(".patch"))
    except OSError:
        found = []
    if shape == "teapot" and "teapot.patch" in found:
        found = ["teapot.patch"]
    if len(found) == 1:
        argv = ["patch", os.path.join(folder, found[0]), values[0], out]
        return Inference(argv, "generator " + shlex.join(argv))
    shown = "generator " + shlex.join(["patch", "PATCHFILE", values[0], out])
    where = folder or "the current folder"
    note = (f"PATCHFILE is the .patch file it was made from: none is in {where}" if not found
            else f"PATCHFILE is one of {', '.join(found)} in {where}")
    return Inference(None, shown, note)


def not_ply_message(name: str, head: bytes) -> str:
    """The one-line error for a model file that is not PLY (``head``: its first bytes).

    Says what the file looks like when it is one of the text formats other groups of
    the course wrote (a count, then coordinates), and the command that makes it.
    """
    first = head.split(b"\n", 1)[0].strip()
    looks = ""
    if re.fullmatch(rb"\d+", first):
        looks = ", it looks like another course format (a vertex count, then coordinates)"
    elif first.startswith((b"v ", b"#")):
        looks = ", it looks like OBJ text: name it .obj"
    msg = (f"{name}: not this project's model format (a .3d file is PLY 1.0; bad magic, "
           f"expected 'ply'{looks})")
    return msg + command_hint(name)


def command_hint(name: str) -> str:
    """"; make it with: generator ..." for an error about the model file ``name``: the
    command its name encodes, or a pointer to the generator's help."""
    guess = infer_command(name)
    if guess.argv is not None:
        return f"; make it with: {guess.shown}"
    if guess.shown is not None:
        return f"; make it with: {guess.shown} ({guess.note})"
    return "; make it with the generator (see 'generator --help')"


__all__ = ["Inference", "command_hint", "infer_command", "not_ply_message"]
