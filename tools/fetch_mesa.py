#!/usr/bin/env python3
"""Fetch a newer lavapipe (Mesa's software Vulkan driver) into a private folder.

Run by ``make`` (standard library only). Debian 12 ships Mesa 22.3; its
``bookworm-backports`` suite has Mesa 25, whose lavapipe runs this engine's windows 1.4-2.4x
faster (docs/performance.md). The system's package sources and installed packages are left
alone: apt reads a private sources list (the Debian archive key checks the signatures as
usual) with private lists and cache folders, ``apt-get download`` fetches the ``.deb``
files, and ``dpkg-deb -x`` unpacks them into a staging folder. Kept from them: the lavapipe
library, an ICD manifest with an absolute ``library_path``, the libraries of the
dependencies the system has too old or lacks (for Mesa 25.0 on Debian 12: libdrm 2.4.123),
and ``driver.json``, which tells the engine what to preload and which ICD to point the
Vulkan loader at (:mod:`vkengine.gpu.driver`).

Nothing is fetched where the installed ``mesa-vulkan-drivers`` is already new enough
(Debian 13 has Mesa 25), where ``VKENGINE_SYSTEM_MESA=1`` is set, or where the system
is not Debian with a ``<codename>-backports`` suite; the engine then uses the system
driver. A failed fetch (no network, say) prints one line and leaves no folder: the engine
falls back to the system driver, so the set-up never fails because of it.

Usage: ``python3 tools/fetch_mesa.py DEST`` (``make`` passes ``.venv/mesa``).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

PACKAGE = "mesa-vulkan-drivers"
# The first Mesa this engine treats as new enough to use as it is (Debian 13 ships 25.0).
MIN_VERSION = "25.0"
ICD_LIBRARY = "libvulkan_lvp.so"
KEYRING = "/usr/share/keyrings/debian-archive-keyring.gpg"
MIRROR = "http://deb.debian.org/debian"
MANIFEST = "driver.json"
# One relation of a Depends field: "libdrm2 (>= 2.4.121)", "python3:any".
DEPENDS = re.compile(r"\s*([^\s(:]+)(?::\S+)?\s*(?:\(\s*(>=|<=|>>|<<|=)\s*([^)\s]+)\s*\))?")
# A shared library's file name (not a development link, libfoo.so).
LIBRARY = re.compile(r"lib.+\.so(\.\d+)+")


class FetchError(Exception):
    """One line saying why the private driver could not be set up."""


def say(text: str) -> None:
    print(f"make: mesa: {text}", flush=True)


def run(cmd: list[str], **kw: object) -> str:
    """Run ``cmd``, returning its stdout; a failure becomes a FetchError with its last line."""
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, check=False, **kw)
    except OSError as exc:
        raise FetchError(f"cannot run {cmd[0]}: {exc.strerror}") from None
    if out.returncode != 0:
        lines = (out.stderr.strip() or out.stdout.strip() or "no output").splitlines()
        raise FetchError(f"{cmd[0]} failed: {lines[-1]}")
    return out.stdout


def installed_version(package: str) -> str | None:
    """The installed version of ``package`` for this machine's architecture, or None."""
    try:
        arch = subprocess.run(["dpkg", "--print-architecture"], capture_output=True,
                              text=True, check=False).stdout.strip()
        # Qualified: with multiarch (amd64 and i386) an unqualified query lists both.
        name = f"{package}:{arch}" if arch and ":" not in package else package
        out = subprocess.run(["dpkg-query", "-W", "-f=${Status}|${Version}\n", name],
                             capture_output=True, text=True, check=False)
        if out.returncode != 0 and name != package:  # an architecture-independent package
            out = subprocess.run(["dpkg-query", "-W", "-f=${Status}|${Version}\n", package],
                                 capture_output=True, text=True, check=False)
    except OSError:  # no dpkg: not Debian, nothing to compare
        return None
    for line in out.stdout.splitlines() if out.returncode == 0 else []:
        status, _, version = line.partition("|")
        if status.endswith(" installed"):
            return version
    return None


def satisfied(relation: str, version: str, wanted: str) -> bool:
    """True when ``version`` satisfies the Depends relation ``relation wanted`` (e.g. >= 2.4)."""
    op = {">=": "ge", "<=": "le", ">>": "gt", "<<": "lt", "=": "eq"}[relation]
    return subprocess.run(
        ["dpkg", "--compare-versions", version, op, wanted], check=False
    ).returncode == 0


def os_release() -> dict[str, str]:
    out: dict[str, str] = {}
    try:
        text = Path("/etc/os-release").read_text()
    except OSError:
        return out
    for line in text.splitlines():
        key, sep, value = line.partition("=")
        if sep:
            out[key.strip()] = value.strip().strip('"')
    return out


