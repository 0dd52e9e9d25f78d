"""Model files in other tools' formats (through trimesh).

``read_foreign`` reads .obj, .stl, .off, .glb/.gltf and ascii PLY layouts the project's
own reader does not take (polygons, extra elements or face properties) into a ``Mesh``:
every mesh of a scene file with its node transform applied, concatenated; missing
normals computed (smooth, area-weighted), missing texture coordinates zero with
``Mesh.has_uvs`` False. Every failure is ``ModelError("path: what is wrong")``.

Which generator command makes a file of a given name is infer.py's.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import FOREIGN_EXTENSIONS  # noqa: F401 (read_model's list, named here as before)
from .errors import ModelError, reading
from .inputs import InputError, read_input, resolve
from .mesh import Mesh, vertex_normals

_KIND = {".obj": "OBJ", ".stl": "STL", ".off": "OFF", ".glb": "glTF", ".gltf": "glTF",
         ".ply": "PLY", ".3d": "PLY"}  # fmt: skip


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence trimesh's logging and numpy's warnings while a foreign file is read.

    trimesh reports what it skips (materials, unknown keys) through ``logging`` and
    its numpy code can warn on bad data; the user gets our one-line error instead.
    """
    log = logging.getLogger("trimesh")
    was = log.disabled
    log.disabled = True
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            yield
    finally:
        log.disabled = was


def _reason(exc: BaseException) -> str:
    """One short line describing ``exc`` (trimesh's messages can be long or multi-line)."""
    text = " ".join(str(exc).split())
    text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def read_foreign(path: str | os.PathLike[str], ext: str | None = None) -> Mesh:
    """Read an OBJ, STL, OFF, glTF/GLB or general PLY file into one validated Mesh.

    ``ext`` (".obj", ...) selects the parser; default: the file's extension. Scenes
    with several meshes are concatenated, each transformed by its node's matrix (a
    mirroring matrix also flips the winding, so front faces stay front faces).
    Points, lines and empty meshes contribute nothing; a file with no triangle at all
    is an error. Raises ModelError("path: ...") on any failure, one line.

    The file is read here (a regular file within ``inputs.LIMITS["model"]``) and handed
    to trimesh as bytes, text formats as UTF-8 (a file that is not UTF-8 is read as
    Latin-1); the files it refers to (an OBJ's material library, a glTF's buffers) are
    read through ``_Folder``, with the same checks, from the model's folder only.
    """
    name = os.fspath(path)
    ext = (ext or os.path.splitext(name)[1]).lower()
    kind = _KIND.get(ext, ext.lstrip(".").upper())
    with reading(name):
        data = read_input(name, "model")
    try:
        import trimesh
    except ImportError:
        raise ModelError(
            f"{name}: reading {kind} files needs the 'trimesh' package (pip install trimesh)"
        ) from None
    stl_binary = _stl_binary(data) if ext == ".stl" else None
    if ext in _TEXT_FORMATS and not (stl_binary and stl_binary[0]):
        data = _utf8(data)
    folder = _folder_resolver(name, ext, data)
    with _quiet():
        try:
            scene = trimesh.load_scene(io.BytesIO(data), file_type=ext.lstrip("."),
                                       resolver=folder, process=False)
            parts = list(_parts(name, scene))
        except ModelError:
            raise
        except Exception as exc:  # trimesh raises every kind; none may reach the user
            if folder.problems:
                raise ModelError(folder.message(folder.problems[0])) from None
            raise ModelError(f"{name}: cannot read as {kind}: "
                             f"{_what_is_wrong(ext, data, stl_binary, exc)}") from None
    serious = [p for p in folder.problems if not p[2]]
    if serious:
        raise ModelError(folder.message(serious[0]))
    if not parts and stl_binary is not None and not stl_binary[0]:
        raise ModelError(f"{name}: cannot read as STL: {_not_stl(data, stl_binary)}")
    return _concatenate(name, kind, parts)


