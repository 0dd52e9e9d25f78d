"""The private newer lavapipe: the engine's choice of driver and the set-up's resolution.

The choice is tested with a fake library loader and a temporary folder, so that these
tests run on any machine; the last two run the engine in a subprocess and check which
Mesa it really loaded (they skip where ``make`` fetched no private Mesa: Debian 13).
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from vkengine.gpu import driver

pytestmark = pytest.mark.vulkan

ROOT = Path(__file__).resolve().parents[2]


def _load_fetch():
    spec = importlib.util.spec_from_file_location("fetch_mesa", ROOT / "tools" / "fetch_mesa.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


fetch_mesa = _load_fetch()


def _folder(tmp_path: Path, library: Path | None = None) -> tuple[Path, str]:
    """A private-Mesa folder as ``tools/fetch_mesa.py`` writes it; returns (folder, icd)."""
    lib = tmp_path / "lib"
    lib.mkdir()
    for name in ("libdrm.so.2", "libdrm_amdgpu.so.1", "libvulkan_lvp.so"):
        (lib / name).write_bytes(b"")
    icd = tmp_path / "lvp_icd.json"
    icd.write_text(json.dumps({"file_format_version": "1.0.0", "ICD": {
        "library_path": str(library or lib / "libvulkan_lvp.so"), "api_version": "1.4.305"}}))
    (tmp_path / "driver.json").write_text(json.dumps({
        "version": "25.0.7-2~bpo12+1", "icd": str(icd),
        "preload": [str(lib / "libdrm.so.2"), str(lib / "libdrm_amdgpu.so.1")]}))
    return tmp_path, str(icd)


class FakeLoad:
    """Stands in for ctypes.CDLL: records (path, mode); raises for paths in ``broken``."""

    def __init__(self, broken: tuple[str, ...] = ()) -> None:
        self.calls: list[tuple[str, int]] = []
        self.broken = broken

    def __call__(self, path: str, mode: int = ctypes.DEFAULT_MODE) -> object:
        if any(path.endswith(b) for b in self.broken):
            raise OSError(f"{path}: cannot open shared object file")
        self.calls.append((Path(path).name, mode))
        return object()


def test_private_driver_is_chosen_and_its_libraries_preloaded_first(tmp_path: Path) -> None:
    folder, icd = _folder(tmp_path)
    env: dict[str, str] = {}
    load = FakeLoad()
    choice = driver.choose(env, folder, load, system_dirs=())
    assert choice.icd == icd and choice.version == "25.0.7-2~bpo12+1"
    assert env == {"VK_DRIVER_FILES": icd, "VK_ICD_FILENAMES": icd}
    # libdrm before the library needing it, both global; the driver last, local.
    assert load.calls == [("libdrm.so.2", ctypes.RTLD_GLOBAL),
                          ("libdrm_amdgpu.so.1", ctypes.RTLD_GLOBAL),
                          ("libvulkan_lvp.so", ctypes.DEFAULT_MODE)]
    assert "private Mesa 25.0.7" in choice.line(env) and icd in choice.line(env)


def test_the_systems_gpu_drivers_stay_visible_beside_the_private_lavapipe(
        tmp_path: Path) -> None:
    """Only the system's own lavapipe is replaced: a machine with a GPU keeps its driver."""
    (tmp_path / "mesa").mkdir()
    folder, icd = _folder(tmp_path / "mesa")
    system = tmp_path / "icd.d"
    system.mkdir()
    for name in ("lvp_icd.x86_64.json", "nvidia_icd.json", "radeon_icd.x86_64.json"):
        (system / name).write_text("{}")
    env: dict[str, str] = {}
    assert driver.choose(env, folder, FakeLoad(), system_dirs=(str(system),)).icd == icd
    want = os.pathsep.join([icd, str(system / "nvidia_icd.json"),
                            str(system / "radeon_icd.x86_64.json")])
    assert env == {"VK_DRIVER_FILES": want, "VK_ICD_FILENAMES": want}
    # a subprocess inheriting that list redoes the choice (it is the engine's, not the user's)
    assert driver.choose(env, folder, FakeLoad(), system_dirs=(str(system),)).icd == icd


@pytest.mark.parametrize("var", driver.LOADER_VARS)
def test_a_driver_the_user_chose_is_left_alone(tmp_path: Path, var: str) -> None:
    folder, _ = _folder(tmp_path)
    env = {var: "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"}
    load = FakeLoad()
    choice = driver.choose(env, folder, load)
    assert choice.icd is None and f"{var} is set" in choice.reason
    assert env == {var: "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"} and not load.calls
    assert "ICDs /usr/share/vulkan/icd.d/lvp_icd.x86_64.json" in choice.line(env)


