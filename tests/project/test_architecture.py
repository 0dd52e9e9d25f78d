"""Structural rules that keep one module from depending on another's internals."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]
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


# --- The layers, from a real import graph ------------------------------------------------
#
# Every import statement of the two packages (lazy ones inside functions included, type-only
# ones too) is resolved to the module it names, relative imports included. The rules:
#
# * ``generator`` imports nothing of ``vkengine`` (the generator stands alone);
# * ``vkengine.scene`` imports neither ``vkengine.gpu`` nor ``vkengine.rendering`` (a scene
#   is read and checked without Vulkan), nor anything above them;
# * ``vkengine.gpu`` does not import ``vkengine.rendering`` (nor anything above it);
# * ``vkengine.rendering`` imports neither the window nor the commands;
# * the window (``WINDOW``) imports neither the commands nor the Python API (``COMMANDS``):
#   what both need (the frame-rate check) lives beneath them;
# * no module imports a private name (``_x``) of another module, and a private module is
#   imported only from inside its own package.

PACKAGES = ("vkengine", "generator")
#: The window: its package, the camera and clock it drives (controls) and its key lists.
WINDOW = ("vkengine.window", "vkengine.controls", "vkengine.keys")
#: What runs the window or draws like it, above it: the command line, the Python API and
#: the notebook (``vkengine SCENE.xml`` opens a window; the notebook uses its controls).
COMMANDS = ("vkengine.commands", "vkengine.api", "vkengine.notebook", "vkengine.__main__")
#: The presentation, API and command layers: the window, the Python API and its writers,
#: the notebook, and what the command line runs (docs/architecture.md).
TOP = (*WINDOW, *COMMANDS, "vkengine.io")


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def known_modules(root: Path = ROOT) -> set[str]:
    return {module_name(p, root) for pkg in PACKAGES for p in (root / pkg).rglob("*.py")
            if ".venv" not in p.parts}


def imports(source: str, name: str, is_package: bool, modules: set[str]
            ) -> list[tuple[int, str, str | None]]:
    """(line, target module, imported name or None) for each import in ``source`` of the
    module ``name``; ``from M import x`` where ``M.x`` is a module gives (``M.x``, None)."""
    package = name if is_package else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.append((node.lineno, sub, None) if sub in modules
                             else (node.lineno, target, a.name))
    return found


def layer_violations(name: str, source: str, is_package: bool, modules: set[str]) -> list[str]:
    """One line per import of module ``name`` that breaks a rule above."""
    out = []
    for line, target, attr in imports(source, name, is_package, modules):
        where = f"{name}:{line}: imports {target}" + (f".{attr}" if attr else "")
        if _within(name, "generator") and _within(target, "vkengine"):
            out.append(f"{where} (generator imports nothing of vkengine)")
        if _within(name, "vkengine.scene") and any(
                _within(target, p) for p in ("vkengine.gpu", "vkengine.rendering", *TOP)):
            out.append(f"{where} (the scene layer reaches no GPU, rendering or command code)")
        if _within(name, "vkengine.gpu") and any(
                _within(target, p) for p in ("vkengine.rendering", *TOP)):
            out.append(f"{where} (the gpu layer does not import rendering)")
        if _within(name, "vkengine.rendering") and any(_within(target, p) for p in TOP):
            out.append(f"{where} (rendering imports neither the window nor the commands)")
        if any(_within(name, p) for p in WINDOW) and any(_within(target, p) for p in COMMANDS):
            out.append(f"{where} (the window imports neither the commands nor the API)")
        if attr is not None and _is_private(attr) and target != name:
            out.append(f"{where} (a private name of another module)")
        private_pkg = [i for i, part in enumerate(target.split(".")) if _is_private(part)]
        if private_pkg:
            owner = ".".join(target.split(".")[:private_pkg[0]])
            if not _within(name, owner):
                out.append(f"{where} (a private module, used outside its package {owner})")
    return out


def test_the_layers_hold() -> None:
    modules = known_modules()
    found = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            found += layer_violations(module_name(path), path.read_text(encoding="utf-8"),
                                      path.name == "__init__.py", modules)
    assert not found, "layering rules broken:\n" + "\n".join(found)


SEEDED = {
    "generator.mesh": ("from vkengine.scene import load_scene\n", "generator imports nothing"),
    "vkengine.scene.loader": ("def f():\n    from ..rendering.resources import read_image\n",
                              "the scene layer"),
    "vkengine.scene.curves": ("from vkengine.gpu.vk import vk\n", "the scene layer"),
    "vkengine.gpu.memory": ("from ..rendering import layouts\n", "the gpu layer"),
    "vkengine.rendering.frame": ("from ..window import run_window\n", "rendering imports"),
    "vkengine.rendering.lod": ("from ..commands import cli\n", "rendering imports"),
    "vkengine.commands": ("from .api import _signature\n", "a private name"),
    # The arrow app.py had: the window up to the commands, lazily inside a function.
    "vkengine.window.app": ("def f():\n    from ..commands.common import check_frame_rate\n",
                            "the window imports neither"),
    "vkengine.controls": ("from .api import render\n", "the window imports neither"),
    "vkengine.commands.batch": ("from ..scene._xml import parse_xml\n", "a private module"),
    "vkengine.commands.compare": ("from vkengine.scene._xml import parse_xml\n",
                                  "a private module"),
}


def test_each_rule_catches_its_seeded_violation() -> None:
    modules = known_modules()
    for name, (source, rule) in SEEDED.items():
        found = layer_violations(name, source, False, modules)
        assert len(found) == 1 and rule in found[0], (name, found)
    # What the rules allow: a package's own private module, public names across layers.
    fine = {"vkengine.scene.loader": "from ._xml import parse_xml\nfrom .types import Scene\n",
            "vkengine.rendering.renderer": "from ..scene import Scene\nfrom ..gpu import vk\n",
            "vkengine.commands.cli": ("from ..scene import load_scene\n"
                                      "from ..rendering import offscreen\n"
                                      "from ..window import run_window\n"),
            "vkengine.window.app": ("from ..frame_rate import check_fps\n"
                                    "from ..io import write_png\n")}
    for name, source in fine.items():
        assert layer_violations(name, source, False, modules) == [], name


def test_scene_and_generator_load_no_vulkan() -> None:
    code = ("import sys, vkengine.scene, generator, vkengine.commands.check, "
            "vkengine.commands.models\n"
            "bad = sorted(m for m in sys.modules if m == 'vulkan' or m.startswith('vulkan.')"
            " or m.startswith('vkengine.gpu') or m.startswith('vkengine.rendering'))\n"
            "print(bad)")
    assert _python_prints(code) == "[]"



def _python_prints(code: str) -> str:
    """What a fresh interpreter running ``code`` in the checkout prints (stripped)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()

