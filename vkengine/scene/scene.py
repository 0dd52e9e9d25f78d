"""The loaded scene and its vectorised per-frame evaluation.

How a frame is computed (and why it is cheap). At load time the group tree is flattened into
"animated nodes", one per animated op (a timed rotate or a timed translate). Every matrix in
the tree is then one of:

* constant: a static subtree's world matrix (precomputed once), or
* ``W[node] @ C``: the world matrix of the nearest animated node above it, times the constant
  product of the static ops written after that node (precomputed once).

An animated node's own world matrix is ``W[parent node] @ P @ A(t)``, where ``P`` is the
constant product of the static ops between the two nodes and ``A(t)`` the op's matrix. Per
frame the evaluator therefore (1) builds every ``A(t)`` in two vectorised passes (all timed
rotates, all curves), (2) multiplies the few non-identity ``P`` in, (3) composes level by level
of the node tree, each level one batched ``np.matmul`` over a contiguous slice (nodes are
sorted by depth at load), and (4) gathers each instance's node matrix and multiplies its ``C``.
Very deep node trees (more than ``LEVEL_LOOP_MAX`` levels) are composed by pointer jumping
instead, ``log2(depth)`` batched products, so a 10,000-level chain costs milliseconds, not a
Python loop of 10,000 steps.

Two refinements, both measured on the 10,000-instance benchmark: a timed rotate written right
after a timed translate in the same group is fused into that curve's node (one node, not two:
the usual "orbit, then spin" group costs one composition), and the ops' own matrices are
computed in float32 (sin/cos and gathers are several times faster) while composition stays
float64 (deep trees use float64 throughout, where float32 rounding would accumulate).
All matrices are column-vector convention (``v' = M @ v``), row-major numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from vkengine.log import child
from vkengine.scene.curves import CatmullRom, CurveTable, align_rows
from vkengine.scene.program import (
    CURVE_KINDS,
    ROTATION_KINDS,
    InstanceSpec,
    NodeKind,
    NodeSpec,
    SceneProgram,
    build_program,
)
from vkengine.scene.types import Camera, Frame, Light, Material

# A scene's warnings, logged by ``Scene.log_warnings``.
_log = child("vkengine.scene")

LEVEL_LOOP_MAX = 48


class _Runs:
    """Writes values computed for a sorted index set into a node buffer.

    Nodes are sorted by (depth, kind), so each kind's nodes form a few contiguous runs and the
    writes are slice copies; many short runs (deep, mixed chains) use one fancy-index write.
    """

    def __init__(self, idx: np.ndarray) -> None:
        self.idx = idx
        self.runs: list[tuple[int, int, int, int]] = []
        if idx.size:
            breaks = np.flatnonzero(np.diff(idx) != 1) + 1
            starts = np.concatenate(([0], breaks)).tolist()
            ends = np.concatenate((breaks, [idx.size])).tolist()
            self.runs = [
                (int(idx[s]), int(idx[s]) + e - s, s, e) for s, e in zip(starts, ends, strict=True)
            ]
        self.fancy = len(self.runs) > 16

    def write(self, buf: np.ndarray, i: int, j: int, values: np.ndarray) -> None:
        """buf[idx, i, j] = values, values (len(idx),)."""
        if self.fancy:
            buf[self.idx, i, j] = values
            return
        for d0, d1, s0, s1 in self.runs:
            buf[d0:d1, i, j] = values[s0:s1]


def _mul3(a: list[np.ndarray], b: list[np.ndarray]) -> list[np.ndarray]:
    """Row-major 3x3 product of matrices given as nine (K,) entry arrays each."""
    return [
        a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
        for i in range(3)
        for j in range(3)
    ]


class Evaluator:
    """The numpy evaluator behind ``Scene.evaluate`` (module docs), built from the scene's
    program alone; what it precomputes is its own."""

    def __init__(self, program: SceneProgram) -> None:
        nodes = program.nodes
        k = program.node_count
        self.node_count = k
        self.parent = nodes["parent"].astype(np.int64)
        lev = nodes["level"]
        block = nodes["kind"]
        self.levels: list[tuple[int, int, np.ndarray]] = []
        if k:
            bounds = np.flatnonzero(np.diff(lev)) + 1
            starts = np.concatenate(([0], bounds))
            ends = np.concatenate((bounds, [k]))
            for lo, hi in zip(starts.tolist(), ends.tolist(), strict=True):
                self.levels.append((lo, hi, self.parent[lo:hi].copy()))
        self.deep = program.depth > LEVEL_LOOP_MAX
        # The ops' own matrices are computed in float32 (SIMD sin/cos and half-size gathers
        # make this several times faster) and composed in float64. Their rounding (~1e-7)
        # is below the float32 output's, except in very deep trees where it would add up
        # level after level: those stay float64 throughout.
        self.local_dtype = np.float64 if self.deep else np.float32

        pre = nodes["pre"]
        self.pre = pre
        ident = np.all(pre == np.eye(4), axis=(1, 2))
        self.pre_idx = np.flatnonzero(~ident)
        self.pre_mat = pre[self.pre_idx]

        self.runs = {b: _Runs(np.flatnonzero(block == b)) for b in NodeKind}

        self._prepare_animation(program)

        # The animated ops' matrices: identity everywhere except the entries rewritten per
        # frame, so the buffer is reused and only those entries are written.
        self.a_buf = np.tile(np.eye(4), (k, 1, 1))

        self._prepare_instances(program)
        self._cache: tuple[float, np.ndarray] | None = None

    def _prepare_animation(self, program: SceneProgram) -> None:
        """What a frame needs of the timed rotations and curves."""
        # Timed rotations (ROTATE nodes' own, and curve nodes' spins), kinds in
        # ROTATION_KINDS, each kind's rows contiguous and in node order (program docs).
        rotations = program.rotations
        self.rot_slice = {b: program.kind_rows(rotations, b) for b in ROTATION_KINDS}
        self.rot_count = int(rotations.shape[0])
        axis: np.ndarray = rotations["axis"].astype(self.local_dtype)
        x, y, z = axis[:, 0].copy(), axis[:, 1].copy(), axis[:, 2].copy()
        # Constant parts of Rodrigues' formula, so a frame does only the angle-dependent work.
        self.rot_axis = (x, y, z)
        self.rot_outer = (x * x, y * y, z * z, x * y, x * z, y * z)
        self.rot_freq = 1.0 / rotations["period"]

        # Curves, kinds in CURVE_KINDS; the aligned ones come first.
        curves = program.curves
        self.cr_slice = {b: program.kind_rows(curves, b) for b in CURVE_KINDS}
        self.cr_count = int(curves.shape[0])
        self.cr_aligned = int(np.count_nonzero(curves["align"]))
        self.cr_table = CurveTable(curves["seg_count"], curves["period"], program.segments,
                                   self.local_dtype)
        self.cr_freq = 1.0 / self.cr_table.period

    def _prepare_instances(self, program: SceneProgram) -> None:
        """What a frame needs to turn node worlds into instance worlds."""
        inst = program.instances
        n = int(inst.shape[0])
        self.instance_count = n
        inst_node = inst["node"].astype(np.int64)
        rel = inst["rel"]
        self.static_world = np.where((inst_node < 0)[:, None, None], rel, 0.0).astype(
            np.float32
        )
        dyn = np.flatnonzero(inst_node >= 0)
        self.dyn_all = dyn.shape[0] == n  # lets the per-frame code skip a scatter
        self.dyn_idx = dyn
        self.dyn_node = inst_node[dyn]
        dyn_rel = rel[dyn]
        # Most rel matrices are identity or a trailing scale: then an elementwise product
        # replaces the batched matrix product.
        diag = np.einsum("nii->ni", dyn_rel)
        is_diag = np.array_equal(dyn_rel, diag[:, :, None] * np.eye(4))
        # Stored expanded to (N, 4, 4): a broadcast over a length-4 axis is several times
        # slower than a flat elementwise product.
        self.dyn_rel_diag = (
            np.ascontiguousarray(np.broadcast_to(diag[:, None, :], dyn_rel.shape))
            if is_diag
            else None
        )
        self.dyn_rel_identity = is_diag and bool(np.all(diag == 1.0))
        self.dyn_rel = dyn_rel

    @property
    def animated(self) -> bool:
        return self.dyn_idx.size > 0

    def _rotation_rows(self, t: float) -> list[np.ndarray]:
        """All timed rotations at time t as nine (R,) entry arrays, row-major."""
        x, y, z = self.rot_axis
        xx, yy, zz, xy, xz, yz = self.rot_outer
        turns = t * self.rot_freq
        # Reduce to one turn first: angles stay small, so sin/cos stay accurate for large t.
        angle = ((turns - np.floor(turns)) * (2.0 * np.pi)).astype(self.local_dtype)
        c = np.cos(angle)
        s = np.sin(angle)
        k = 1.0 - c
        xyk, xzk, yzk = xy * k, xz * k, yz * k
        xs, ys, zs = x * s, y * s, z * s
        return [
            xx * k + c, xyk - zs, xzk + ys,
            xyk + zs, yy * k + c, yzk - xs,
            xzk - ys, yzk + xs, zz * k + c,
        ]  # fmt: skip

    def _write_rotation(self, a: np.ndarray, b: NodeKind, rows: list[np.ndarray]) -> None:
        runs = self.runs[b]
        for e in range(9):
            runs.write(a, e // 3, e % 3, rows[e])

    def _fill(self, t: float, a: np.ndarray) -> None:
        """Write every animated op's matrix at time t into the node buffer a (K, 4, 4)."""
        if self.rot_count:
            rot = self._rotation_rows(t)
            for b in (NodeKind.ROTATE, NodeKind.CURVE_SPIN):
                sl = self.rot_slice[b]
                if sl.stop > sl.start:
                    self._write_rotation(a, b, [r[sl] for r in rot])
        if not self.cr_count:
            return
        pos, der = self.cr_table.evaluate(t * self.cr_freq)
        for b in CURVE_KINDS:
            sl = self.cr_slice[b]
            if sl.stop > sl.start:
                for i in range(3):
                    self.runs[b].write(a, i, 3, pos[i][sl])
        if self.cr_aligned:
            na = self.cr_aligned
            align = align_rows(*(d[:na] if na < self.cr_count else d for d in der))
            sl = self.cr_slice[NodeKind.CURVE_ALIGN_SPIN]
            if sl.stop > sl.start:
                both = NodeKind.CURVE_ALIGN_SPIN
                spin = [r[self.rot_slice[both]] for r in rot]
                self._write_rotation(a, both, _mul3([e[sl] for e in align], spin))
            sl = self.cr_slice[NodeKind.CURVE_ALIGN]
            if sl.stop > sl.start:
                self._write_rotation(a, NodeKind.CURVE_ALIGN, [e[sl] for e in align])

    def node_worlds(self, t: float) -> np.ndarray:
        """World matrices of all animated nodes at time t, (K, 4, 4) float64."""
        cached = self._cache
        if cached is not None and cached[0] == t:
            return cached[1]
        a = self.a_buf
        self._fill(t, a)
        if self.pre_idx.size:
            b = a.copy()
            b[self.pre_idx] = np.matmul(self.pre_mat, a[self.pre_idx])
        else:
            b = a
        if self.deep:
            w = self._compose_jumping(b)
        else:
            w = np.empty_like(b)
            for lo, hi, par in self.levels:
                if par[0] < 0:  # level 0: no animated node above
                    w[lo:hi] = b[lo:hi]
                else:
                    np.matmul(np.take(w, par, axis=0), b[lo:hi], out=w[lo:hi])
        self._cache = (t, w)
        return w

    def _compose_jumping(self, b: np.ndarray) -> np.ndarray:
        # Invariant: w[i] = product of b over the nodes after anc[i] down to i. Each round
        # doubles the span, so depth D needs ceil(log2 D) rounds of batched products.
        w = b.copy()
        anc = self.parent.copy()
        sel = np.flatnonzero(anc >= 0)
        while sel.size:
            up = anc[sel]
            w[sel] = np.matmul(np.take(w, up, axis=0), np.take(w, sel, axis=0))
            anc[sel] = anc[up]
            sel = sel[anc[sel] >= 0]
        return w

    def node_pre_world(self, node: int, t: float) -> np.ndarray:
        """(4, 4) float64 matrix in which node's op is applied: W[parent] @ pre."""
        p = int(self.parent[node])
        pre: np.ndarray = self.pre[node]
        if p < 0:
            return pre.copy()
        world: np.ndarray = self.node_worlds(t)[p] @ pre
        return world

    def evaluate(self, t: float) -> np.ndarray:
        """World (N, 4, 4) matrices, float32, at time t."""
        if not self.animated:
            return self.static_world.copy()
        g = np.take(self.node_worlds(t), self.dyn_node, axis=0)
        if self.dyn_rel_diag is not None:
            if not self.dyn_rel_identity:
                g *= self.dyn_rel_diag  # multiplies column j by rel[j, j]
        else:
            g = np.matmul(g, self.dyn_rel)
        dyn_world = g.astype(np.float32)
        if self.dyn_all:
            return dyn_world
        world = self.static_world.copy()
        world[self.dyn_idx] = dyn_world
        return world


