"""Generator speed: whole-process wall clock (best of 3) and in-process model reading.

Run: .venv/bin/python benchmarks/bench_generator.py
Prints a table of target vs measured seconds; exits 1 if a target is missed
(the targets are for an ordinary desktop; slow CI machines may miss them).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 3


def _teapot() -> Path:
    """The course's teapot: ../shared/reference next to the repo, else the shipped copy."""
    for candidate in (
        ROOT.parent / "shared" / "reference" / "teapot.patch",
        ROOT / "scenes" / "models" / "teapot.patch",
    ):
        if candidate.is_file():
            return candidate
    raise SystemExit("teapot.patch not found")


def _generator_command() -> list[str]:
    """The installed console script next to this interpreter, else ``python -m generator``."""
    script = Path(sys.executable).with_name("generator")
    if script.is_file():
        return [str(script)]
    found = shutil.which("generator")
    return [found] if found else [sys.executable, "-m", "generator"]


def _best(fn: Callable[[], None]) -> float:
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _process(args: list[str]) -> Callable[[], None]:
    cmd = [*_generator_command(), *args]

    def go() -> None:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr.strip()}")

    return go


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        sphere = str(Path(tmp) / "s.3d")
        teapot = str(Path(tmp) / "t.3d")
        rows: list[tuple[str, float | None, float]] = []

        def baseline() -> None:
            subprocess.run([sys.executable, "-c", "import numpy"], check=True)

        # No target: the floor every generator run pays (interpreter start + numpy import),
        # printed so that a slow or busy machine is recognisable in the table.
        rows.append(("python -c 'import numpy' (baseline)", None, _best(baseline)))
        rows.append(
            ("generator sphere 1 1000 1000 s.3d", 0.5, _best(_process(["sphere", "1", "1000",
                                                                        "1000", sphere])))
        )  # fmt: skip
        rows.append(
            (f"generator patch {_teapot().name} 64 t.3d", 0.2,
             _best(_process(["patch", str(_teapot()), "64", teapot])))
        )  # fmt: skip

        from generator import read_model

        mesh = read_model(sphere)  # warm the page cache and the import
        rows.append(
            (f"read_model(s.3d), {mesh.vertex_count:,} vertices", 0.1,
             _best(lambda: read_model(sphere)))
        )  # fmt: skip

    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{width}}  {'target s':>9}  {'best of 3 s':>11}  ok")
    print(f"{'-' * width}  {'-' * 9}  {'-' * 11}  --")
    missed = 0
    for name, target, measured in rows:
        if target is None:
            print(f"{name:<{width}}  {'-':>9}  {measured:>11.3f}")
            continue
        ok = measured <= target
        missed += not ok
        print(f"{name:<{width}}  {target:>9.3f}  {measured:>11.3f}  {'yes' if ok else 'NO'}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