def test_importing_the_gpu_layer_changes_no_environment() -> None:
    """The driver is chosen when a context or window is made, not at import."""
    code = ("import os; before = dict(os.environ); import vkengine.gpu.context, vkengine.api; "
            "print(sorted(k for k in set(os.environ) | set(before) "
            "if os.environ.get(k) != before.get(k)))")
    assert _python_prints(code) == "[]"


# --- The gpu layer's and the window's imports form no cycle -------------------------------
#
# Counting every import (type-only ones under ``if TYPE_CHECKING:`` and lazy ones inside
# functions too), the modules of ``vkengine.gpu`` import each other as a DAG: the context's
# type that the modules below it need is ``handles.DeviceContext``, a protocol beneath them.
# So do the window's: ``input.Input`` reaches the app through ``input.WindowActions``, a
# protocol the app meets, and ``title.overlay_lines`` takes the title bar, clock and camera.

GPU = "vkengine.gpu"


def import_graph(package: str = GPU, root: Path = ROOT,
                 extra: dict[str, str] | None = None) -> dict[str, set[str]]:
    """Module -> the modules of ``package`` it imports, for each module of it;
    ``extra``: source added to a module's own (to seed a cycle)."""
    modules = known_modules(root)
    graph: dict[str, set[str]] = {}
    for path in sorted(root.joinpath(*package.split(".")).rglob("*.py")):
        name = module_name(path, root)
        source = path.read_text(encoding="utf-8") + "\n" + (extra or {}).get(name, "")
        found = imports(source, name, path.name == "__init__.py", modules)
        graph[name] = {t for _, t, _ in found if _within(t, package) and t in modules
                       and t != name}
    return graph