@dataclass(eq=False)
class Scene:
    """A loaded scene file; see ``load_scene``.

    Instances are the ``<model>`` elements in document order. ``instance_model`` (N,) int32
    indexes ``model_files``; ``instance_material`` (N,) int32 indexes ``materials``.
    ``program`` holds the scene's tables (program.py); the loader passes the node and
    instance specs they are built from.
    """

    path: Path
    name: str
    width: int
    height: int
    camera: Camera
    lights: list[Light]
    model_files: list[Path]
    materials: list[Material]
    instance_model: np.ndarray
    instance_material: np.ndarray
    paths: list[CatmullRom]
    warnings: list[str] = field(default_factory=list)
    file_lines: dict[Path, int] = field(default_factory=dict)
    """Model or texture file -> the first scene line naming it (for messages)."""
    window_line: int = 0
    """The line of the ``<window>`` element, 0 if the scene has none (for messages)."""
    camera_written: bool = True
    """False for a scene in the course's syntax before 2020/21 without a ``<camera>``: the
    renderer then frames it (rendering/camera.py ``framing_camera``) and sets ``camera``."""
    filled_unlit: bool = False
    """A scene without lights whose models have textures or colours: drawn filled and
    unlit (every material flat), as the students' engines drew it; else the course's
    white wireframe."""
    program: SceneProgram = field(init=False, repr=False)
    """The scene as tables (program.py): what the evaluators read."""
    _nodes: list[NodeSpec] = field(default_factory=list, repr=False)
    _instances: list[InstanceSpec] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        self.program, row_of_spec = build_program(self._nodes, self._instances,
                                                  self.materials, self.paths)
        self._eval = Evaluator(self.program)
        # Each curve finds its local-to-world matrix through the evaluator.
        for spec, row in zip(self._nodes, row_of_spec.tolist(), strict=True):
            if spec.curve is not None:
                spec.curve.set_parent_matrix(partial(self._eval.node_pre_world, row))
        # The specs are only needed to build the program.
        self._nodes = []
        self._instances = []

    def log_warnings(self) -> None:
        """Each of ``warnings`` logged on the ``vkengine.scene`` logger (vkengine/log.py):
        how the command line, the window and ``vkengine.render`` show them."""
        for line in self.warnings:
            _log.warning("%s", line)

    @property
    def has_lights(self) -> bool:
        """True when the scene has a ``<lights>`` entry (the course then draws lit, filled)."""
        return bool(self.lights)

    @property
    def instance_count(self) -> int:
        """Number of drawn models, N."""
        return int(self.instance_model.shape[0])

    @property
    def animated(self) -> bool:
        """True when some instance moves (a frame then depends on time)."""
        return self.program.animated

    def evaluate(self, t: float) -> Frame:
        """The scene at time ``t`` seconds (any finite real; curves and rotations loop)."""
        t = float(t)
        if not np.isfinite(t):
            raise ValueError(f"time must be finite, not {t}")
        return Frame(self._eval.evaluate(t), t)
