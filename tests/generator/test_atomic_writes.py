"""The generator's file output under faults: signals, SIGKILL leftovers, non-regular targets,
permissions, full disks and file-size limits, and a stdout reader that goes away.

Each test runs the real command line in a subprocess (``python -W error -m generator``),
since signals, ulimit and broken pipes act on a process, and checks the directory
afterwards: the old file intact or the new one complete, and no temporary file.
"""

from __future__ import annotations

import os
import re
import signal
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import generator as g
from generator._atomic import atomic_writer

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "error"}
GENERATOR = [sys.executable, "-W", "error", "-m", "generator"]
# The real command line, with the model writer's file made to stall after its first
# write (it prints "writing" and sleeps), so a signal lands in the middle of a write
# however loaded the machine is.
SLOW_DRIVER = """
import sys, time
import generator.obj, generator.ply
from generator._atomic import atomic_writer

class Stalling:
    def __init__(self, f):
        self.f = f
    def write(self, data):
        self.f.write(data)
        self.f.flush()
        print("writing", flush=True)
        time.sleep(600)

class StallingWriter:
    def __init__(self, path):
        self.real = atomic_writer(path)
    def __enter__(self):
        return Stalling(self.real.__enter__())
    def __exit__(self, *exc):
        return self.real.__exit__(*exc)

generator.ply.atomic_writer = generator.obj.atomic_writer = StallingWriter
from generator.cli import main
sys.exit(main(sys.argv[1:]))
"""


def start_stalled(args: list[str]) -> subprocess.Popen[str]:
    """Run the command line with a write that stalls; return once it is writing."""
    # The signals as a terminal would deliver them, even when the suite itself was started
    # in the background or under nohup (a non-interactive shell's "cmd &" ignores SIGINT,
    # nohup SIGHUP, and the child would inherit that).
    def default_signals() -> None:
        for signum in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
            signal.signal(signum, signal.SIG_DFL)

    proc = subprocess.Popen(
        [sys.executable, "-W", "error", "-c", SLOW_DRIVER, *args], env=ENV,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=default_signals,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    assert line == "writing\n", (line, proc.communicate())
    return proc


def generate(args: list[str], **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*GENERATOR, *args], env=ENV, capture_output=True, text=True, check=False, timeout=120,
        **kw,  # type: ignore[call-overload]
    )


def temp_files(directory: Path) -> list[str]:
    return sorted(n for n in os.listdir(directory) if n.endswith(".tmp"))


def old_model(path: Path) -> bytes:
    assert subprocess.run([*GENERATOR, "plane", "1", "1", str(path)], env=ENV).returncode == 0
    return path.read_bytes()


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_signal_during_write_removes_temp_file(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "big.3d"
    before = old_model(out)
    proc = start_stalled(["sphere", "1", "8", "4", str(out)])
    assert len(temp_files(tmp_path)) == 1
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert os.listdir(tmp_path) == ["big.3d"], "the temporary file was left behind"
    assert out.read_bytes() == before, "the old model must be untouched"
    if signum == signal.SIGINT:  # KeyboardInterrupt: the command line's own message
        assert proc.returncode == 130 and err == "generator: error: interrupted\n"
    else:  # re-sent after the clean-up: the process ends as the signal's default says
        assert proc.returncode == -signum and err == ""


def test_sigkill_leftover_is_removed_by_next_write(tmp_path: Path) -> None:
    out = tmp_path / "big.3d"
    proc = start_stalled(["sphere", "1", "8", "4", str(out)])
    proc.kill()
    proc.communicate(timeout=60)
    found = temp_files(tmp_path)  # SIGKILL cannot be caught
    assert len(found) == 1 and os.path.getsize(tmp_path / found[0]) > 0
    leftover = found[0]
    match = re.fullmatch(r"\.big\.3d\.~([0-9a-f]{4})\.(\d+)\.[0-9a-f]{8}\.tmp", leftover)
    assert match, leftover
    host = match.group(1)
    # Files the sweep must not touch: a user's look-alikes, another host's temporary
    # file, and one of a process that is still running (this one).
    keep = [
        ".big.3d.tmp",
        "big.3d.~1.tmp",
        f".big.3d.~{host}.{proc.pid}.0123456789.tmp",
        f".big.3d.~{'0000' if host != '0000' else '1111'}.{proc.pid}.deadbeef.tmp",
        f".big.3d.~{host}.{os.getpid()}.deadbeef.tmp",
        f".other.3d.~{host}.{proc.pid}.deadbeef.tmp",
    ]
    for name in keep:
        (tmp_path / name).write_text("user data")
    result = generate(["plane", "1", "2", str(out)])
    assert (result.returncode, result.stderr) == (0, "")
    assert sorted(os.listdir(tmp_path)) == sorted(["big.3d", *keep])
    assert g.read_model(out).vertex_count == 9


def _null_device(folder: Path) -> Path:
    """A character device that discards writes. As root, a private node in ``folder`` (a
    writer that regressed to replacing devices then breaks only that node, never the
    machine's /dev/null); otherwise /dev/null itself, which a non-root writer cannot replace.
    """
    if os.geteuid() != 0:
        return Path(os.devnull)
    node = folder / "null"
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    return node


def test_device_and_fifo_targets_are_written_not_replaced(tmp_path: Path,
                                                          tmp_path_factory) -> None:
    device = _null_device(tmp_path_factory.mktemp("dev"))
    null_link = tmp_path / "null.3d"
    null_link.symlink_to(device)
    result = generate(["sphere", "1", "8", "4", str(null_link)])
    assert (result.returncode, result.stderr) == (0, "")
    assert null_link.is_symlink() and stat.S_ISCHR(os.stat(device).st_mode)

    fifo = tmp_path / "pipe.3d"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    result = generate(["sphere", "1", "8", "4", str(fifo)])
    reader.join(timeout=60)
    assert (result.returncode, result.stderr) == (0, "")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced"
    regular = tmp_path / "regular.3d"
    assert generate(["sphere", "1", "8", "4", str(regular)]).returncode == 0
    # The same bytes as a file, less the comment line that names the output.
    assert received[0].replace(b"pipe.3d", b"regular.3d") == regular.read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["null.3d", "pipe.3d", "regular.3d"]


def test_library_writer_on_a_device(tmp_path: Path) -> None:
    device = _null_device(tmp_path)
    with atomic_writer(device) as f:
        f.write(b"discarded")
    assert stat.S_ISCHR(os.stat(device).st_mode)


def test_symlink_is_followed_and_kept(tmp_path: Path) -> None:
    real = tmp_path / "real.3d"
    before = old_model(real)
    link = tmp_path / "link.3d"
    link.symlink_to("real.3d")
    assert generate(["plane", "1", "3", str(link)]).returncode == 0
    assert link.is_symlink() and os.readlink(link) == "real.3d"
    assert real.read_bytes() != before and g.read_model(real).vertex_count == 16
    assert sorted(os.listdir(tmp_path)) == ["link.3d", "real.3d"]


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o755, 0o444])
def test_replaced_file_keeps_its_permissions(tmp_path: Path, mode: int) -> None:
    out = tmp_path / "m.obj"
    old_model(out)
    out.chmod(mode)
    assert generate(["box", "1", "2", str(out)]).returncode == 0
    assert stat.S_IMODE(out.stat().st_mode) == mode
    assert "\nf " in out.read_text()