def gpu_import_graph(root: Path = ROOT,
                     extra: dict[str, str] | None = None) -> dict[str, set[str]]:
    return import_graph(GPU, root, extra)


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One cycle of ``graph`` as ``[a, b, ..., a]`` (a imports b ... imports a), or ``[]``
    where there is none (depth-first, in name order, so the answer is always the same)."""
    done: set[str] = set()
    path: list[str] = []

    def visit(node: str) -> list[str]:
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if target in path:
                return [*path[path.index(target):], target]
            if target not in done:
                cycle = visit(target)
                if cycle:
                    return cycle
        path.pop()
        done.add(node)
        return []

    for node in sorted(graph):
        if node not in done:
            cycle = visit(node)
            if cycle:
                return cycle
    return []


def test_the_gpu_layer_imports_form_no_cycle() -> None:
    graph = gpu_import_graph()
    # The scan sees run-time, lazy and type-only imports alike.
    assert {"vkengine.gpu.commands", "vkengine.gpu.lifetime", "vkengine.gpu.sync",
            "vkengine.gpu.instance", "vkengine.gpu.device"} <= graph["vkengine.gpu.context"]
    assert "vkengine.gpu.context" in graph["vkengine.gpu.framebuffer"]   # TYPE_CHECKING
    assert "vkengine.gpu.handles" in graph["vkengine.gpu.commands"]
    cycle = find_cycle(graph)
    assert not cycle, "the gpu layer's imports form a cycle: " + " -> ".join(cycle)


def test_the_cycle_check_finds_a_seeded_cycle() -> None:
    # A type-only import of the context from below it, as commands.py had, is a cycle.
    seeded = {"vkengine.gpu.commands": ("from typing import TYPE_CHECKING\n"
                                        "if TYPE_CHECKING:\n"
                                        "    from .context import Context\n")}
    cycle = find_cycle(gpu_import_graph(extra=seeded))
    assert cycle[0] == cycle[-1] and len(cycle) >= 3, cycle
    assert {"vkengine.gpu.commands", "vkengine.gpu.context"} <= set(cycle), cycle
    # A lazy import deeper down closes a longer one: vk (the bottom) -> memory -> vk.
    lazy = {"vkengine.gpu.vk": "def f():\n    from . import memory\n"}
    cycle = find_cycle(gpu_import_graph(extra=lazy))
    assert "vkengine.gpu.vk" in cycle and "vkengine.gpu.memory" in cycle, cycle
    # The finder itself, on graphs by hand.
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
    assert find_cycle({"a": {"a"}}) == ["a", "a"]


def test_the_window_imports_form_no_cycle() -> None:
    graph = import_graph("vkengine.window")
    assert {"vkengine.window.input", "vkengine.window.title",
            "vkengine.window.xdisplay"} <= graph["vkengine.window.app"]   # lazy, type-only
    cycle = find_cycle(graph)
    assert not cycle, "the window's imports form a cycle: " + " -> ".join(cycle)


def test_the_cycle_check_finds_a_seeded_window_cycle() -> None:
    # What input.py had: the app imported back for its type.
    seeded = {"vkengine.window.input": ("from typing import TYPE_CHECKING\n"
                                        "if TYPE_CHECKING:\n"
                                        "    from .app import WindowApp\n")}
    cycle = find_cycle(import_graph("vkengine.window", extra=seeded))
    assert cycle == ["vkengine.window.app", "vkengine.window.input", "vkengine.window.app"], \
        cycle
    # Through the package: title -> the package (its __init__ imports app) -> title.
    seeded = {"vkengine.window.title": "def f():\n    from . import run_window\n"}
    cycle = find_cycle(import_graph("vkengine.window", extra=seeded))
    assert "vkengine.window.title" in cycle and "vkengine.window" in cycle, cycle


def _base_names(cls: ast.ClassDef) -> list[str]:
    return [b.id if isinstance(b, ast.Name) else b.attr for b in cls.bases
            if isinstance(b, (ast.Name, ast.Attribute))]


def scene_readers(sources: dict[str, str]) -> set[str]:
    """The loader's reader classes: the classes of vkengine/scene named ``...Reader``."""
    return {node.name for source in sources.values() for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.ClassDef) and node.name.endswith("Reader")}


