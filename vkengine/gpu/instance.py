"""The Vulkan instance, the validation layer and its messenger.

``create_instance`` chooses the driver (driver.py) before the loader's first scan and
creates the instance, with the Khronos validation layer when asked; every message the
layer sends goes to ``validation_log`` (tests fail on any). What the loader says while it
fails becomes part of one line (``DeviceError``), not a screenful.

``VKENGINE_VALIDATION_FEATURES`` (``sync``, ``best-practices``, comma-separated) turns on the
layer's synchronization validation and best-practices checks, chained at instance creation
(``VkValidationFeaturesEXT``) when validation is on; the tests set ``sync``.

Portability (MoltenVK on macOS): where the loader offers ``VK_KHR_portability_enumeration``
it is enabled with ``VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR``, so that current
loaders list portability drivers at all (``instance_choice``, a pure function).
"""

from __future__ import annotations

import os
from collections.abc import Collection, Sequence

from ..errors import DeviceError, is_vulkan_error
from ..log import VALIDATION, child
from . import driver
from .lifetime import DeletionQueue
from .vk import CData, ffi, result_name, vk

# The layer's messages, each logged (vkengine/log.py): ``vkengine: validation: ...``.
_validation = child(VALIDATION)

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"
DEBUG_UTILS = "VK_EXT_debug_utils"
VALIDATION_FEATURES = "VK_EXT_validation_features"   # the layer's own instance extension
PORTABILITY_ENUMERATION = "VK_KHR_portability_enumeration"
PROPERTIES2 = "VK_KHR_get_physical_device_properties2"   # core in Vulkan 1.1
# VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR: not named by every binding's version.
ENUMERATE_PORTABILITY = 0x1
# The API version the engine asks for (it uses 1.1's vkGetPhysicalDeviceProperties2).
API_VERSION = (1 << 22) | (2 << 12)   # VK_MAKE_VERSION(1, 2, 0)
VERSION_1_1 = (1 << 22) | (1 << 12)

FEATURES_VAR = "VKENGINE_VALIDATION_FEATURES"
# The words of FEATURES_VAR and the VkValidationFeatureEnableEXT each turns on (values of
# the Vulkan headers: BEST_PRACTICES 2, SYNCHRONIZATION_VALIDATION 4).
FEATURE_WORDS = {"sync": 4, "best-practices": 2}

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
    text: str = ffi.string(value).decode("utf-8", "replace")
    return text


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
            _validation.warning("%s", text)
        return int(vk.VK_FALSE)


validation_log = ValidationLog()


def validation_requested() -> bool:
    """True when ``VKENGINE_VALIDATION`` asks for the Khronos validation layer."""
    return driver.truthy(os.environ.get("VKENGINE_VALIDATION"))


def validation_features(value: str | None = None) -> list[int]:
    """The ``VkValidationFeatureEnableEXT`` values ``FEATURES_VAR`` (or ``value``) asks for,
    e.g. ``[4]`` for ``sync``; a ``DeviceError`` of one line for an unknown word."""
    if value is None:
        value = os.environ.get(FEATURES_VAR, "")
    out: list[int] = []
    for word in value.replace(",", " ").lower().split():
        if word not in FEATURE_WORDS:
            raise DeviceError(f"{FEATURES_VAR}={value!r}: {word!r} is not one of "
                              f"{', '.join(FEATURE_WORDS)}")
        if FEATURE_WORDS[word] not in out:
            out.append(FEATURE_WORDS[word])
    return out


def instance_choice(available: Collection[str], instance_version: int,
                    wanted: Sequence[str] = ()) -> tuple[list[str], int]:
    """(instance extensions, ``VkInstanceCreateFlags``) for a loader offering ``available``
    at ``instance_version`` (``vkEnumerateInstanceVersion``; 1.0 where it is missing):
    ``wanted`` in order, then ``VK_KHR_portability_enumeration`` with its flag where
    offered (MoltenVK's devices are listed only then), then
    ``VK_KHR_get_physical_device_properties2`` where the instance is older than 1.1
    (``VK_KHR_portability_subset`` needs it; the engine calls its functions)."""
    exts = list(dict.fromkeys(wanted))
    flags = 0
    if PORTABILITY_ENUMERATION in available:
        flags |= ENUMERATE_PORTABILITY
        exts.append(PORTABILITY_ENUMERATION)
    if instance_version < VERSION_1_1 and PROPERTIES2 in available:
        exts.append(PROPERTIES2)
    return list(dict.fromkeys(exts)), flags


def _instance_version() -> int:
    """The loader's instance version; 1.0 where it cannot say (a Vulkan 1.0 loader)."""
    try:
        return int(vk.vkEnumerateInstanceVersion())
    except Exception:   # missing from a 1.0 loader: the binding's own error
        return int(vk.VK_MAKE_VERSION(1, 0, 0))


def _instance_extensions(layer: str | None = None) -> set[str]:
    try:
        return {text_of(e.extensionName) for e in
                vk.vkEnumerateInstanceExtensionProperties(layer)}
    except vk.VkError:
        return set()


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


def create_messenger(instance: CData, deletions: DeletionQueue, keep: list[CData]) -> CData:
    """The debug-utils messenger of ``instance`` (created with validation), its destroy
    call pushed on ``deletions``; ``keep`` holds what the binding must keep alive."""
    create = vk.vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT")
    destroy = vk.vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT")
    info = messenger_info()
    keep.append(info)
    messenger = create(instance, info, None)
    deletions.push(lambda: destroy(instance, messenger, None))
    return messenger


def create_instance(validation: bool, extensions: Sequence[str]
                    ) -> tuple[CData, list[CData]]:
    """The instance, and what the binding must keep alive as long as it lives."""
    # The driver is chosen before the loader's first scan (which loads a driver library);
    # a window chooses it earlier still, before GLFW's own scan (window.WindowApp).
    driver.select()
    layers: list[str] = []
    version = min(_instance_version(), API_VERSION)
    exts, flags = instance_choice(_instance_extensions(), version, extensions)
    keep: list[CData] = []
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
        enables = validation_features()
        if enables and VALIDATION_FEATURES in _instance_extensions(VALIDATION_LAYER):
            exts.append(VALIDATION_FEATURES)
            next_info = vk.VkValidationFeaturesEXT(
                pNext=next_info, enabledValidationFeatureCount=len(enables),
                pEnabledValidationFeatures=enables)
            keep += [next_info, enables]
    app = vk.VkApplicationInfo(
        pApplicationName="vkengine",
        applicationVersion=1,
        pEngineName="vkengine",
        engineVersion=1,
        apiVersion=API_VERSION,
    )
    info = vk.VkInstanceCreateInfo(
        pNext=next_info,
        flags=flags,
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
            _validation.warning("%s", text)
    return instance


__all__ = ["API_VERSION", "DEBUG_UTILS", "ENUMERATE_PORTABILITY", "FEATURES_VAR", "NO_DRIVER",
           "PORTABILITY_ENUMERATION", "PROPERTIES2", "VALIDATION_LAYER", "ValidationLog",
           "create_instance", "create_messenger", "failure_name", "instance_choice",
           "messenger_info", "no_driver", "text_of", "validation_features", "validation_log",
           "validation_requested"]