def test_new_file_mode_follows_umask(tmp_path: Path) -> None:
    out = tmp_path / "m.3d"
    result = generate(["box", "1", "2", str(out)], preexec_fn=lambda: os.umask(0o027))
    assert result.returncode == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o640


def check_file_error(result: subprocess.CompletedProcess[str], path: Path, reason: str) -> None:
    """One line, exit 1, naming the user's path (never the temporary file)."""
    assert result.returncode == 1
    assert result.stderr == f"generator: error: cannot write {str(path)!r}: {reason}\n"


def test_file_size_limit_names_the_path(tmp_path: Path) -> None:
    out = tmp_path / "big.3d"
    before = old_model(out)
    # ulimit -f counts 1024-byte blocks in bash: 64 KiB, the model is 1.3 MB.
    cmd = " ".join([*GENERATOR, "sphere", "1", "200", "200", str(out)])
    result = subprocess.run(
        ["bash", "-c", f"ulimit -f 64 && exec {cmd}"],
        env=ENV, capture_output=True, text=True, check=False, timeout=120,
    )
    check_file_error(result, out, "File too large")
    assert os.listdir(tmp_path) == ["big.3d"] and out.read_bytes() == before


def test_full_device_names_the_path(tmp_path: Path) -> None:
    out = tmp_path / "full.3d"
    out.symlink_to("/dev/full")  # every write to it fails with ENOSPC
    check_file_error(generate(["plane", "1", "1", str(out)]), out, "No space left on device")


def test_full_file_system_names_the_path(tmp_path: Path) -> None:
    small = tmp_path / "small"
    small.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(small)],
        capture_output=True, check=False,
    )
    if mounted.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root); ENOSPC is covered "
                    "by test_full_device_names_the_path")
    try:
        out = small / "big.3d"
        before = old_model(out)
        check_file_error(generate(["sphere", "1", "200", "200", str(out)]), out,
                         "No space left on device")
        assert os.listdir(small) == ["big.3d"] and out.read_bytes() == before
    finally:
        subprocess.run(["umount", str(small)], check=True)


def test_error_names_user_path_not_temp_file(tmp_path: Path) -> None:
    out = tmp_path / "missing" / "m.3d"
    check_file_error(generate(["plane", "1", "1", str(out)]), out, "No such file or directory")


def test_info_to_a_closed_pipe_is_quiet(tmp_path: Path) -> None:
    model = tmp_path / "s.3d"
    old_model(model)
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the first byte, as with `| head -0`
    try:
        result = subprocess.run(
            [*GENERATOR, "info", str(model)], env=ENV, stdout=write_end,
            stderr=subprocess.PIPE, text=True, check=False, timeout=60,
        )
    finally:
        os.close(write_end)
    assert (result.returncode, result.stderr) == (0, "")


def test_info_piped_to_head(tmp_path: Path) -> None:
    model = tmp_path / "s.3d"
    old_model(model)
    result = subprocess.run(
        ["bash", "-c", f"set -o pipefail; {' '.join(GENERATOR)} info {model} | head -1"],
        env=ENV, capture_output=True, text=True, check=False, timeout=60,
    )
    assert (result.returncode, result.stdout, result.stderr) == (0, f"{model}:\n", "")
