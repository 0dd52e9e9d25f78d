"""What ``vkengine models`` may touch: the folders it reads and writes (``Tree``), the files
it may replace (``replaceable``) and how much it may make in one run (``Budget``).

The rule (docs/generator.md, "What a scene may make the generator touch"):

* A scene's **tree** is the folder the scene file is in (resolved, links followed) and
  every folder below it. ``--allow-dir DIR`` adds DIR's tree on purpose (a course's shared
  ``models/`` folder beside the scenes, a repository's root).
* A model is **written** only inside the tree: its path is resolved (links followed, a
  dangling link to where it points) and checked, its missing folders are made from the
  tree's root one name at a time, never through a link, and the file is created in the
  folder so opened (``generator.confined``): a folder swapped for a link meanwhile is
  refused, not written through. Anything else is one line naming the path and why.
* An **input** a scene names (a patch file in a generator comment) is read only from the
  tree; one found only outside it is named, not read.
* A file is **replaced** only when this generator wrote it (its PLY header's ``comment
  generator ...`` line, an OBJ's first ``# generator ...`` line) and recorded another
  command; a file without the mark, or another format's, is never replaced.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import printable


@dataclass(frozen=True)
class Tree:
    """The folders (resolved) one ``vkengine models`` run reads and writes: the scene's
    folder first, then the ``--allow-dir`` folders."""

    roots: tuple[Path, ...]
    #: The ``*.patch`` files of the tree, once searched (``patch_files``): one search a run.
    patches: list[Path] = field(default_factory=list, compare=False, hash=False, repr=False)
    searched: list[bool] = field(default_factory=list, compare=False, hash=False, repr=False)

    @classmethod
    def of(cls, scene: Path, allowed: list[str] | None = None) -> Tree:
        """The tree of ``scene`` as the user named it: the folder that holds that name (a
        scene that is a link to a file elsewhere does not bring its target's folder in)."""
        from generator.inputs import resolve

        return cls((resolve(Path(scene).absolute().parent),
                    *(resolve(d) for d in allowed or [])))

    def root_of(self, path: Path) -> Path | None:
        """The deepest root holding ``path`` (resolved), None if none does."""
        holding = [r for r in self.roots if path == r or path.is_relative_to(r)]
        return max(holding, key=lambda r: len(r.parts)) if holding else None

    def holds(self, path: Path) -> bool:
        return self.root_of(path) is not None

    def outside(self, path: Path) -> str:
        """Why ``path`` (resolved) is refused: it is outside every root."""
        from .models_infer import shown_path

        where = "the scene's folder tree" + (" and the --allow-dir folders"
                                             if len(self.roots) > 1 else "")
        return f"outside {where} ({shown_path(self.roots[0]) or '.'})"

    def bases(self, scene_folder: Path) -> list[Path]:
        """``scene_folder`` and its parents up to the root that holds it (a repository's
        root, where ``--allow-dir`` names it): where relative input paths are tried."""
        holding = [r for r in self.roots if scene_folder.is_relative_to(r)]
        if not holding:
            return [scene_folder]
        root = min(holding, key=lambda r: len(r.parts))   # the widest
        out = [scene_folder]
        while out[-1] != root and out[-1].parent != out[-1]:
            out.append(out[-1].parent)
        return out

    @property
    def strs(self) -> tuple[str, ...]:
        return tuple(str(r) for r in self.roots)


#: How a user widens the tree on purpose, said where it refuses a file.
HINT = "'vkengine models --allow-dir DIR' allows a folder on purpose"

#: Folders, relative to the scene's folder and to each of its parents within the tree, where
#: an input named in a comment is looked for by its file name.
PLACES = (".", "models", "patches")
#: The usual places above a scene's folder, named (never read) when the tree stops below.
ABOVE = ("..", "../patches", "../models", "../../patches")


def find_input(name: str, scene: Path, model: Path, tree: Tree, search: bool = True
               ) -> tuple[Path | None, str]:
    """A file named in a comment: as written, relative to the scene's folder (then to its
    parents within the tree: a path from the repository's root), else its file name in the
    usual places, the model's folder and ``PLACES`` of the scene's folder and its parents
    within the tree. Only a file inside the tree is taken; one found only outside is
    named, unread. A ``.patch`` file found nowhere there is searched for in the whole tree
    (``search_patch``; not with ``search`` False). Returns (the path, "" or a remark on
    where it was found); with no path, the remark says why."""
    from generator.inputs import InputError, resolve

    from .models_infer import shown_path

    folder = scene.parent
    bases = tree.bases(folder)
    outside: Path | None = None

    def usable(candidate: Path) -> Path | None:
        nonlocal outside
        try:
            found = resolve(candidate)
        except (InputError, OSError, ValueError):
            return None
        if not tree.holds(found):
            outside = outside or found
            return None
        return found if found.is_file() else None

    # A path with folders may be written from a parent (the repository's root); a bare
    # name is looked for in the usual places below.
    for base in bases if os.path.dirname(name) else bases[:1]:
        found = usable(base / name)
        if found is not None:
            note = "" if base == folder else (f"{name} is taken from "
                                              f"{shown_path(base) or '.'}/, above the scene")
            return found, note
    base_name = os.path.basename(name)
    places = [(model.parent, "the model's folder")] + [
        (b / p, os.path.normpath(os.path.relpath(b / p, folder)) + "/")
        for b in bases for p in PLACES]
    for place, label in places:
        found = usable(place / base_name)
        if found is not None:
            return found, (f"{name} is not in the scene's folder: the one in {label} "
                           f"({shown_path(found)}) is used")
    if outside is not None:
        return None, f"{name}, which is {tree.outside(outside)}: not read ({HINT})"
    searched = ""  # a file named, found only outside the tree, is never searched for
    if search and base_name.lower().endswith(".patch"):
        stem = os.path.splitext(model.name)[0]
        found, searched = search_patch((base_name, stem + ".patch", "teapot.patch"),
                                       folder, tree)
        if found is not None:
            return found, f"{name} is in none of the usual places: {searched}"
        searched = f"; {searched}"
    for up in ABOVE:   # named, never read: the tree stops below them
        there = folder / up / base_name
        if os.path.isfile(there) and not tree.holds(Path(os.path.abspath(there))):
            return None, (f"{name}: the one in {up}/ ({shown_path(Path(there))}) is "
                          f"{tree.outside(Path(os.path.abspath(there)))}: not read ({HINT})")
    return None, (f"{name} is in none of the usual places (the scene's folder, models/, "
                  f"patches/ and the model's folder, within the scene's tree){searched}")


#: How deep and how wide the search of a tree for a patch file goes (hidden folders and
#: links to folders are skipped).
SEARCH_DEPTH = 8
SEARCH_ENTRIES = 50_000


def patch_files(tree: Tree) -> list[Path]:
    """The ``*.patch`` regular files in ``tree`` (resolved, inside it), breadth-first from
    each root; hidden folders and links to folders are not entered, and the search stops
    after ``SEARCH_DEPTH`` levels or ``SEARCH_ENTRIES`` entries."""
    if not tree.searched:
        tree.patches.extend(_search(tree))
        tree.searched.append(True)
    return list(tree.patches)


def _search(tree: Tree) -> list[Path]:
    """``patch_files``'s search (not remembered)."""
    from generator.inputs import InputError, resolve

    found: dict[Path, None] = {}
    seen = 0
    for root in tree.roots:
        level = [root]
        for _ in range(SEARCH_DEPTH):
            below: list[Path] = []
            for folder in level:
                try:
                    entries = list(os.scandir(folder))
                except OSError:
                    continue
                for entry in sorted(entries, key=lambda e: e.name):
                    seen += 1
                    if seen > SEARCH_ENTRIES:
                        return list(found)
                    if entry.name.startswith("."):
                        continue
                    if entry.is_dir(follow_symlinks=False):
                        below.append(Path(entry.path))
                    elif entry.name.lower().endswith(".patch"):
                        try:
                            path = resolve(Path(entry.path))
                        except (InputError, OSError, ValueError):
                            continue
                        if tree.holds(path) and path.is_file():
                            found[path] = None
            level = below
    return list(found)


def search_patch(names: tuple[str, ...], folder: Path, tree: Tree) -> tuple[Path | None, str]:
    """The patch file to use from a search of ``tree`` (``patch_files``): the first of
    ``names`` found (the nearest to the scene's ``folder`` where several share it), else
    the only one. Returns (the path, a remark naming it) or (None, what the search saw)."""
    from .models_infer import shown_path

    files = patch_files(tree)

    def distance(path: Path) -> tuple[int, str]:
        return len(Path(os.path.relpath(path.parent, folder)).parts), str(path)

    for wanted in dict.fromkeys(n.lower() for n in names):
        same = sorted((p for p in files if p.name.lower() == wanted), key=distance)
        if same:
            more = f", of {len(same)} named so" if len(same) > 1 else ""
            return same[0], (f"{shown_path(same[0])} is used (found by a search of the "
                             f"allowed tree{more})")
    if len(files) == 1:
        return files[0], (f"{shown_path(files[0])} is used (the only .patch file in the "
                          "allowed tree)")
    if not files:
        return None, f"no .patch file anywhere in the allowed tree ({HINT})"
    return None, (f"{len(files)} .patch files in the allowed tree, none named "
                  f"{' or '.join(dict.fromkeys(names))}: name one in a comment")


def make_folder(tree: Tree, folder: Path) -> None:
    """Make ``folder`` (resolved, inside ``tree``) and its missing parents, from the root
    one name at a time, never through a symbolic link (``generator.open_folder``);
    ``OSError`` (``PermissionError`` for a link on the way) when it cannot."""
    from generator import open_folder

    os.close(open_folder(folder, tree.strs, make=True))


def has_mark(path: Path) -> bool:
    """Whether ``path`` says this generator wrote it, in the format its extension names:
    a PLY (``.3d``, ``.ply``) whose header has a ``comment generator ...`` line, an OBJ
    whose first lines have ``# generator ...``; a text file of another format named
    ``.3d`` with a ``# generator`` line is not one."""
    from .models_infer import recorded_command

    return recorded_command(path) is not None


def replace_refusal(path: Path, state: str) -> str | None:
    """Why an existing model file is not replaced (None: it may be): a file without this
    generator's mark (another group's format, a text file named like a model) is never
    replaced, whatever a comment says; ``state`` is ``_state``'s ("unreadable", ...)."""
    if has_mark(path):
        return None
    if state == "unreadable":
        return ("it exists and this generator did not write it (no 'generator' line in its "
                "header: another format or another program's file): not replaced; move it "
                "away to have it made")
    return None


@dataclass
class Budget:
    """The most one run makes in all: vertices, bytes written and seconds; each model is
    bounded by the generator's own limit, and the run stops, in one line, when a total is
    reached. ``vertices`` also bounds the next model before it is made."""

    vertices: int = 20_000_000
    bytes: int = 2 << 30
    seconds: float = 600.0
    used_vertices: int = 0
    used_bytes: int = 0
    refused: int = 0   # the vertices of a model refused for the total
    stopped: bool = False   # a total was reached (and said): nothing more is made
    start: float = field(default_factory=time.monotonic)

    def left(self) -> int:
        return max(self.vertices - self.used_vertices, 0)

    def spend(self, path: Path) -> None:
        """Count a model just made: its vertices and its file's size."""
        from generator import ModelError, read_model

        try:
            self.used_vertices += read_model(path).vertex_count
            self.used_bytes += path.stat().st_size
        except (ModelError, OSError):   # made and read a moment ago: a race only
            pass

    def hit(self) -> str | None:
        """The line to print when a total is reached, else None."""
        elapsed = time.monotonic() - self.start
        if self.refused:
            what = (f"a model of {self.refused:,} vertices was refused, {self.left():,} "
                    f"are left of the total of {self.vertices:,} (--max-vertices)")
        elif self.used_vertices >= self.vertices:
            what = (f"{self.used_vertices:,} vertices made, the total is {self.vertices:,} "
                    "(--max-vertices)")
        elif self.used_bytes >= self.bytes:
            what = f"{self.used_bytes:,} bytes written, the total is {self.bytes:,} (--max-bytes)"
        elif elapsed >= self.seconds:
            what = f"{elapsed:.0f} s spent, the total is {self.seconds:g} s (--max-seconds)"
        else:
            return None
        return (f"the run's budget is spent: {what}; no more models are made in this run "
                "(raise the total to make them)")


def name(text: object) -> str:
    """A name for the terminal: ``vkengine.errors.printable``."""
    return printable(text)
