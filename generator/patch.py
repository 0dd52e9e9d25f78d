"""Bezier patch files (the course's .patch format) and their tessellation.

File format (text)::

    P                       number of patches
    i0, i1, ..., i15        P lines: 16 control point indices per patch (row-major 4x4)
    K                       number of control points
    x, y, z                 K lines: one control point each

Patch control point ``4*i + j`` is P_ij; the surface is
``p(u, v) = sum_ij B_i(u) B_j(v) P_ij`` with the cubic Bernstein basis, i.e. the
course's ``U M P M^T V^T`` with u along i and v along j.

Files as the students' own readers took them are read too, each with one note (the
``notes`` list of ``read_patch_file``; the generator prints them as warnings): comments
(``//`` or ``#`` to the end of a line), extra separators (spaces, semicolons, doubled or
trailing commas), and a point section with one point more (ignored) or one fewer (read as far
as every index is in range) than its count declares.
"""

from __future__ import annotations

import os
import re

import numpy as np

from ._grid import (
    FLOAT32_MAX,
    check_count,
    check_vertex_budget,
    float32_coordinates,
    grid_triangles,
)
from .errors import ModelError, UsageError, quote
from .inputs import read_input
from .mesh import Mesh

#: Offsets tried, in order, when the tangents cross to zero at a vertex (a
#: patch edge collapsed to a point, as at the teapot's lid knob and bottom):
#: the normal is taken a little way inside the patch, where it is defined and
#: (to within the offset) equal to the limit normal at the degenerate point.
_DEGENERATE_OFFSETS = (1e-4, 1e-3, 1e-2, 1e-1)


def read_patch_file(path: str | os.PathLike[str], notes: list[str] | None = None
                    ) -> np.ndarray:
    """Parse a .patch file into control points, (P, 4, 4, 3) float64 (P patches, P_ij xyz).

    Raises ModelError("path:line: what is wrong") for malformed content and
    ModelError("path: ...") when the file cannot be read. Every count is checked
    against the lines the file has before anything is allocated for it, indices
    may be integers of any size (too large is out of range, not an overflow) and
    coordinates must fit float32, the model file's type. Quoted text is cut short.
    What the students' readers tolerated (module docs) is read, with one line each
    appended to ``notes`` (``path:line: what``).
    """
    name = os.fspath(path)
    try:
        text = read_input(name, "patch").decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ModelError(f"{name}: cannot read patch file: {reason}") from None
    lines = _Lines(name, text)
    patches = _read_indices(lines)
    n_points_line = lines.next_line_number()
    points, point_lines = _read_points(lines)
    if lines.pos == len(lines.items) - 1 and len(lines.fields(lines.items[-1])) == 3:
        no, _ = lines.items[-1]
        lines.note(no, f"one control point more than the {len(points):,} declared on line "
                   f"{n_points_line}: ignored, as the course's readers read only as many as "
                   "declared")
        lines.pos += 1
    if lines.pos < len(lines.items):
        no, _ = lines.items[lines.pos]
        raise ModelError(f"{name}:{no}: unexpected data after the last control point")
    _check_range(name, points, point_lines)
    out_of_range = np.argwhere(patches >= len(points))
    if out_of_range.size:
        bad_patch, col = (int(i) for i in out_of_range[0])
        no, ln = lines.items[1 + bad_patch]
        raise ModelError(
            f"{name}:{no}: control point index "
            f"{quote(lines.fields((no, ln))[col], quoted=False)} "
            f"out of range (the file has {len(points)} points, declared on line {n_points_line})"
        )
    control: np.ndarray = points[patches].reshape(len(patches), 4, 4, 3)
    if notes is not None:
        notes += lines.notes
    return control


_COMMENT = re.compile(r"//|#")
_SEPARATORS = re.compile(r"[\s,;]+")


