"""The Python API: ``render(path, time=0.0, size=None, ...) -> (H, W, 4) uint8``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import EngineError


def write_png(path: str | Path, rgba: np.ndarray) -> Path:
    """Write (H, W, 4) uint8 pixels to ``path`` atomically (no half-written file)."""
    from PIL import Image

    from generator import atomic_writer

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_writer(path) as fh:
            Image.fromarray(np.ascontiguousarray(rgba), "RGBA").save(fh, format="PNG")
    except OSError as exc:
        raise EngineError(f"{path}: cannot write PNG ({exc.strerror or exc})") from None
    return path


def render(path: str | Path, time: float = 0.0, size: tuple[int, int] | None = None, *,
           axes: bool = False, paths: bool = False, shading: str = "phong",
           polygon: str | None = None, samples: int | None = None,
           device: str | None = None) -> np.ndarray:
    """Render the scene file at ``path`` for scene time ``time`` (seconds).

    ``size`` is (width, height); default the scene's window. ``samples`` is the MSAA count
    (default 4 on a GPU, 1 on lavapipe). Returns (H, W, 4) uint8 RGBA.
    Raises ``EngineError`` (one-line message) for bad scenes, models or devices.
    """
    from .gpu.context import create_context
    from .rendering.offscreen import OffscreenRenderer
    from .rendering.renderer import RenderOptions
    from .rendering.resources import ModelPrefetch
    from .scene import load_scene

    scene = load_scene(path)
    width, height = size or (scene.width, scene.height)
    opts = RenderOptions(shading=shading, axes=axes, paths=paths, polygon=polygon,
                         samples=samples)
    prefetch = ModelPrefetch(scene.model_files)
    ctx, _ = create_context(device=device)
    try:
        with OffscreenRenderer(ctx, scene, width, height, opts, prefetch) as off:
            return off.draw(time, read=True)
    finally:
        ctx.destroy()
