"""``LoadState``: what the loader's readers build while one scene file is read.

One dataclass, made by loader.py and handed to each reader (files.py, colours.py,
models.py, groups.py), so that what a reader reads and fills is named in its constructor
and here, not spread over mixin classes. The messages (errors and warnings) go through the
``ElementReader`` (reader.py) each reader is handed too, into ``Diagnostics``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from vkengine.scene.curves import CatmullRom
from vkengine.scene.program import InstanceSpec, NodeSpec
from vkengine.scene.types import Light, Material

if TYPE_CHECKING:
    from vkengine.scene.colours import Colour


@dataclass(eq=False)
class LoadState:
    """The tables of one scene being read.

    ``path``: the scene file (resolved); ``base``: its folder, which file names are
    relative to; ``check_files``: require every named file to exist."""

    path: Path
    check_files: bool
    nodes: list[NodeSpec] = field(default_factory=list)
    """The animated nodes the group tree is flattened into (groups.py)."""
    instances: list[InstanceSpec] = field(default_factory=list)
    """One a drawn ``<model>``, in document order (models.py)."""
    model_index: dict[Path, int] = field(default_factory=dict)
    """Model file -> its index in the scene's model files (models.py)."""
    material_index: dict[Material, int] = field(default_factory=dict)
    """Material -> its index in the scene's materials (models.py, colours.py)."""
    paths: list[CatmullRom] = field(default_factory=list)
    """The Catmull-Rom curves of the timed translates (groups.py)."""
    files: dict[str, Path | None] = field(default_factory=dict)
    """File name as written -> resolved path (None: unusable, reported) (files.py)."""
    file_lines: dict[Path, int] = field(default_factory=dict)
    """File -> the first scene line naming it (files.py)."""
    file_kind: dict[Path, tuple[str, int]] = field(default_factory=dict)
    """File -> (model or texture, column of the element first naming it) (files.py)."""
    pending: list[tuple[int, Colour, Path | None]] = field(default_factory=list)
    """Instances whose material is a glColor's, known once every light is read:
    (instance, colour, texture) (models.py; resolved by colours.py)."""
    outside: list[Colour] = field(default_factory=list)
    """The ``<color>``s outside a ``<model>``, in document order (colours.py)."""
    group_lights: list[Light] = field(default_factory=list)
    """The lights written inside groups, placed by the group's matrix (groups.py)."""
    dialect: str = ""
    """The warning of a file in an earlier year's syntax (legacy.py); "" for today's."""

    @property
    def base(self) -> Path:
        return self.path.parent