class _Lines:
    """The non-blank lines of a .patch file with their real line numbers, read in order
    (comments removed); ``notes``: what was read as the students' readers read it."""

    def __init__(self, name: str, text: str) -> None:
        self.name = name
        self.notes: list[str] = []
        all_lines = text.splitlines()
        self.items = []
        commented = 0
        for no, ln in enumerate(all_lines, 1):
            found = _COMMENT.search(ln)
            if found is not None:
                commented = commented or no
                ln = ln[:found.start()]
            if ln.strip():
                self.items.append((no, ln.strip()))
        if commented:
            self.note(commented, "comments (// or #) ignored, from this line on")
        self.last_line = len(all_lines)
        self.pos = 0
        self.loose = 0

    def note(self, no: int, what: str) -> None:
        self.notes.append(f"{self.name}:{no}: {what}")

    def fields(self, item: tuple[int, str]) -> list[str]:
        """The values of a line: separated by commas as the course writes them, or, as
        the students' readers took them, by spaces, semicolons and doubled or trailing
        commas (one note for the file, at the first such line)."""
        no, ln = item
        tidy = [f.strip() for f in ln.split(",")]
        if all(f and not _SEPARATORS.search(f) for f in tidy):
            return tidy
        loose = [f for f in _SEPARATORS.split(ln) if f]
        if not self.loose and loose:
            self.loose = no
            self.note(no, "values separated by spaces, semicolons or extra commas: read as "
                      "the values between them")
        return loose

    def next_line_number(self) -> int:
        return self.items[self.pos][0] if self.pos < len(self.items) else self.last_line + 1

    def take(self, what: str) -> tuple[int, str]:
        if self.pos >= len(self.items):
            raise ModelError(f"{self.name}:{self.last_line + 1}: unexpected end of file, "
                             f"expected {what}")
        item = self.items[self.pos]
        self.pos += 1
        return item

    def count(self, what: str, short: bool = False) -> int:
        """A count line; each counted item is one of the lines that follow. ``short``:
        the file may have one line fewer than the count (the caller reads what is there)."""
        no, ln = self.take(what)
        values = self.fields((no, ln))
        if len(values) == 1:
            ln = values[0]
        try:
            value = int(ln)
        except ValueError:  # also a number of more than 4300 digits
            if self.pos == 1 and not ln.lstrip("+-").isdigit():
                # not even a count first: no patch file, and its text is not quoted
                raise ModelError(f"{self.name}:{no}: not a patch file (its first line is "
                                 f"not {what})") from None
            raise ModelError(f"{self.name}:{no}: expected {what}, got {quote(ln)}") from None
        if value < 1:
            raise ModelError(f"{self.name}:{no}: {what} must be at least 1, got {quote(ln)}")
        # Each item is one line, so a count beyond the lines left (10^12 patches in a
        # small file) is refused here, before it sizes an array.
        left = len(self.items) - self.pos
        if value > left and not (short and value == left + 1):
            many = f"{value:,}" if value < 10**18 else quote(ln)
            raise ModelError(
                f"{self.name}:{no}: {what} is {many}, but the file has only "
                f"{max(left, 0):,} more lines for them"
            )
        return value


def _read_indices(lines: _Lines) -> np.ndarray:
    """The patch count and the patches' control point indices, (P, 16) int64."""
    name = lines.name
    n_patches = lines.count("the number of patches")
    # Indices beyond the file's line count cannot name a point (each point is a line);
    # they are stored as that bound, and the line is read again for the message.
    too_big = len(lines.items)
    patches = np.empty((n_patches, 16), dtype=np.int64)
    for p in range(n_patches):
        no, ln = lines.take(f"patch {p + 1} of {n_patches} (16 indices)")
        fields = lines.fields((no, ln))
        if len(fields) != 16:
            raise ModelError(
                f"{name}:{no}: a patch needs 16 control point indices, got {len(fields)}"
            )
        row = []
        for f in fields:
            try:
                index = int(f)
            except ValueError:
                # More digits than int() converts: out of range whatever the file holds.
                if f.isascii() and f.isdigit():
                    index = too_big
                else:
                    raise ModelError(
                        f"{name}:{no}: control point indices must be integers, got {quote(f)}"
                    ) from None
            if index < 0:
                raise ModelError(f"{name}:{no}: negative control point index {quote(f)}")
            row.append(min(index, too_big))
        patches[p] = row
    return patches


