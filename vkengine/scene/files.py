"""The files of a scene: the scene file itself, and the model and texture files it names.

``read_scene_file`` reads the XML file's bytes (a regular file within the size bound, or a
one-line ``SceneError``). ``FileReader`` resolves each ``file`` attribute against the scene's
folder and, when asked, checks that the file can be opened (``check_files``), remembering the
first line naming each file; ``open_files`` reads them all (``vkengine check``).

Names as students on Windows and macOS wrote them are found as their systems found them:
``normalise_file_name`` reads a backslash as a folder separator (``models\\sun.3d``; every
command that names a scene's file uses it), and a name that differs from the file on disk
only in case (``Earth.JPG`` for ``earth.jpg``) is the file of that name, with a warning
naming both (``case_insensitive``).
"""

from __future__ import annotations

import errno
import os
import re
from pathlib import Path

from generator.errors import quote
from generator.inputs import InputError, read_input, resolve
from generator.inputs import check as check_input
from vkengine.errors import EngineError, SceneError
from vkengine.scene._xml import XmlElement
from vkengine.scene.asset_folders import asset_match
from vkengine.scene.reader import AttrValue, ElementReader
from vkengine.scene.state import LoadState

# A Windows drive (C:/...; backslashes are separators already).
_DRIVE = re.compile(r"^[A-Za-z]:/")


class AmbiguousAsset(FileNotFoundError):
    """Several files of the name equally near in asset folders: none is taken."""


def read_scene_file(path: str | os.PathLike[str]) -> tuple[bytes, Path]:
    """The bytes of scene file ``path`` and its resolved path; SceneError when it cannot be
    read (not found, a folder, unreadable, a NUL byte in its name, too large for memory)."""
    source = str(path)
    p = Path(path)
    try:
        # A regular file of at most inputs.LIMITS["scene"] bytes: a FIFO or /dev/zero is
        # refused before it is opened.
        data = read_input(p, "scene")
        resolved = resolve(p)
    except FileNotFoundError:
        raise SceneError(f"{source}: scene file not found") from None
    except OSError as err:
        if err.errno == errno.EISDIR:
            raise SceneError(f"{source}: is a directory, not a scene file") from None
        raise SceneError(f"{source}: cannot read scene file: {os_reason(err, source)}") from None
    except ValueError:
        raise SceneError(f"{quote(source, quoted=False)}: the file name contains a NUL "
                         "byte") from None
    except MemoryError:
        raise SceneError(f"{source}: not enough memory to read the scene file") from None
    return data, resolved


def normalise_file_name(raw: str) -> str:
    """A scene's ``file`` attribute as a POSIX relative path: backslashes are folder
    separators, as on Windows (``textures\\solar\\sun.jpg`` -> ``textures/solar/sun.jpg``).
    Shared by the loader and ``vkengine models``, so that neither reads nor writes a
    name with a backslash in it."""
    return raw.replace("\\", "/")


def case_insensitive(base: Path, name: str) -> Path | None:
    """``base / name`` found as a case-insensitive file system finds it: each part of
    ``name`` that does not exist as written is the one entry of its folder that differs
    only in case (the first in sorted order if several do); None when a part has no such
    entry. Only called when ``base / name`` does not exist."""
    here = base
    for part in Path(name).parts:
        exact = here / part
        if part in ("..", ".", "/") or os.path.lexists(exact):
            here = exact
            continue
        low = part.casefold()
        try:
            found = sorted(e for e in os.listdir(here) if e.casefold() == low)
        except OSError:
            return None
        if not found:
            return None
        here = here / found[0]
    return here


def os_reason(err: OSError, name: str) -> str:
    """Why the system refused file ``name``, for a message."""
    if err.errno == errno.ENAMETOOLONG:
        return f"the name is too long for the system ({len(name):,} characters)"
    return err.strerror or str(err)