def test_the_engines_own_choice_inherited_by_a_subprocess_is_redone(tmp_path: Path) -> None:
    """A child process sees VK_DRIVER_FILES = the private ICD: it must preload again."""
    folder, icd = _folder(tmp_path)
    env = {"VK_DRIVER_FILES": icd, "VK_ICD_FILENAMES": icd}
    load = FakeLoad()
    assert driver.choose(env, folder, load).icd == icd
    assert load.calls[0][0] == "libdrm.so.2"


def test_opt_out_in_a_subprocess_drops_the_inherited_private_icd(tmp_path: Path) -> None:
    """A benchmark's system-driver child inherits VK_DRIVER_FILES from its private parent."""
    folder, icd = _folder(tmp_path)
    env = {"VK_DRIVER_FILES": icd, "VK_ICD_FILENAMES": icd, "VKENGINE_SYSTEM_MESA": "1"}
    assert driver.choose(env, folder, FakeLoad()).icd is None
    assert env == {"VKENGINE_SYSTEM_MESA": "1"}


def test_opt_out_uses_the_system_driver(tmp_path: Path) -> None:
    folder, _ = _folder(tmp_path)
    env = {"VKENGINE_SYSTEM_MESA": "1"}
    load = FakeLoad()
    choice = driver.choose(env, folder, load)
    assert choice.icd is None and "VKENGINE_SYSTEM_MESA=1" in choice.reason
    assert "VK_DRIVER_FILES" not in env and not load.calls


def test_missing_or_corrupt_folder_falls_back_silently(tmp_path: Path) -> None:
    env: dict[str, str] = {}
    assert driver.choose(env, tmp_path / "absent", FakeLoad()).icd is None
    folder, _ = _folder(tmp_path)
    (folder / "driver.json").write_text("{not json")
    choice = driver.choose(env, folder, FakeLoad())
    assert choice.icd is None and "no private Mesa" in choice.reason and env == {}


@pytest.mark.parametrize("broken", ["libdrm.so.2", "libvulkan_lvp.so"])
def test_a_library_that_does_not_load_falls_back(tmp_path: Path, broken: str) -> None:
    folder, _ = _folder(tmp_path)
    env: dict[str, str] = {}
    choice = driver.choose(env, folder, FakeLoad(broken=(broken,)))
    assert choice.icd is None and "does not load" in choice.reason and broken in choice.reason
    assert env == {}


def test_depends_parsing() -> None:
    groups = fetch_mesa.relations(
        "libvulkan1, python3:any | python3-minimal:any, libdrm2 (>= 2.4.121), libc6 (>> 2.3)")
    assert groups == [[("libvulkan1", "", "")],
                      [("python3", "", ""), ("python3-minimal", "", "")],
                      [("libdrm2", ">=", "2.4.121")], [("libc6", ">>", "2.3")]]


class FakeApt:
    """The suite's records, for ``resolve`` (a small bookworm-backports)."""

    suite = "bookworm-backports"

    def __init__(self) -> None:
        bpo = "2.4.123-1~bpo12+1"
        self.records = {
            "mesa-vulkan-drivers": {"Version": "25.0.7-2~bpo12+1", "Depends":
                                    "libvulkan1, libdrm-amdgpu1 (>= 2.4.121), "
                                    "libdrm2 (>= 2.4.121), libllvm15, libc6 (>= 2.34)"},
            "libdrm-amdgpu1": {"Version": bpo, "Depends": "libc6, libdrm2 (>= 2.4.108)"},
            "libdrm2": {"Version": bpo, "Depends": "libdrm-common (>= 2.4.123), libc6"},
            "libdrm-common": {"Version": bpo},
        }

    def fields(self, package: str) -> dict[str, str]:
        return self.records.get(package, {})


def test_resolve_fetches_only_what_is_missing_or_too_old_dependencies_first(monkeypatch) -> None:
    installed = {"libvulkan1": "1.3.239.0-1", "libdrm-amdgpu1": "2.4.114-1+b1",
                 "libdrm2": "2.4.114-1+b1", "libdrm-common": "2.4.114-1", "libllvm15": "1:15.0.6-4",
                 "libc6": "2.36-9+deb12u10"}
    monkeypatch.setattr(fetch_mesa, "installed_version", installed.get)
    version, order = fetch_mesa.resolve(FakeApt())
    assert version == "25.0.7-2~bpo12+1"
    # libdrm-amdgpu1's own libdrm2 (>= 2.4.108) is met by the system, yet libdrm2 is fetched
    # for Mesa and must come first; libdrm-common (>= 2.4.123) is too old on the system.
    assert order == ["libdrm-common", "libdrm2", "libdrm-amdgpu1"]
    installed["libdrm2"] = installed["libdrm-amdgpu1"] = installed["libdrm-common"] = "2.4.124-1"
    assert fetch_mesa.resolve(FakeApt())[1] == []


