"""The course's model generator: primitives and Bezier patches as indexed meshes, and the
.3d (PLY) model reader/writer the renderer uses.

Quick use::

    from generator import sphere, write_model, read_model
    write_model("sphere.3d", sphere(1.0, 32, 16))
    mesh = read_model("sphere.3d")   # Mesh: positions, normals, uvs, indices
"""

from __future__ import annotations

import importlib
import os
import re
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ._atomic import atomic_writer, confined, open_folder
    from ._grid import check_count, check_length, vertex_allowance
    from .errors import ModelError, UsageError
    from .formats import read_foreign
    from .infer import Inference, infer_command
    from .mesh import Mesh, vertex_normals
    from .obj import write_obj
    from .ply import read_ply, write_ply
    from .primitives import box, cone, cylinder, plane, ring, sphere, stars, torus

#: Model file extensions the generator writes.
MODEL_EXTENSIONS = (".3d", ".ply", ".obj")

#: Extensions read_model hands to trimesh (PLY goes through the project's reader first).
FOREIGN_EXTENSIONS = (".obj", ".stl", ".off", ".glb", ".gltf")

#: Model file extensions read_model reads (any other file is read by its content: PLY or
#: one of the other groups' own formats).
READ_EXTENSIONS = (".3d", ".ply", *FOREIGN_EXTENSIONS)

# Imported at once: generator.patch is also the name of this submodule.
from .patch import bezier_patches, patch, read_patch_file  # noqa: E402

# The package's names are imported on first use (PEP 562), so that a module needing one
# small part (generator.inputs, for the scene loader) does not load numpy's readers and
# writers with it.
_LAZY = {
    "atomic_writer": "_atomic", "confined": "_atomic", "open_folder": "_atomic",
    "check_count": "_grid", "check_length": "_grid",
    "vertex_allowance": "_grid",
    "ModelError": "errors", "UsageError": "errors",
    "Inference": "infer", "infer_command": "infer", "read_foreign": "formats",
    "Mesh": "mesh", "vertex_normals": "mesh", "write_obj": "obj",
    "read_ply": "ply", "write_ply": "ply",
    **{name: "primitives" for name in ("box", "cone", "cylinder", "plane", "ring", "sphere",
                                       "stars", "torus")},
}  # fmt: skip


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def read_model(path: str | os.PathLike[str]) -> Mesh:
    """Read a model file into a validated Mesh: by its extension, then by its content.

    .obj, .stl, .off, .glb, .gltf: through trimesh. Any other file that starts with
    ``ply``: PLY 1.0 through the project's fast reader (other tools' PLY layouts through
    trimesh). Any other file (a .3d most often): the other groups' own formats of the
    course, told apart by their content (foreign.py: text, XML, binary, OBJ text).
    Normals the file lacks are computed; texture coordinates it lacks are zero and
    ``mesh.has_uvs`` is False. Every failure is one-line
    ``ModelError("path: what is wrong")``.
    """
    return identify_model(path)[0]


#: Lines of a PLY header: a file holding them is PLY, whatever its first line says.
_PLY_HEADER = re.compile(rb"(?m)^(end_header|element vertex|format (ascii|binary))")


def identify_model(path: str | os.PathLike[str]) -> tuple[Mesh, str]:
    """``read_model``'s Mesh and the format it read, in words (``generator info``)."""
    from .errors import reading
    from .formats import read_foreign
    from .inputs import open_input, read_input
    from .ply import read_ply

    name = os.fspath(path)
    ext = os.path.splitext(name)[1].lower()
    if ext in FOREIGN_EXTENSIONS:
        return read_foreign(name, ext), f"{ext.lstrip('.').upper()} (through trimesh)"
    with reading(name):
        # PLY is bounded by its header's counts (read_ply), the others by LIMITS["model"].
        with open_input(name) as f:
            head = f.read(4096)
        if head.startswith(b"ply") or _PLY_HEADER.search(head):
            return read_ply(name), "PLY 1.0"  # (a damaged header: read_ply says what is wrong)
        data = read_input(name, "model")
    from .foreign import read_course

    return read_course(name, data)


def write_model(
    path: str | os.PathLike[str], mesh: Mesh, comment: str = "", ascii: bool = False
) -> None:
    """Write ``mesh`` in the format named by the extension: .3d/.ply (PLY) or .obj.

    ``ascii`` applies to PLY only (OBJ is always text). Raises UsageError for
    any other extension. Atomic: on failure the old file (if any) is untouched.
    """
    from .errors import UsageError
    from .obj import write_obj
    from .ply import write_ply

    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext in (".3d", ".ply"):
        write_ply(path, mesh, comment=comment, ascii=ascii)
    elif ext == ".obj":
        write_obj(path, mesh, comment=comment)
    else:
        raise UsageError(f"OUT must end in .3d, .ply or .obj (got {os.fspath(path)!r})")


__all__ = [
    "FOREIGN_EXTENSIONS",
    "MODEL_EXTENSIONS",
    "READ_EXTENSIONS",
    "Inference",
    "Mesh",
    "ModelError",
    "UsageError",
    "atomic_writer",
    "bezier_patches",
    "box",
    "check_count",
    "check_length",
    "cone",
    "confined",
    "cylinder",
    "identify_model",
    "infer_command",
    "open_folder",
    "patch",
    "plane",
    "read_foreign",
    "read_model",
    "read_patch_file",
    "read_ply",
    "ring",
    "sphere",
    "stars",
    "torus",
    "vertex_allowance",
    "vertex_normals",
    "write_model",
    "write_obj",
    "write_ply",
]
