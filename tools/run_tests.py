"""``make test``: the suite as two pytest processes side by side, one a half of the folders.

    .venv/bin/python tools/run_tests.py [--jobs N] [PYTEST_ARGS...]

pytest runs one test at a time, and most of the suite's time is a test waiting for a
process it started (the engine, Xvfb, Chromium) or lavapipe drawing on one core: two
halves of the folders run at once keep both cores of a small machine busy. The halves are
``FIRST`` (the commands, the notebook, the project, the gpu layer) and everything else
(the scene, rendering, window, generator and API tests, and any test file directly in
tests/), about equal in time (tests/README.md). The first half's output is shown as it
runs, the second's after it; the exit status is the first non-zero one.

``--jobs 1`` runs one pytest as before; so does a PYTEST_ARGS that names a test path
(``tests/scene``, ``tests/x.py::test_y``): it is run as given.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"
#: The first half, by folder (the before/after durations in tests/README.md).
FIRST = ("commands", "notebook", "project", "gpu")


def halves() -> tuple[list[str], list[str]]:
    """The test folders and files of each half, as paths relative to the checkout."""
    first, second = [], []
    for path in sorted(TESTS.iterdir()):
        if path.is_dir() and path.name in FIRST:
            first.append(path)
        elif (path.is_dir() and any(path.rglob("test_*.py"))) or (
                path.is_file() and path.name.startswith("test_") and path.suffix == ".py"):
            second.append(path)
    return ([str(p.relative_to(ROOT)) for p in first],
            [str(p.relative_to(ROOT)) for p in second])


def names_a_path(args: list[str]) -> bool:
    return any(not a.startswith("-") and (ROOT / a.split("::")[0]).exists() for a in args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    parser.add_argument("--jobs", type=int, default=int(os.environ.get("JOBS", "2") or 2),
                        help="1: one pytest process (default 2, or $JOBS)")
    args, pytest_args = parser.parse_known_args(argv)
    command = [sys.executable, "-m", "pytest"]
    if args.jobs <= 1 or names_a_path(pytest_args):
        return subprocess.run([*command, *pytest_args], cwd=ROOT).returncode
    first, second = halves()
    with tempfile.TemporaryFile("w+", encoding="utf-8", errors="replace") as log:
        later = subprocess.Popen([*command, *pytest_args, *second], cwd=ROOT,
                                 stdout=log, stderr=subprocess.STDOUT)
        try:
            print(f"run_tests: {' '.join(first)} here; {' '.join(second)} beside it "
                  "(shown after)", flush=True)
            code = subprocess.run([*command, *pytest_args, *first], cwd=ROOT).returncode
            later_code = later.wait()
        finally:
            if later.poll() is None:
                later.terminate()
                later.wait()
        log.seek(0)
        print(f"\nrun_tests: {' '.join(second)}:", flush=True)
        sys.stdout.write(log.read())
    return code or later_code


if __name__ == "__main__":
    raise SystemExit(main())
