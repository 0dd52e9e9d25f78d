"""tools/run_tests.py, what ``make test`` runs: its two halves hold every test module once,
and a PYTEST_ARGS that names a test path runs as given, in one process."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.cpu


def load_runner():
    spec = importlib.util.spec_from_file_location("run_tests", ROOT / "tools" / "run_tests.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_halves_hold_every_test_module_once() -> None:
    runner = load_runner()
    first, second = runner.halves()
    assert first and second and not set(first) & set(second)

    def modules(paths: list[str]) -> list[Path]:
        found: list[Path] = []
        for p in map(ROOT.joinpath, paths):
            found += sorted(p.rglob("test_*.py")) if p.is_dir() else [p]
        return found

    every = sorted((ROOT / "tests").rglob("test_*.py"))
    every = [p for p in every if "_artifacts" not in p.parts]
    assert sorted(modules(first) + modules(second)) == every


def test_a_named_test_path_is_run_as_given() -> None:
    runner = load_runner()
    assert runner.names_a_path(["-q", "tests/project/test_run_tests.py::test_x"])
    assert runner.names_a_path(["tests/scene"])
    assert not runner.names_a_path(["-q", "-m", "not vulkan and not window", "-x"])
