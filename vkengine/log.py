"""How the engine's warnings and notices reach the user: Python's ``logging``, under the
``vkengine`` logger (one child a module: ``vkengine.scene``, ``vkengine.rendering.renderer``,
..., and ``vkengine.validation`` for the Vulkan validation layer's messages).

Library code prints nothing: it logs. A warning (``logger.warning``) is something the user
should hear about (a scene's warnings, a texture downscaled); a notice (``logger.info``)
says what the engine chose for a request it could not honour as asked (the MSAA count
used). As in pygfx, what a program that configures no logging sees is Python's own rule:
records no handler takes go to a last-resort handler that prints warnings (not notices) to
stderr. The engine's ``Fallback`` handler is that last resort, in the engine's words
(``vkengine: warning: WHAT``, as the engine always printed them), and steps aside as soon
as any other handler would take the record:

* a script calling ``vkengine.render()`` sees the warnings on stderr, as before;
* ``logging.getLogger("vkengine").setLevel(logging.ERROR)`` silences them, as does a
  ``logging.NullHandler()`` added to that logger;
* a program that configures logging (``logging.basicConfig``, a handler of its own) gets
  them as records, printed once, by its handlers; ``collect()`` here gathers them.

The command line (``vkengine ...``, the window it opens) installs ``CliHandler``
(``cli_output``), which prints every record as the engine always printed them, on
stderr: ``vkengine: warning: WHAT`` for a warning, ``vkengine: WHAT`` for a notice,
``vkengine: validation: WHAT`` for a validation message.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

#: The engine's logger; every module logs on a child of it.
LOGGER = "vkengine"
#: The logger of the Vulkan validation layer's messages (gpu/instance.py).
VALIDATION = "vkengine.validation"

logger = logging.getLogger(LOGGER)


def child(name: str) -> logging.Logger:
    """The logger of module ``name`` (``__name__``: ``vkengine.x.y``), a child of ``vkengine``."""
    return logging.getLogger(name)


def line(record: logging.LogRecord) -> str:
    """The line the command line prints for ``record``."""
    if record.name == VALIDATION or record.name.startswith(VALIDATION + "."):
        return f"vkengine: validation: {record.getMessage()}"
    if record.levelno >= logging.ERROR:
        return f"vkengine: error: {record.getMessage()}"
    if record.levelno >= logging.WARNING:
        return f"vkengine: warning: {record.getMessage()}"
    return f"vkengine: {record.getMessage()}"


class CliHandler(logging.Handler):
    """Prints each record as ``line`` makes it, through ``show`` (the command line's
    ``printable``: a control character in a name is escaped), on the ``sys.stderr`` of the
    moment (tests and commands replace it)."""

    def __init__(self, show: Callable[[str], str] = str) -> None:
        super().__init__(logging.INFO)
        self.show = show

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = line(record)
            if record.name != VALIDATION:   # the layer's text as it sent it
                text = self.show(text)
            print(text, file=sys.stderr, flush=True)
        except Exception:   # as logging's own handlers: a broken stream is no crash
            self.handleError(record)


@contextmanager
def cli_output(show: Callable[[str], str] = str) -> Iterator[CliHandler]:
    """While the block runs (a command), the command line's handler on the ``vkengine``
    logger, its only one: warnings and notices printed as the engine always printed them,
    and not passed on to the root logger's handlers, so nothing prints twice. The logger
    is as it was afterwards (a test runs many commands in one process)."""
    handler = CliHandler(show)
    with _only(logger, handler, logging.INFO):
        yield handler


@contextmanager
def _only(target: logging.Logger, handler: logging.Handler, level: int) -> Iterator[None]:
    """``handler`` the only one of ``target``, which passes on records from ``level`` on,
    while the block runs."""
    saved = target.propagate, target.level, target.handlers[:]
    target.handlers = [handler]
    target.propagate = False
    if target.level == logging.NOTSET or target.level > level:
        target.setLevel(level)
    try:
        yield
    finally:
        target.propagate, target.handlers = saved[0], saved[2]
        target.setLevel(saved[1])


class Fallback(logging.Handler):
    """The ``vkengine`` logger's last resort: a warning (or worse) that no other handler
    takes, on the way from its logger up to the root, printed as the command line prints
    it, on stderr. Installed once, when this module is imported."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)

    def taken(self, record: logging.LogRecord) -> bool:
        """Whether another handler takes ``record`` (as logging walks the loggers)."""
        at: logging.Logger | None = logging.getLogger(record.name)
        while at is not None:
            if any(h is not self for h in at.handlers):
                return True
            if not at.propagate:
                return False
            at = at.parent
        return False

    def emit(self, record: logging.LogRecord) -> None:
        if self.taken(record):
            return
        try:
            print(line(record), file=sys.stderr, flush=True)
        except Exception:
            self.handleError(record)


def use_cli_output(show: Callable[[str], str] = str) -> None:
    """For the rest of the process (a worker a command started): the command line's
    handler on the ``vkengine`` logger, as ``cli_output`` sets it for a block."""
    if not any(isinstance(h, CliHandler) for h in logger.handlers):
        logger.handlers = [CliHandler(show)]
    logger.propagate = False
    if logger.level == logging.NOTSET or logger.level > logging.INFO:
        logger.setLevel(logging.INFO)


class _Collector(logging.Handler):
    def __init__(self, level: int) -> None:
        super().__init__(level)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextmanager
def collect(name: str = LOGGER, level: int = logging.WARNING
            ) -> Iterator[list[logging.LogRecord]]:
    """The records of logger ``name`` (and its children) at ``level`` or above logged
    while the block runs, kept from every other handler (nothing is printed)."""
    handler = _Collector(level)
    with _only(logging.getLogger(name), handler, level):
        yield handler.records


if not any(isinstance(h, Fallback) for h in logger.handlers):
    logger.addHandler(Fallback())

__all__ = ["LOGGER", "VALIDATION", "CliHandler", "Fallback", "child", "cli_output", "collect",
           "line", "logger", "use_cli_output"]