def mixin_violations(sources: dict[str, str]) -> list[str]:
    """``file:line: Class(Base)`` for each class of vkengine/scene (``sources``: file ->
    text) that inherits from one of the loader's reader classes: they are composed (each
    handed the ``ElementReader``, the ``LoadState`` and the readers it uses), never
    chained as mixins."""
    readers = scene_readers(sources)
    found = []
    for name, source in sources.items():
        for node in ast.walk(ast.parse(source, name)):
            if isinstance(node, ast.ClassDef):
                found += [f"{name}:{node.lineno}: {node.name}({base})"
                          for base in _base_names(node) if base in readers]
    return found


def _scene_sources() -> dict[str, str]:
    return {str(p.relative_to(ROOT)): p.read_text() for p in sorted(SCENE.glob("*.py"))}


def test_no_scene_reader_inherits_another() -> None:
    sources = _scene_sources()
    assert {"ElementReader", "ColourReader", "FileReader", "WorldReader", "ModelReader",
            "GroupReader"} <= scene_readers(sources)   # the scan sees them
    found = mixin_violations(sources)
    assert not found, "a mixin chain in the scene loader:\n" + "\n".join(found)


def test_the_mixin_check_finds_a_seeded_chain() -> None:
    sources = _scene_sources()
    # What groups.py had: the group reader built on the model and world readers.
    seeded = {**sources, "vkengine/scene/chain.py": (
        "from vkengine.scene import models, world\n"
        "class GroupReader(models.ModelReader, world.WorldReader):\n    pass\n"
        "class Other(ElementReader):\n    pass\n")}
    assert mixin_violations(seeded) == [
        "vkengine/scene/chain.py:2: GroupReader(ModelReader)",
        "vkengine/scene/chain.py:2: GroupReader(WorldReader)",
        "vkengine/scene/chain.py:4: Other(ElementReader)"]


#: Where ``print`` may stand: the command line and what it runs for the person at the
#: terminal (the window's key help, frame summary and screenshot lines, the notebook's
#: error line), the developer tools run as scripts, and the handlers of vkengine/log.py.
#: The library (gpu, rendering, scene, io, api, ...) logs instead (vkengine/log.py).
PRINTS_ALLOWED = ("vkengine.commands", "vkengine.window", "vkengine.notebook",
                  "vkengine.__main__", "vkengine.log", "vkengine.scene.doc",
                  "vkengine.assets.make_font")


def print_calls(name: str, source: str) -> list[str]:
    """``module:line: print`` for each ``print(...)`` in library module ``name``."""
    if any(_within(name, p) for p in PRINTS_ALLOWED):
        return []
    return [f"{name}:{node.lineno}: print" for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == "print"]


def test_library_code_prints_nothing() -> None:
    found = []
    for path in sorted((ROOT / "vkengine").rglob("*.py")):
        found += print_calls(module_name(path), path.read_text(encoding="utf-8"))
    assert not found, "library code prints (log it: vkengine/log.py):\n" + "\n".join(found)


def test_the_print_check_finds_a_seeded_print() -> None:
    # What rendering/resources.py had for a downscaled texture.
    seeded = 'def _warn(line):\n    print(f"vkengine: warning: {line}", file=sys.stderr)\n'
    assert print_calls("vkengine.rendering.resources", seeded) == [
        "vkengine.rendering.resources:2: print"]
    assert print_calls("vkengine.commands.cli", seeded) == []


