"""Issue 32, §6-9, 11, 12, 14: nothing a command writes is lost or half-written, and no input
it reads can crash or hang it.

* §6: ``--report`` (and ``-o``, ``compare --out``) never writes where an input is.
* §7: two times that print alike get two files; the same time twice is one line.
* §8: ``vkengine examples`` on a full disk (``ulimit -f``, a monkeypatched ENOSPC) leaves
  nothing behind, and the next run works.
* §9: an image sequence never mixes an earlier run's frames with this one's.
* §11: the report after a batch: a decompression bomb as a reference, a name that is not
  UTF-8, a report folder that cannot be written.
* §12: a FIFO or a device as a reference: refused at once, "not a regular file".
* §14: a folder name too long for ``examples``, one short line.
"""

from __future__ import annotations

import errno
import os
import resource
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.commands import cli, examples, report
from vkengine.commands.batch_plan import Job, Outcome
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0.3" diry="0.5" dirz="1"/>'


def run(*args: str, timeout: float = 180, **kw: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vkengine", *args], capture_output=True,
                          text=True, timeout=timeout, **kw)  # type: ignore[call-overload]


def one_line(done: subprocess.CompletedProcess, code: int, *parts: str) -> None:
    assert done.returncode == code, done.stdout + done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    for part in parts:
        assert part in done.stderr, done.stderr


def png_claiming(width: int, height: int) -> bytes:
    """A PNG of a few bytes whose header claims ``width`` x ``height`` (a bomb)."""
    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(b"")) + chunk(b"IEND", b""))


def textured_scene(folder: Path, texture: str) -> Path:
    """A box textured with ``texture`` (a path relative to ``folder``, written here)."""
    folder.mkdir(parents=True, exist_ok=True)
    tex = folder / texture
    tex.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.full((8, 8, 3), 90, np.uint8)).save(tex)
    path = scene_file(folder, model("box.3d", colour(), texture=texture), LIGHT, size=48)
    return path.rename(folder / "cube.xml")


# -- §6 outputs never land on inputs -----------------------------------------------------

def test_report_is_refused_in_an_input_folder(tmp_path: Path) -> None:
    """A group's texture named like the report's first picture survives a ``--report`` into
    its folder: refused before any render, as ``--out`` over an input is."""
    group = tmp_path / "subs" / "g1"
    scene = textured_scene(group, "img/0000_render.png")
    texture = (group / "img" / "0000_render.png").read_bytes()
    done = run("batch", str(tmp_path / "subs"), "--out", str(tmp_path / "out"),
               "--report", str(group))
    one_line(done, 2, "--report", "input", str(scene))
    assert (group / "img" / "0000_render.png").read_bytes() == texture
    assert not (group / "index.html").exists() and not (tmp_path / "out").exists()
    # Its img/ as --out, and the references' folder, are refused too.
    (tmp_path / "rep").mkdir()
    done = run("batch", str(scene), "--out", str(tmp_path / "rep" / "img"), "--report",
               str(tmp_path / "rep"))
    one_line(done, 2, "img/", "--out")
    refs = tmp_path / "refs"
    refs.mkdir()
    Image.fromarray(np.zeros((48, 48, 3), np.uint8)).save(refs / "cube.png")
    done = run("batch", str(scene), "--out", str(tmp_path / "out"), "--compare", str(refs),
               "--report", str(refs))
    one_line(done, 2, "--report", "references")


def test_output_is_never_a_file_the_scene_reads(tmp_path: Path) -> None:
    """``vkengine scene.xml -o tex.png`` where tex.png is the scene's texture."""
    scene = textured_scene(tmp_path, "tex.png")
    before = (tmp_path / "tex.png").read_bytes()
    done = run(str(scene), "-o", str(tmp_path / "tex.png"))
    one_line(done, 1, "--output", "tex.png", "input")
    assert (tmp_path / "tex.png").read_bytes() == before


# -- §7 times that print alike ------------------------------------------------------------

def test_times_that_print_alike_get_their_own_files(tmp_path: Path) -> None:
    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=32)
    out = tmp_path / "out"
    done = run("batch", str(scene), "--out", str(out), "--time", "1,1.0000001")
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["scene_t1.0000001.png", "scene_t1.png"]
    done = run("batch", str(scene), "--out", str(tmp_path / "out2"), "--time", "1",
               "--time", "0,1.0")
    one_line(done, 2, "--time", "given twice")
    assert not (tmp_path / "out2").exists()


