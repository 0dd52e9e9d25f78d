"""The test suite on every supported Python this machine has, and on the lowest and newest
versions of the dependencies ``pyproject.toml`` allows (``make test-matrix``).

    python3 tools/test_matrix.py [--lanes py3.12,lowest] [--list] [-- PYTEST_ARGS...]

Lanes:

* ``py3.11`` ... ``py3.14``: that interpreter, the newest dependencies pip resolves for it.
* ``lowest``: the oldest supported interpreter present, every direct dependency (the
  project's and the ``test`` extra's) pinned to the minimum ``pyproject.toml`` names.
* ``newest``: the newest interpreter present, every package upgraded to its newest release.

Each lane has its own virtual environment under ``.venv-matrix/<lane>/`` with the project
installed editable; it is made again only when ``pyproject.toml`` or the lane's pins change.
The lanes use the Mesa driver ``make`` fetched into ``.venv/mesa`` when it is there (a
link), so every lane draws with the same lavapipe as ``make test``. Interpreters are looked
for on ``PATH`` (``python3.X``) and in pyenv's folder (``$PYENV_ROOT`` or ``~/.pyenv``,
``versions/3.X.*``); a missing one is one line saying so, and its lane is skipped. The exit
status is 0 only when every lane that ran passed; a closing table gives each lane's Python,
numpy, result and time.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MATRIX = ROOT / ".venv-matrix"
SUPPORTED = ("3.11", "3.12", "3.13", "3.14")
LANES = (*(f"py{v}" for v in SUPPORTED), "lowest", "newest")


def say(text: str) -> None:
    print(f"test-matrix: {text}", flush=True)


def _version_of(python: str) -> str | None:
    """``X.Y`` of an interpreter, or None when it does not run."""
    try:
        out = subprocess.run([python, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def find_interpreter(version: str) -> str | None:
    """An interpreter of ``version`` (``3.X``): on PATH, else pyenv's newest patch release."""
    on_path = shutil.which(f"python{version}")
    candidates = [on_path] if on_path else []
    pyenv = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"

    def patch(p: Path) -> tuple[int, ...]:
        return tuple(int(x) for x in re.findall(r"\d+", p.name))

    found = [p for p in pyenv.glob(f"{version}.*") if re.fullmatch(r"\d+\.\d+\.\d+", p.name)]
    for folder in sorted(found, key=patch, reverse=True):
        candidates.append(str(folder / "bin" / f"python{version}"))
    for python in candidates:
        # pyenv's shims answer for versions that are not installed: ask the interpreter.
        if Path(python).exists() and _version_of(python) == version:
            return python
    return None


def minimums(pyproject: dict) -> list[str]:
    """``name==minimum`` for every direct dependency written ``name>=minimum``."""
    project = pyproject["project"]
    deps = [*project["dependencies"], *project["optional-dependencies"]["test"]]
    pins = []
    for dep in deps:
        m = re.fullmatch(r"\s*([A-Za-z0-9_.\-]+)\s*>=\s*([0-9][^,;\s]*)\s*", dep)
        if m is None:
            raise SystemExit(f"test-matrix: cannot pin {dep!r} to its minimum (write 'name>=X')")
        pins.append(f"{m[1]}=={m[2]}")
    return pins


@dataclass
class Lane:
    name: str
    python: str
    pins: list[str]
    upgrade: bool

    @property
    def venv(self) -> Path:
        return MATRIX / self.name

    @property
    def bin(self) -> Path:
        return self.venv / "bin"


def plan(names: list[str], pyproject: dict) -> list[Lane]:
    present = {v: find_interpreter(v) for v in SUPPORTED}
    lanes = []
    for name in names:
        if name.startswith("py"):
            python = present[name[2:]]
            if python is None:
                say(f"skip {name}: no python{name[2:]} on PATH or in pyenv's versions folder")
                continue
            lanes.append(Lane(name, python, [], False))
            continue
        have = [v for v in SUPPORTED if present[v]]
        if not have:
            say(f"skip {name}: no supported interpreter found")
            continue
        if name == "lowest":
            lanes.append(Lane(name, present[have[0]], minimums(pyproject), False))
        else:
            lanes.append(Lane(name, present[have[-1]], [], True))
    return lanes


