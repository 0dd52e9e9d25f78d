"""The marks every module writes (``pytestmark``) are checked at collection against what its
tests use (tests/conftest.py, "Marks"): seeded modules, one mistake each, collected in a
scratch copy of the suite's conftest and helpers; each mistake fails the collection with
a line naming the test and the mark to write, and the correct module passes."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.cpu

SEEDED = {
    "test_unmarked.py": """
def test_nothing():
    assert True
""",
    "test_cpu_but_vulkan.py": """
import pytest
from vkengine.gpu.context import create_context

pytestmark = pytest.mark.cpu

def test_makes_a_context():
    create_context()
""",
    "test_vulkan_but_window.py": """
import pytest

pytestmark = pytest.mark.vulkan

def test_on_the_display(xdisplay):
    assert xdisplay
""",
    "test_cpu_written_beside_vulkan.py": """
import pytest

pytestmark = pytest.mark.vulkan

@pytest.mark.cpu
def test_says_both():
    assert True
""",
    "test_right.py": """
import pytest
from vkengine.gpu.context import create_context

pytestmark = pytest.mark.cpu

def test_plain():
    assert True

@pytest.mark.vulkan
def test_makes_a_context():
    create_context()

@pytest.mark.vulkan
@pytest.mark.window
def test_on_the_display(xdisplay):
    create_context()
""",
}


def collect(tmp_path: Path, names: list[str]) -> subprocess.CompletedProcess[str]:
    tests = tmp_path / "tests"
    shutil.copytree(ROOT / "tests" / "helpers", tests / "helpers",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "tests" / "conftest.py", tests / "conftest.py")
    for name in names:
        (tests / name).write_text(SEEDED[name], encoding="utf-8")
    return subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
         "--rootdir", str(tmp_path), "-c", "/dev/null", "-m", "not vulkan and not window",
         *[str(tests / n) for n in names]],
        capture_output=True, text=True, cwd=tmp_path, timeout=120)


def test_each_seeded_mistake_fails_the_collection(tmp_path: Path) -> None:
    done = collect(tmp_path, sorted(SEEDED))
    assert done.returncode != 0
    lines = [line.strip() for line in (done.stdout + done.stderr).splitlines()]
    found = {line.split("::")[0].rpartition("/")[2]: line for line in lines if "::" in line
             and ": " in line}
    assert "4 test(s) marked otherwise than they need" in done.stderr, done.stderr
    assert "no mark: write pytestmark = pytest.mark.cpu" in found["test_unmarked.py"]
    assert "it uses Vulkan: mark the test @pytest.mark.vulkan" in found["test_cpu_but_vulkan.py"]
    assert "mark it @pytest.mark.window" in found["test_vulkan_but_window.py"]
    assert "marked cpu on the test and vulkan" in found["test_cpu_written_beside_vulkan.py"]
    assert "test_right.py" not in found, found["test_right.py"]


def test_a_module_marked_right_is_collected_into_its_lanes(tmp_path: Path) -> None:
    done = collect(tmp_path, ["test_right.py"])
    assert done.returncode == 0, done.stdout + done.stderr
    # The CPU-only lane's selection: the plain test only.
    assert "test_right.py::test_plain" in done.stdout
    assert "test_makes_a_context" not in done.stdout
    assert "test_on_the_display" not in done.stdout