class FileReader:
    """The ``file`` attributes of ``<model>`` and ``<texture>``, resolved against
    ``state.base`` (checked when ``state.check_files``): fills ``state.files``,
    ``state.file_lines`` and ``state.file_kind``."""

    def __init__(self, read: ElementReader, state: LoadState) -> None:
        self.read = read
        self.state = state

    def file_path(self, el: XmlElement, values: dict[str, AttrValue], what: str) -> Path | None:
        raw = values.get("file")
        if raw is None:
            if self.read.absent(el, "file"):
                self.read.error(el, f'<{quote(el.tag, quoted=False)}> needs attribute "file"',
                           kind="missing attribute")
            return None
        assert isinstance(raw, str)
        if raw in self.state.files:  # big scenes name the same few files thousands of times
            return self.state.files[raw]
        resolved: Path | None = None
        problem = ""
        try:
            resolved = resolve(self.found(el, raw, what))
            if self.state.check_files:
                check_input(resolved)
        except AmbiguousAsset as err:
            shown = quote(str(self.state.base / raw), 300, quoted=False)
            problem = f"{what} file not found: {shown} ({err})"
        except FileNotFoundError:
            problem = f"{what} file not found: {quote(str(resolved), 300, quoted=False)}"
        except InputError as err:
            # A folder, a FIFO, a device, a loop of symbolic links: said as what it is.
            shown = quote(str(resolved or self.state.base / raw), 300, quoted=False)
            problem = (f"{what} file not found: {shown} (it is a folder)"
                       if err.errno == errno.EISDIR else f"{what} file {shown}: {err.strerror}")
            resolved = None
        except OSError as err:
            resolved = None
            problem = (f'{what} file name "{quote(raw, quoted=False)}" cannot be used: '
                       f"{os_reason(err, raw)}")
        except ValueError:
            resolved = None
            problem = f'{what} file name "{quote(raw, quoted=False)}" contains a NUL byte'
        if problem:
            self.read.error(el, problem, "file", kind=f"{what} file")
            resolved = None
        self.state.files[raw] = resolved
        if resolved is not None:
            self.state.file_lines.setdefault(resolved, el.line)
            self.state.file_kind.setdefault(resolved, (what, self.read.doc.column(el.offset)))
        return resolved

    def found(self, el: XmlElement, raw: str, what: str) -> Path:
        """The path of file name ``raw`` (not resolved): backslashes as separators, and a
        name that exists only in another case found as Windows and macOS find it (with a
        warning naming both)."""
        name = normalise_file_name(raw)
        path = self.state.base / name
        if "\x00" in name or os.path.lexists(path):
            return path
        other = case_insensitive(self.state.base, name)
        if other is None:
            moved = self.author_path(el, raw, name, what)
            if moved is None:
                moved = self.asset_folder(el, raw, name, what)
            return path if moved is None else moved
        shown = os.path.relpath(other, self.state.base)
        self.read.warn(el, f'{what} file "{quote(raw, quoted=False)}" is not there as written: '
                  f'using "{quote(shown, quoted=False)}", whose name differs only in case '
                  "(Windows and macOS find it; Linux does not: rename one of them)", "file",
                  kind="file name case")
        return other

    def author_path(self, el: XmlElement, raw: str, name: str, what: str) -> Path | None:
        """A missing absolute path from the author's machine (``C:\\Users\\...\\gerador\\
        sphere.3d``, ``/home/x/.../models/box.obj``): its trailing components found in the
        scene's folder, the longest first, with a warning naming the file used; None when
        the name is not absolute or no such file exists."""
        drive = _DRIVE.match(name)
        if drive is None and not name.startswith("/"):
            return None
        parts = [p for p in name[drive.end() if drive else 0:].split("/")
                 if p not in ("", ".", "..")]
        for i in range(len(parts)):
            candidate = self.state.base.joinpath(*parts[i:])
            if os.path.isfile(candidate):
                shown = "/".join(parts[i:])
                self.read.warn(el, f'{what} file "{quote(raw, quoted=False)}" is a path on the '
                          "author's machine and is not here: using "
                          f'"{quote(shown, quoted=False)}" in the scene\'s folder '
                          "(write names relative to the scene)", "file",
                          kind="author's path")
                return candidate
        return None

    def asset_folder(self, el: XmlElement, raw: str, name: str, what: str) -> Path | None:
        """The file's base name in its group's asset folder (``3d/``, ``../models/``, ...:
        ``asset_folders``), with a warning naming the file used; None when there is none;
        ``AmbiguousAsset`` naming the candidates when several are equally near."""
        found, candidates = asset_match(self.state.base, name)
        if candidates:
            shown = ", ".join(quote(os.path.relpath(c, self.state.base), quoted=False)
                              for c in candidates)
            raise AmbiguousAsset(f"{len(candidates)} equally near files of that name in "
                                 f"asset folders, none used: {shown}")
        if found is None:
            return None
        shown = quote(os.path.relpath(found, self.state.base), quoted=False)
        self.read.warn(el, f'{what} file "{quote(raw, quoted=False)}" not found beside the scene; '
                  f'using "{shown}" (its group\'s asset folder)', "file",
                  kind="asset folder")
        return found

    def open_files(self) -> None:
        """Read every model and texture the scene names (check mode): a file that cannot be
        used is an error at the first line naming it."""
        from generator import ModelError, read_model
        from vkengine.scene.images import read_image

        for path, line in self.state.file_lines.items():
            kind, col = self.state.file_kind[path]
            try:
                if kind == "model":
                    read_model(path)
                else:
                    read_image(path)
            except (ModelError, EngineError) as err:
                self.read.diag.error(line, col, f"cannot use the {kind} file: {err}")
            except (OSError, ValueError, MemoryError) as err:
                self.read.diag.error(line, col, f"cannot read the {kind} file "
                                f"{quote(str(path), 300, quoted=False)}: "
                                f"{err.strerror if isinstance(err, OSError) else err}")



def outside_tree(scene_path: Path, file_lines: dict[Path, int],
                 roots: list[Path]) -> str | None:
    """The one-line problem for the first model or texture file (resolved, in
    ``file_lines``: file -> the scene line naming it) outside every folder of ``roots``
    (resolved; each with its sub-folders), None when all are inside. What ``batch`` and
    ``compare`` check before reading a submission's files: nothing outside its tree is read."""
    for path, line in sorted(file_lines.items(), key=lambda item: item[1]):
        if not any(path == r or path.is_relative_to(r) for r in roots):
            where = ", ".join(str(r) for r in roots)
            return (f"{scene_path}:{line}: {quote(str(path), 300, quoted=False)} is outside "
                    "the scene's "
                    f"tree ({quote(where, 300, quoted=False)}): not read")
    return None
