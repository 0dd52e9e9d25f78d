"""Errors whose text is the one line a user sees (no traceback)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager


def printable(text: object) -> str:
    """``generator.errors.printable``: the one helper for every name printed to a terminal,
    the generator's and the engine's. Imported when first called: importing the
    ``generator`` package imports numpy, and ``import vkengine`` (``--help``, a notebook
    without a view) costs nothing."""
    from generator.errors import printable as escape

    return escape(text)


class EngineError(Exception):
    """A failure the user can act on; ``str(err)`` is the whole message, one line: the
    control characters of the names it quotes (a newline, a NUL) are shown escaped."""

    def __str__(self) -> str:
        return printable(super().__str__())


class SceneError(EngineError):
    """A scene file that cannot be read: ``scene.xml:LINE: what is wrong``; ``column``
    the column it names (0: none)."""

    column: int = 0


class DeviceError(EngineError):
    """No usable Vulkan driver or device."""


def out_of_files(exc: OSError) -> str | None:
    """The reason for an ``EMFILE``/``ENFILE`` error, naming the limit reached and what to
    do (``Renderer.close()`` frees a Renderer's files); None for any other error."""
    import errno

    if exc.errno == errno.EMFILE:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
        limit = "unlimited" if soft == resource.RLIM_INFINITY else f"{soft:,}"
        return (f"this process has too many open files (its limit, ulimit -n, is {limit}): "
                "close the Renderers it no longer uses (Renderer.close()) or raise the limit")
    if exc.errno == errno.ENFILE:
        return "the system has too many open files (its limit, fs.file-max, is reached)"
    return None


def is_vulkan_error(exc: BaseException) -> bool:
    """Whether ``exc`` is one of the binding's exceptions (one class per VkResult: out of
    memory, device lost...), which callers turn into one line naming their request."""
    return type(exc).__module__.startswith("vulkan")


@contextmanager
def vulkan_errors(message: Callable[[BaseException], EngineError]) -> Iterator[None]:
    """Within the block, a Vulkan error of the binding is ``message(exc)``, raised alone
    (``from None``: one line, no traceback of the binding); other exceptions pass."""
    try:
        yield
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        raise message(exc) from None
