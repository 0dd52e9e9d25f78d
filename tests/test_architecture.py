"""Structural rules that keep one module from depending on another's internals."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "vkengine" / "scene"


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def scene_private_names() -> set[str]:
    """Every private name vkengine.scene defines: modules, module globals, classes,
    functions, methods, dataclass fields and attributes it assigns on ``self``."""
    names = {p.stem for p in SCENE.glob("*.py") if _is_private(p.stem)}
    for path in SCENE.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                names.add(node.attr)
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names.add(node.target.id)
    return {n for n in names if _is_private(n)}


def _imports_scene(module: str | None, level: int, path: Path) -> bool:
    if level:
        base = path.parent
        for _ in range(level - 1):
            base = base.parent
        target = base.joinpath(*(module or "").split("."))
        return target == SCENE or SCENE in target.parents
    return module is not None and (module == "vkengine.scene"
                                   or module.startswith("vkengine.scene."))


def violations(source: str, path: Path, private: set[str]) -> list[str]:
    """``file:line: name`` for each use of one of ``private`` in ``source``: imported from
    vkengine.scene, or read as an attribute of anything but ``self``/``cls``."""
    found = []
    for node in ast.walk(ast.parse(source, str(path))):
        if isinstance(node, ast.ImportFrom) and _imports_scene(node.module, node.level, path):
            found += [f"{path}:{node.lineno}: {a.name}" for a in node.names
                      if _is_private(a.name) or _is_private((node.module or "").split(".")[-1])]
        elif isinstance(node, ast.Import):
            found += [f"{path}:{node.lineno}: {a.name}" for a in node.names
                      if a.name.startswith("vkengine.scene.")
                      and any(_is_private(p) for p in a.name.split("."))]
        elif (isinstance(node, ast.Attribute) and node.attr in private
              and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
            found.append(f"{path}:{node.lineno}: {node.attr}")
    return found


def outside_files() -> list[Path]:
    files = [p for d in ("vkengine", "tests", "benchmarks", "scenes") for p in
             (ROOT / d).rglob("*.py")]
    return [p for p in files if SCENE not in p.parents and ".venv" not in p.parts]


def test_nothing_outside_the_scene_package_uses_its_private_names() -> None:
    private = scene_private_names()
    assert {"_Runs", "_eval", "_parent_fn", "_xml"} <= private   # the scan sees them
    found = []
    for path in outside_files():
        found += violations(path.read_text(), path.relative_to(ROOT), private)
    assert not found, "private names of vkengine.scene used outside it:\n" + "\n".join(found)


def test_the_scan_finds_what_it_forbids() -> None:
    private = scene_private_names()
    here = ROOT / "vkengine" / "rendering" / "example.py"
    bad = ("from ..scene import scene as S\n"
           "from ..scene._xml import parse\n"
           "from vkengine.scene.scene import _Runs\n"
           "import vkengine.scene._xml\n"
           "x = scene._eval.levels\n"
           "y = curve._parent_fn\n")
    assert len(violations(bad, here, private)) == 5
    fine = ("from ..scene import Scene\n"
            "class A:\n    def f(self):\n        return self._eval\n"
            "z = scene.program.nodes\n")
    assert violations(fine, here, private) == []