#: Formats trimesh reads as text (STL and PLY only when they are not binary).
_TEXT_FORMATS = (".obj", ".off", ".stl", ".ply")


def _utf8(data: bytes) -> bytes:
    """``data`` as UTF-8: as it is when it is UTF-8 (or ASCII), else read as Latin-1, the
    usual encoding of older tools' comments and names (every byte is a Latin-1 character).
    trimesh would otherwise guess the encoding with an optional module."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1").encode("utf-8")
    return data


def _stl_binary(data: bytes) -> tuple[bool, str]:
    """(whether ``data`` is binary STL: its size is what its triangle count makes, and a
    description of that for a message)."""
    if len(data) < 84:
        return False, f"{len(data):,} bytes, shorter than binary STL's 84-byte header"
    count = int.from_bytes(data[80:84], "little")
    want = 84 + 50 * count
    return len(data) == want, (f"{len(data):,} bytes, where the {count:,} triangles its "
                               f"header counts take {want:,}")


def _not_stl(data: bytes, binary: tuple[bool, str], reason: str = "") -> str:
    if data.lstrip()[:5].lower() != b"solid":
        text = "it does not start with 'solid'"
    else:
        text = reason or "no facet in it could be read"
    return f"neither binary STL ({binary[1]}) nor ASCII STL ({text})"


def _what_is_wrong(ext: str, data: bytes, stl_binary: tuple[bool, str] | None,
                   exc: BaseException) -> str:
    """What is wrong with a file trimesh failed on, in this project's words where the
    format says (trimesh's own message, cut short, otherwise)."""
    if ext == ".gltf":
        problem = _gltf_problem(data)
        if problem:
            return problem
    # trimesh falls back to optional modules on input it cannot parse otherwise.
    reason = "malformed file" if isinstance(exc, ImportError) else _reason(exc)
    if stl_binary is not None and not stl_binary[0]:
        return _not_stl(data, stl_binary, reason)
    return reason


def _gltf_problem(data: bytes) -> str:
    """Why ``data`` is not a .gltf file's JSON, "" when it is a JSON object."""
    if not data.strip():
        return "the file is empty" if not data else "the file holds only blanks"
    try:
        tree = json.loads(data)
    except UnicodeDecodeError:
        return "not JSON text (a .gltf file is JSON; binary glTF is .glb)"
    except ValueError as exc:
        return f"not JSON text (a .gltf file is JSON; {exc})"
    if not isinstance(tree, dict):
        return "its JSON is not an object, as a glTF file's is"
    return ""


_Problem = tuple[str, str, bool]
"""A referred file that could not be read: (the name as written, why, whether missing)."""


def _folder_resolver(name: str, ext: str, data: bytes) -> Any:
    """A trimesh resolver for the files the model ``name`` refers to: only files in the
    model's folder (or below), each checked as ``inputs.read_input`` checks; what it
    could not read is kept in ``problems``, since trimesh swallows some of its errors
    (a material library it cannot read is skipped)."""
    from trimesh.resolvers import FilePathResolver

    class _Folder(FilePathResolver):
        def __init__(self, source: str, root: Path | None = None,
                     problems: list[_Problem] | None = None) -> None:
            super().__init__(source)
            self.root = root
            self.problems: list[_Problem] = [] if problems is None else problems

        def namespaced(self, namespace: str) -> _Folder:
            return _Folder(os.path.join(self.parent, namespace), self.root, self.problems)

        def message(self, problem: _Problem) -> str:
            written, why, _ = problem
            low = written.lower()
            role = ("material" if low.endswith(".mtl") else
                    "image" if low.endswith(_IMAGE_EXTENSIONS) else
                    "buffer" if ext in (".gltf", ".glb") else "referenced")
            return f"{name}: cannot read its {role} file {written}: {why}"

        def get(self, key: str) -> bytes:
            written = key.strip()
            if written == "model.gltf" and ext == ".gltf":
                # trimesh asks for this name when the file itself is not glTF JSON.
                raise ModelError(f"{name}: cannot read as glTF: "
                                 f"{_gltf_problem(data) or 'malformed file'}")
            try:
                if self.root is None:
                    self.root = resolve(self.parent)
                target = resolve(Path(self.parent) / written)
                if not target.is_relative_to(self.root):
                    raise InputError(0, "it is outside the model's folder", str(target))
                return read_input(target, "model")
            except FileNotFoundError:
                self.problems.append((written, "no such file", True))
                raise
            except OSError as exc:
                self.problems.append((written, exc.strerror or str(exc), False))
                raise
            except ValueError:  # a NUL byte in the name
                self.problems.append((written, "the name contains a NUL byte", False))
                raise OSError(written) from None

    return _Folder(os.path.abspath(name))


_IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tga", ".tif", ".tiff", ".gif",
                     ".webp", ".ktx", ".ktx2")


