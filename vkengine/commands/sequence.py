"""Image sequences (``-o OUT.png --frames N``: OUT_0000.png, OUT_0001.png ...) written as one
set: never a mix of this run's frames and an earlier run's, never a set that looks complete
when it is not.

* The frames are written into a temporary folder beside OUT (``.OUT_frames-XXXX``), each
  atomically; only when every frame is there are they renamed into place (with SIGINT,
  SIGTERM and SIGHUP held back for the renames, so an interrupt lands before or after
  them, never in between).
* A run that fails or is interrupted removes its temporary folder: the earlier run's
  frames, if any, stay as they were, whole, and one line says that none of this run's
  frames were kept.
* The frames of an earlier, longer run that continue the numbering (OUT_N, OUT_N+1 ... as
  long as they follow on) are removed after the renames, and one line says how many: the
  folder then holds exactly this run's N frames.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

import numpy as np

_HELD = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def frame_path(base: Path, k: int) -> Path:
    """Frame ``k`` of the sequence named by ``base`` (``OUT.png``: ``OUT_0007.png``)."""
    return base.with_name(f"{base.stem}_{k:04d}{base.suffix}")


def stale_frames(base: Path, frames: int) -> list[Path]:
    """The frames of an earlier run beyond this run's ``frames``: ``frame_path(base, k)``
    for k = frames, frames + 1 ... while such a file exists."""
    stale = []
    k = frames
    while (p := frame_path(base, k)).is_file() or p.is_symlink():
        stale.append(p)
        k += 1
    return stale


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP held back for the block (delivered after it); from the
    main thread only, where Python handles them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def write_frames(base: str | Path, pixels: Iterable[np.ndarray], prog: str = "vkengine", *,
                 text: Callable[[int], dict[str, str]] | None = None) -> list[Path]:
    """Write ``pixels`` as ``frame_path(base, k)``, as one set (see
    the module's docstring); returns the paths. ``text(k)``: frame k's PNG text chunks
    (``vkengine.provenance``). Notices go to stderr as ``prog: ...``."""
    from ..errors import EngineError
    from ..io import write_image
    from ..names import name_refusal, short_name

    base = Path(base)
    folder = base.parent
    why = name_refusal(frame_path(base, 0))
    if why is not None:   # OUT's name, with _0000 added, too long: before any frame
        raise EngineError(f"{short_name(frame_path(base, 0))}: {why}")
    try:
        tmp = Path(tempfile.mkdtemp(dir=folder, prefix=f".{base.stem[:100]}_frames-"))
    except OSError as exc:
        raise EngineError(f"{base}: cannot write the frames in {folder} "
                          f"({exc.strerror or exc})") from None
    paths: list[Path] = []
    placed = False   # every frame renamed into place: an interrupt now changes nothing
    try:
        staged = []
        for k, rgba in enumerate(pixels):
            staged.append(write_image(tmp / frame_path(base, k).name, rgba,
                                      text(k) if text is not None else None))
            paths.append(frame_path(base, k))
        stale = stale_frames(base, len(paths))
        with _signals_held():
            for src, dst in zip(staged, paths, strict=True):
                os.replace(src, dst)
            for p in stale:
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
            placed = True
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if placed:
            raise
        if paths or isinstance(exc, KeyboardInterrupt):
            earlier = " (an earlier run's frames are as they were)" if frame_path(
                base, 0).exists() else ""
            print(f"{prog}: none of this run's frames of {base.name} were kept{earlier}",
                  file=sys.stderr)
        if isinstance(exc, OSError):
            raise EngineError(f"{base}: cannot write the frames ({exc.strerror or exc})"
                              ) from None
        raise
    with contextlib.suppress(OSError):
        tmp.rmdir()
    if stale:
        print(f"{prog}: removed {len(stale)} frame(s) of an earlier, longer run "
              f"({stale[0].name} .. {stale[-1].name}): {folder} holds this run's "
              f"{len(paths)} frames only", file=sys.stderr)
    return paths
