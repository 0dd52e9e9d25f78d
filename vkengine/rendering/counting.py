"""What a renderer holds on the GPU, counted where it is created or acquired (``--stats``).

Each function that creates a buffer or allocates descriptor sets for a renderer passes them
through its ``ResourceCount`` as it makes them, so the statistics cannot drift from the code
the way a formula does. Buffers are counted while alive: one destroyed and replaced (the
overlay lines' buffer grows) counts once.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TypeVar

from ..gpu.memory import Buffer

T = TypeVar("T")


@dataclass
class ResourceCount:
    """Buffers, descriptor sets, meshes and textures one renderer created or took from a
    cache; meshes and textures (and a mesh's buffers) count once however often named."""

    buffer_list: list[Buffer] = field(default_factory=list)
    descriptor_sets: int = 0
    mesh_ids: set[int] = field(default_factory=set)
    texture_ids: set[int] = field(default_factory=set)

    def buffer(self, buf: Buffer) -> Buffer:
        """Count ``buf`` (just created) and return it."""
        self.buffer_list.append(buf)
        return buf

    def sets(self, sets: list[T]) -> list[T]:
        """Count descriptor sets just allocated and return them."""
        self.descriptor_sets += len(sets)
        return sets

    def meshes(self, meshes: Iterable[object]) -> None:
        """Count GPU meshes (``resources.GpuMesh``) and their vertex and index buffers."""
        for mesh in meshes:
            if id(mesh) not in self.mesh_ids:
                self.mesh_ids.add(id(mesh))
                self.buffer(mesh.vertices)
                self.buffer(mesh.indices)

    def textures(self, textures: Iterable[object]) -> None:
        """Count GPU textures (``resources.GpuTexture``)."""
        self.texture_ids.update(id(t) for t in textures)

    @property
    def buffers(self) -> int:
        """Buffers counted and not destroyed since."""
        return sum(b.handle is not None for b in self.buffer_list)
