"""Test infrastructure shared by every test module.

* Every Vulkan object a test creates lives under ``VK_LAYER_KHRONOS_validation`` with a
  debug-utils messenger and its synchronization validation (``VKENGINE_VALIDATION=1`` and
  ``VKENGINE_VALIDATION_FEATURES=sync`` are set for this process and for every subprocess
  it starts). Any warning or error the layer reports fails the test that was
  running, with the message printed; engine subprocesses exit 3 when the layer spoke.
* ``xdisplay`` starts a private Xvfb on a free display and stops it by its PID.
* ``reference`` is the course's reference scenes and screenshots, ``../shared/reference``
  next to the repository (they are not in it). Without them a test that uses the fixture
  is skipped with a reason naming the missing directory; with
  ``VKENGINE_REQUIRE_REFERENCE=1`` (set by .ci/run) it fails instead.
* ``display`` is that server as ``DISPLAY``; ``open_app`` opens WindowApps on it.

Marks, written: every module has a ``pytestmark`` at its top, ``pytest.mark.cpu``,
``pytest.mark.vulkan`` or ``[pytest.mark.vulkan, pytest.mark.window]``, and a test that needs
more than its module says has its own ``@pytest.mark.vulkan`` / ``@pytest.mark.window`` (a
module of CPU and Vulkan tests is marked cpu; ``-m`` sees every mark of a test, so a mark is
only ever added). ``make test-fast`` runs ``-m "not vulkan and not window"``, the CPU-only
lane. At collection (``pytest_collection_modifyitems``) the marks are checked against this
rule, and collection fails, listing every test whose marks say less than it needs and the
mark to write:

* ``window``: the test uses the ``xdisplay`` fixture, directly or through another fixture
  (``display``, ``open_app``), or starts an Xvfb of its own (``start_xvfb``).
* ``vulkan``, by module: every test of a module that runs the engine to draw in a
  subprocess (a command line with ``-m vkengine``, ``helpers.engine.VKENGINE`` or a path
  ``.../vkengine`` followed by anything but ``check``, ``models``, ``examples`` or
  ``--help``);
  by test, in any other module: its code, a fixture it uses, or a function they call (in
  its module, ``helpers`` or here, followed transitively) uses a name that makes Vulkan
  objects (``create_context``, ``OffscreenRenderer``, ``SceneRenderer``, ``vkengine.render``,
  ``vkengine.Renderer``, ``WindowApp``, ...: so does the ``gpu`` fixture) or the raw
  binding (``vulkan``, ``vkengine.gpu.vk``), or calls ``cli.main`` / ``batch.main`` /
  ``demo.main`` to draw. tests/helpers/marks.py reads this from the code.
* ``cpu``: every other test (no Vulkan, no X server).

A written mark may say more than the rule sees (``vulkan`` or ``window`` for what a test
reaches in a way the rule cannot read: a kernel or a script it starts, an Xvfb of a
fixture's own), never less, but for ``@pytest.mark.cpu`` written on the test itself, which
overrides the vulkan rule where it sees a name but the test makes no Vulkan object.

The marks cannot drift: a test without the ``vulkan`` mark that creates a Vulkan instance
in this process (``vkCreateInstance`` is counted) or starts a ``vkengine`` subprocess that
draws (``subprocess.Popen`` is watched) fails, saying so.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import ClassVar

import pytest

os.environ["VKENGINE_VALIDATION"] = "1"
# The layer's synchronization validation too (gpu/instance.py, VkValidationFeaturesEXT):
# a missing barrier, wrong stage or access mask, or wrong layout fails the test. Set
# VKENGINE_VALIDATION_FEATURES= (empty) to run without it, e.g. to time what it costs.
os.environ.setdefault("VKENGINE_VALIDATION_FEATURES", "sync")

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference"
ARTIFACTS = ROOT / "tests" / "_artifacts"
REQUIRE_REFERENCE_ENV = "VKENGINE_REQUIRE_REFERENCE"


def reference_missing() -> str | None:
    """Why the reference scenes cannot be used (one line), or None when they are there."""
    if (REFERENCE / "README.md").is_file():
        return None
    return (f"the course's reference scenes are missing: no {REFERENCE} (they live next to "
            "the repository, not in it; see docs/usage.md, 'Conformance with the course's "
            "screenshots')")


def require_reference() -> Path:
    """``REFERENCE``; else skip the calling test, or fail it when ``VKENGINE_REQUIRE_REFERENCE``
    is 1 (CI, where a skip would hide that nothing was compared)."""
    why = reference_missing()
    if why is None:
        return REFERENCE
    if os.environ.get(REQUIRE_REFERENCE_ENV, "") not in ("", "0"):
        pytest.fail(f"{why}; {REQUIRE_REFERENCE_ENV}=1 requires them", pytrace=False)
    pytest.skip(why)


def _log():
    # Imported lazily: CPU-only test modules must not need the Vulkan loader.
    if "vkengine.gpu.instance" not in sys.modules:
        return None
    return sys.modules["vkengine.gpu.instance"].validation_log


def _check_validation(phase: str) -> None:
    log = _log()
    if log is None or not log.messages:
        return
    messages = list(log.messages)
    log.clear()
    text = "\n".join(f"  - {m}" for m in messages)
    raise AssertionError(f"Vulkan validation layer reported {len(messages)} message(s) "
                         f"during {phase}:\n{text}")


# -- markers ------------------------------------------------------------------------------

MARKERS = (
    "cpu: the test needs neither Vulkan nor an X server (put on every other test; written "
    "on a test, it overrides the vulkan rule)",
)
#: vkengine subcommands and options that draw nothing: a subprocess running one needs no mark.
CPU_COMMANDS = frozenset({"check", "models", "examples", "--help", "-h", "--version"})


def pytest_configure(config: pytest.Config) -> None:
    for line in MARKERS:
        config.addinivalue_line("markers", line)
    if not any(isinstance(f, _VulkanImportHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _VulkanImportHook())
    if "vulkan" in sys.modules:
        _count_instances(sys.modules["vulkan"])
    if not getattr(subprocess.Popen.__init__, "_vkengine_watched", False):
        subprocess.Popen.__init__ = _watched_popen(subprocess.Popen.__init__)


def _fixture_functions(item: pytest.Item) -> Iterator[tuple[Path, str]]:
    """(file, qualified name) of the test function and of every fixture it uses."""
    function = getattr(item, "function", None)
    if function is not None:
        yield Path(function.__code__.co_filename), function.__qualname__
    info = getattr(item, "_fixtureinfo", None)
    for name in item.fixturenames:
        defs = info.name2fixturedefs.get(name) if info is not None else None
        func = getattr(defs[-1], "func", None) if defs else None
        code = getattr(func, "__code__", None)
        if code is not None:
            yield Path(code.co_filename), func.__qualname__


def _starts_xvfb(item: pytest.Item) -> bool:
    function = getattr(item, "function", None)
    return function is not None and "start_xvfb" in function.__code__.co_names


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Check every test's written marks against the rule in this docstring; collection
    fails, listing each test whose marks disagree and what to write."""
    from helpers.marks import module_draws, needs_vulkan

    problems = []
    for item in items:
        window = "xdisplay" in item.fixturenames or _starts_xvfb(item)
        vulkan = module_draws(item.path) or any(
            needs_vulkan(path, name) for path, name in _fixture_functions(item)
            if path.suffix == ".py" and path.is_file())
        problem = mark_problem(item, vulkan=vulkan, window=window)
        if problem is not None:
            problems.append(f"  {item.nodeid}: {problem}")
    if problems:
        raise pytest.UsageError(
            f"{len(problems)} test(s) marked otherwise than they need (tests/conftest.py, "
            "'Marks'):\n" + "\n".join(problems))


