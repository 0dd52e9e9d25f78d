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


def missing_packages() -> list[str]:
    """Those of ``NOTEBOOK_PACKAGES`` that cannot be imported."""
    import importlib.util

    return [name for name in NOTEBOOK_PACKAGES if importlib.util.find_spec(name) is None]


def view(scene: object, size: tuple[int, int] | None = None, **kwargs: Any) -> Viewer:
    """An interactive view of ``scene`` (a path, a string of XML, a ``Scene``) in the cell.

    ``size`` (width, height) is the starting size of the cell's picture (default: the
    scene's window fitted to 800x500); the frame follows the cell's size when resized.
    Keywords: ``time`` (start, s), ``play`` (start running), ``fps`` (the step of [ and ]),
    ``watch`` (reload a file that changes), ``quality`` (JPEG quality while moving),
    ``renderer`` or ``device``, and the render options of ``vkengine.render``.
    """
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
    from .still import show as _show

    return _show(scene, time, size, **kwargs)


def close_all() -> None:
    """Close every open view and the kernel's shared Vulkan context."""
    from .shared import close_all as _close_all

    _close_all()


__all__ = ["INSTALL", "NOTEBOOK_PACKAGES", "close_all", "missing_packages", "show", "view"]