# -- §8 examples on a full disk -----------------------------------------------------------

def _fsize_limit() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (16 << 10, 16 << 10))


def test_examples_on_a_full_disk_leave_nothing(tmp_path: Path) -> None:
    """Under ``ulimit -f`` 16 KB (a file of the examples is larger): one line, no file or
    folder left, and the next run (no limit) copies them all."""
    dest = tmp_path / "ex"
    done = subprocess.run([sys.executable, "-m", "vkengine", "examples", str(dest)],
                          capture_output=True, text=True, timeout=120,
                          preexec_fn=_fsize_limit)
    assert not dest.exists(), sorted(dest.rglob("*"))
    one_line(done, 1, "ulimit -f")
    done = run("examples", str(dest), timeout=120)
    assert done.returncode == 0, done.stderr
    shipped = examples.shipped_files(examples.examples_dir())
    for rel in shipped:
        assert (dest / rel).read_bytes() == (examples.examples_dir() / rel).read_bytes()


def test_a_failed_copy_removes_what_it_made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                            ) -> None:
    """ENOSPC on the fifth file: the four copied and the folders made are removed; an empty
    folder that was there stays, empty."""
    calls = []
    real = shutil.copyfileobj

    def full(src: object, dst: object, *a: object) -> None:
        calls.append(1)
        if len(calls) == 5:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(src, dst, *a)  # type: ignore[arg-type]

    monkeypatch.setattr(examples.shutil, "copyfileobj", full)
    dest = tmp_path / "empty"
    dest.mkdir()
    with pytest.raises(EngineError, match="No space left on device") as err:
        examples.copy_examples(dest)
    assert "\n" not in str(err.value)
    assert list(dest.iterdir()) == []
    assert examples.check_destination(dest) is None   # a second run may use it


# -- §9 image sequences ---------------------------------------------------------------------

class FakeTarget:
    """What ``write_sequence`` draws from: frames of one grey level, and a KeyboardInterrupt
    at frame ``stop`` (a Ctrl-C during the render)."""

    def __init__(self, level: int, stop: int | None = None) -> None:
        from types import SimpleNamespace

        from vkengine.rendering.renderer import RenderOptions

        self.level, self.stop, self.drawn = level, stop, 0
        self.width = self.height = 4
        # what each frame's PNG text chunks are taken from (vkengine.provenance)
        self.renderer = SimpleNamespace(scene=SimpleNamespace(path="s.xml"),
                                        options=RenderOptions(), samples=1)

    def draw(self, t: float, read: bool = True) -> np.ndarray:
        if self.drawn == self.stop:
            raise KeyboardInterrupt
        self.drawn += 1
        return np.full((4, 4, 4), self.level, np.uint8)


def levels(folder: Path) -> dict[str, int]:
    out = {}
    for p in sorted(folder.iterdir()):
        with Image.open(p) as im:
            out[p.name] = int(np.asarray(im)[0, 0, 0])
    return out


def test_a_shorter_sequence_leaves_no_frame_of_the_earlier_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "seq" / "f.png"
    out.parent.mkdir()
    cli.write_sequence(FakeTarget(10), out, 5, 30.0)   # type: ignore[arg-type]
    cli.write_sequence(FakeTarget(200), out, 3, 30.0)   # type: ignore[arg-type]
    assert levels(out.parent) == {"f_0000.png": 200, "f_0001.png": 200, "f_0002.png": 200}
    assert "earlier" in capsys.readouterr().err   # said so


