"""Test infrastructure shared by every test module.

* Every Vulkan object a test creates lives under ``VK_LAYER_KHRONOS_validation`` with a
  debug-utils messenger (``VKENGINE_VALIDATION=1`` is set for this process and for every
  subprocess it starts). Any warning or error the layer reports fails the test that was
  running, with the message printed; engine subprocesses exit 3 when the layer spoke.
* ``xdisplay`` starts a private Xvfb on a free display and stops it by its PID.
* ``reference`` is the course's reference scenes and screenshots, ``../shared/reference``
  next to the repository (they are not in it). Without them a test that uses the fixture
  is skipped with a reason naming the missing directory; with
  ``VKENGINE_REQUIRE_REFERENCE=1`` (set by .ci/run) it fails instead.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

os.environ["VKENGINE_VALIDATION"] = "1"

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
    if "vkengine.gpu.context" not in sys.modules:
        return None
    return sys.modules["vkengine.gpu.context"].validation_log


def _check_validation(phase: str) -> None:
    log = _log()
    if log is None or not log.messages:
        return
    messages = list(log.messages)
    log.clear()
    text = "\n".join(f"  - {m}" for m in messages)
    raise AssertionError(f"Vulkan validation layer reported {len(messages)} message(s) "
                         f"during {phase}:\n{text}")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    log = _log()
    if log is not None:
        log.clear()
    yield
    _check_validation("set-up")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Iterator[None]:
    result = yield
    _check_validation("the test")
    return result


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    result = yield
    _check_validation("tear-down")
    return result


def pytest_report_header(config: pytest.Config) -> list[str]:
    return ["vulkan: VKENGINE_VALIDATION=1, VK_LAYER_KHRONOS_validation with a debug-utils "
            "messenger on every Vulkan test; any message fails the test"]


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
    from xvfb import XvfbError, start_xvfb, stop_xvfb

    try:
        proc, display = start_xvfb()
    except XvfbError as exc:
        pytest.fail(str(exc))
    try:
        yield display
    finally:
        stop_xvfb(proc)
