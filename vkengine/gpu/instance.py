"""The Vulkan instance, the validation layer and its messenger.

``create_instance`` chooses the driver (driver.py) before the loader's first scan and
creates the instance, with the Khronos validation layer when asked; every message the
layer sends goes to ``validation_log`` (tests fail on any). What the loader says while it
fails becomes part of one line (``DeviceError``), not a screenful.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from ..errors import DeviceError, is_vulkan_error
from . import driver
from .lifetime import DeletionQueue
from .vk import CData, ffi, result_name, vk

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"
DEBUG_UTILS = "VK_EXT_debug_utils"

NO_DRIVER = (
    "no Vulkan device found: install a Vulkan driver, e.g. the Debian package "
    "'mesa-vulkan-drivers' (lavapipe, software rendering)"
)


def no_driver(call: str | None = None) -> str:
    """The one line for "no driver could be loaded": where the loader looked, named by the
    variable that told it (and what is wrong with what it points to), or the system's
    folders with the package to install; ``call`` the failed call and its result."""
    failed = f" ({call})" if call else ""
    if driver.user_chose_drivers():
        return (f"no Vulkan driver could be loaded from {driver.driver_setting()}{failed}: "
                "point it at a driver's ICD manifest, or unset it to use the system's "
                "drivers (Debian: 'mesa-vulkan-drivers')")
    if call:
        return (f"no Vulkan driver could be loaded from {driver.driver_setting()}{failed}: "
                "install a Vulkan driver, e.g. the Debian package 'mesa-vulkan-drivers' "
                "(lavapipe, software rendering)")
    return NO_DRIVER


def failure_name(exc: BaseException) -> str:
    """``VK_ERROR_INCOMPATIBLE_DRIVER`` for the binding's exception of that VkResult."""
    for code, cls in vk.exception_codes.items():
        if type(exc) is cls:
            return result_name(code)
    return type(exc).__name__


def text_of(value: CData) -> str:
    """A char array of the binding's as ``str`` (it gives ``str`` or cdata)."""
    if isinstance(value, str):
        return value
    return ffi.string(value).decode("utf-8", "replace")


class ValidationLog:
    """Collects every message the validation layer sends; tests fail on any."""

    def __init__(self) -> None:
        self.messages: list[str] = []
        self.echo = True

    def clear(self) -> None:
        self.messages.clear()

    def __call__(self, severity: int, types: int, data: CData, user: CData) -> int:
        text = text_of(data.pMessage)
        self.messages.append(text)
        if self.echo:
            print(f"vkengine: validation: {text}", file=sys.stderr, flush=True)
        return vk.VK_FALSE


validation_log = ValidationLog()


def validation_requested() -> bool:
    """True when ``VKENGINE_VALIDATION`` asks for the Khronos validation layer."""
    return driver.truthy(os.environ.get("VKENGINE_VALIDATION"))


def _layer_available(name: str) -> bool:
    try:
        layers = vk.vkEnumerateInstanceLayerProperties()
    except vk.VkError:
        return False
    return any(text_of(p.layerName) == name for p in layers)


def messenger_info() -> CData:
    """A messenger create info feeding ``validation_log`` warnings and errors."""
    sev = (
        vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT
    )
    kinds = (
        vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT
    )
    return vk.VkDebugUtilsMessengerCreateInfoEXT(
        messageSeverity=sev, messageType=kinds, pfnUserCallback=validation_log
    )


def create_messenger(instance: CData, deletions: DeletionQueue, keep: list) -> CData:
    """The debug-utils messenger of ``instance`` (created with validation), its destroy
    call pushed on ``deletions``; ``keep`` holds what the binding must keep alive."""
    create = vk.vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT")
    destroy = vk.vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT")
    info = messenger_info()
    keep.append(info)
    messenger = create(instance, info, None)
    deletions.push(lambda: destroy(instance, messenger, None))
    return messenger


def create_instance(validation: bool, extensions: Sequence[str]) -> tuple[CData, list]:
    """The instance, and what the binding must keep alive as long as it lives."""
    # The driver is chosen before the loader's first scan (which loads a driver library);
    # a window chooses it earlier still, before GLFW's own scan (window.WindowApp).
    driver.select()
    layers: list[str] = []
    exts = list(extensions)
    keep: list = []
    next_info = None
    if validation:
        if not _layer_available(VALIDATION_LAYER):
            raise DeviceError(
                f"validation was requested but {VALIDATION_LAYER} is not installed: "
                "install the Debian package 'vulkan-validationlayers'"
            )
        layers.append(VALIDATION_LAYER)
        exts.append(DEBUG_UTILS)
        # Chained so that instance creation and destruction are checked too.
        next_info = messenger_info()
        keep.append(next_info)
    app = vk.VkApplicationInfo(
        pApplicationName="vkengine",
        applicationVersion=1,
        pEngineName="vkengine",
        engineVersion=1,
        apiVersion=vk.VK_MAKE_VERSION(1, 2, 0),
    )
    info = vk.VkInstanceCreateInfo(
        pNext=next_info,
        pApplicationInfo=app,
        enabledLayerCount=len(layers),
        ppEnabledLayerNames=layers or None,
        enabledExtensionCount=len(exts),
        ppEnabledExtensionNames=exts or None,
    )
    keep += [app, info, layers, exts]
    return _create_quietly(info, exts), keep


def _create_quietly(info: CData, exts: list[str]) -> CData:
    """``vkCreateInstance(info)``. What the loader says while it fails (a manifest it
    cannot parse...) is in the one line raised, not echoed: held back until the instance
    exists."""
    seen, echo = len(validation_log.messages), validation_log.echo
    validation_log.echo = False
    try:
        instance = vk.vkCreateInstance(info, None)
    except vk.VkErrorExtensionNotPresent:
        del validation_log.messages[seen:]
        raise DeviceError(
            f"the Vulkan loader lacks an instance extension among {exts}: "
            "install 'mesa-vulkan-drivers' (and a display for windowed mode)"
        ) from None
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        del validation_log.messages[seen:]
        raise DeviceError(no_driver(f"vkCreateInstance: {failure_name(exc)}")) from None
    finally:
        validation_log.echo = echo
    if echo:
        for text in validation_log.messages[seen:]:
            print(f"vkengine: validation: {text}", file=sys.stderr, flush=True)
    return instance


__all__ = ["DEBUG_UTILS", "NO_DRIVER", "VALIDATION_LAYER", "ValidationLog", "create_instance",
           "create_messenger", "failure_name", "messenger_info", "no_driver", "text_of",
           "validation_log", "validation_requested"]
