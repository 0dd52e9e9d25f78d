"""Live editing: the scene's files are polled, and ``ReloadWatcher.poll`` says when the
window should load the scene again (``WindowApp.reload``)."""

from __future__ import annotations

from pathlib import Path

from ..rendering.caches import file_signature
from ..scene import Scene

# The scene's files are looked at this often; a change is reloaded once the files have
# stayed the same for one more look (an editor may write a file in pieces).
WATCH_INTERVAL = 0.25


def scene_files(scene: Scene) -> list[Path]:
    """Every file the scene is made of: its XML, its models and its textures."""
    textures = [m.texture for m in scene.materials if m.texture is not None]
    return [Path(scene.path), *scene.model_files, *textures]


class ReloadWatcher:
    """Polls the (mtime, size) of files; ``poll`` says when to reload.

    ``poll(now)`` is True when the files differ from what was last loaded and have not
    changed since the previous look, ``WATCH_INTERVAL`` earlier: a reload 0.25 to 0.5 s
    after the last write, never half-way through one. Polling (a few ``stat`` calls, four
    times a second) needs no inotify and works for files on any file system.
    """

    def __init__(self, paths: list[Path], interval: float = WATCH_INTERVAL) -> None:
        self.interval = interval
        self.paths: list[Path] = []
        self._loaded: tuple = ()
        self._seen: tuple = ()
        self._next = 0.0
        self.watch(paths)

    def watch(self, paths: list[Path]) -> None:
        """Watch ``paths`` from now on; files already watched keep the state last loaded."""
        known = dict(zip(self.paths, self._loaded, strict=True))
        self.paths = list(dict.fromkeys(Path(p) for p in paths))
        self._loaded = tuple(known[p] if p in known else file_signature(p) for p in self.paths)
        self._seen = self._loaded

    def poll(self, now: float) -> bool:
        if now < self._next:
            return False
        self._next = now + self.interval
        # (mtime, size); None for a file missing (an editor replacing it) or unreadable.
        stamps = tuple(file_signature(p) for p in self.paths)
        settled = stamps == self._seen
        self._seen = stamps
        if stamps == self._loaded or not settled:
            return False
        self._loaded = stamps   # this state is the one about to be loaded
        return True


__all__ = ["WATCH_INTERVAL", "ReloadWatcher", "scene_files"]
