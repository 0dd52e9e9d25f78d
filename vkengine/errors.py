"""Errors whose text is the one line a user sees (no traceback)."""


class EngineError(Exception):
    """A failure the user can act on; ``str(err)`` is the whole message."""


class SceneError(EngineError):
    """A scene file that cannot be read: ``scene.xml:LINE: what is wrong``."""


class DeviceError(EngineError):
    """No usable Vulkan driver or device."""
