"""The group tree: ``<group>``s walked in document order, their ``<transform>``s, and the
animated nodes (timed rotates, Catmull-Rom translates) the tree is flattened into.

A group's transforms apply to all of it, wherever they stand, except in a group with
``<models>`` both before and after a ``<transform>`` (``sequential``): that group is read in
document order, as the students' sequential OpenGL engines drew it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from generator.errors import quote
from vkengine.scene import transforms as tf
from vkengine.scene._xml import XmlElement
from vkengine.scene.colours import Colour, ColourReader
from vkengine.scene.curves import CatmullRom
from vkengine.scene.models import ModelReader, has_models
from vkengine.scene.program import NodeSpec
from vkengine.scene.reader import AttrValue, ElementReader
from vkengine.scene.schema import MAGNITUDE_LIMIT
from vkengine.scene.state import LoadState
from vkengine.scene.world import WorldReader

# Shorter periods make t / period overflow for times a window reaches in days.
MIN_PERIOD = 1e-3
# Catmull-Rom weights sum to at most 1.25 in absolute value: |curve(t)| <= 1.25 max |p|.
CR_OVERSHOOT = 1.25

# A group walk's transform state (node, rel, lin, tr): see ``GroupWalk``.
WalkState = tuple[int, np.ndarray, float, float]


@dataclass(eq=False)
class GroupWalk:
    """A group being walked, in document order: ``state`` (node, rel, lin, tr) is what
    its next model or group is drawn with: the nearest animated node above (-1: none),
    the constant (4, 4) product since then, and bounds on the world matrix's 3x3 part
    (spectral norm) and translation (length), to refuse transforms the GPU's float32
    cannot hold before they overflow anywhere. ``colour``: the current glColor;
    ``sequential``: its transforms are applied where they stand (``sequential``); ``spin``:
    the curve node a timed rotate may still be fused into (-1: none); ``drawn``: the line
    of its first models or group (0: none yet); ``transforms``: how many it has had."""

    el: XmlElement
    children: Iterator[XmlElement]
    state: WalkState
    colour: Colour | None
    sequential: bool = False
    spin: int = -1
    drawn: int = 0
    transforms: int = 0

    def drew(self, el: XmlElement) -> None:
        """Models or a group drawn with the state as it is: no curve can take a spin now."""
        self.drawn = self.drawn or el.line
        self.spin = -1



def sequential(group: XmlElement) -> bool:
    """Whether ``group`` has ``<models>`` both before and after a ``<transform>``: only a
    sequential engine draws such a group as meant (some models moved, some not)."""
    models_before = transform_after = False
    for child in group.children:
        if has_models(child):
            if transform_after:
                return True
            models_before = True
        elif child.name == "transform" and models_before:
            transform_after = True
    return False


class GroupReader:
    """``<group>`` and ``<transform>``: fills ``state.nodes`` and ``state.paths``, and
    ``state.group_lights`` with the ``<lights>`` written in a group (read by ``world``);
    the ``<models>`` are read by ``models``, the ``<color>``s outside them by ``colours``."""

    def __init__(self, read: ElementReader, state: LoadState, models: ModelReader,
                 colours: ColourReader, world: WorldReader) -> None:
        self.read = read
        self.state = state
        self.models = models
        self.colours = colours
        self.world = world

    def group_tree(self, top: XmlElement) -> None:
        """Walk one root group with an explicit stack (no recursion limit on nesting).

        A group's children are read in document order, as the students' sequential OpenGL
        engines drew them: a ``<color>`` outside a ``<model>`` sets the colour of the models
        after it, and in a group with models on both sides of a ``<transform>`` the transform
        moves only the models and groups after it (``open_group``).
        """
        stack = [self.open_group(top, (-1, np.eye(4), 1.0, 0.0), None)]
        while stack:
            g = stack[-1]
            child = next(g.children, None)
            if child is None:
                stack.pop()
            elif child.name == "group":
                g.drew(child)
                stack.append(self.open_group(child, g.state, g.colour))
            elif child.name == "models":
                self.models.models(child, g)
            elif child.name == "transform":
                self.transform(child, g)
            elif child.name == "color":
                g.colour = self.colours.outside_colour(child)
            elif child.name in ("lights", "light"):   # a bare <light> (2019/20) too
                self.lights_in_group(child if child.name == "lights" else XmlElement(
                    "lights", "lights", {}, child.line, child.offset, [child]), g)
            else:
                self.read.unknown(child, g.el)

    def lights_in_group(self, el: XmlElement, g: GroupWalk) -> None:
        """A ``<lights>`` inside a group: its lights placed by the group's matrix where the
        walk meets them, at time 0, as the students' OpenGL engines placed them (the
        modelview transformed a light's position and direction when it was set)."""
        matrix = self.matrix_at_zero(g.state)
        found = self.world.lights(el, len(self.state.group_lights))
        animated = g.state[0] >= 0
        self.read.warn(el, f"<{el.tag}> inside <{g.el.tag}>: its lights are placed by the group's "
                  "transform" + (" at time 0 (they do not follow its animation)" if animated
                                 else "") + ", as an OpenGL engine setting them while "
                  "drawing the group did; write them in <world>", kind="lights in group")
        for light in found:
            position = matrix[:3, :3] @ light.position + matrix[:3, 3]
            direction = matrix[:3, :3] @ light.direction
            length = float(np.linalg.norm(direction))
            if length > 0.0:
                direction = direction / length
            if light.kind == "directional":
                position = light.position
            self.state.group_lights.append(replace(light, position=position, direction=direction))

    def matrix_at_zero(self, state: WalkState) -> np.ndarray:
        """The world matrix of a walk state at time 0 (a timed rotate has turned 0)."""
        node, matrix = state[0], state[1]
        while node >= 0:
            spec = self.state.nodes[node]
            local = spec.curve.local_matrix(0.0) if spec.curve is not None else np.eye(4)
            matrix = spec.pre @ local @ matrix
            node = spec.parent
        return matrix

    def open_group(self, group: XmlElement, state: WalkState, colour: Colour | None
                   ) -> GroupWalk:
        """The group's walk state. A group with ``<models>`` both before and after a
        ``<transform>`` is read in document order (``sequential``, as the students' engines
        drew it); in any other its transforms apply to all of it, wherever they stand (the
        course's reading), and are applied here."""
        self.read.attrs(group)
        self.bare_models(group)
        g = GroupWalk(group, iter(group.children), state, colour, sequential=sequential(group))
        if g.sequential:
            return g
        transforms = [c for c in group.children if c.name == "transform"]
        if len(transforms) > 1:
            self.read.warn(transforms[1], "more than one <transform> in a group; they are applied "
                      "in order", kind="several transforms")
        drawn = 0
        for child in group.children:
            if child.name == "transform":
                if drawn:
                    self.read.warn(child, f"<{child.tag}> after models of its group (line "
                              f"{drawn}): "
                              "applied to the whole group, as if written first (an engine "
                              "that draws in document order would not move what comes before "
                              "it; write the <transform> first)", kind="transform after models")
                self.transform_ops(child, g)
            elif not drawn and (child.name == "group" or has_models(child)):
                drawn = child.line
        return g

    def bare_models(self, group: XmlElement) -> None:
        """``<model>``s written directly in ``group``, without ``<models>``: each run of
        them read as one ``<models>`` (as the 2019/20 engines that took them drew them),
        with one warning a group."""
        if not any(c.name == "model" for c in group.children):
            return
        children: list[XmlElement] = []
        run: XmlElement | None = None
        warned = False
        for child in group.children:
            if child.name != "model":
                children.append(child)
                run = None
            elif run is not None:
                run.children.append(child)
            else:
                if not warned:
                    warned = True
                    self.read.warn(child, f"<{child.tag}> directly in <{group.tag}>, without "
                              "<models>: read as if inside <models>",
                              kind="model outside models")
                run = XmlElement("models", "models", {}, child.line, child.offset, [child])
                children.append(run)
        group.children = children

    def transform(self, transform: XmlElement, g: GroupWalk) -> None:
        """A ``<transform>`` met in the walk: its ops now in a sequential group (applied on
        entry in any other), its ``<color>``s now in any group."""
        if g.sequential:
            g.transforms += 1
            if g.transforms == 2:
                self.read.warn(transform, "more than one <transform> in a group; they are applied "
                          "in order", kind="several transforms")
            if g.drawn:
                self.read.warn(transform, f"<{transform.tag}> after models of its group (line "
                          f"{g.drawn}): the picture depends on the order: as models follow it "
                          "too, the group is read in document order, as the students' OpenGL "
                          "engines drew it: the models and groups before it are drawn without "
                          "it, those after it with it (write the <transform> first to move "
                          "them all)", kind="transform after models")
            self.transform_ops(transform, g)
        for op in transform.children:
            if op.name == "color":
                g.colour = self.colours.outside_colour(op)

    def transform_ops(self, transform: XmlElement, g: GroupWalk) -> None:
        """Apply a ``<transform>``'s ops to the group's state (``GroupWalk``).

        A static op multiplies ``rel`` on the right, an animated op becomes a new node
        whose ``pre`` is ``rel`` and restarts ``rel`` at identity.
        """
        state = g.state
        self.read.attrs(transform)
        # A curve node made by this group and followed at once by a timed rotate (nothing
        # static between, nothing else can use it yet) takes the rotate as its "spin": one
        # node instead of two, which halves the per-frame work of the course's usual
        # "orbit then spin" groups.
        spin_target = g.spin
        for op in transform.children:
            name = op.name
            if name == "color":  # read where the walk meets the transform
                continue
            if name not in ("translate", "rotate", "scale"):
                self.read.unknown(op, transform)
                continue
            fusable, spin_target = spin_target, -1
            values = self.read.attrs(op)
            if name == "translate" and not self.read.absent(op, "time"):
                made = self.curve_node(op, values, state)
                if made is not None:
                    state = made
                    spin_target = state[0]
            elif name == "rotate":
                self.read.no_children(op)
                state = self.rotate_op(op, values, state, fusable)
            else:
                state = self.static_op(op, values, state)
        g.state = state
        g.spin = spin_target

    def curve_node(self, op: XmlElement, values: dict[str, AttrValue], state: WalkState
                   ) -> WalkState | None:
        """A timed translate: the state after its new curve node; None after an error."""
        node, rel, lin, tr = state
        made = self.curve(op, values)
        if made is None:
            return None
        curve, extent = made
        grown = tr + lin * extent
        if self.too_large(op, lin, grown):
            return None
        self.state.nodes.append(NodeSpec(node, rel, curve=curve))
        return len(self.state.nodes) - 1, np.eye(4), lin, grown

    def static_op(self, op: XmlElement, values: dict[str, AttrValue], state: WalkState
                  ) -> WalkState:
        """A ``<translate>`` without time or a ``<scale>``: the state after it."""
        node, rel, lin, tr = state
        if op.name == "translate":
            if op.children:
                self.read.error(op, "<translate> with <point>s needs a time")
                return state
            v = self.read.vec(values, ("x", "y", "z"), (0.0, 0.0, 0.0))
            grown = tr + lin * math.hypot(*v)
            if not self.too_large(op, lin, grown):
                tr = grown
                rel = rel @ tf.translate(*v)
        else:
            self.read.no_children(op)
            v = self.read.vec(values, ("x", "y", "z"), (1.0, 1.0, 1.0))
            grown = lin * max(abs(v[0]), abs(v[1]), abs(v[2]))
            if not self.too_large(op, grown, tr):
                lin = grown
                rel = rel @ tf.scale(*v)
        return node, rel, lin, tr

    def rotate_op(self, op: XmlElement, values: dict[str, AttrValue], state: WalkState,
                  fusable: int) -> WalkState:
        """A ``<rotate>``: the state after it. A timed one is a new node, or the spin of
        curve node ``fusable`` (>= 0) right before it."""
        made_rot = self.rotation(op, values)
        if made_rot is None:
            return state
        node, rel, lin, tr = state
        axis, period, angle = made_rot
        if period is None:
            return node, rel @ tf.rotate(angle, axis), lin, tr
        rot = (axis, period)
        if angle:  # both angle and time: the turn starts at that angle (same axis: commutes)
            rel = rel @ tf.rotate(angle, axis)
        elif fusable >= 0:
            self.state.nodes[fusable].spin = rot
            return state
        self.state.nodes.append(NodeSpec(node, rel, rotate=rot))
        return len(self.state.nodes) - 1, np.eye(4), lin, tr

    def too_large(self, op: XmlElement, lin: float, tr: float) -> bool:
        if max(lin, tr) <= MAGNITUDE_LIMIT:
            return False
        self.read.error(op, f"with this <{op.tag}> the model's transform exceeds the engine's "
                   f"range of +-{MAGNITUDE_LIMIT:g} (the GPU computes in float32)")
        return True

    def rotation(self, op: XmlElement, values: dict[str, AttrValue]
                 ) -> tuple[np.ndarray, float | None, float] | None:
        """(unit axis, period or None, angle) of a ``<rotate>``; None: no rotation."""
        timed = "time" in values
        if not timed and "angle" not in values:
            if self.read.absent(op, "time") and self.read.absent(op, "angle"):
                self.read.error(op, '<rotate> needs attribute "angle" or "time"',
                           kind="missing attribute")
            return None
        axis = np.array(self.read.vec(values, ("x", "y", "z"), (0.0, 0.0, 0.0)))
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            self.read.warn(op, "<rotate> axis (x, y, z) is zero: no rotation", kind="zero axis")
            return None
        axis = axis / length
        if not timed:
            return axis, None, float(values["angle"])
        period = float(values["time"])
        if period == 0.0:   # 2019/20 engines: time 0 is no animation
            angle = float(values.get("angle", 0.0))
            self.read.warn(op, f'<rotate> time="0": a static rotate by angle {angle:g}, as the '
                      "engines that wrote it read it (leave time out for that; a negative "
                      "time spins the other way)", "time", kind="rotate time 0")
            return axis, None, angle
        if abs(period) < MIN_PERIOD:
            self.read.error(op, f"<rotate> time {period:g} is too short (at least {MIN_PERIOD:g} "
                       "seconds a turn)", "time")
            return None
        # A negative period turns the other way: about the opposite axis. With an angle
        # too the turn starts at that angle (about the axis as written).
        start = float(values.get("angle", 0.0))
        if period > 0:
            return axis, period, start
        return -axis, -period, -start

    def curve(self, op: XmlElement, values: dict[str, AttrValue]
              ) -> tuple[CatmullRom, float] | None:
        """The Catmull-Rom curve of a timed translate and a bound on its distance from the
        origin; None after an error."""
        for key in ("x", "y", "z"):
            if key in op.attrs:
                self.read.warn(op, f'<{op.tag}> with time: "{op.attrs[key][0]}" ignored', key)
                break
        written = values.get("time")
        period = None if written is None else float(written)
        backwards = period is not None and period < 0.0
        if period is not None and backwards:  # runs the loop backwards, as a rotate's
            period = -period
        ok = True
        if period is None:
            ok = False  # an unusable value, reported already
        elif not float(period) > 0.0:
            self.read.error(op, f'<{op.tag}> time="{quote(op.attrs["time"][1], quoted=False)}" '
                       "must not be zero (a negative time runs the curve backwards)", "time")
            ok = False
        elif float(period) < MIN_PERIOD:
            self.read.error(op, f"<{op.tag}> time {period:g} is too short (at least "
                       f"{MIN_PERIOD:g} seconds a loop)", "time")
            ok = False
        align = bool(values.get("align", False))
        points = []
        for child in op.children:
            if child.name != "point":
                self.read.unknown(child, op)
                continue
            p = self.read.attrs(child)
            self.read.no_children(child)
            points.append(self.read.vec(p, ("x", "y", "z"), (0.0, 0.0, 0.0)))
        if len(points) < 4:
            self.read.error(op, f"a Catmull-Rom <{op.tag}> needs at least 4 <point>s, found "
                       f"{len(points)}")
            return None
        if not ok or period is None:   # period None: not ok
            return None
        pts = np.array(points)
        if backwards:  # from the first point towards the last: the same loop reversed
            pts = np.concatenate((pts[:1], pts[:0:-1]))
        curve = CatmullRom(pts, float(period), align, line=op.line)
        self.state.paths.append(curve)
        return curve, CR_OVERSHOOT * float(np.sqrt((pts * pts).sum(axis=1).max()))