_Part = tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray]


def _parts(name: str, scene: Any) -> Iterator[_Part]:
    """(positions, normals or None, uvs or None, faces) of each triangle mesh in the
    scene, in world space: float64 (n, 3), (n, 3), (n, 2) and int64 (m, 3); positions
    and faces of another shape (an OBJ's vertices of two coordinates) are a ModelError."""
    import trimesh

    # ``scene``: a trimesh.Scene (trimesh is untyped: Any).
    for node in scene.graph.nodes_geometry:
        matrix, geom_name = scene.graph[node]
        geom = scene.geometry.get(geom_name)
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        pos = np.asarray(geom.vertices, dtype=np.float64)
        faces = np.asarray(geom.faces, dtype=np.int64)
        check_shape(name, "positions", pos)
        check_shape(name, "faces", faces)
        # Normals the file itself gave are in trimesh's cache; anything else it would
        # compute itself (angle-weighted): we compute ours (area-weighted) instead.
        nrm = None
        if "vertex_normals" in geom._cache:
            cached = np.asarray(geom.vertex_normals, dtype=np.float64)
            if cached.shape == pos.shape:
                nrm = cached
        uv = getattr(geom.visual, "uv", None)
        uv = np.asarray(uv, dtype=np.float64) if uv is not None else None
        if uv is not None and uv.shape != (len(pos), 2):
            uv = None
        if nrm is None and uv is None:
            # Nothing but positions (STL stores each triangle's corners apart): merging
            # equal positions loses nothing and makes the computed normals smooth.
            pos, inverse = np.unique(pos, axis=0, return_inverse=True)
            faces = inverse.reshape(-1)[faces]
        m = np.asarray(matrix, dtype=np.float64)
        if not np.allclose(m, np.eye(4)):
            lin = m[:3, :3]
            if not np.isfinite(m).all() or abs(np.linalg.det(lin)) < 1e-300:
                continue  # a node scaled to nothing (a common way to hide one) draws nothing
            pos = pos @ lin.T + m[:3, 3]
            if nrm is not None:
                nrm = nrm @ np.linalg.inv(lin).T
                length = np.linalg.norm(nrm, axis=1, keepdims=True)
                nrm = np.where(length > 0, nrm / np.where(length > 0, length, 1.0), 0.0)
            if np.linalg.det(lin) < 0:
                faces = faces[:, ::-1]
        yield pos, nrm, uv, faces


def _concatenate(name: str, kind: str, parts: list[_Part]) -> Mesh:
    if not parts:
        raise ModelError(f"{name}: the {kind} file holds no triangles")
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])
    pos = np.concatenate([p[0] for p in parts])
    faces = np.concatenate([p[3] + off for p, off in zip(parts, offsets[:-1], strict=True)])
    has_normals = all(p[1] is not None for p in parts)
    has_uvs = all(p[2] is not None for p in parts)
    nrm = np.concatenate([p[1] for p in parts]) if has_normals else None
    uv = None
    if any(p[2] is not None for p in parts):
        uv = np.concatenate([p[2] if p[2] is not None else np.zeros((len(p[0]), 2))
                             for p in parts])
    return checked_mesh(name, pos, nrm, uv, faces, has_uvs=has_uvs)


