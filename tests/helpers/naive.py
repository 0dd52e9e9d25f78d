"""A naive, recursive evaluation of a scene's group tree (as glRotate/glTranslate would
build it), and random scenes to compare the vectorised evaluation with."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

CR = np.array(
    [[-0.5, 1.5, -1.5, 0.5], [1.0, -2.5, 2.0, -0.5], [-0.5, 0.0, 0.5, 0.0], [0.0, 1.0, 0.0, 0.0]]
)


# ---------------------------------------------------------------- naive reference


def gl_rotate(angle_deg: float, x: float, y: float, z: float) -> np.ndarray:
    """glRotate as its manual page writes it."""
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    m = np.eye(4)
    m[:3, :3] = [
        [x * x * (1 - c) + c, x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
        [y * x * (1 - c) + z * s, y * y * (1 - c) + c, y * z * (1 - c) - x * s],
        [x * z * (1 - c) - y * s, y * z * (1 - c) + x * s, z * z * (1 - c) + c],
    ]
    return m


def curve_matrix(op: ET.Element, t: float) -> np.ndarray:
    pts = np.array([[float(p.get(k, 0)) for k in "xyz"] for p in op.findall("point")])
    n = len(pts)
    gt = (t / float(op.get("time"))) % 1.0
    seg = min(math.floor(gt * n), n - 1)
    u = gt * n - seg
    p = np.array([pts[(seg + i) % n] for i in (-1, 0, 1, 2)])
    pos = np.array([u**3, u**2, u, 1]) @ CR @ p
    der = np.array([3 * u**2, 2 * u, 1, 0]) @ CR @ p
    m = np.eye(4)
    m[:3, 3] = pos
    if op.get("align") == "true":
        x = der / np.linalg.norm(der)
        z = np.cross(x, (0, 1, 0))
        z /= np.linalg.norm(z)
        y = np.cross(z, x)
        m[:3, :3] = np.column_stack((x, y, z))
    return m


def op_matrix(op: ET.Element, t: float) -> np.ndarray:
    g = {k: float(v) for k, v in op.attrib.items() if k not in ("align",)}
    if op.tag == "translate":
        if "time" in g:
            return curve_matrix(op, t)
        m = np.eye(4)
        m[:3, 3] = (g.get("x", 0), g.get("y", 0), g.get("z", 0))
        return m
    if op.tag == "scale":
        return np.diag((g.get("x", 1), g.get("y", 1), g.get("z", 1), 1.0))
    angle = 360.0 * t / g["time"] if "time" in g else g["angle"]
    return gl_rotate(angle, g.get("x", 0), g.get("y", 0), g.get("z", 0))


def naive_group(group: ET.Element, parent: np.ndarray, t: float, out: list[np.ndarray]) -> None:
    m = parent
    for transform in group.findall("transform"):
        for op in transform:
            m = m @ op_matrix(op, t)
    for child in group:
        if child.tag == "models":
            out.extend(m for _model in child.findall("model"))
        elif child.tag == "group":
            naive_group(child, m, t, out)


def naive(path: Path, t: float) -> np.ndarray:
    out: list[np.ndarray] = []
    for group in ET.parse(path).getroot().findall("group"):
        naive_group(group, np.eye(4), t, out)
    return np.array(out).reshape(-1, 4, 4)


# ---------------------------------------------------------------- random scenes


def random_op(rng: np.random.Generator, animated: float) -> str:
    kind = rng.integers(3)
    if rng.random() < animated:
        if kind == 0 or rng.random() < 0.4:
            n = int(rng.integers(4, 8))
            pts = "".join(
                '<point x="{:.4f}" y="{:.4f}" z="{:.4f}"/>'.format(*rng.uniform(-3, 3, 3))
                for _ in range(n)
            )
            align = "true" if rng.random() < 0.6 else "false"
            return f'<translate time="{rng.uniform(0.5, 9):.4f}" align="{align}">{pts}</translate>'
        x, y, z = rng.normal(size=3)
        return f'<rotate time="{rng.uniform(0.5, 9):.4f}" x="{x:.4f}" y="{y:.4f}" z="{z:.4f}"/>'
    if kind == 0:
        x, y, z = rng.uniform(-2, 2, 3)
        return f'<translate x="{x:.4f}" y="{y:.4f}" z="{z:.4f}"/>'
    if kind == 1:
        x, y, z = rng.normal(size=3)
        a = rng.uniform(-360, 360)
        return f'<rotate angle="{a:.4f}" x="{x:.4f}" y="{y:.4f}" z="{z:.4f}"/>'
    x, y, z = rng.uniform(0.5, 1.5, 3)
    return f'<scale x="{x:.4f}" y="{y:.4f}" z="{z:.4f}"/>'


def random_group(rng: np.random.Generator, depth: int, animated: float) -> str:
    ops = "".join(random_op(rng, animated) for _ in range(int(rng.integers(0, 5))))
    parts = []
    if ops or rng.random() < 0.5:
        parts.append(f"<transform>{ops}</transform>")
    if rng.random() < 0.7:
        files = "".join(
            f'<model file="m{rng.integers(3)}.3d"/>' for _ in range(int(rng.integers(1, 3)))
        )
        parts.append(f"<models>{files}</models>")
    if depth > 0:
        for _ in range(int(rng.integers(0, 4))):
            parts.append(random_group(rng, depth - 1, animated))
    rng.shuffle(parts)  # the transform may even follow the children; it still applies first
    return "<group>" + "".join(parts) + "</group>"


def random_scene(tmp_path: Path, seed: int, animated: float, depth: int = 4) -> Path:
    rng = np.random.default_rng(seed)
    groups = "".join(random_group(rng, depth, animated) for _ in range(int(rng.integers(1, 3))))
    path = tmp_path / f"random_{seed}.xml"
    path.write_text(f"<world>{groups}</world>")
    return path


def pts(seed: int) -> str:
    rng = np.random.default_rng(seed)
    return "".join(
        '<point x="{:.3f}" y="{:.3f}" z="{:.3f}"/>'.format(*rng.uniform(-3, 3, 3))
        for _ in range(5)
    )
