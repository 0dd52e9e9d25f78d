"""What the window shows its frames through: the presenter (present.py) and the images
drawn into (``Targets``), rebuilt at the window's framebuffer size when it changes."""

from __future__ import annotations

from ..errors import EngineError
from ..gpu.context import Context
from ..log import child
from ..rendering.overlay import Overlay
from ..rendering.renderer import SceneRenderer
from .handles import Glfw, GlfwWindow
from .present import Presenter, PresentImages
from .targets import Targets

_log = child(__name__)


class Screen:
    """The presenter and the current ``Targets`` of one window.

    ``resized``: the framebuffer changed size (or could not be drawn into yet), so the
    targets are rebuilt before the next frame.
    """

    def __init__(self, ctx: Context, glfw: Glfw, window: GlfwWindow | None,
                 presenter: Presenter) -> None:
        self.ctx, self.glfw, self.window, self.presenter = ctx, glfw, window, presenter
        self.targets: Targets | None = None
        self.resized = True
        self._said_clamped = False

    @property
    def format(self) -> int:
        """The colour format of the images drawn into."""
        return self.presenter.format

    @property
    def layout(self) -> int:
        """The layout render passes leave the window's images in."""
        return self.presenter.final_layout

    def recreate(self, renderer: SceneRenderer, overlay: Overlay) -> bool:
        """(Re)build the swapchain at the framebuffer's size; False while minimised."""
        w, h = self.glfw.get_framebuffer_size(self.window)
        if w == 0 or h == 0:
            return False
        limit = self.ctx.max_target_size
        if w > limit[0] or h > limit[1]:
            self._clamp_window(w, h, limit)
            self.resized = True   # drawn again once the window has the smaller size
            return False
        self.presenter.drain()
        self.ctx.wait_idle()
        old = self.targets
        if old is not None:
            old.destroy(keep_swapchain=True)
        sc = self.presenter.swapchain(w, h, old.swapchain if old else None)
        self.targets = self._targets(renderer, overlay, sc)
        self.resized = False
        return True

    def detach(self) -> None:
        """A reload, first: destroy what is made for the old renderer's render pass, and
        keep the swapchain for ``attach``."""
        if self.targets is not None:   # None while no images could be made yet (minimised)
            self.targets.destroy(keep_swapchain=True)

    def attach(self, renderer: SceneRenderer, overlay: Overlay) -> None:
        """A reload, last: the targets of ``renderer``'s render pass, same swapchain."""
        if self.targets is not None:
            self.targets = self._targets(renderer, overlay, self.targets.swapchain)

    def current(self) -> Targets:
        """The targets being drawn into (there are some once a frame could be drawn)."""
        if self.targets is None:
            raise EngineError("the window has no images to draw into yet (minimised?)")
        return self.targets

    def destroy_targets(self) -> None:
        if self.targets is not None:
            self.targets.destroy()

    def _targets(self, renderer: SceneRenderer, overlay: Overlay,
                 sc: PresentImages) -> Targets:
        return Targets(self.ctx, renderer, overlay, sc, self.presenter.semaphores)

    def _clamp_window(self, width: int, height: int, limit: tuple[int, int]) -> None:
        """Shrink a window resized past the device's largest image (16384 on lavapipe)
        back to it; said once per window."""
        size = (min(width, limit[0]), min(height, limit[1]))
        if not self._said_clamped:
            self._said_clamped = True
            _log.warning("the window was resized to %sx%s; %s renders at most %sx%s, so it "
                         "is kept at %sx%s", width, height, self.ctx.device_name, *limit,
                         *size)
        self.glfw.set_window_size(self.window, *size)


__all__ = ["Screen"]