def _written(item: pytest.Item, name: str) -> list[pytest.Node]:
    """The nodes (the test, its class, its module) that carry mark ``name``."""
    return [node for node in item.listchain() if any(m.name == name for m in node.own_markers)]


def mark_problem(item: pytest.Item, *, vulkan: bool, window: bool) -> str | None:
    """What is wrong with ``item``'s written marks, given what the rule finds it needs
    (``vulkan``, ``window``); None when they agree."""
    cpu_on, vulkan_on, window_on = (_written(item, n) for n in ("cpu", "vulkan", "window"))
    if not (cpu_on or vulkan_on):
        return (f"no mark: write pytestmark = pytest.mark.{'vulkan' if vulkan else 'cpu'} "
                "at the top of its module (or mark the test)")
    if cpu_on and item in cpu_on and (vulkan_on or window_on):
        return ("marked cpu on the test and vulkan or window too: a test in a vulkan module "
                "that needs no Vulkan goes into a module marked cpu")
    if vulkan and not vulkan_on and item not in cpu_on:
        return ("it uses Vulkan: mark the test @pytest.mark.vulkan (or @pytest.mark.cpu, "
                "where it makes no Vulkan object)")
    if window and not window_on:
        return "it uses an X server (xdisplay, start_xvfb): mark it @pytest.mark.window"
    return None


# -- what a test did: Vulkan instances made here, engine subprocesses started ---------------

class _Activity:
    instances = 0
    engines: ClassVar[list[str]] = []


def _count_instances(vulkan: object) -> None:
    """Count every ``vkCreateInstance`` made through the binding (the engine calls it as
    ``vk.vkCreateInstance``, looked up at each call)."""
    create = getattr(vulkan, "vkCreateInstance", None)
    if create is None or getattr(create, "_vkengine_counted", False):
        return

    def counted(*args: object, **kwargs: object) -> object:
        _Activity.instances += 1
        return create(*args, **kwargs)

    counted._vkengine_counted = True  # type: ignore[attr-defined]
    vulkan.vkCreateInstance = counted  # type: ignore[attr-defined]


