"""The course's model generator: primitives and Bezier patches as indexed meshes, and the
.3d (PLY) model reader/writer the renderer uses.

Quick use::

    from generator import sphere, write_model, read_model
    write_model("sphere.3d", sphere(1.0, 32, 16))
    mesh = read_model("sphere.3d")   # Mesh: positions, normals, uvs, indices
"""

from __future__ import annotations

import os

from ._atomic import atomic_writer
from .errors import ModelError, UsageError
from .mesh import Mesh
from .obj import write_obj
from .patch import bezier_patches, patch, read_patch_file
from .ply import read_ply, write_ply
from .primitives import box, cone, cylinder, plane, ring, sphere, stars, torus

#: Model file extensions and what writes them.
MODEL_EXTENSIONS = (".3d", ".ply", ".obj")

#: read_model reads .3d and .ply (both are PLY 1.0, by content not by name).
read_model = read_ply


def write_model(
    path: str | os.PathLike[str], mesh: Mesh, comment: str = "", ascii: bool = False
) -> None:
    """Write ``mesh`` in the format named by the extension: .3d/.ply (PLY) or .obj.

    ``ascii`` applies to PLY only (OBJ is always text). Raises UsageError for
    any other extension. Atomic: on failure the old file (if any) is untouched.
    """
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext in (".3d", ".ply"):
        write_ply(path, mesh, comment=comment, ascii=ascii)
    elif ext == ".obj":
        write_obj(path, mesh, comment=comment)
    else:
        raise UsageError(f"OUT must end in .3d, .ply or .obj (got {os.fspath(path)!r})")


__all__ = [
    "MODEL_EXTENSIONS",
    "Mesh",
    "ModelError",
    "UsageError",
    "atomic_writer",
    "bezier_patches",
    "box",
    "cone",
    "cylinder",
    "patch",
    "plane",
    "read_model",
    "read_patch_file",
    "read_ply",
    "ring",
    "sphere",
    "stars",
    "torus",
    "write_model",
    "write_obj",
    "write_ply",
]