def test_no_test_module_imports_another() -> None:
    """Shared test code lives in tests/helpers/ (or conftest.py): a test module imported by
    another would run its tests twice and tie the two files together."""
    tests = ROOT / "tests"
    test_modules = {p.stem for p in tests.rglob("test_*.py")}
    found = []
    for path in sorted(tests.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            found += [f"{path.relative_to(ROOT)}:{node.lineno}: imports {name}" for name in names
                      if name.split(".")[0] in test_modules
                      or (name.startswith("tests.") and name.split(".")[1] in test_modules)]
    assert not found, "test modules imported (move the shared code to tests/helpers/):\n" + \
        "\n".join(found)


# --- docs/architecture.md names every module ---------------------------------------------
#
# A module is named by its file name (``xshm.py``), or, where two modules share one, by its
# folder and name (``gpu/handles.py``, ``window/handles.py``); a package by its folder
# (``gpu/``). And every ``*.py`` the document names in backquotes exists.

ARCHITECTURE = ROOT / "docs" / "architecture.md"


def unnamed_modules(doc: str, paths: list[Path]) -> list[str]:
    """The modules of ``paths`` (files under ROOT) that ``doc`` does not name."""
    import re
    from collections import Counter

    shared = Counter(p.name for p in paths if p.name != "__init__.py")
    missing = []
    for path in paths:
        rel = path.relative_to(ROOT)
        if path.name == "__init__.py":
            names = [f"{rel.parent.name}/"]
        elif shared[path.name] > 1:
            names = [f"{rel.parent.name}/{path.name}"]
        else:
            names = [path.name]
        # Not part of a longer name: ``ply.py`` is not named by ``foreign_ply.py``.
        if not any(re.search(rf"(?<![\w.]){re.escape(n)}(?![\w])", doc) for n in names):
            missing.append(str(rel))
    return missing


def package_modules(root: Path = ROOT) -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (root / pkg).rglob("*.py")
                  if ".venv" not in p.parts)


def test_the_architecture_document_names_every_module() -> None:
    missing = unnamed_modules(ARCHITECTURE.read_text(encoding="utf-8"), package_modules())
    assert not missing, ("docs/architecture.md does not name these modules (a line each "
                         "on what they do):\n" + "\n".join(missing))


def test_the_module_check_finds_a_seeded_omission() -> None:
    doc = ARCHITECTURE.read_text(encoding="utf-8")
    paths = package_modules()
    before = set(unnamed_modules(doc, paths))

    def left_out(changed: str) -> set[str]:
        return set(unnamed_modules(changed, paths)) - before

    # A module left out; a shared name given without its folder; a longer name is not it.
    assert left_out(doc.replace("xshm.py", "xshm")) == {"vkengine/gpu/xshm.py"}
    assert left_out(doc.replace("gpu/handles.py", "handles.py")) == {"vkengine/gpu/handles.py"}
    ply = [ROOT / "generator" / "ply.py"]
    assert unnamed_modules("`ply_general.py`, `foreign.ply.py`", ply) == ["generator/ply.py"]
    assert unnamed_modules("`ply.py`", ply) == []


def test_the_architecture_document_names_no_module_that_is_gone() -> None:
    import re

    doc = ARCHITECTURE.read_text(encoding="utf-8")
    files = {p.relative_to(ROOT).as_posix() for d in (*PACKAGES, "tests", "benchmarks", "tools",
                                                      "shaders", "scenes", "examples")
             for p in (ROOT / d).rglob("*.py") if ".venv" not in p.parts}
    gone = [name for name in sorted(set(re.findall(r"`([\w/.]+\.py)`", doc)))
            if not any(f == name or f.endswith("/" + name) for f in files)]
    assert not gone, "docs/architecture.md names files that do not exist: " + ", ".join(gone)
