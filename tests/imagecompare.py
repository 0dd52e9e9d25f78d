"""Image comparison used by the conformance tests (numpy only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of an (H, W, C) float array, edges clamped."""
    radius = int(np.ceil(3 * sigma))
    x = np.arange(-radius, radius + 1)
    k = np.exp(-(x ** 2) / (2 * sigma ** 2))
    k /= k.sum()
    out = img.astype(np.float64)
    for axis in (0, 1):
        pad = [(0, 0)] * out.ndim
        pad[axis] = (radius, radius)
        padded = np.pad(out, pad, mode="edge")
        acc = np.zeros_like(out)
        n = out.shape[axis]
        for i, w in enumerate(k):
            acc += w * np.take(padded, np.arange(i, i + n), axis=axis)
        out = acc
    return out


def max_filter(mask: np.ndarray, size: int) -> np.ndarray:
    r = size // 2
    padded = np.pad(mask, r, mode="constant")
    out = np.zeros_like(mask)
    h, w = mask.shape
    for dy in range(size):
        for dx in range(size):
            out |= padded[dy:dy + h, dx:dx + w]
    return out


def crop_client(screenshot: np.ndarray, width: int, height: int, x: int = 1,
                y: int = 31) -> np.ndarray:
    """The window's client area (the course screenshots are whole windows).

    The client area starts at (1, 31) behind a one-pixel border; a screenshot cut
    without its left border (test_2_4.png is 513 wide) starts at x = 0.
    """
    if screenshot.shape[1] < width + 2:
        x = 0
    return screenshot[y:y + height, x:x + width, :3]


def compare(render: np.ndarray, reference: np.ndarray, sigma: float = 1.5) -> tuple[float, float]:
    """(mean absolute RGB difference 0..255, IoU of dilated non-black masks)."""
    h = min(render.shape[0], reference.shape[0])
    a = gaussian_blur(render[:h, :, :3], sigma)
    b = gaussian_blur(reference[:h, :, :3], sigma)
    mae = float(np.abs(a - b).mean())
    luma = np.array([0.299, 0.587, 0.114])
    ma = max_filter(a @ luma > 20, 5)
    mb = max_filter(b @ luma > 20, 5)
    union = (ma | mb).sum()
    iou = float((ma & mb).sum() / union) if union else 1.0
    return mae, iou


def side_by_side(path: Path, render: np.ndarray, reference: np.ndarray) -> None:
    """Render | reference | amplified difference, for a failing comparison."""
    from PIL import Image

    h = min(render.shape[0], reference.shape[0])
    r, f = render[:h, :, :3].astype(np.int16), reference[:h, :, :3].astype(np.int16)
    diff = np.clip(np.abs(r - f) * 4, 0, 255)
    img = np.concatenate([r, f, diff], axis=1).astype(np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img, "RGB").save(path)