class PrivateApt:
    """apt-get and apt-cache with a private sources list, lists and cache under ``root``."""

    def __init__(self, root: Path, suite: str) -> None:
        self.root = root
        for sub in ("lists/partial", "cache/archives/partial", "debs"):
            (root / sub).mkdir(parents=True, exist_ok=True)
        sources = root / "sources.list"
        sources.write_text(f"deb [signed-by={KEYRING}] {MIRROR} {suite} main\n")
        self.suite = suite
        self.options = [
            "-o", f"Dir::Etc::SourceList={sources}",
            "-o", "Dir::Etc::SourceParts=/dev/null",
            "-o", f"Dir::State::Lists={root / 'lists'}",
            "-o", f"Dir::Cache={root / 'cache'}",
            # The private folders are ours alone: no need for the system's apt lock, nor
            # for apt's unprivileged download user, who cannot write into them.
            "-o", "Debug::NoLocking=1",
            "-o", "APT::Sandbox::User=root",
        ]

    def update(self) -> None:
        run(["apt-get", *self.options, "-qq", "update"])

    def fields(self, package: str) -> dict[str, str]:
        """The suite's record of ``package`` (Version, Depends, ...), or {} when absent."""
        try:
            text = run(["apt-cache", *self.options, "show", f"{package}/{self.suite}"])
        except FetchError:
            return {}
        record = text.split("\n\n", 1)[0]
        out: dict[str, str] = {}
        key = ""
        for line in record.splitlines():
            if line.startswith(" ") and key:
                out[key] += " " + line.strip()
            else:
                key, _, value = line.partition(":")
                out[key] = value.strip()
        return out

    def download(self, packages: list[str]) -> list[Path]:
        dest = self.root / "debs"
        run(["apt-get", *self.options, "-qq", "download",
             *(f"{p}/{self.suite}" for p in packages)], cwd=dest)
        return sorted(dest.glob("*.deb"))


def relations(depends: str) -> list[list[tuple[str, str, str]]]:
    """A Depends field as groups of alternatives, each (package, relation, version).

    ``libc6 (>= 2.34), python3:any | python3-minimal:any`` gives
    ``[[("libc6", ">=", "2.34")], [("python3", "", ""), ("python3-minimal", "", "")]]``;
    architecture qualifiers are dropped.
    """
    groups = []
    for group in filter(None, (g.strip() for g in depends.split(","))):
        options = []
        for alt in group.split("|"):
            m = DEPENDS.match(alt)
            if m:
                options.append((m.group(1), m.group(2) or "", m.group(3) or ""))
        if options:
            groups.append(options)
    return groups


def unmet(depends: str) -> list[tuple[str, str, str]]:
    """The first alternative of every Depends group the installed system does not satisfy."""
    missing = []
    for options in relations(depends):
        if not any(
            (have := installed_version(name)) is not None and (not rel or satisfied(rel, have, ver))
            for name, rel, ver in options
        ):
            missing.append(options[0])
    return missing


def resolve(apt: PrivateApt) -> tuple[str, list[str]]:
    """The backports Mesa's version and the packages to fetch, dependencies first.

    A dependency is fetched only where the system lacks it or has it too old; its own
    unmet dependencies are followed the same way. The order puts each package after
    the fetched packages it depends on (met by the system or not): the preload order.
    """
    mesa = apt.fields(PACKAGE)
    if not mesa.get("Version"):
        raise FetchError(f"{apt.suite} has no {PACKAGE}")
    depends = {PACKAGE: mesa.get("Pre-Depends", "") + "," + mesa.get("Depends", "")}
    todo = [PACKAGE]
    while todo:
        for name, rel, ver in unmet(depends[todo.pop()]):
            if name in depends:
                continue
            record = apt.fields(name)
            have = record.get("Version", "")
            if not have or (rel and not satisfied(rel, have, ver)):
                raise FetchError(f"{PACKAGE} needs {name} {rel} {ver}".rstrip()
                                 + f", which neither the system nor {apt.suite} provides")
            depends[name] = record.get("Pre-Depends", "") + "," + record.get("Depends", "")
            todo.append(name)
    order: list[str] = []
    entered: set[str] = set()

    def place(name: str) -> None:
        if name in entered:  # placed already, or a dependency cycle: stop
            return
        entered.add(name)
        for options in relations(depends[name]):
            for dep, _rel, _ver in options:
                if dep in depends:
                    place(dep)
        order.append(name)

    for name in sorted(depends):
        place(name)
    order.remove(PACKAGE)
    return mesa["Version"], order


