"""Issue 13, PLY: integers of any size, files larger or smaller than their header says
(refused from the size, before reading or allocating), and a small fuzz campaign in which
only ModelError may ever escape the reader."""

from __future__ import annotations

import os
import random
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import generator as g
from generator import ModelError, read_model

pytestmark = pytest.mark.cpu

HEAD = ("ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
        "property float z\nelement face {m}\nproperty list uchar {itype} vertex_indices\n"
        "end_header\n")


def _error(path: Path) -> str:
    with pytest.raises(ModelError) as info:
        read_model(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text and len(text) < 400
    return text


def _ascii(tmp_path: Path, n: object, m: object, body: str, itype: str = "int") -> Path:
    path = tmp_path / "a.ply"
    path.write_text(HEAD.format(fmt="ascii", n=n, m=m, itype=itype) + body)
    return path


TRI = "0 0 0\n1 0 0\n0 1 0\n"


@pytest.mark.parametrize("index", ["9223372036854775808", "18446744073709551616",
                                   "1" + "0" * 400, "-9223372036854775809", "4294967296",
                                   # beyond Python's 4,300-digit limit on int() of text
                                   "9" * 5000, "-" + "9" * 5000])
def test_ascii_face_index_of_any_size(tmp_path: Path, index: str) -> None:
    text = _error(_ascii(tmp_path, 3, 1, TRI + f"3 0 1 {index}\n"))
    assert "face 0 refers to" in text
    assert ("negative" in text) if index.startswith("-") else ("out of range" in text)


@pytest.mark.parametrize("count", ["18446744073709551619", "1" + "0" * 400, "9" * 5000])
def test_ascii_face_count_of_any_size(tmp_path: Path, count: str) -> None:
    assert "does not match" in _error(_ascii(tmp_path, 3, 1, TRI + f"{count} 0 1 2\n"))


@pytest.mark.parametrize("value", ["1" * 400, "1e400", "-1e39", "inf", "nan"])
def test_ascii_coordinates_beyond_float32(tmp_path: Path, value: str) -> None:
    text = _error(_ascii(tmp_path, 3, 1, f"0 0 {value}\n1 0 0\n0 1 0\n3 0 1 2\n"))
    assert "vertex 0 has a non-finite position" in text


@pytest.mark.parametrize("n, m", [(10**30, 1), (3, 10**30), (10**1000, 10**1000),
                                  (2**64, 0), ("9" * 5000, 1)])
def test_huge_counts_are_refused_before_allocating(tmp_path: Path, n: int, m: int) -> None:
    for fmt in ("ascii", "binary_little_endian"):
        path = tmp_path / f"{fmt}.ply"
        path.write_text(HEAD.format(fmt=fmt, n=n, m=m, itype="int") + TRI)
        text = _error(path)
        assert "truncated" in text and "need at least" in text
        assert len(text) < 300  # a thousand-digit count is shown as its magnitude


def test_binary_header_claiming_more_than_the_file_has(tmp_path: Path) -> None:
    path = tmp_path / "s.3d"
    g.write_ply(path, g.sphere(1.0, 8, 4))
    data = path.read_bytes()
    n = g.sphere(1.0, 8, 4).vertex_count
    path.write_bytes(data.replace(f"element vertex {n}\n".encode(),
                                  b"element vertex 4000000000\n"))
    text = _error(path)
    assert "truncated" in text and "4,000,000,000 vertex" in text


def test_sparse_40_gb_file_is_refused_from_its_size(tmp_path: Path) -> None:
    path = tmp_path / "huge.3d"
    g.write_ply(path, g.plane(1.0, 1))
    os.truncate(path, 40 * 2**30)  # sparse: no disk space used; reading it would take minutes
    start = time.perf_counter()
    text = _error(path)
    assert "unexpected bytes" in text and "not read" in text
    # Not a speed claim: a read of 40 GB would not finish within the test's lifetime at all.
    assert time.perf_counter() - start < 5.0


def test_ascii_file_far_larger_than_its_header(tmp_path: Path) -> None:
    path = _ascii(tmp_path, 3, 1, TRI + "3 0 1 2\n")
    with open(path, "ab") as f:
        f.truncate(path.stat().st_size + 2**30)
    assert "unexpected bytes" in _error(path)


def test_binary_lists_allow_their_range_of_sizes(tmp_path: Path) -> None:
    # The size check takes lists as a range: a file of quads is inside it (not refused).
    path = tmp_path / "q.ply"
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "<f4")
    face = bytes([4]) + np.array([0, 1, 2, 3], "<i4").tobytes()
    path.write_bytes(HEAD.format(fmt="binary_little_endian", n=4, m=1, itype="int").encode()
                     + pts.tobytes() + face)
    assert read_model(path).triangle_count == 2
    path.write_bytes(path.read_bytes() + bytes(4096))
    assert "unexpected bytes" in _error(path)


