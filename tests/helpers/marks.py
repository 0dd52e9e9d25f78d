"""Which tests need Vulkan: the rule conftest.py marks the tests with (its docstring says it
in words), read from the tests' code without running it.

A test needs Vulkan when its own code, a fixture it uses (directly or through another
fixture), or a function those call (in its module, in ``helpers`` or in ``conftest``,
followed transitively) does one of these:

* uses a name that makes Vulkan objects: ``ENTRY_POINTS`` (``create_context``,
  ``OffscreenRenderer``, ``vkengine.render``, ``WindowApp``, ...) imported from ``vkengine``,
  or anything of the raw binding (``vulkan``, ``vkengine.gpu.vk``);
* runs the engine in-process (``cli.main``, ``batch.main``, ``demo.main``) with anything but
  a command that draws nothing (``CPU_COMMANDS``) as its first argument.

And every test of a module that runs the engine to draw in a subprocess anywhere
(``module_draws``: ``-m vkengine``, ``helpers.engine.VKENGINE`` or a path
``.../vkengine`` followed by anything but such a command) needs Vulkan: which of its tests
reach that command line is not read.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
#: Names whose use makes a Vulkan instance (a context, a renderer, a window).
ENTRY_POINTS = frozenset({
    "create_context", "OffscreenRenderer", "SceneRenderer", "Renderer", "render",
    "WindowApp", "run_window", "run_job", "run_jobs",
})
#: The command lines' ``main``: run in-process, they draw unless told a command that does not.
COMMAND_MAINS = frozenset({"vkengine.commands.cli.main", "vkengine.commands.batch.main",
                           "vkengine.commands.demo.main", "vkengine.__main__.main"})
#: The raw Vulkan binding: anything used from it talks to the Vulkan loader.
RAW = ("vulkan", "vkengine.gpu.vk")
#: ``vkengine`` subcommands and options that draw nothing (no Vulkan instance).
CPU_COMMANDS = frozenset({"check", "models", "examples", "--help", "-h", "--version"})


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _imports(node: ast.AST, module: str) -> dict[str, str]:
    """Local name -> the qualified name it is bound to, for an import statement."""
    out: dict[str, str] = {}
    if isinstance(node, ast.Import):
        for a in node.names:
            out[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
    elif isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:  # relative imports do not occur in tests; keep them resolvable
            base = ".".join([*module.split(".")[:-node.level], base]).strip(".")
        for a in node.names:
            out[a.asname or a.name] = f"{base}.{a.name}"
    return out


class ModuleScan:
    """One test or helper module's imports and functions (by qualified name)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        self.tree = tree
        self.names: dict[str, str] = {}
        self.functions: dict[str, ast.AST] = {}
        for node in tree.body:
            self.names.update(_imports(node, path.stem))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                self.functions[node.name] = node
            elif isinstance(node, ast.ClassDef):
                self.functions[node.name] = node
                for item in node.body:
                    if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        self.functions[f"{node.name}.{item.name}"] = item


@cache
def scan(path: Path) -> ModuleScan:
    return ModuleScan(path)


def _module_file(qualified: str) -> tuple[Path, str] | None:
    """(file, function name) of a name from ``helpers`` or ``conftest``, else None."""
    module, _, name = qualified.rpartition(".")
    if module == "conftest":
        return TESTS / "conftest.py", name
    if _within(module, "helpers"):
        return TESTS.joinpath(*module.split(".")).with_suffix(".py"), name
    return None


def _is_engine(node: ast.AST, names: dict[str, str]) -> bool:
    """``*VKENGINE`` (helpers.engine), or the command's path (``BIN / "vkengine"``)."""
    if isinstance(node, ast.Starred) and isinstance(node.value, ast.Name):
        return names.get(node.value.id, "").endswith("helpers.engine.VKENGINE")
    if isinstance(node, ast.Call) and len(node.args) == 1:  # str(BIN / "vkengine")
        node = node.args[0]
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div)
            and isinstance(node.right, ast.Constant) and node.right.value == "vkengine")


def _command_main(call: ast.Call, names: dict[str, str]) -> str | None:
    """For an in-process ``main([...])`` of the command line (cli, batch, demo): "cpu" when
    its first argument is a command that draws nothing, else "vulkan"; None otherwise."""
    func = call.func
    if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
        qualified = f"{names.get(func.value.id, '')}.{func.attr}"
    elif isinstance(func, ast.Name):
        qualified = names.get(func.id, "")
    else:
        return None
    if qualified not in COMMAND_MAINS:
        return None
    argv = call.args[0] if call.args else None
    first = argv.elts[0] if isinstance(argv, (ast.List, ast.Tuple)) and argv.elts else None
    words = CPU_COMMANDS if qualified == "vkengine.commands.cli.main" else {"--help", "-h"}
    return "cpu" if isinstance(first, ast.Constant) and first.value in words else "vulkan"