def test_resolve_names_a_dependency_nobody_provides(monkeypatch) -> None:
    monkeypatch.setattr(fetch_mesa, "installed_version", lambda name: None)
    apt = FakeApt()
    apt.records = {"mesa-vulkan-drivers": {"Version": "25.0", "Depends": "libfoo9 (>= 2)"}}
    with pytest.raises(fetch_mesa.FetchError, match="libfoo9 >= 2"):
        fetch_mesa.resolve(apt)


def _list_devices(**env: str) -> str:
    import os

    full = {k: v for k, v in os.environ.items() if k not in driver.LOADER_VARS}
    full.update(env)
    out = subprocess.run([sys.executable, "-m", "vkengine", "--list-devices"], env=full,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout


needs_private = pytest.mark.skipif(not (driver.MESA_DIR / driver.MANIFEST).is_file(),
                                   reason=f"make fetched no private Mesa into {driver.MESA_DIR}")


@needs_private
def test_list_devices_shows_the_private_mesa_in_use() -> None:
    version = json.loads((driver.MESA_DIR / driver.MANIFEST).read_text())["version"]
    out = _list_devices()
    assert f"Mesa {version}" in out.splitlines()[0], out
    assert f"driver: private Mesa {version}" in out and "lvp_icd.json" in out


@needs_private
def test_list_devices_with_opt_out_shows_the_system_mesa() -> None:
    out = _list_devices(VKENGINE_SYSTEM_MESA="1")
    version = json.loads((driver.MESA_DIR / driver.MANIFEST).read_text())["version"]
    assert "Mesa " in out.splitlines()[0] and f"Mesa {version}" not in out, out
    assert "driver: system drivers (VKENGINE_SYSTEM_MESA=1 is set)" in out


def _no_apt(*args: object) -> None:
    raise AssertionError("apt must not run here")


def test_debian_13_fetches_nothing_and_drops_a_stale_folder(monkeypatch, tmp_path: Path,
                                                            capsys) -> None:
    """Debian 13 ships Mesa 25.0.7-2: the installed version decides, apt never runs."""
    monkeypatch.setattr(fetch_mesa, "installed_version",
                        {"mesa-vulkan-drivers": "25.0.7-2"}.get)
    monkeypatch.setattr(fetch_mesa, "os_release",
                        lambda: {"ID": "debian", "VERSION_CODENAME": "trixie"})
    monkeypatch.setattr(fetch_mesa, "PrivateApt", _no_apt)
    fetch_mesa.fetch(tmp_path / "absent")
    assert not (tmp_path / "absent").exists() and capsys.readouterr().out == ""
    (tmp_path / "stale").mkdir()
    stale, _ = _folder(tmp_path / "stale")
    fetch_mesa.fetch(stale)
    assert not stale.exists() and "new enough" in capsys.readouterr().out


def test_not_debian_fetches_nothing(monkeypatch, tmp_path: Path, capsys) -> None:
    monkeypatch.setattr(fetch_mesa, "installed_version", lambda name: None)
    monkeypatch.setattr(fetch_mesa, "os_release", lambda: {"ID": "fedora"})
    monkeypatch.setattr(fetch_mesa, "PrivateApt", _no_apt)
    fetch_mesa.fetch(tmp_path / "mesa")
    assert not (tmp_path / "mesa").exists() and "not Debian" in capsys.readouterr().out


def test_a_complete_folder_is_not_fetched_again(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setattr(fetch_mesa, "installed_version",
                        {"mesa-vulkan-drivers": "22.3.6-1+deb12u2"}.get)
    monkeypatch.setattr(fetch_mesa, "os_release",
                        lambda: {"ID": "debian", "VERSION_CODENAME": "bookworm"})
    monkeypatch.setattr(fetch_mesa, "PrivateApt", _no_apt)
    folder, _ = _folder(tmp_path)
    fetch_mesa.fetch(folder)
    assert (folder / "driver.json").is_file()


def test_a_file_size_limit_takes_the_systems_lavapipe_where_there_is_one(tmp_path: Path) -> None:
    """Mesa 25's lavapipe keeps GPU memory in a memfd that ``ulimit -f`` cuts short (SIGBUS);
    Debian 12's own Mesa 22.3 allocates with malloc."""
    (tmp_path / "mesa").mkdir()
    folder, icd = _folder(tmp_path / "mesa")
    system = tmp_path / "icd.d"
    system.mkdir()
    env: dict[str, str] = {}
    choice = driver.choose(env, folder, FakeLoad(), system_dirs=(str(system),),
                           size_limited=True)
    assert choice.icd == icd   # no system lavapipe to take instead
    (system / "lvp_icd.x86_64.json").write_text("{}")
    env = {}
    choice = driver.choose(env, folder, FakeLoad(), system_dirs=(str(system),),
                           size_limited=True)
    assert choice.icd is None and "ulimit -f" in choice.reason and env == {}
