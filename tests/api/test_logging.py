"""One way for warnings to reach the user: the ``vkengine`` logger (vkengine/log.py).

The command line prints every record as it always printed its lines; a program that
configures no logging sees the warnings on stderr in the same words (the ``Fallback``
handler, Python's last resort in the engine's words); a program can collect them or
silence them.
"""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

import pytest

from vkengine import log
from vkengine.scene import load_scene

pytestmark = pytest.mark.vulkan

SCENE = """<world>
  <window width="32" height="24" colour="red"/>
  <group><modelz/></group>
</world>
"""


def _scene(tmp_path: Path) -> Path:
    path = tmp_path / "warned.xml"
    path.write_text(SCENE)
    return path


def _python(code: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, timeout=120)


def test_a_scene_s_warnings_are_collected_as_records(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    scene = load_scene(_scene(tmp_path))
    assert len(scene.warnings) == 2   # the unknown attribute and the unknown element
    with log.collect() as records:
        scene.log_warnings()
    assert [r.getMessage() for r in records] == scene.warnings
    assert {(r.name, r.levelno) for r in records} == {("vkengine.scene", logging.WARNING)}
    assert capsys.readouterr().err == ""   # collected, not printed
    assert log.Fallback in {type(h) for h in log.logger.handlers}   # put back afterwards


@pytest.mark.vulkan
def test_render_logs_the_scene_s_warnings(tmp_path: Path,
                                          caplog: pytest.LogCaptureFixture) -> None:
    import vkengine

    path = _scene(tmp_path)
    with caplog.at_level(logging.INFO, logger="vkengine"):
        vkengine.render(path, samples=8)
    told = [(r.name, r.getMessage()) for r in caplog.records if r.name.startswith("vkengine")]
    scene_lines = [m for name, m in told if name == "vkengine.scene"]
    assert scene_lines == load_scene(path).warnings
    # The scene has no lights: drawn in lines, which are never multisampled (a notice).
    assert ("vkengine.gpu.choices", "MSAA 8: line drawing is not multisampled (the "
            "course's aliased lines); using 1") in told


_LIBRARY = """
import logging, sys
from vkengine.scene import load_scene
if sys.argv[2] == "silenced":
    logging.getLogger("vkengine").setLevel(logging.ERROR)
elif sys.argv[2] == "null":
    logging.getLogger("vkengine").addHandler(logging.NullHandler())
elif sys.argv[2] == "configured":
    logging.basicConfig(format="%(name)s|%(levelname)s|%(message)s")
load_scene(sys.argv[1]).log_warnings()
"""


def test_a_script_sees_the_warnings_as_the_command_line_prints_them(tmp_path: Path) -> None:
    path = _scene(tmp_path)
    done = _python(_LIBRARY, str(path), "plain")
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [f"vkengine: warning: {w}"
                                        for w in load_scene(path).warnings]


@pytest.mark.parametrize("how", ["silenced", "null"])
def test_a_script_silences_the_warnings(tmp_path: Path, how: str) -> None:
    done = _python(_LIBRARY, str(_scene(tmp_path)), how)
    assert done.returncode == 0 and done.stderr == "", done.stderr


def test_a_program_that_configures_logging_gets_each_warning_once(tmp_path: Path) -> None:
    path = _scene(tmp_path)
    done = _python(_LIBRARY, str(path), "configured")
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [f"vkengine.scene|WARNING|{w}"
                                        for w in load_scene(path).warnings]


def test_the_command_line_prints_each_record_as_before(capsys: pytest.CaptureFixture) -> None:
    with log.cli_output(lambda text: text.replace("\x1b", "\\x1b")):
        log.child("vkengine.scene").warning("%s", "s.xml:3: odd \x1b name")
        log.child("vkengine.rendering.renderer").info("MSAA %s: using %s", 8, 4)
        log.child(log.VALIDATION).warning("%s", "Validation Error: [ VUID-x ] \x1b")
        log.child("vkengine.other").debug("not shown")
    assert capsys.readouterr().err.splitlines() == [
        "vkengine: warning: s.xml:3: odd \\x1b name",   # names escaped, as printable does
        "vkengine: MSAA 8: using 4",
        "vkengine: validation: Validation Error: [ VUID-x ] \x1b"]   # the layer's text as is
    # Afterwards the logger is as it was: the fallback alone, nothing printed at INFO.
    assert [type(h) for h in log.logger.handlers] == [log.Fallback]
    assert log.logger.propagate and log.logger.level == logging.NOTSET


def test_a_script_sees_validation_messages_as_the_command_line_prints_them() -> None:
    """The layer's messages in a program without logging set up (tests/test_best_practices
    reads them so from a script's stderr)."""
    done = _python("from vkengine import log\n"
                   "log.child(log.VALIDATION).warning('%s', 'Validation Error: [ x ]')\n"
                   "log.child('vkengine.rendering.renderer').info('MSAA 8: using 4')\n")
    assert done.returncode == 0, done.stderr
    assert done.stderr == "vkengine: validation: Validation Error: [ x ]\n"   # no notice