def _engine_run(call: ast.Call, names: dict[str, str]) -> str | None:
    """For a call that starts the engine: "cpu", "vulkan", or "pass" (its arguments come
    from the caller); None for any other call."""
    in_process = _command_main(call, names)
    if in_process is not None:
        return in_process
    flat: list[ast.AST] = []
    for arg in call.args:
        flat += arg.elts if isinstance(arg, (ast.List, ast.Tuple)) else [arg]
    for i, node in enumerate(flat):
        module = (isinstance(node, ast.Constant) and node.value == "vkengine" and i > 0
                  and isinstance(flat[i - 1], ast.Constant) and flat[i - 1].value == "-m")
        if not (module or _is_engine(node, names)):
            continue
        after = flat[i + 1] if i + 1 < len(flat) else None
        if isinstance(after, ast.Constant):
            return "cpu" if after.value in CPU_COMMANDS else "vulkan"
        return "pass" if isinstance(after, ast.Starred) else "vulkan"
    return None


def _first_arg(call: ast.Call) -> object:
    return call.args[0].value if call.args and isinstance(call.args[0], ast.Constant) else None


@cache
def _runs(path: Path, qualname: str) -> tuple[bool, bool]:
    """(needs Vulkan, passes its arguments on to the engine) for one function."""
    module = scan(path)
    node = module.functions.get(qualname)
    if node is None:
        return False, False
    _runs_in_progress.add((path, qualname))
    try:
        return _walk(module, node)
    finally:
        _runs_in_progress.discard((path, qualname))


_runs_in_progress: set[tuple[Path, str]] = set()


def _resolve(module: ModuleScan, names: dict[str, str], name: str) -> tuple[Path, str] | None:
    """The function a name in ``module`` stands for, when the scan can follow it."""
    if name in module.functions and name not in names:
        return module.path, name
    qualified = names.get(name)
    return _module_file(qualified) if qualified else None


def _walk(module: ModuleScan, top: ast.AST) -> tuple[bool, bool]:
    names = dict(module.names)
    for node in ast.walk(top):
        names.update(_imports(node, module.path.stem))
    passes = False
    for node in ast.walk(top):
        if isinstance(node, (ast.Name, ast.Attribute)) and _uses_entry(node, names):
            return True, passes
        if not isinstance(node, ast.Call):
            continue
        run = _engine_run(node, names)
        if run == "vulkan":
            return True, passes
        passes = passes or run == "pass"
        target = node.func.id if isinstance(node.func, ast.Name) else None
        found = _resolve(module, names, target) if target else None
        if found is None or found in _runs_in_progress:
            continue
        vulkan, passing = _runs(*found)
        if vulkan or (passing and _first_arg(node) not in CPU_COMMANDS):
            return True, passes
    return False, passes


def _uses_entry(node: ast.AST, names: dict[str, str]) -> bool:
    if isinstance(node, ast.Name):
        qualified = names.get(node.id)
        if qualified is None:
            return False
        if any(_within(qualified, r) for r in RAW):
            return True
        return _within(qualified, "vkengine") and qualified.rpartition(".")[2] in ENTRY_POINTS
    assert isinstance(node, ast.Attribute)
    base = node.value.id if isinstance(node.value, ast.Name) else None
    qualified = names.get(base, "") if base else ""
    return _within(qualified, "vkengine") and node.attr in ENTRY_POINTS


def needs_vulkan(path: Path, qualname: str) -> bool:
    """Whether function ``qualname`` of file ``path`` (a test or a fixture) needs Vulkan."""
    return _runs(Path(path).resolve(), qualname)[0]


@cache
def module_draws(path: Path) -> bool:
    """Whether the module runs the engine to draw in a subprocess anywhere (a command line
    with ``-m vkengine`` or ``VKENGINE`` followed by anything but a command that draws
    nothing, or handed to a helper whose first argument is not such a command)."""
    module = scan(Path(path).resolve())
    tree = module.tree
    names = dict(module.names)
    for node in ast.walk(tree):
        names.update(_imports(node, module.path.stem))
    for node in ast.walk(tree):
        if isinstance(node, (ast.List, ast.Tuple)):
            run = _engine_run(ast.Call(func=ast.Name("list"), args=[node], keywords=[]), names)
        elif isinstance(node, ast.Call):
            run = _engine_run(node, names)
            target = node.func.id if isinstance(node.func, ast.Name) else None
            found = _resolve(module, names, target) if target else None
            if run is None and found is not None and _runs(*found)[1] \
                    and _first_arg(node) not in CPU_COMMANDS:
                return True
        else:
            continue
        if run == "vulkan":
            return True
    return False