#: What each array of a mesh holds, for messages: (width, what, its items).
_SHAPES = {
    "positions": (3, "vertex positions", "coordinates"),
    "normals": (3, "vertex normals", "components"),
    "uvs": (2, "texture coordinates", "components"),
    "faces": (3, "faces", "corners"),
}


def check_shape(name: str, label: str, arr: np.ndarray, n: int | None = None) -> None:
    """Raise ModelError unless ``arr``, the ``label`` array of a mesh read from ``name``
    (a key of ``_SHAPES``), is (N, width) with N = ``n`` for a vertex attribute: what a
    foreign reader returns is checked before anything indexes it."""
    width, what, items = _SHAPES[label]
    shape = np.shape(arr)
    if len(shape) != 2:
        raise ModelError(f"{name}: the {what} are not a table of {width} {items} each "
                         f"(their shape is {shape})")
    if shape[1] != width:
        raise ModelError(f"{name}: {what} have {shape[1]} {items}, not {width}")
    if n is not None and label in ("normals", "uvs") and shape[0] != n:
        counted = "normals" if label == "normals" else "texture coordinates"
        raise ModelError(f"{name}: {shape[0]} {counted} for {n} vertices")


def checked_mesh(
    name: str,
    pos: np.ndarray,
    nrm: np.ndarray | None,
    uv: np.ndarray | None,
    idx: np.ndarray,
    has_uvs: bool | None = None,
    known_finite: bool = False,
) -> Mesh:
    """Validate and assemble a Mesh read from file ``name``.

    ``pos`` (N, 3), ``nrm`` (N, 3) or None (computed from the triangles), ``uv``
    (N, 2) or None (zero, ``has_uvs`` False), ``idx`` (M, 3) integer. Checks that
    every value is finite after conversion to float32 (a double beyond float32's
    range is reported, not turned into inf), that every index is in 0..N-1 and that
    there is a triangle at all.
    ``known_finite`` skips the finiteness scan when the caller did it already.
    """
    for label, arr in (("positions", pos), ("normals", nrm), ("uvs", uv), ("faces", idx)):
        if arr is not None:
            check_shape(name, label, arr, int(pos.shape[0]) if pos.ndim else 0)
    n = int(pos.shape[0])
    if idx.shape[0] == 0:
        # Nothing to draw: surely not what the scene's author meant.
        raise ModelError(f"{name}: the model holds no triangles ({n} vertices, no faces)")
    if idx.size:
        if idx.dtype.kind == "i" and idx.min() < 0:
            face = int(np.argwhere(idx < 0)[0, 0])
            raise ModelError(f"{name}: face {face} has a negative vertex index")
        top = int(idx.max())
        if top >= n:
            face = int(np.argwhere(idx >= n)[0, 0])
            raise ModelError(
                f"{name}: face {face} refers to vertex {top}, out of range (the file has {n})"
            )
    with np.errstate(over="ignore", invalid="ignore"):
        pos32 = np.asarray(pos, dtype=np.float32)
        nrm32, uv32 = (np.asarray(a, dtype=np.float32) if a is not None else None
                       for a in (nrm, uv))
    if not known_finite:
        for label, arr in (("position", pos32), ("normal", nrm32), ("texture coordinate", uv32)):
            if arr is None:
                continue
            finite = np.isfinite(arr)
            if not finite.all():
                bad = int(np.argwhere(~finite)[0, 0])
                raise ModelError(
                    f"{name}: vertex {bad} has a non-finite {label} (NaN, inf or beyond "
                    "float32's range)"
                )
    if nrm32 is None:
        nrm32 = vertex_normals(pos32, idx)
    if has_uvs is None:
        has_uvs = uv32 is not None
    if uv32 is None:
        uv32 = np.zeros((n, 2), np.float32)
    return Mesh(positions=pos32, normals=nrm32, uvs=uv32, indices=idx, has_uvs=has_uvs)

