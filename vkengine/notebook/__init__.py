"""The engine in a Jupyter notebook (docs/notebook.md).

* ``view(scene, size=None, ...)``: a widget that shows the scene in the cell: drag to
  orbit, wheel to zoom, middle- or shift-drag to pan, the window's keys, a time slider
  with play/pause and the frame rate. A file path reloads when the file changes; a string
  of XML is a scene too. Needs ``pip install 'vkengine[notebook]'`` (jupyter-rfb and
  ipywidgets).
* ``show(scene, time=0.0, ...)``: one picture (or, with ``duration``, an animated GIF or
  an mp4) that stays in the saved notebook; needs no Jupyter package.

Importing this module imports neither Jupyter nor Vulkan; ``import vkengine`` does not
import it at all.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import EngineError

if TYPE_CHECKING:
    from .still import Picture
    from .widget import Viewer

#: What the widget needs beyond the engine, and the line that installs it.
NOTEBOOK_PACKAGES = ("jupyter_rfb", "ipywidgets")
INSTALL = "pip install 'vkengine[notebook]'"


def one_line_errors() -> None:
    """In IPython (a Jupyter kernel), show the engine's errors as their one line rather
    than a traceback, as the command line does; a handler of the user's own is kept."""
    import sys

    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    if shell is None or getattr(shell, "custom_exceptions", ()) != ():
        return

    def handler(self: object, etype: type, value: BaseException, tb: object,
                tb_offset: object = None) -> list[str]:
        line = f"{etype.__name__}: {value}"
        show = getattr(self, "_showtraceback", None)   # the kernel's error output
        if show is not None:
            show(etype, value, [line])
        else:
            print(line, file=sys.stderr)
        return [line]

    shell.set_custom_exc((EngineError,), handler)


def missing_packages() -> list[str]:
    """Those of ``NOTEBOOK_PACKAGES`` that cannot be imported."""
    import importlib.util

    return [name for name in NOTEBOOK_PACKAGES if importlib.util.find_spec(name) is None]


def view(scene: object, size: tuple[int, int] | None = None, **kwargs: Any) -> Viewer:
    """An interactive view of ``scene`` (a path, a string of XML, a ``Scene``) in the cell.

    ``size`` (width, height) is the starting size of the cell's picture (default: the
    scene's window, made smaller to fit 800x500); the frame follows the cell's size when resized.
    Keywords: ``time`` (start, s), ``play`` (start running), ``fps`` (the step of [ and ]),
    ``watch`` (reload a file that changes), ``quality`` (JPEG quality while moving),
    ``moving_scale`` and ``moving_quality`` (the size, as a part of the cell's, and the JPEG
    quality of the frames drawn while a mouse button is held: default 0.5 and ``quality``;
    the frame at the release is full size), ``renderer`` or ``device``, and the render
    options of ``vkengine.render``.
    """
    one_line_errors()
    missing = missing_packages()
    if missing:
        raise EngineError(f"vkengine.notebook.view() needs {' and '.join(missing)}, which "
                          f"{'is' if len(missing) == 1 else 'are'} not installed: {INSTALL}")
    from .widget import Viewer

    return Viewer(scene, size, **kwargs)


def show(scene: object, time: float = 0.0, size: tuple[int, int] | None = None,
         **kwargs: Any) -> Picture:
    """``scene`` at scene time ``time`` as a picture the notebook displays and keeps; with
    ``duration=`` seconds an animation (``format="gif"`` or ``"mp4"``) at ``fps``."""
    one_line_errors()
    from .still import show as _show

    return _show(scene, time, size, **kwargs)


def close_all() -> None:
    """Close every open view and the kernel's shared Vulkan context."""
    from .shared import close_all as _close_all

    _close_all()


__all__ = ["INSTALL", "NOTEBOOK_PACKAGES", "close_all", "missing_packages", "one_line_errors",
           "show", "view"]