def _read_points(lines: _Lines) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """The control point count and the points, (K, 3) float64, with their lines."""
    name = lines.name
    count_line = lines.next_line_number()
    declared = lines.count("the number of control points", short=True)
    n_points = min(declared, len(lines.items) - lines.pos)
    if n_points < declared:
        lines.note(count_line, f"{declared:,} control points declared, {n_points:,} given: "
                   "read as far as every index is in range, as the course's readers did")
    points = np.empty((n_points, 3), dtype=np.float64)
    for k in range(n_points):
        no, ln = lines.take(f"control point {k + 1} of {n_points} (x, y, z)")
        fields = lines.fields((no, ln))
        if len(fields) != 3:
            raise ModelError(f"{name}:{no}: a control point needs 3 coordinates, got {len(fields)}")
        try:
            points[k] = [float(f) for f in fields]
        except ValueError:
            raise ModelError(f"{name}:{no}: coordinates must be numbers, got {quote(ln)}") from None
    return points, lines.items[lines.pos - n_points : lines.pos]


def _check_range(name: str, points: np.ndarray, point_lines: list[tuple[int, str]]) -> None:
    """Model files hold float32: a coordinate beyond it (or inf, nan) cannot be written."""
    bad = np.flatnonzero(~(np.abs(points) <= FLOAT32_MAX).all(axis=1))
    if bad.size:
        no, ln = point_lines[int(bad[0])]
        raise ModelError(
            f"{name}:{no}: coordinates must be finite and at most {FLOAT32_MAX:.8g} in "
            f"magnitude (the float32 range of model files), got {quote(ln)}"
        )


