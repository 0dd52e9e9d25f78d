"""Which Vulkan driver the loader uses: the private newer lavapipe, where ``make`` fetched one.

On Debian 12 ``make`` unpacks Mesa 25's lavapipe from ``bookworm-backports`` into
``<venv>/mesa`` (``tools/fetch_mesa.py``) without touching the system's packages. Before the
Vulkan loader first looks for drivers, :func:`select` points it at that driver's ICD
manifest (``VK_DRIVER_FILES``) and loads the newer libraries it needs (libdrm) into the
process first: the loader's ``dlopen`` of the driver then finds them already loaded by
soname. ``LD_LIBRARY_PATH`` cannot do this, because the dynamic linker reads it only when the
process starts.

The system driver is used instead, silently, where the user chose a driver
(``VK_DRIVER_FILES``, ``VK_ICD_FILENAMES`` or ``VK_ADD_DRIVER_FILES`` set), where
``VKENGINE_SYSTEM_MESA=1`` asks for it, where the private folder is missing or does not
load, or where a file size limit (``ulimit -f``) is set and the system has a lavapipe of its
own (``FSIZE_REASON``). ``vkengine --list-devices`` prints the choice.

:func:`select` also decides on Mesa's shader disk cache (``tune_cache``), and
:func:`driver_setting` names where the loader looks for drivers, for the one line a driver
that cannot be loaded gets.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import resource
import sys
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # not at run time: the binding is loaded only once a driver is chosen
    from .allocator import FileLimit
    from .vk import CData

OPT_OUT = "VKENGINE_SYSTEM_MESA"
# The loader's own variables: any of them set means the user picked the drivers.
LOADER_VARS = ("VK_DRIVER_FILES", "VK_ICD_FILENAMES", "VK_ADD_DRIVER_FILES")
MESA_DIR = Path(sys.prefix) / "mesa"
MANIFEST = "driver.json"
# Where the loader looks for ICD manifests when no variable names them (Debian's paths).
SYSTEM_ICD_DIRS = ("/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d", "/usr/share/vulkan/icd.d")
# Mesa's software rasterisers (lavapipe, llvmpipe) read their sampling switches from this
# variable when the driver starts. "brilinear" blends two mip levels only near the middle
# between them (one bilinear lookup elsewhere); "rho_approx" estimates the level of detail
# the cheaper way the Vulkan spec allows. Measured on the course's test_4_6 (four textured
# models on a grass plane, ../shared/reference/phase4/; Gouraud, 512x512): ~8-10 %
# less CPU per frame, the picture within 0.6 (mean, 0..255) of exact trilinear. Other
# drivers ignore it; a user's own value (even empty: exact trilinear) is kept.
SAMPLING_VAR = "GALLIVM_PERF"
SAMPLING = "brilinear,rho_approx"
# Mesa's shader disk cache: set by the user (any of these), it is left alone. Otherwise the
# engine turns it off where Mesa could not use it (HOME a file: Mesa prints two lines a run)
# or where a file size limit (ulimit -f) could cut its files short.
CACHE_VARS = ("MESA_SHADER_CACHE_DIR", "MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DIR",
              "MESA_GLSL_CACHE_DISABLE")
CACHE_OFF = "MESA_SHADER_CACHE_DISABLE"
# Mesa 24 and later's lavapipe keep all device memory in one memfd grown by ftruncate: past
# RLIMIT_FSIZE the ftruncate fails, and the first write to the memory beyond it is SIGBUS
# (exit 135, nothing printed). Mesa 22.3 (Debian 12's own) allocates with malloc.
FSIZE_REASON = ("ulimit -f is set: the private Mesa keeps GPU memory in a file that the "
                "limit would cut short")


@dataclass(frozen=True)
class DriverChoice:
    """The outcome of :func:`select`.

    ``icd`` is the manifest the loader was pointed at (None: the loader's own search, i.e.
    the system's drivers); ``version`` the private Mesa's Debian version; ``reason`` one
    line saying why.
    """

    icd: str | None
    version: str | None
    reason: str

    def line(self, env: MutableMapping[str, str] = os.environ) -> str:
        """One line for ``--list-devices``: which driver, why, and the ICD manifests."""
        if self.icd is not None:
            return f"private Mesa {self.version} ({self.reason}), ICD {self.icd}"
        named = [env[v] for v in LOADER_VARS if env.get(v)]
        icds = named or sorted(str(p) for d in SYSTEM_ICD_DIRS for p in Path(d).glob("*.json"))
        return f"system drivers ({self.reason}), ICDs {', '.join(icds) or 'none found'}"


_choice: DriverChoice | None = None
# Handles of the preloaded libraries: kept so that they stay loaded for the process.
_loaded: list[ctypes.CDLL] = []


def truthy(value: str | None) -> bool:
    """Whether an environment variable's value says yes (1, true, yes, on; any case)."""
    return (value or "").lower() in ("1", "true", "yes", "on")


def other_drivers(system_dirs: tuple[str, ...] = SYSTEM_ICD_DIRS) -> list[str]:
    """The system's ICD manifests except its own lavapipe (``lvp_icd*.json``): a real GPU's
    driver stays visible next to the private lavapipe, which only replaces the old one."""
    return sorted(str(p) for d in system_dirs for p in Path(d).glob("*.json")
                  if not p.name.startswith("lvp_icd"))


def file_size_limited() -> bool:
    """Whether this process has a file size limit (``ulimit -f``, RLIMIT_FSIZE)."""
    return resource.getrlimit(resource.RLIMIT_FSIZE)[0] != resource.RLIM_INFINITY


def system_lavapipe(system_dirs: tuple[str, ...] = SYSTEM_ICD_DIRS) -> bool:
    """Whether the system has a lavapipe ICD manifest of its own."""
    return any(p.name.startswith("lvp_icd") for d in system_dirs for p in Path(d).glob("*.json"))


def choose(env: MutableMapping[str, str], mesa_dir: Path,
           load: type[ctypes.CDLL] = ctypes.CDLL,
           system_dirs: tuple[str, ...] = SYSTEM_ICD_DIRS,
           size_limited: bool = False) -> DriverChoice:
    """Decide on the driver, and for the private one preload its libraries and set ``env``
    (the private lavapipe first, then the system's other drivers, see ``other_drivers``).

    A loader variable whose first manifest is the private one counts as this engine's own
    choice (inherited by a subprocess), not the user's. ``size_limited`` (a file size
    limit, see ``FSIZE_REASON``) takes the system's lavapipe where there is one.
    """
    try:
        manifest = json.loads((mesa_dir / MANIFEST).read_text())
        icd = str(manifest["icd"])
        version = str(manifest["version"])
        preload = [str(p) for p in manifest["preload"]]
        library = json.loads(Path(icd).read_text())["ICD"]["library_path"]
    except (OSError, ValueError, KeyError, TypeError):
        manifest = None
    chosen = [v for v in LOADER_VARS if env.get(v)]
    if chosen and (manifest is None
                   or any(env[v].split(os.pathsep)[0] != icd for v in chosen)):
        return DriverChoice(None, None, f"{chosen[0]} is set")
    for var in chosen:  # this engine's own, inherited: decided afresh below
        del env[var]
    if truthy(env.get(OPT_OUT)):
        return DriverChoice(None, None, f"{OPT_OUT}={env[OPT_OUT]} is set")
    if manifest is None:
        return DriverChoice(None, None, f"no private Mesa in {mesa_dir}")
    if size_limited and system_lavapipe(system_dirs):
        return DriverChoice(None, None, FSIZE_REASON)
    try:
        # Dependencies first (the manifest's order), each global so that the driver's
        # own dlopen resolves its sonames to them; then the driver itself, to learn now,
        # rather than inside vkCreateInstance, whether it loads at all.
        handles = [load(path, mode=ctypes.RTLD_GLOBAL) for path in preload]
        handles.append(load(library))
    except OSError as exc:
        return DriverChoice(None, None, f"the private Mesa in {mesa_dir} does not load: {exc}")
    _loaded.extend(handles)
    env["VK_DRIVER_FILES"] = env["VK_ICD_FILENAMES"] = os.pathsep.join(
        [icd, *other_drivers(system_dirs)])
    return DriverChoice(icd, version, f"fetched by make into {mesa_dir}")


def tune_sampling(env: MutableMapping[str, str]) -> None:
    """Ask Mesa's software rasterisers for the faster texture filtering (``SAMPLING``),
    unless ``env`` already has ``SAMPLING_VAR``."""
    env.setdefault(SAMPLING_VAR, SAMPLING)


def _cache_usable(env: MutableMapping[str, str]) -> bool:
    """Whether Mesa's default shader cache folder (``$XDG_CACHE_HOME`` or ``$HOME/.cache``,
    then ``mesa_shader_cache*`` in it) can be made and written, as Mesa makes it: one
    level at a time, the folder above it existing."""
    if env.get("XDG_CACHE_HOME"):
        base = Path(env["XDG_CACHE_HOME"])
    else:
        home = env.get("HOME")
        if not home:
            try:
                import pwd

                home = pwd.getpwuid(os.getuid()).pw_dir
            except (ImportError, KeyError):
                return False
        base = Path(home) / ".cache"
    try:
        if not base.exists():
            return base.parent.is_dir() and os.access(base.parent, os.W_OK | os.X_OK)
        if not base.is_dir() or not os.access(base, os.W_OK | os.X_OK):
            return False
        return not any((base / name).exists() and not (base / name).is_dir()
                       for name in ("mesa_shader_cache", "mesa_shader_cache_db"))
    except OSError:
        return False


def tune_cache(env: MutableMapping[str, str], file_size_limited: bool) -> None:
    """Turn Mesa's shader disk cache off where its default folder is unusable (Mesa would
    print "Cannot use ... for shader cache" on every run) or ``file_size_limited``; a
    user's own cache setting (``CACHE_VARS``) is kept."""
    if any(env.get(v) for v in CACHE_VARS):
        return
    if file_size_limited or not _cache_usable(env):
        env[CACHE_OFF] = "true"


def select() -> DriverChoice:
    """Choose the driver for this process once, before the loader first scans for drivers."""
    global _choice
    if _choice is None:
        limited = file_size_limited()
        tune_sampling(os.environ)
        tune_cache(os.environ, limited)
        _choice = choose(os.environ, MESA_DIR, size_limited=limited)
    return _choice


def _manifest_problem(path: str) -> str | None:
    """What is wrong with the ICD manifest (or folder of them) at ``path``, if anything
    the engine can see: missing, not JSON, its library missing."""
    p = Path(path)
    if p.is_dir():
        return None if any(p.glob("*.json")) else "a folder without ICD manifests"
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return "no such file"
    except OSError as exc:
        return f"unreadable: {exc.strerror or exc}"
    try:
        library = str(json.loads(text)["ICD"]["library_path"])
    except (ValueError, KeyError, TypeError):
        return "not a JSON ICD manifest with ICD.library_path"
    if "/" in library:
        lib = Path(library) if os.path.isabs(library) else p.parent / library
        if not lib.exists():
            return f"its library {lib} does not exist"
    return None


def driver_setting(env: MutableMapping[str, str] = os.environ) -> str:
    """Where the Vulkan loader was told to find drivers, for an error message:
    ``VK_DRIVER_FILES=/x/bad.json (no such file)``, or the system's ICD folders."""
    for var in LOADER_VARS:
        value = env.get(var)
        if not value:
            continue
        paths = [p for p in value.split(os.pathsep) if p]
        problems = [(p, _manifest_problem(p)) for p in paths]
        problems = [(p, why) for p, why in problems if why]
        if len(paths) == 1 and problems:
            return f"{var}={value} ({problems[0][1]})"
        if problems:
            return f"{var}={value} ({'; '.join(f'{p}: {why}' for p, why in problems)})"
        return f"{var}={value}"
    icds = sorted(str(p) for d in SYSTEM_ICD_DIRS for p in Path(d).glob("*.json"))
    return (f"the system's ICD manifests ({', '.join(icds)})" if icds else
            f"the system's ICD folders ({', '.join(SYSTEM_ICD_DIRS)}: none there)")


def user_chose_drivers(env: MutableMapping[str, str] = os.environ) -> bool:
    """Whether a loader variable names the drivers (the user's, or the private Mesa's)."""
    return any(env.get(v) for v in LOADER_VARS)


# VkDriverId of lavapipe (VK_DRIVER_ID_MESA_LLVMPIPE), and the first Mesa release whose
# lavapipe keeps device memory in a memfd (see FSIZE_REASON).
LLVMPIPE_DRIVER_ID = 13
MEMFD_MESA = 24


def file_limit_for(driver_id: int, driver_info: str, soft_limit: int) -> FileLimit | None:
    """The ``FileLimit`` the allocator keeps to, for a device whose driver is ``driver_id``
    and ``driver_info`` (``VkPhysicalDeviceDriverProperties``) in a process whose file size
    limit is ``soft_limit`` (RLIMIT_FSIZE; ``resource.RLIM_INFINITY``: none): only
    lavapipe from Mesa 24 on keeps its memory in a file."""
    from .allocator import FileLimit

    version = re.match(r"Mesa (\d+)\.(\d+)", driver_info)
    if (driver_id != LLVMPIPE_DRIVER_ID or soft_limit == resource.RLIM_INFINITY
            or version is None or int(version[1]) < MEMFD_MESA):
        return None
    return FileLimit(int(soft_limit), f"lavapipe (Mesa {version[1]}.{version[2]})")


def file_limit(vk: ModuleType, ffi: CData, physical_device: CData) -> FileLimit | None:
    """``file_limit_for`` of this process and ``physical_device``."""
    soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if soft == resource.RLIM_INFINITY:
        return None
    driver_id, _name, info, _api = _driver_properties(vk, ffi, physical_device)
    return file_limit_for(driver_id, info, soft)


def _driver_properties(vk: ModuleType, ffi: CData, physical_device: CData
                       ) -> tuple[int, str, str, int]:
    """(driverID, driverName, driverInfo, apiVersion) of a physical device."""
    driver = vk.VkPhysicalDeviceDriverProperties(
        sType=vk.VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES)
    props = vk.VkPhysicalDeviceProperties2(pNext=driver)
    vk.vkGetPhysicalDeviceProperties2(physical_device, props)
    return (int(driver.driverID), ffi.string(driver.driverName).decode("utf-8", "replace"),
            ffi.string(driver.driverInfo).decode("utf-8", "replace"),
            int(props.properties.apiVersion))

def describe(vk: ModuleType, ffi: CData, physical_device: CData) -> str:
    """``driverName driverInfo, Vulkan X.Y.Z`` of a physical device, for ``--list-devices``."""
    _id, name, info, api = _driver_properties(vk, ffi, physical_device)
    return (f"{name} {info}, Vulkan {vk.VK_VERSION_MAJOR(api)}.{vk.VK_VERSION_MINOR(api)}."
            f"{vk.VK_VERSION_PATCH(api)}")
