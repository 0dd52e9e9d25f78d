"""What a renderer holds on the GPU, for ``--stats``: read from counts kept where things
are made.

The gpu layer counts what it creates: each buffer, image and descriptor set is reported
by the function that made it to the ``gpu.tally.Tally`` it was given, and a buffer
reports its own destruction (gpu/tally.py). A renderer gives its own tally (a child of the
context's) to everything it creates, so its counts cannot drift from the code the way a
formula does; buffers count while alive, so one destroyed and replaced (the overlay lines'
buffer grows) counts once. What a renderer takes from its mesh and texture caches was made
by the caches (perhaps for another renderer): ``ResourceCount`` notes those meshes and
textures as the renderer names them, each once, and counts a mesh's two buffers with the
renderer's own.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..gpu.memory import Buffer
from ..gpu.tally import Tally

if TYPE_CHECKING:
    from .resources import GpuMesh, GpuTexture


@dataclass
class ResourceCount:
    """``made``: the tally of what the renderer created itself (buffers, descriptor sets);
    the meshes and textures it took from caches, each once however often named."""

    made: Tally = field(default_factory=Tally)
    mesh_ids: set[int] = field(default_factory=set)
    texture_ids: set[int] = field(default_factory=set)
    mesh_buffers: list[Buffer] = field(default_factory=list)

    def meshes(self, meshes: Iterable[GpuMesh]) -> None:
        """Note GPU meshes (``resources.GpuMesh``) with their vertex and index buffers."""
        for mesh in meshes:
            if id(mesh) not in self.mesh_ids:
                self.mesh_ids.add(id(mesh))
                self.mesh_buffers += [mesh.vertices, mesh.indices]

    def textures(self, textures: Iterable[GpuTexture]) -> None:
        """Note GPU textures (``resources.GpuTexture``)."""
        self.texture_ids.update(id(t) for t in textures)

    @property
    def buffers(self) -> int:
        """Buffers made by the renderer, and of its meshes, that are alive."""
        return self.made.buffers + sum(b.handle is not None for b in self.mesh_buffers)

    @property
    def descriptor_sets(self) -> int:
        """Descriptor sets the renderer allocated."""
        return self.made.descriptor_sets