def test_an_interrupted_sequence_keeps_the_earlier_set_whole(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "seq" / "f.png"
    out.parent.mkdir()
    cli.write_sequence(FakeTarget(10), out, 5, 30.0)   # type: ignore[arg-type]
    with pytest.raises(KeyboardInterrupt):
        cli.write_sequence(FakeTarget(200, stop=3), out, 5, 30.0)   # type: ignore[arg-type]
    # Not frames 0-2 of this run before 3-4 of the earlier one: the earlier set, whole.
    assert levels(out.parent) == {f"f_{k:04d}.png": 10 for k in range(5)}
    assert "none of this run's frames" in capsys.readouterr().err
    # A first run interrupted leaves no frame at all (no set that looks complete).
    with pytest.raises(KeyboardInterrupt):
        cli.write_sequence(FakeTarget(200, stop=2), tmp_path / "g.png", 4, 30.0)  # type: ignore[arg-type]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]


def test_ctrl_c_during_a_sequence_keeps_no_frame_of_it(tmp_path: Path) -> None:
    """A real SIGINT to ``vkengine -o f.png --frames N`` while it renders: exit 130, one
    line, and the folder holds the earlier run's 3 frames, unmixed."""
    import signal
    import time

    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=64)
    out = tmp_path / "seq"
    out.mkdir()
    done = run(str(scene), "-o", str(out / "f.png"), "--frames", "3")
    assert done.returncode == 0, done.stderr
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = subprocess.Popen([sys.executable, "-m", "vkengine", str(scene), "-o",
                             str(out / "f.png"), "--frames", "100000", "--size", "128x128",
                             "--time", "0.5"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            # SIGINT as a terminal gives it: a suite started in the
                            # background of a shell (``make test &``) ignores SIGINT,
                            # and its children would inherit that and never see this one.
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while not any(out.glob(".f_frames-*/f_0004.png")) and time.monotonic() < deadline:
        time.sleep(0.2)   # until it has written a few frames of its own
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "none of this run's frames" in err and "Traceback" not in err, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


# -- §11 the report after the batch --------------------------------------------------------

def rendered_job(tmp_path: Path, scene: Path, index: int, reference: Path | None = None
                 ) -> tuple[Job, Outcome]:
    """A job the batch rendered (its image written) and its outcome, without Vulkan."""
    out = tmp_path / "out" / f"r{index}.png"
    out.parent.mkdir(exist_ok=True)
    Image.fromarray(np.full((16, 16, 3), 40 * index, np.uint8)).save(out)
    job = Job(scene, f"r{index}", [0.0], [out], reference, tmp_path / "out" / f"d{index}.png")
    outcome = Outcome(job.name, seconds=[0.01])
    if reference is not None:
        outcome.error = f"{reference}: the image is over the limit of 89,478,485 pixels"
    return job, outcome


def test_report_survives_a_bomb_and_a_name_that_is_not_utf8(tmp_path: Path) -> None:
    bomb = tmp_path / "refs" / "a.png"
    bomb.parent.mkdir()
    bomb.write_bytes(png_claiming(100_000, 100_000))
    latin1 = tmp_path / "subs" / os.fsdecode(b"gr\xe9") / "b.xml"   # from an old zip
    pairs = [rendered_job(tmp_path, tmp_path / "subs" / "g1" / "a.xml", 0, bomb),
             rendered_job(tmp_path, latin1, 1)]
    jobs, outcomes = [p[0] for p in pairs], [p[1] for p in pairs]
    index = report.write_report(tmp_path / "rep", jobs, outcomes, [str(tmp_path / "subs")],
                                bomb.parent)
    page = index.read_text(encoding="utf-8")
    assert "gr\\xe9" in page
    csv_text = (tmp_path / "rep" / "results.csv").read_text(encoding="utf-8")
    assert "gr\\xe9" in csv_text
    assert not list((tmp_path / "rep" / "img").glob("ref_*"))   # the bomb is not shown


def test_a_batch_of_a_latin1_group_prints_and_reports_under_a_strict_stdout(
        tmp_path: Path) -> None:
    """The summary table and the report of a group folder named in Latin-1, with a stdout
    that refuses what is not UTF-8 (PYTHONIOENCODING=utf-8): nothing crashes after the
    renders."""
    folder = Path(os.fsdecode(bytes(tmp_path) + b"/subs/gr\xe9"))
    folder.mkdir(parents=True)
    scene_file(folder, model("sphere.3d", colour()), LIGHT, size=24).rename(
        folder / os.fsdecode(b"c\xe9.xml"))
    done = subprocess.run([sys.executable, "-m", "vkengine", "batch", str(tmp_path / "subs"),
                           "--out", str(tmp_path / "out"), "--report", str(tmp_path / "rep")],
                          capture_output=True, timeout=180,
                          env={**os.environ, "PYTHONIOENCODING": "utf-8"})
    assert done.returncode == 0, (done.stdout + done.stderr).decode("utf-8", "replace")
    assert b"c\\udce9" in done.stdout   # the table's name escaped, not a crash
    assert "gr\\xe9" in (tmp_path / "rep" / "results.csv").read_text(encoding="utf-8")


def test_report_that_cannot_be_written_is_one_line_and_no_page(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    job, outcome = rendered_job(tmp_path, tmp_path / "s" / "a.xml", 0)
    rep = tmp_path / "rep"
    report.write_report(rep, [job], [outcome], [str(tmp_path / "s")])
    assert (rep / "index.html").is_file()

    def full(*args: object, **kw: object) -> tuple[int, str]:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report.tempfile, "mkstemp", full)
    monkeypatch.setattr(report.os, "link", full)
    with pytest.raises(EngineError, match="No space left on device") as err:
        report.write_report(rep, [job], [outcome], [str(tmp_path / "s")])
    assert "\n" not in str(err.value) and "--report" in str(err.value)
    assert not (rep / "index.html").exists()   # no page over a half-written report
    assert not [p for p in rep.rglob("*") if p.name.endswith(".tmp")]


# -- §12 FIFOs and devices as references ---------------------------------------------------

def test_a_fifo_or_a_device_as_a_reference_is_refused_at_once(tmp_path: Path) -> None:
    render = tmp_path / "r.png"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(render)
    fifo = tmp_path / "ref.png"
    os.mkfifo(fifo)
    done = run("compare", str(render), str(fifo), timeout=60)
    one_line(done, 2, "not a regular file (a FIFO)")
    done = run("compare", str(render), "/dev/zero", timeout=60)
    one_line(done, 2, "/dev/zero", "not a regular file")
    # The report reads references too: a FIFO among them does not stop it.
    code = (
        "import sys; from pathlib import Path; import numpy as np; from PIL import Image\n"
        "from vkengine.commands import report\n"
        "from vkengine.commands.batch_plan import Job, Outcome\n"
        f"t = Path({str(tmp_path)!r}); Image.fromarray(np.zeros((8, 8, 3), np.uint8))"
        ".save(t / 'o.png')\n"
        "job = Job(t / 'a.xml', 'a', [0.0], [t / 'o.png'], t / 'ref.png', t / 'd.png')\n"
        "report.write_report(t / 'rep', [job], [Outcome('a', seconds=[0.01])], [str(t)], t)\n"
        "print('written')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and "written" in done.stdout, done.stderr


# -- §14 names too long ----------------------------------------------------------------------

def test_examples_into_a_name_too_long_is_one_short_line(tmp_path: Path) -> None:
    done = run("examples", str(tmp_path / ("x" * 300)), timeout=60)
    one_line(done, 1, "too long")
    assert len(done.stderr) < 200


def test_a_batch_goes_on_past_a_group_folder_with_a_long_name(tmp_path: Path) -> None:
    """A 248-character group folder (legal) makes an output name the system refuses: the
    name is cut to fit and every group renders."""
    for group in ("g" * 248, "ok"):
        folder = tmp_path / "subs" / group
        folder.mkdir(parents=True)
        scene_file(folder, model("sphere.3d", colour()), LIGHT, size=24).rename(
            folder / "cube.xml")
    out = tmp_path / "out"
    done = run("batch", str(tmp_path / "subs"), "--out", str(out))
    assert done.returncode == 0, done.stdout[-500:] + done.stderr[-500:]
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 2 and all(len(n.encode()) <= 255 for n in names), names
    assert all(n.endswith("cube.png") for n in names)


def test_output_names_too_long_are_one_short_line(tmp_path: Path) -> None:
    """Each command's output option with a name the system refuses: one short line before
    any work (they were tracebacks: ``Path.is_dir`` raises ENAMETOOLONG)."""
    scene = scene_file(tmp_path, model("sphere.3d", colour()), LIGHT, size=16)
    long = str(tmp_path / ("x" * 300))
    near = str(tmp_path / ("y" * 250))   # legal, but not with _0000 added
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    for args, code in (([str(scene), "-o", f"{long}.png"], 1),
                       ([str(scene), "-o", f"{long}/a.png"], 1),
                       ([str(scene), "-o", f"{near}.png", "--frames", "2"], 1),
                       (["compare", str(scene), str(scene), "--out", f"{long}.png"], 2),
                       (["compare", f"{long}.png", f"{long}.png"], 2),
                       (["demo", "--offscreen", "-o", f"{long}.png"], 1),
                       ([str(scene), "--screenshots", long], 1)):
        done = run(*args, env=env)
        one_line(done, code, "too long")
        assert len(done.stderr) < 200, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["scene.xml", "sphere.3d", "plane.3d", "box.3d"])
