"""The X display's error handlers: a window or display taken away from outside ends the
program with one line (``XDisplayGuard``). Imported only where the window is an X11 one."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from typing import ClassVar

from .handles import CData

# The core protocol's error codes, for the one line an unexpected X error gets.
X_ERRORS = dict(enumerate(("Success", "BadRequest", "BadValue", "BadWindow", "BadPixmap",
                           "BadAtom", "BadCursor", "BadFont", "BadMatch", "BadDrawable",
                           "BadAccess", "BadAlloc", "BadColor", "BadGC", "BadIDChoice",
                           "BadName", "BadLength", "BadImplementation")))


class XDisplayGuard:
    """One line instead of an Xlib dump when the window or the display goes away.

    GLFW's X11 backend leaves Xlib's default handlers in place: an X error about a window
    another client destroyed (``xdotool windowclose``) prints a five-line "X Error of
    failed request" and exits, and a lost connection (the X server killed, the client
    disconnected by ``xdotool windowkill`` / ``xkill``) prints "XIO: fatal IO error" and
    calls exit(). Installed through ctypes on libX11 (the library GLFW itself uses):

    * errors about one of our windows mark it ``gone`` and are otherwise ignored; the
      frame loop then ends like a closed window (one line, exit 0, everything freed);
      other X errors go to the handler that was there before if the program set one;
      where that is Xlib's default (which prints five lines and exits) they are one
      line naming the error and the request, and exit status 1 (Mesa's swapchain on a
      16-bit display, for one, fails so now and then; shared memory presents there);
    * a lost connection prints one line and ends the process at once with exit status 1.
      Xlib gives no way back from this handler (if it returns, Xlib exits), and no Vulkan
      or X call can be made any more, so ``os._exit`` is the one clean way out; 1 is the
      engine's "it failed" status, because the run did not end as the user asked (a
      script running ``--frames N`` must see that it was cut short).
    """

    gone: ClassVar[set[int]] = set()
    _windows: ClassVar[set[int]] = set()
    # (libX11, the previous handlers, our two callbacks: ctypes must keep them alive)
    _installed: ClassVar[tuple | None] = None

    _ERROR = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
    _IO_ERROR = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p)

    class _Event(ctypes.Structure):   # XErrorEvent
        _fields_ = [("type", ctypes.c_int), ("display", ctypes.c_void_p),
                    ("resourceid", ctypes.c_ulong), ("serial", ctypes.c_ulong),
                    ("error_code", ctypes.c_ubyte), ("request_code", ctypes.c_ubyte),
                    ("minor_code", ctypes.c_ubyte)]

    def __init__(self, window_id: int) -> None:
        self.window_id = int(window_id)
        cls = type(self)
        if cls._installed is None:
            cls._install()
        cls._windows.add(self.window_id)
        cls.gone.discard(self.window_id)

    @property
    def window_gone(self) -> bool:
        return self.window_id in self.gone

    def probe(self, display: CData) -> bool:
        """Ask the X server (one round trip) whether the window still exists; marks it
        gone if not. For after a Vulkan surface error, which comes before any X error."""
        installed = type(self)._installed
        assert installed is not None   # by __init__
        x11 = installed[0]
        attributes = ctypes.create_string_buffer(512)   # XWindowAttributes is 136 bytes
        x11.XGetWindowAttributes(display, self.window_id, attributes)
        return not self.window_gone

    @classmethod
    def _install(cls) -> None:
        name = ctypes.util.find_library("X11") or "libX11.so.6"
        x11 = ctypes.CDLL(name)
        x11.XSetErrorHandler.restype = ctypes.c_void_p
        x11.XSetErrorHandler.argtypes = [ctypes.c_void_p]
        x11.XSetIOErrorHandler.restype = ctypes.c_void_p
        x11.XSetIOErrorHandler.argtypes = [ctypes.c_void_p]
        x11.XGetWindowAttributes.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_void_p]
        previous: list = []

        def on_error(display: int, event: int) -> int:
            e = ctypes.cast(event, ctypes.POINTER(cls._Event)).contents
            if e.resourceid in cls._windows:
                cls.gone.add(int(e.resourceid))
                return 0
            if previous[0] and previous[0] != previous[1]:
                return cls._ERROR(previous[0])(display, event)
            where = os.environ.get("DISPLAY", "")
            name = X_ERRORS.get(e.error_code, "an extension's")
            print(f"vkengine: the X display {where} refused a request (X error "
                  f"{e.error_code} {name}, request {e.request_code}.{e.minor_code}); exiting",
                  file=sys.stderr, flush=True)
            os._exit(1)

        def on_io_error(display: int) -> int:
            where = os.environ.get("DISPLAY", "")
            print(f"vkengine: lost the connection to the X display {where}; exiting",
                  file=sys.stderr, flush=True)
            os._exit(1)

        error_cb, io_cb = cls._ERROR(on_error), cls._IO_ERROR(on_io_error)
        previous.append(x11.XSetErrorHandler(ctypes.cast(error_cb, ctypes.c_void_p)))
        # Xlib's default handler: what setting None installs (its address is not exported).
        x11.XSetErrorHandler(None)
        previous.append(x11.XSetErrorHandler(ctypes.cast(error_cb, ctypes.c_void_p)))
        old_io = x11.XSetIOErrorHandler(ctypes.cast(io_cb, ctypes.c_void_p))
        cls._installed = (x11, previous[0], old_io, error_cb, io_cb)

    def release(self) -> None:
        """Stop guarding this window (after it was destroyed)."""
        type(self)._windows.discard(self.window_id)


__all__ = ["X_ERRORS", "XDisplayGuard"]
