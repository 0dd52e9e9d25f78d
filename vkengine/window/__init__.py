"""The windowed engine: a GLFW window, its swapchain and the interactive controls.

The same ``SceneRenderer`` that draws offscreen draws here, into the window's images, with
two frames in flight. One module per job:

* ``app``: ``WindowApp``, which owns the Vulkan objects and runs the frame loop (it
  submits each frame and hands it to the presenter), ``run_window`` and ``WindowOptions``;
* ``present``: the ``Presenter`` protocol and the Vulkan swapchain's presenter; ``shm``:
  the X shared-memory presenter, imported only for an X11 window (with ``gpu/xshm.py``);
  ``choose``: ``choose_presenter``, which picks one of the two;
* ``targets``: what is sized to the window's images, rebuilt on resize;
* ``input``: GLFW callbacks to camera, clock and toggles, and what each key does, through
  ``WindowActions`` (the protocol ``WindowApp`` meets: no import of the app back);
* ``reload``: live editing (the scene's files polled, the scene reloaded when they change);
* ``title``: the title bar (frames/s and errors), the overlay's text, ``--frames`` timings;
* ``screenshot``: where S saves, and the read-back of a window image;
* ``xdisplay``: a window or display taken away from outside ends the program with one line
  (X11 only, imported there); ``wayland``: the Wayland runtime check (imported there);
* ``handles``: the names of GLFW's and cffi's objects in signatures.
"""

from __future__ import annotations

from .app import WindowApp, WindowOptions, run_window
from .choose import choose_presenter
from .present import Presenter, PresentImages, WsiPresenter
from .reload import ReloadWatcher, scene_files
from .screenshot import ScreenshotFolder

__all__ = ["PresentImages", "Presenter", "ReloadWatcher", "ScreenshotFolder", "WindowApp",
           "WindowOptions", "WsiPresenter", "choose_presenter", "run_window", "scene_files"]