def install(dest: Path, debs: dict[str, Path], order: list[str], version: str,
            staging: Path) -> None:
    """Unpack the packages and keep lavapipe, its manifest and the dependencies' libraries."""
    lib = dest / "lib"
    lib.mkdir(parents=True)
    preload: list[str] = []
    for name in [*order, PACKAGE]:
        root = staging / name
        root.mkdir(parents=True)
        run(["dpkg-deb", "-x", str(debs[name]), str(root)])
        if name == PACKAGE:
            continue
        # The shared libraries themselves (libdrm.so.2.123.0, libLLVM.so.19.1), not their
        # links: a library preloaded by path is then found by its soname (DT_SONAME).
        for path in sorted(root.glob("usr/lib/*/*.so.*")) + sorted(root.glob("lib/*/*.so.*")):
            if LIBRARY.fullmatch(path.name) and path.is_file() and not path.is_symlink():
                shutil.copyfile(path, lib / path.name)
                preload.append(str(lib / path.name))
    found = sorted((staging / PACKAGE).glob(f"usr/lib/*/{ICD_LIBRARY}"))
    if not found:
        raise FetchError(f"{PACKAGE} {version} has no {ICD_LIBRARY}")
    shutil.copyfile(found[0], lib / ICD_LIBRARY)
    stock = sorted((staging / PACKAGE).glob("usr/share/vulkan/icd.d/lvp_icd*.json"))
    api = "1.3.0"
    if stock:
        api = json.loads(stock[0].read_text()).get("ICD", {}).get("api_version", api)
    icd = dest / "lvp_icd.json"
    icd.write_text(json.dumps({
        "file_format_version": "1.0.0",
        "ICD": {"library_path": str(lib / ICD_LIBRARY), "api_version": api},
    }, indent=2) + "\n")
    (dest / MANIFEST).write_text(json.dumps({
        "package": PACKAGE, "version": version, "icd": str(icd), "preload": preload,
        "fetched": [f"{n} {debs[n].name}" for n in [*order, PACKAGE]],
    }, indent=2) + "\n")


def current(dest: Path) -> bool:
    """True when ``dest`` holds a complete set-up whose files all exist."""
    try:
        manifest = json.loads((dest / MANIFEST).read_text())
        icd = json.loads(Path(manifest["icd"]).read_text())
        paths = [icd["ICD"]["library_path"], *manifest["preload"]]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return all(Path(p).is_file() for p in paths)


def fetch(dest: Path) -> None:
    release = os_release()
    codename = release.get("VERSION_CODENAME", "")
    have = installed_version(PACKAGE)
    if have is not None and satisfied(">=", have, MIN_VERSION):
        if dest.exists():
            shutil.rmtree(dest)  # left from before an upgrade: the system's is new enough
            say(f"system {PACKAGE} {have} is new enough; removed {dest}")
        return
    if current(dest):
        return
    if release.get("ID") != "debian" or not codename:
        say(f"not Debian ({release.get('ID', 'unknown')}): using the system driver")
        return
    suite = f"{codename}-backports"
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mesa-", dir=dest.parent) as tmp:
        work = Path(tmp)
        apt = PrivateApt(work / "apt", suite)
        say(f"fetching {PACKAGE} from {suite} into {dest} (private apt lists; "
            "the system's sources are untouched)")
        apt.update()
        version, order = resolve(apt)
        if not satisfied(">=", version, MIN_VERSION):
            say(f"{suite} has {PACKAGE} {version} only: using the system driver")
            return
        debs_list = apt.download([*order, PACKAGE])
        debs = {}
        for name in [*order, PACKAGE]:
            match = [d for d in debs_list if d.name.startswith(f"{name}_")]
            if not match:
                raise FetchError(f"apt-get download gave no .deb for {name}")
            debs[name] = match[0]
        staged = work / "out"
        install(staged, debs, order, version, work / "staging")
        if dest.exists():
            shutil.rmtree(dest)
        # The manifests name absolute paths under dest: rewrite them for the final place.
        for name in (MANIFEST, "lvp_icd.json"):
            path = staged / name
            path.write_text(path.read_text().replace(str(staged), str(dest)))
        staged.rename(dest)
    extra = ", ".join(order) or "none"
    say(f"lavapipe {version} ready in {dest} (newer dependencies: {extra})")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: fetch_mesa.py DEST", file=sys.stderr)
        return 2
    dest = Path(argv[1]).resolve()
    if os.environ.get("VKENGINE_SYSTEM_MESA", "").lower() in ("1", "true", "yes", "on"):
        return 0
    try:
        fetch(dest)
    except FetchError as exc:
        say(f"{exc}; using the system driver")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