def _bernstein(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Bernstein basis and its derivative at parameters t (n,): two (n, 4) float64."""
    s = 1.0 - t
    basis = np.stack([s**3, 3 * t * s**2, 3 * t**2 * s, t**3], axis=1)
    deriv = np.stack([-3 * s**2, 3 * s * (1 - 3 * t), 3 * t * (2 - 3 * t), 3 * t**2], axis=1)
    return basis, deriv


def _tangent_cross(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """dp/dv x dp/du at pointwise parameters: control (K,4,4,3), u, v (K,) -> (K, 3)."""
    bu, du = _bernstein(u)
    bv, dv = _bernstein(v)
    tu = np.einsum("ki,kj,kijc->kc", du, bv, control)
    tv = np.einsum("ki,kj,kijc->kc", bu, dv, control)
    return np.cross(tv, tu)


def bezier_patches(control: np.ndarray, tessellation: int) -> Mesh:
    """Tessellate bicubic Bezier patches, all at once.

    Args:
        control: (P, 4, 4, 3) control points, as returned by read_patch_file.
        tessellation: T >= 1 divisions per patch side.

    Returns a Mesh with P*(T+1)^2 vertices and 2*P*T^2 triangles; each patch has
    its own grid (vertices are not merged across patches). Vertex (u, v) has
    texture (1-u, 1-v) and normal normalise(dp/dv x dp/du) (the course's
    tangentV x tangentU, outward for the teapot); where that cross product
    vanishes the normal is taken slightly inside the patch, so it is never
    NaN or zero. Triangles are counter-clockwise seen from the normal side.
    """
    t = check_count("TESSELLATION", tessellation, 1)
    control = np.asarray(control, dtype=np.float64)
    if control.ndim != 4 or control.shape[1:] != (4, 4, 3):
        raise ValueError(f"control points must have shape (P, 4, 4, 3), got {control.shape}")
    if not (np.abs(control) <= FLOAT32_MAX).all():
        # read_patch_file reports this with the line; here it is a caller's array.
        raise UsageError(
            f"control points must be finite and at most {FLOAT32_MAX:.8g} in magnitude"
        )
    n_patches = control.shape[0]
    g = t + 1
    check_vertex_budget(n_patches * g * g)

    params = np.linspace(0.0, 1.0, g)
    basis, deriv = _bernstein(params)
    # (P, T+1, T+1, 3): axis 1 is u (along control index i), axis 2 is v.
    pos = np.einsum("ai,bj,pijc->pabc", basis, basis, control, optimize=True)
    # The normal's direction does not depend on the patch's size, so the tangents are
    # taken of each patch scaled to extent 1: a cross product of 1e-300-sized tangents
    # would underflow to zero and one of 1e200-sized ones overflow to inf.
    extent = np.ptp(control.reshape(n_patches, -1, 3), axis=1).max(axis=1)
    unit = control / np.where(extent > 0.0, extent, 1.0)[:, None, None, None]
    tan_u = np.einsum("ai,bj,pijc->pabc", deriv, basis, unit, optimize=True)
    tan_v = np.einsum("ai,bj,pijc->pabc", basis, deriv, unit, optimize=True)
    nrm = np.cross(tan_v, tan_u).reshape(-1, 3)

    # A cross product this small (the patch's size being 1) means a vanishing
    # tangent (degenerate edge), not a genuinely tiny patch.
    length = np.linalg.norm(nrm, axis=1)
    bad = np.flatnonzero(length <= 1e-10)
    uu = np.broadcast_to(params[None, :, None], (n_patches, g, g)).reshape(-1)
    vv = np.broadcast_to(params[None, None, :], (n_patches, g, g)).reshape(-1)
    for eps in _DEGENERATE_OFFSETS:
        if bad.size == 0:
            break
        # Step toward the patch centre in both parameters.
        u = uu[bad] + eps * np.sign(0.5 - uu[bad])
        v = vv[bad] + eps * np.sign(0.5 - vv[bad])
        fixed = _tangent_cross(unit[bad // (g * g)], u, v)
        nrm[bad] = fixed
        length[bad] = np.linalg.norm(fixed, axis=1)
        bad = bad[length[bad] <= 1e-10]
    if bad.size:
        # Only a patch collapsed to a line or point gets here; any unit vector
        # is as right as another, and it keeps the normals finite.
        nrm[bad] = (0.0, 1.0, 0.0)
        length[bad] = 1.0
    nrm /= length[:, None]

    uv = np.empty((g, g, 2))
    uv[:, :, 0] = 1.0 - params[:, None]
    uv[:, :, 1] = 1.0 - params[None, :]
    uvs = np.broadcast_to(uv[None], (n_patches, g, g, 2)).reshape(-1, 2)

    # Grid columns follow v and rows follow u, so the template's winding faces
    # d/dv x d/du, the same side as the normal.
    local = grid_triangles(t, t, g)
    offsets = (np.arange(n_patches, dtype=np.uint32) * np.uint32(g * g))[:, None, None]
    indices = (local[None, :, :] + offsets).reshape(-1, 3)
    return Mesh(
        # A convex combination of the control points, so within their (float32) range.
        positions=float32_coordinates(pos.reshape(-1, 3), ("control points",)),
        normals=nrm,
        uvs=uvs,
        indices=indices,
    )


def patch(source: str | os.PathLike[str] | np.ndarray, tessellation: int,
          notes: list[str] | None = None) -> Mesh:
    """Tessellate a patch file (path) or already parsed control points (P, 4, 4, 3);
    ``notes`` as ``read_patch_file``'s."""
    if isinstance(source, np.ndarray):
        return bezier_patches(source, tessellation)
    check_count("TESSELLATION", tessellation, 1)
    return bezier_patches(read_patch_file(source, notes), tessellation)