class _VulkanImportHook(importlib.abc.MetaPathFinder):
    """Counts instances from the moment ``vulkan`` is imported (lazily, by a test)."""

    def find_spec(self, fullname: str, path: object = None, target: object = None):
        if fullname != "vulkan":
            return None
        sys.meta_path.remove(self)  # once: later imports find the module in sys.modules
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_count(module: object) -> None:
            exec_module(module)
            _count_instances(module)

        spec.loader.exec_module = exec_and_count  # type: ignore[method-assign]
        return spec


def _draws(argv: object) -> str | None:
    """The command line when ``argv`` runs the engine to draw (not check/models/...)."""
    if isinstance(argv, (str, bytes, os.PathLike)):
        return None
    try:
        words = [os.fsdecode(a) if isinstance(a, (bytes, os.PathLike)) else str(a) for a in argv]
    except TypeError:
        return None
    for i, word in enumerate(words):
        engine = (word == "vkengine" and i > 0 and words[i - 1] == "-m") or (
            Path(word).name == "vkengine" and i == 0)
        if engine:
            rest = words[i + 1:]
            return None if rest and rest[0] in CPU_COMMANDS else " ".join(words)[:200]
    return None


def _watched_popen(init: Callable) -> Callable:
    def watched(self: subprocess.Popen, args: object, *rest: object, **kw: object) -> None:
        line = _draws(args)
        if line is not None:
            _Activity.engines.append(line)
        init(self, args, *rest, **kw)

    watched._vkengine_watched = True  # type: ignore[attr-defined]
    return watched


def _check_marks(item: pytest.Item, before: int) -> None:
    """Fail a test that made a Vulkan instance or drew in a subprocess without ``vulkan``."""
    made = _Activity.instances - before
    engines, _Activity.engines = _Activity.engines, []
    if item.get_closest_marker("vulkan") is not None or not (made or engines):
        return
    did = [f"created {made} Vulkan instance(s)"] if made else []
    did += [f"ran the engine: {line}" for line in engines[:3]]
    raise AssertionError(
        f"{item.nodeid} is not marked vulkan but {'; '.join(did)}: mark it "
        "@pytest.mark.vulkan, or teach tests/helpers/marks.py the name it reached Vulkan by")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    log = _log()
    if log is not None:
        log.clear()
    item.stash[_INSTANCES_KEY] = _Activity.instances
    _Activity.engines = []
    yield
    _check_validation("set-up")


_INSTANCES_KEY = pytest.StashKey[int]()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Iterator[None]:
    result = yield
    _check_validation("the test")
    _check_marks(item, item.stash.get(_INSTANCES_KEY, _Activity.instances))
    return result


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    result = yield
    _check_validation("tear-down")
    return result


def pytest_report_header(config: pytest.Config) -> list[str]:
    return ["vulkan: VKENGINE_VALIDATION=1, VK_LAYER_KHRONOS_validation with a debug-utils "
            "messenger and synchronization validation (VKENGINE_VALIDATION_FEATURES=sync) "
            "on every Vulkan test; any message fails the test"]


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    lines = config.stash.get(SMOKE_KEY, [])
    for line in lines:
        terminalreporter.write_line(line)


SMOKE_KEY = pytest.StashKey[list]()


@pytest.fixture
def report(request: pytest.FixtureRequest):
    """``report(line)`` prints ``line`` in the run's closing summary."""
    stash = request.config.stash
    stash.setdefault(SMOKE_KEY, [])
    return stash[SMOKE_KEY].append


@pytest.fixture
def gpu():
    """A validated Vulkan context on the default device, destroyed after the test."""
    from vkengine.gpu.context import create_context

    ctx, _ = create_context(validation=True)
    try:
        yield ctx
    finally:
        ctx.destroy()


@pytest.fixture(scope="session")
def reference() -> Path:
    """The reference directory (see ``require_reference``: skip or fail when missing)."""
    return require_reference()


@pytest.fixture(scope="session")
def xdisplay() -> Iterator[str]:
    """A private Xvfb server; yields its ``DISPLAY`` string, e.g. ``":5"``."""
    from helpers.xvfb import xvfb_fixture

    yield from xvfb_fixture()


@pytest.fixture
def display(xdisplay: str, monkeypatch: pytest.MonkeyPatch) -> str:
    """``xdisplay`` as this test's ``DISPLAY`` (Wayland's left out)."""
    monkeypatch.setenv("DISPLAY", xdisplay)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    return xdisplay


@pytest.fixture
def open_app(display: str) -> Iterator[Callable]:
    """``open_app(path, options, **kw)``: a WindowApp (``kw``: WindowOptions fields), paused,
    without the overlay, closed after the test."""
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene
    from vkengine.window import WindowApp, WindowOptions

    apps = []

    def make(path: Path, options: RenderOptions | None = None, **kw: object) -> WindowApp:
        kw.setdefault("present", "immediate")
        kw.setdefault("overlay_seconds", 0.0)   # these tests compare with offscreen renders
        app = WindowApp(load_scene(path), options or RenderOptions(), WindowOptions(**kw))
        apps.append(app)
        app.clock.paused = True
        return app

    yield make
    for app in apps:
        app.close()