def test_float_list_count_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "f.ply"
    path.write_text(HEAD.format(fmt="ascii", n=3, m=1, itype="int")
                    .replace("list uchar int", "list float int") + TRI + "3 0 1 2\n")
    assert "count type" in _error(path)


# --- fuzz ----------------------------------------------------------------------------------------


def _seeds(tmp_path: Path) -> list[bytes]:
    out = []
    mesh = g.sphere(1.0, 6, 3)
    for ascii_ in (False, True):
        p = tmp_path / "seed.3d"
        g.write_ply(p, mesh, comment="generator sphere 1 6 3 seed.3d", ascii=ascii_)
        out.append(p.read_bytes())
    out.append((HEAD.format(fmt="ascii", n=4, m=1, itype="int")
                + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n").encode())
    return out


_TOKENS = [b"0", b"3", b"4", b"-1", b"255", b"4294967296", b"1" * 40, b"1e39", b"nan",
           b"element face 9", b"property list uint int vertex_indices", b"\n", b" ",
           b"property double x", b"format binary_big_endian 1.0", b"end_header\n"]


def _mutate(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(5)
        at = rng.randrange(len(b) + 1)
        if op == 0 and b:
            b[min(at, len(b) - 1)] = rng.randrange(256)
        elif op == 1:
            b[at:at] = rng.choice(_TOKENS)
        elif op == 2:
            del b[at : at + rng.randint(1, 16)]
        elif op == 3:
            b = b[:at]
        else:
            b[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
    return bytes(b)


def test_fuzzed_ply_files_only_raise_model_error(tmp_path: Path) -> None:
    rng = random.Random(1313)
    seeds = _seeds(tmp_path)
    path = tmp_path / "fuzz.ply"
    outcomes = {"ok": 0, "error": 0}
    deadline = time.perf_counter() + 60.0  # bounds the test on a slow machine, not a claim
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy RuntimeWarning fails the case
        for case in range(400):
            if time.perf_counter() > deadline:
                break
            data = _mutate(rng, rng.choice(seeds))
            path.write_bytes(data)
            try:
                mesh = read_model(path)
            except ModelError as exc:
                text = str(exc)
                assert "\n" not in text and text.startswith(f"{path}: "), (case, text)
                outcomes["error"] += 1
            else:
                assert np.isfinite(mesh.interleaved()).all(), case
                assert mesh.indices.size == 0 or int(mesh.indices.max()) < mesh.vertex_count
                outcomes["ok"] += 1
    # Both outcomes occur: the mutations are neither all fatal nor all harmless.
    assert outcomes["error"] > 50 and outcomes["ok"] > 5, outcomes


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_empty_model_is_an_error(tmp_path: Path, fmt: str) -> None:
    path = tmp_path / "e.ply"
    path.write_text(HEAD.format(fmt=fmt, n=3, m=0, itype="int")
                    + (TRI if fmt == "ascii" else ""))
    if fmt != "ascii":
        path.write_bytes(path.read_bytes() + np.zeros(9, "<f4").tobytes())
    assert "holds no triangles (3 vertices, no faces)" in _error(path)


@pytest.mark.parametrize("face, expected", [
    ("3 0 1 18446744073709551616", "face 0 refers to vertex about 10^19, out of range"),
    ("18446744073709551616 0 1 2", "list count about 10^19 is out of range"),
    ("3 0 1 -5", "negative vertex index"),
    ("3 0 1 2 5", "5 values, its properties take 4"),
    ("4 0 1 2 " + "9" * 300, "face 0 refers to vertex about 10^299"),
    ("3 0 1 x", "malformed face line"),
])
def test_foreign_ascii_lists_checked_as_integers(tmp_path: Path, face: str,
                                                 expected: str) -> None:
    # An extra element sends the file to the general reader (trimesh), which reads lists
    # through floats: the integers are checked exactly before it sees them.
    body = TRI + face + "\n" + "7" * 30 + "\n"
    path = tmp_path / "x.ply"
    path.write_text(HEAD.format(fmt="ascii", n=3, m=1, itype="int")
                    .replace("end_header", "element extra 1\nproperty int v\nend_header")
                    + body)
    assert expected in _error(path)
    path.write_text(path.read_text().replace(face, "4 0 1 2 0"))
    assert read_model(path).triangle_count == 2
