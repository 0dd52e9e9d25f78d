"""Vectorised building blocks shared by the primitives: argument checks and index templates."""

from __future__ import annotations

import contextlib
import contextvars
import math
from collections.abc import Iterator, Sequence

import numpy as np

from .errors import UsageError, quote

#: Largest vertex count a primitive may be asked for. 50 M vertices is 1.6 GB of
#: vertex data; beyond that a typo (an extra zero) would exhaust memory instead
#: of giving a clear error.
MAX_VERTICES = 50_000_000

#: The largest float32, 3.4028235e38: model files store float32, so no coordinate
#: may exceed it. Lengths are refused from there on, which also keeps every
#: float64 intermediate of the primitives (at most a few times a length, or a
#: length squared in a patch's normal) far from float64 overflow.
FLOAT32_MAX = float(np.finfo(np.float32).max)


def _shown(value: object) -> str:
    """An argument as an error message shows it: repr, cut short (a 1 MB argument stays a
    short line; an integer of thousands of digits is given by its magnitude)."""
    if isinstance(value, int) and abs(value) >= 10**18:
        return f"about 10^{int((abs(value).bit_length() - 1) * math.log10(2))}"
    return quote(value) if isinstance(value, str) else quote(repr(value), quoted=False)


def check_length(name: str, value: float | str) -> float:
    """Return ``value`` (a number or its text) as float if it is finite, > 0 and below
    FLOAT32_MAX, else raise UsageError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        v = math.nan
    if not (0.0 < v < FLOAT32_MAX):  # also false for nan
        raise UsageError(
            f"{name} must be a positive number below {FLOAT32_MAX:.8g} (got {_shown(value)})"
        )
    return v


def check_count(name: str, value: int | float | str, minimum: int) -> int:
    """Return ``value`` as int if it is an integer >= ``minimum``, else raise UsageError.

    Text is accepted as the command line gives it, including "10.0" (some scripts
    write counts that way) but not "10.5".
    """
    number = value
    if isinstance(value, str):
        try:
            number = int(value)
        except ValueError:
            if value.strip().isascii() and value.strip().isdigit():
                # More digits than int() converts (4300): an integer, just far too large.
                raise UsageError(f"{name} is far too large (got {_shown(value)})") from None
            try:
                number = float(value)
            except ValueError:
                number = math.nan
    if isinstance(number, float) and number.is_integer():  # inf and nan are not
        number = int(number)
    if isinstance(number, bool) or not isinstance(number, (int, np.integer)) or number < minimum:
        raise UsageError(f"{name} must be an integer >= {minimum} (got {_shown(value)})")
    return int(number)


class Allowance:
    """What a caller still allows (``vertex_allowance``): ``left`` vertices; ``refused``
    becomes the vertex count of a mesh refused for it."""

    def __init__(self, left: int) -> None:
        self.left = left
        self.refused = 0


#: The caller's allowance, None: only MAX_VERTICES.
_ALLOWANCE: contextvars.ContextVar[Allowance | None] = contextvars.ContextVar(
    "generator_vertex_allowance", default=None)


@contextlib.contextmanager
def vertex_allowance(vertices: int) -> Iterator[Allowance]:
    """Within the block a mesh of more than ``vertices`` vertices is refused, like one over
    MAX_VERTICES, before anything is allocated (``vkengine models``: what is left of the
    run's total); the ``Allowance`` yielded says whether one was."""
    allowance = Allowance(vertices)
    token = _ALLOWANCE.set(allowance)
    try:
        yield allowance
    finally:
        _ALLOWANCE.reset(token)


def check_vertex_budget(vertices: int) -> None:
    """Refuse meshes above MAX_VERTICES (or the caller's allowance) before any array is
    allocated."""
    many = f"{vertices:,}" if vertices < 10**18 else _shown(vertices)
    if vertices > MAX_VERTICES:
        raise UsageError(
            f"the requested mesh would have {many} vertices, more than the limit "
            f"of {MAX_VERTICES:,}; use fewer divisions/slices/stacks"
        )
    allowance = _ALLOWANCE.get()
    if allowance is not None and vertices > allowance.left:
        allowance.refused = vertices
        raise UsageError(f"the requested mesh would have {many} vertices, more than the "
                         f"{allowance.left:,} left of this run's total")


def float32_coordinates(values: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """``values`` (float64, any shape) as float32; UsageError naming ``names`` (the
    arguments that scale the model) when a value is not finite in float32.

    The one place where a primitive's or patch's evaluated positions become the
    file's float32: the check is on the result, so a sum of lengths that is too
    large (a torus of radii 3e38 and 2e38) is caught as well as a single one.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below
        out = values.astype(np.float32)
    if not np.isfinite(out).all():
        largest = float(np.max(np.abs(values), initial=0.0))  # nan propagates, silently
        raise UsageError(
            f"{' and '.join(names)} too large: the model's coordinates reach {largest:.4g}, "
            f"beyond the float32 range of model files ({FLOAT32_MAX:.8g})"
        )
    return out


def grid_triangles(rows: int, cols: int, stride: int, offset: int = 0) -> np.ndarray:
    """Triangles of a grid of ``rows`` x ``cols`` quads.

    Vertex (r, c) has index ``offset + r * stride + c``. Each quad is split along its
    (r, c+1)-(r+1, c) diagonal into (r,c)(r,c+1)(r+1,c) and (r,c+1)(r+1,c+1)(r+1,c),
    counter-clockwise seen from the side of ``d/dc x d/dr`` (the column direction
    crossed with the row direction). That diagonal is the course engine's: its
    wireframe screenshots show it. Returns (rows*cols*2, 3) uint32.
    """
    base = (
        np.arange(rows, dtype=np.uint32)[:, None] * np.uint32(stride)
        + np.arange(cols, dtype=np.uint32)[None, :]
        + np.uint32(offset)
    )
    s = np.uint32(stride)
    one = np.uint32(1)
    tri = np.empty((rows, cols, 2, 3), dtype=np.uint32)
    tri[:, :, 0, 0] = base
    tri[:, :, 0, 1] = base + one
    tri[:, :, 0, 2] = base + s
    tri[:, :, 1, 0] = base + one
    tri[:, :, 1, 1] = base + s + one
    tri[:, :, 1, 2] = base + s
    return tri.reshape(-1, 3)


def flipped(tris: np.ndarray) -> np.ndarray:
    """Reverse the winding of (M, 3) triangles (swap the last two corners)."""
    return np.ascontiguousarray(tris[:, [0, 2, 1]])
