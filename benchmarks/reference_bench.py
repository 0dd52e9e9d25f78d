"""What the benchmarks on the course's reference scenes share (bench_batch.py,
bench_report.py): the scenes' folder and their preparation (the conformance tests'), the
validation layer off, and the options and check every such benchmark starts with.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The checkout itself too: tests/generator/ would otherwise be taken for the generator
# package (a namespace portion wins over an editable install's finder).
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from conftest import REFERENCE  # noqa: E402
from helpers.reference import prepare_scene  # noqa: E402

# The tests' conftest turns validation on for the process it is imported into: a benchmark
# measures the engine as users run it.
os.environ["VKENGINE_VALIDATION"] = "0"


def parse_args(doc: str, prog: str, extra: tuple[tuple[str, int], ...] = (),
               flags: tuple[str, ...] = ()) -> argparse.Namespace | None:
    """``--repeat`` (3) and ``--jobs`` (1), then ``extra`` integer options (name, default)
    and ``flags`` (on/off); None, with a line printed, when the reference scenes are
    missing."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    for name, default in extra:
        p.add_argument(name, type=int, default=default)
    for name in flags:
        p.add_argument(name, action="store_true")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--jobs", type=int, default=1)
    args = p.parse_args()
    if not REFERENCE.is_dir():
        print(f"{prog}: {REFERENCE} is missing (the course's reference scenes)")
        return None
    return args


__all__ = ["REFERENCE", "ROOT", "parse_args", "prepare_scene"]
