"""Command-line tests for the generator: success paths, --help, every usage and file error."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import generator as g
from generator.cli import main

pytestmark = pytest.mark.cpu

TEAPOT = str(Path(__file__).resolve().parents[2] / "scenes" / "models" / "teapot.patch")


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize(
    ("argv", "nv", "nt"),
    [
        (["plane", "2", "3"], 16, 18),
        (["box", "2.5", "3"], 96, 108),
        (["sphere", "1", "10", "10"], 9 * 11 + 20, 180),
        (["cone", "1", "2", "4", "3"], 3 * 5 + 4 + 5, 24),
        (["cylinder", "0.5", "1.5", "8", "2"], 27 + 18, 48),
        (["torus", "2", "0.5", "8", "6"], 63, 96),
        (["ring", "1.5", "2.5", "16"], 68, 64),
        (["patch", TEAPOT, "4"], 32 * 25, 32 * 32),
    ],
)
@pytest.mark.parametrize("ext", [".3d", ".ply", ".obj", "ascii.3d"])
def test_generate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], nv: int, nt: int, ext: str
) -> None:
    extra = ["--ascii"] if ext == "ascii.3d" else []
    out = tmp_path / ("model" + (".3d" if ext == "ascii.3d" else ext))
    rc, _stdout, err = run([*argv, str(out), *extra], capsys)
    assert (rc, err) == (0, "")
    assert os.listdir(tmp_path) == [out.name]
    if out.suffix == ".obj":
        text = out.read_text()
        assert text.count("\nv ") == nv and text.count("\nf ") == nt
        return
    mesh = g.read_model(out)
    assert (mesh.vertex_count, mesh.triangle_count) == (nv, nt)
    head = out.read_bytes()[:300].decode("ascii", "replace")
    assert ("format ascii 1.0" in head) == bool(extra)
    cmd = " ".join(["generator", *argv, str(out), *extra])
    assert f"\ncomment {cmd}\n" in head


def test_info(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s.3d"
    assert main(["sphere", "2", "8", "4", str(out)]) == 0
    rc, stdout, err = run(["info", str(out)], capsys)
    assert rc == 0 and err == ""
    assert "vertices:  43" in stdout and "triangles: 48" in stdout
    assert "min (-2" in stdout and "max (2" in stdout
    assert "comment generator sphere 2 8 4" in stdout
    assert "s, t:" in stdout


def test_help(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(["--help"], capsys)
    assert rc == 0
    for cmd in ("plane", "box", "sphere", "cone", "patch", "cylinder", "torus", "ring", "info"):
        assert cmd in out
    rc, out, _ = run(["sphere", "--help"], capsys)
    assert rc == 0
    for arg in ("RADIUS", "SLICES", "STACKS", "OUT", "--ascii", ".obj"):
        assert arg in out
    rc, out, _ = run(["patch", "--help"], capsys)
    assert rc == 0 and "PATCHFILE" in out and "TESSELLATION" in out


USAGE_ERRORS = [
    ([], "command"),
    (["frobnicate", "1", "x.3d"], "invalid choice"),
    (["plane"], "LENGTH"),
    (["plane", "2"], "DIVISIONS"),
    (["plane", "2", "3"], "OUT"),
    (["plane", "abc", "3", "{out}"], "LENGTH"),
    (["plane", "0", "3", "{out}"], "LENGTH"),
    (["plane", "-1", "3", "{out}"], "LENGTH"),
    (["plane", "inf", "3", "{out}"], "LENGTH"),
    (["plane", "2", "0", "{out}"], "DIVISIONS"),
    (["plane", "2", "1.5", "{out}"], "DIVISIONS"),
    (["plane", "2", "3", "{out}", "extra"], "unrecognized"),
    (["box", "2", "x", "{out}"], "DIVISIONS"),
    (["box", "0", "2", "{out}"], "LENGTH"),
    (["sphere", "1", "2", "10", "{out}"], "SLICES"),
    (["sphere", "1", "10", "1", "{out}"], "STACKS"),
    (["sphere", "nan", "10", "10", "{out}"], "RADIUS"),
    (["sphere", "1", "10000", "10000", "{out}"], "vertices"),
    (["sphere", "1", "10", "10", "{dir}/x.stl"], "OUT"),
    (["sphere", "1", "10", "10", "{dir}/x"], "OUT"),
    (["cone", "0", "2", "8", "2", "{out}"], "RADIUS"),
    (["cone", "1", "0", "8", "2", "{out}"], "HEIGHT"),
    (["cone", "1", "2", "2", "2", "{out}"], "SLICES"),
    (["cone", "1", "2", "8", "0", "{out}"], "STACKS"),
    (["cylinder", "1", "-2", "8", "1", "{out}"], "HEIGHT"),
    (["cylinder", "1", "2", "8", "0", "{out}"], "STACKS"),
    (["torus", "1", "2", "8", "8", "{out}"], "MINOR_RADIUS"),
    (["torus", "0", "2", "8", "8", "{out}"], "MAJOR_RADIUS"),
    (["torus", "2", "1", "8", "2", "{out}"], "STACKS"),
    (["ring", "2", "1", "8", "{out}"], "INNER_RADIUS"),
    (["ring", "1", "0", "8", "{out}"], "OUTER_RADIUS"),
    (["ring", "1", "2", "2", "{out}"], "SLICES"),
    (["patch", TEAPOT, "0", "{out}"], "TESSELLATION"),
    (["patch", TEAPOT, "ten", "{out}"], "TESSELLATION"),
    (["patch", TEAPOT, "2000", "{out}"], "vertices"),
    (["info"], "FILE"),
]


@pytest.mark.parametrize(("argv", "name"), USAGE_ERRORS)
def test_usage_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], name: str
) -> None:
    argv = [a.format(out=tmp_path / "out.3d", dir=tmp_path) for a in argv]
    rc, _out, err = run(argv, capsys)
    assert rc == 2
    assert err.startswith("generator: error: ") and err.endswith("\n")
    assert err.count("\n") == 1, "one line, no traceback"
    assert name in err
    assert os.listdir(tmp_path) == []


def test_output_directory_is_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "d.3d").mkdir()
    rc, _, err = run(["plane", "1", "1", str(tmp_path / "d.3d")], capsys)
    assert rc == 2 and "OUT" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["patch", "{dir}/missing.patch", "3", "{out}"], "missing.patch: cannot read"),
        (["patch", "{dir}/bad.patch", "3", "{out}"], "bad.patch:2: "),
        (["plane", "1", "1", "{dir}/no/such/dir/p.3d"], "cannot write"),
        (["info", "{dir}/missing.3d"], "missing.3d: cannot read"),
        (["info", "{dir}/bad.patch"], "bad.patch: "),
    ],
)
def test_file_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    (tmp_path / "bad.patch").write_text("1\n1, 2, 3\n")
    argv = [a.format(out=tmp_path / "out.3d", dir=tmp_path) for a in argv]
    rc, _, err = run(argv, capsys)
    assert rc == 1
    assert err.startswith("generator: error: ") and err.count("\n") == 1
    assert message in err
    assert sorted(os.listdir(tmp_path)) == ["bad.patch"]


def test_failed_run_keeps_old_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.3d"
    assert main(["plane", "1", "1", str(out)]) == 0
    before = out.read_bytes()
    rc, _, _ = run(["sphere", "1", "2", "2", str(out)], capsys)
    assert rc == 2 and out.read_bytes() == before


def test_python_dash_m(tmp_path: Path) -> None:
    out = tmp_path / "b.3d"
    proc = subprocess.run(
        [sys.executable, "-m", "generator", "box", "1", "2", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    mesh = g.read_model(out)
    assert mesh.vertex_count == 54
    proc = subprocess.run(
        [sys.executable, "-m", "generator", "box", "1", "0", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2 and "DIVISIONS" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_matches_library(tmp_path: Path) -> None:
    out = tmp_path / "t.3d"
    assert main(["torus", "3", "1", "12", "7", str(out)]) == 0
    a, b = g.read_model(out), g.torus(3.0, 1.0, 12, 7)
    np.testing.assert_array_equal(a.interleaved(), b.interleaved())
    np.testing.assert_array_equal(a.indices, b.indices)


# --- extreme values: one line, no numpy warning (warnings are errors in these runs) -------

STRICT = [sys.executable, "-W", "error", "-m", "generator"]
STRICT_ENV = {
    **os.environ,
    "PYTHONPATH": str(Path(__file__).resolve().parents[2]),
    "PYTHONWARNINGS": "error",
}
HUGE = "9" * 1_000_000  # a 1 MB line: quoted cut short
LONG_ARG = "9" * 100_000  # the longest argument Linux passes is 128 KiB


def strict(argv: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*STRICT, *argv], env=STRICT_ENV, capture_output=True, text=True, check=False, timeout=60
    )


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["plane", "1e39", "3"], ["LENGTH"]),
        (["box", "3.5e38", "1"], ["LENGTH"]),
        (["sphere", "1e400", "8", "4"], ["RADIUS"]),
        (["sphere", "1", "8", "1e400"], ["STACKS"]),
        (["cone", "1", "1e300", "8", "2"], ["HEIGHT"]),
        (["cylinder", "3.4028236e38", "1", "8", "2"], ["RADIUS"]),
        # Each length fits float32, their sum does not: caught on the result.
        (["torus", "3e38", "2e38", "8", "8"], ["MAJOR_RADIUS", "MINOR_RADIUS"]),
        (["ring", "1", "1e39", "8"], ["OUTER_RADIUS"]),
        (["stars", "10", "1e39"], ["RADIUS"]),
        (["plane", LONG_ARG, "3"], ["LENGTH", "100,000 characters"]),
        (["plane", "1", LONG_ARG], ["DIVISIONS", "100,000 characters"]),
    ],
)
def test_overflowing_arguments(tmp_path: Path, argv: list[str], names: list[str]) -> None:
    proc = strict([*argv, str(tmp_path / "out.3d")])
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("generator: error: ") and proc.stderr.count("\n") == 1
    assert len(proc.stderr) < 400, "a long argument is quoted cut short"
    for name in names:
        assert name in proc.stderr
    assert os.listdir(tmp_path) == []


def test_largest_lengths_still_work(tmp_path: Path) -> None:
    out = tmp_path / "big.3d"
    proc = strict(["torus", "2e38", "1e38", "8", "8", str(out)])
    assert (proc.returncode, proc.stderr) == (0, "")
    mesh = g.read_model(out)
    assert np.isfinite(mesh.positions).all() and np.abs(mesh.positions).max() > 2.9e38


ZEROS = ", ".join(["0"] * 16)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("1000000000000\n" + ZEROS + "\n1\n1, 2, 3\n", 1, "1,000,000,000,000, but the file"),
        ("9" * 40 + "\n" + ZEROS + "\n1\n1, 2, 3\n", 1, "but the file has only 3"),
        (HUGE + "\n" + ZEROS + "\n1\n1, 2, 3\n", 1, "1,000,000 characters"),
        ("1\n" + ZEROS + "\n" + "9" * 30 + "\n1, 2, 3\n", 3, "number of control points"),
        ("1\n" + ZEROS[:-1] + "1" + "9" * 30 + "\n1\n1, 2, 3\n", 2, "index 1999"),
        ("1\n" + ZEROS[:-1] + HUGE + "\n1\n1, 2, 3\n", 2, "out of range"),
        ("1\n" + ZEROS[:-1] + "-" + "9" * 30 + "\n1\n1, 2, 3\n", 2, "negative"),
        ("1\n" + ZEROS + "\n1\n1e39, 2, 3\n", 4, "float32"),
        ("1\n" + ZEROS + "\n1\n-1e300, 2, 3\n", 4, "float32"),
        ("1\n" + ZEROS + "\n1\n" + HUGE + ", 2, 3\n", 4, "float32"),
        ("1\n" + ZEROS + "\n1\n1, 2, " + HUGE + "x\n", 4, "1,000,007 characters"),
    ],
)
def test_patch_file_extremes(tmp_path: Path, text: str, line: int, message: str) -> None:
    patch = tmp_path / "bad.patch"
    patch.write_text(text)
    proc = strict(["patch", str(patch), "2", str(tmp_path / "out.3d")])
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith(f"generator: error: {patch}:{line}: ")
    assert proc.stderr.count("\n") == 1 and len(proc.stderr) < 400
    assert message in proc.stderr
    assert os.listdir(tmp_path) == ["bad.patch"]


def test_patch_at_float32_limit_is_finite(tmp_path: Path) -> None:
    patch = tmp_path / "edge.patch"
    indices = ", ".join(str(i % 2) for i in range(16))
    patch.write_text(f"1\n{indices}\n2\n-3.4e38, 1e-300, 3.4e38\n3.4e38, -3e38, 1\n")
    out = tmp_path / "edge.3d"
    proc = strict(["patch", str(patch), "3", str(out)])
    assert (proc.returncode, proc.stderr) == (0, "")
    assert np.isfinite(g.read_model(out).interleaved()).all()
