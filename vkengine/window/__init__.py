"""The windowed engine: a GLFW window, its swapchain and the interactive controls.

The same ``SceneRenderer`` that draws offscreen draws here, into the window's images, with
two frames in flight. One module per job:

* ``app``: ``WindowApp``, which owns the Vulkan objects and runs the frame loop (it
  submits each frame and hands it to the presenter), ``run_window`` and ``WindowOptions``;
* ``present``: the ``Presenter`` protocol, the Vulkan swapchain's presenter and
  ``choose_presenter``; ``shm``: the X shared-memory presenter, imported only for an X11
  window (with ``gpu/xshm.py``);
* ``targets``: what is sized to the window's images, rebuilt on resize;
* ``input``: GLFW callbacks to camera, clock and toggles, and what each key does;
* ``reload``: live editing (the scene's files polled, the scene reloaded when they change);
* ``title``: the title bar (frames/s and errors), the overlay's text, ``--frames`` timings;
* ``screenshot``: where S saves, and the read-back of a window image;
* ``xdisplay``: a window or display taken away from outside ends the program with one line
  (X11 only, imported there);
* ``handles``: the names of GLFW's and cffi's objects in signatures.
"""

from __future__ import annotations

from .app import WindowApp, WindowOptions, run_window
from .present import Presenter, PresentImages, WsiPresenter, choose_presenter
from .reload import ReloadWatcher, scene_files
from .screenshot import ScreenshotFolder

__all__ = ["PresentImages", "Presenter", "ReloadWatcher", "ScreenshotFolder", "WindowApp",
           "WindowOptions", "WsiPresenter", "choose_presenter", "run_window", "scene_files"]
