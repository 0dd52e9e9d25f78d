"""The one check of a frame rate (``check_fps``), beneath both the window (its clock steps by
1/fps) and the commands (``--fps``), so that neither imports the other for it."""

from __future__ import annotations

import math
import numbers

from .errors import EngineError

# --fps / a window's fps: its frame time 1/fps must be finite and at most this (one frame
# an hour); a frame rate of more than a million frames/s is a typo too.
MAX_FRAME_TIME = 3600.0
MAX_FPS = 1e6


def check_fps(fps: object, what: str = "fps") -> float:
    """``fps`` as a float whose frame time 1/fps is finite and at most ``MAX_FRAME_TIME``
    (denormal rates make it infinite), and at most ``MAX_FPS``; one-line ``EngineError``."""
    if not isinstance(fps, numbers.Real) or isinstance(fps, bool) or not math.isfinite(fps):
        raise EngineError(f"{what} {fps!r}: expected a finite number of frames per second")
    fps = float(fps)
    if fps <= 0:
        raise EngineError(f"{what} {fps:g}: must be more than 0")
    frame_time = 1.0 / fps   # inf for a denormal fps such as 5e-324
    if not frame_time <= MAX_FRAME_TIME:
        raise EngineError(f"{what} {fps:g}: its frame time 1/{what} is {frame_time:g} s; "
                          f"at most {MAX_FRAME_TIME:g} s (an {what} of at least "
                          f"{1 / MAX_FRAME_TIME:.6g}) is allowed")
    if fps > MAX_FPS:
        raise EngineError(f"{what} {fps:g}: at most {MAX_FPS:g} frames per second")
    return fps


__all__ = ["MAX_FPS", "MAX_FRAME_TIME", "check_fps"]