def prepare(lane: Lane) -> None:
    """The lane's virtual environment, made again only when its inputs changed."""
    stamp = lane.venv / ".installed"
    digest = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()
                            + "\n".join([lane.python, *lane.pins, str(lane.upgrade)]).encode()
                            ).hexdigest()
    if stamp.is_file() and stamp.read_text() == digest and (lane.bin / "python").exists():
        return
    say(f"{lane.name}: making {lane.venv.relative_to(ROOT)} with {lane.python}")
    shutil.rmtree(lane.venv, ignore_errors=True)
    subprocess.run([lane.python, "-m", "venv", str(lane.venv)], check=True)
    pip = [str(lane.bin / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    subprocess.run([*pip, "--upgrade", "pip"], check=True, stdout=subprocess.DEVNULL)
    cmd = [*pip, "-e", f"{ROOT}[test]"]
    if lane.pins:
        constraints = lane.venv / "constraints.txt"
        constraints.write_text("".join(f"{p}\n" for p in lane.pins))
        cmd += ["-c", str(constraints)]
    if lane.upgrade:
        cmd += ["--upgrade", "--upgrade-strategy", "eager"]
    subprocess.run(cmd, check=True)
    mesa = ROOT / ".venv" / "mesa"
    if mesa.is_dir() and not (lane.venv / "mesa").exists():
        (lane.venv / "mesa").symlink_to(mesa, target_is_directory=True)
    stamp.write_text(digest)


def versions(lane: Lane) -> str:
    code = ("import sys, numpy, PIL, trimesh, vulkan; from importlib.metadata import version; "
            "print('Python %d.%d.%d' % sys.version_info[:3], 'numpy', numpy.__version__, "
            "'Pillow', PIL.__version__, 'trimesh', trimesh.__version__, "
            "'vulkan', version('vulkan'), 'pytest', version('pytest'))")
    out = subprocess.run([str(lane.bin / "python"), "-c", code], capture_output=True, text=True)
    return out.stdout.strip() or out.stderr.strip().splitlines()[-1]


def run(lane: Lane, pytest_args: list[str]) -> tuple[int, float]:
    env = {**os.environ, "VIRTUAL_ENV": str(lane.venv),
           "PATH": f"{lane.bin}{os.pathsep}{os.environ.get('PATH', '')}"}
    env.pop("PYTHONHOME", None)
    t0 = time.perf_counter()
    # tools/run_tests.py, as ``make test``: the suite as two pytest processes side by side
    # (run with the lane's interpreter, it starts both with it).
    code = subprocess.run([str(lane.bin / "python"), str(ROOT / "tools" / "run_tests.py"),
                           "-p", "no:cacheprovider", *pytest_args], cwd=ROOT, env=env).returncode
    return code, time.perf_counter() - t0


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="tools/test_matrix.py", description=__doc__.split("\n")[0])
    p.add_argument("--lanes", default=",".join(LANES),
                   help=f"comma-separated lanes (default all: {','.join(LANES)})")
    p.add_argument("--list", action="store_true", help="print the lanes' interpreters and exit")
    p.add_argument("pytest_args", nargs="*", help="arguments for pytest (after --)")
    args = p.parse_args(argv)
    names = [n for n in args.lanes.split(",") if n]
    unknown = [n for n in names if n not in LANES]
    if unknown:
        p.error(f"unknown lane(s) {', '.join(unknown)} (known: {', '.join(LANES)})")
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    lanes = plan(names, pyproject)
    if args.list:
        for lane in lanes:
            print(f"{lane.name}: {lane.python}" + (f" ({' '.join(lane.pins)})" if lane.pins
                                                   else ""))
        return 0
    rows = []
    for lane in lanes:
        t0 = time.perf_counter()
        try:
            prepare(lane)
        except subprocess.CalledProcessError as exc:
            say(f"{lane.name}: could not install the project ({exc})")
            rows.append((lane.name, "-", "install failed", time.perf_counter() - t0))
            continue
        what = versions(lane)
        say(f"{lane.name}: {what}")
        code, seconds = run(lane, args.pytest_args or ["-q"])
        rows.append((lane.name, what, "passed" if code == 0 else f"FAILED (exit {code})",
                     time.perf_counter() - t0))
    print()
    for name, what, result, seconds in rows:
        print(f"{name:8} {result:18} {seconds:6.0f} s  {what}")
    if not rows:
        say("no lane ran")
        return 1
    return 0 if all(r[2] == "passed" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
