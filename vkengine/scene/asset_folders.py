"""Models and textures in a group's own asset folder (issue 30, the survey of other groups'
repositories): their engines prefixed a folder of their own to every name, so a scene names
``sphere.3d`` or ``textures/earth.jpg`` and the file lies in ``../3d/``, ``../../models/``,
``texturas/``, ... beside or above the scene's folder.

``asset_match`` finds such a file by its base name (case-insensitively) in folders named
like asset folders (``ASSET_FOLDERS``) in the scene's folder and its ancestors, up to
``MAX_UP`` levels above it, nearest first: never in the file system root or the home folder
itself, and no higher than a folder holding ``.git`` (a repository root, looked in). Only
called when the name is not found as written; the nearest single match is the file, several
at the same distance are none (the caller names them in its not-found error).
"""

from __future__ import annotations

import os
from pathlib import Path

ASSET_FOLDERS = ("3d", "shapes", "primitives", "models", "modelos", "modelos3d", "figures",
                 "gerador", "generator", "textures", "texturas", "texture", "images",
                 "imagens", "img")
"""Folder names (compared case-insensitively) that the groups' engines read files from."""
MAX_UP = 3
"""How many folders above the scene's folder are looked in."""

_NAMES = frozenset(ASSET_FOLDERS)


def _entries(folder: Path) -> list[str]:
    try:
        return sorted(os.listdir(folder))
    except OSError:
        return []


def _in_folder(folder: Path, base_name: str) -> Path | None:
    """The file ``base_name`` in ``folder``: as written, else the first in sorted order
    whose name differs only in case."""
    exact = folder / base_name
    if os.path.isfile(exact):
        return exact
    low = base_name.casefold()
    for entry in _entries(folder):
        if entry.casefold() == low and os.path.isfile(folder / entry):
            return folder / entry
    return None


def _ancestors(base: Path) -> list[Path]:
    """``base`` and up to MAX_UP folders above it, nearest first: not the root or the home
    folder, and none above a folder holding ``.git``."""
    home = os.path.abspath(os.path.expanduser("~"))
    here = Path(os.path.abspath(base))
    found: list[Path] = []
    for _ in range(MAX_UP + 1):
        if here == here.parent or str(here) == home:
            break
        found.append(here)
        if os.path.lexists(here / ".git"):
            break
        here = here.parent
    return found


def asset_match(base: Path, name: str) -> tuple[Path | None, list[Path]]:
    """(the file, []) for the nearest single asset-folder file with ``name``'s last
    component; (None, the candidates) when several are equally near; (None, []) when
    there is none."""
    base_name = name.rstrip("/").rsplit("/", 1)[-1]
    if base_name in ("", ".", ".."):
        return None, []
    for folder in _ancestors(base):
        hits = [hit for entry in _entries(folder)
                if entry.casefold() in _NAMES and os.path.isdir(folder / entry)
                and (hit := _in_folder(folder / entry, base_name)) is not None]
        if len(hits) == 1:
            return hits[0], []
        if hits:
            return None, hits
    return None, []
