"""What the window checks before GLFW's Wayland build connects: libwayland prints a line of
its own (``error: XDG_RUNTIME_DIR is invalid or not set``) before it fails, so the engine
says it first, in its one line."""

from __future__ import annotations

import os
from collections.abc import Mapping

from ..errors import EngineError


def check_wayland_runtime(hint: str, env: Mapping[str, str] = os.environ) -> None:
    """One-line ``EngineError`` where libwayland would print its own "XDG_RUNTIME_DIR is
    invalid or not set" line and fail: a WAYLAND_DISPLAY that is a socket name (not an
    absolute path) needs XDG_RUNTIME_DIR, an existing folder, to be found."""
    name = env.get("WAYLAND_DISPLAY") or "wayland-0"
    runtime = env.get("XDG_RUNTIME_DIR", "")
    if not os.path.isabs(name) and not (runtime and os.path.isdir(runtime)):
        what = "is not set" if not runtime else f"{runtime} is not a folder"
        raise EngineError(f"cannot open a window: XDG_RUNTIME_DIR {what}, where the Wayland "
                          f"socket {name} is looked for; {hint}")
