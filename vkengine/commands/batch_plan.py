"""What ``vkengine batch`` does before any render: the arguments expanded into scene files
(directories, glob patterns, list files), the output names (unique, also to a file system
that ignores case), the references of ``--compare``, and the checks that refuse an output
name the system would refuse or one that would land on an input. The jobs it plans are run
by ``vkengine.commands.batch``.
"""

from __future__ import annotations

import fnmatch
import glob
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import EngineError
from ..names import NAME_MAX
from ..names import name_refusal as _refusal
from ..names import short_name as _short

if TYPE_CHECKING:
    import numpy as np

    from .report_pictures import Pictures


@dataclass
class Job:
    """One scene and where its renders go: ``outputs[i]`` is the image for ``times[i]``."""

    scene: Path
    name: str
    times: list[float]
    outputs: list[Path]
    reference: Path | None = None
    diff: Path | None = None
    objects: bool = False   # show each top-level group's figures (--objects)
    report: bool = False    # make the report's pictures while the render is in memory
    tree: Path | None = None   # the group's folder: no file outside it is read (None: any)
    error: str | None = None   # refused when planned (a path the system refuses): not run
    references: list[Path] = field(default_factory=list)   # every reference of the scene
    reference_objects: bool = False   # --references: record the objects' places too


@dataclass
class Outcome:
    """What a worker did with a ``Job``: seconds per render, figures, or the error."""

    name: str
    seconds: list[float] = field(default_factory=list)
    error: str | None = None
    mae: float | None = None
    iou: float | None = None
    passed: bool | None = None
    validation: int = 0   # messages the validation layer reported in the worker
    warnings: list[str] = field(default_factory=list)   # the scene's, as file:LINE: what
    max_mae: float | None = None   # the thresholds of the comparison
    min_iou: float | None = None
    objects: list[dict] = field(default_factory=list)   # per region, with --objects
    regions: np.ndarray | None = None   # (H, W) uint8: 1 + the index of the region drawn, 0 none
    pictures: list[Pictures] = field(default_factory=list)   # per render, with --report
    # One per reference compared (``batch.compare_one``): time, reference, figures,
    # thresholds, passed, reason, failed_objects, objects, notes, k (the time's index).
    comparisons: list[dict] = field(default_factory=list)


def _has_magic(text: str) -> bool:
    return any(c in text for c in "*?[")


def check_name(path: str | Path, where: str) -> None:
    """One-line ``EngineError`` (``where``: the option or list line) for a name the system
    refuses, before anything is read or written."""
    why = _refusal(path)
    if why is not None:
        where = f"{where} " if where.startswith("-") else f"{where}: " if where else ""
        raise EngineError(f"{where}{_short(path)}: {why}")


def _match(parts: list[str], segments: list[str]) -> bool:
    """Whether path ``parts`` match the glob ``segments`` as ``glob.glob(recursive=True)``
    matches them (``**`` any number of folders; ``*`` and ``**`` skip hidden names)."""
    def close(states: set[int]) -> set[int]:
        done, todo = set(), list(states)
        while todo:
            i = todo.pop()
            if i not in done:
                done.add(i)
                if i < len(segments) and segments[i] == "**":
                    todo.append(i + 1)   # "**" may match no folder
        return done

    states = close({0})
    for name in parts:
        hidden = name.startswith(".")
        step = set()
        for i in states:
            if i == len(segments):
                continue
            seg = segments[i]
            if seg == "**":
                if not hidden:
                    step.add(i)
            elif fnmatch.fnmatchcase(name, seg) and (not hidden or seg.startswith(".")):
                step.add(i + 1)
        states = close(step)
        if not states:
            return False
    return len(segments) in states


def _glob(pattern: str) -> list[Path]:
    """The files ``pattern`` matches, sorted. A ``**`` pattern walks the folders without
    following links to folders (a link to its own folder would make the walk endless)."""
    parts = list(Path(pattern).parts)
    if "**" not in parts:
        return sorted(Path(m) for m in glob.glob(pattern))   # no recursion: finite
    first = next(i for i, part in enumerate(parts) if _has_magic(part))
    root, segments = Path(*parts[:first]) if first else Path(), parts[first:]
    dotted = any(seg.startswith(".") for seg in segments)
    found: list[Path] = []
    for folder, dirs, files in os.walk(root, followlinks=False):
        rel = Path(folder).relative_to(root).parts
        if not dotted:
            dirs[:] = [d for d in dirs if not d.startswith(".")]
        found.extend(root / Path(*rel, f) for f in files if _match([*rel, f], segments))
    return sorted(found)


def expand(args: list[str]) -> tuple[list[Path], list[str]]:
    """Scene files named by ``args`` (in order, each once) and one-line problems, among
    them a name the system refuses (an argument, a list file's line: too long, a NUL),
    which is left out while the others go on."""
    found: list[Path] = []
    seen: set[Path] = set()   # resolved: one scene named two ways renders once
    problems: list[str] = []

    def add(p: Path) -> None:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            found.append(p)

    for arg in args:
        p = Path(arg)
        if _has_magic(arg):
            matches = _glob(arg)
            if not matches:
                problems.append(f"{arg}: no file matches")
            for m in matches:
                if m.is_file():
                    add(m)
        else:
            why = _refusal(arg)
            if why is not None:   # one short line; the other arguments go on
                problems.append(f"{_short(arg)}: {why}")
                continue
            if p.is_dir():
                scenes = sorted(p.rglob("*.xml"))   # rglob does not follow links to folders
                if not scenes:
                    problems.append(f"{arg}: no .xml file in this directory")
                for m in scenes:
                    add(m)
            elif p.suffix.lower() == ".xml" or not p.is_file():
                add(p)   # a missing scene is reported in the table like any bad scene
            else:
                try:
                    lines = p.read_text(encoding="utf-8").splitlines()
                except (OSError, UnicodeDecodeError) as exc:
                    problems.append(f"{arg}: cannot read the list ({exc})")
                    continue
                for number, line in enumerate(lines, 1):
                    line = line.split("#", 1)[0].strip()
                    if line:
                        q = Path(line)
                        q = q if q.is_absolute() else p.parent / q
                        why = _refusal(q)
                        if why is not None:
                            problems.append(f"{_short(arg, 120)}:{number}: {_short(q)}: {why}")
                        else:
                            add(q)
    return found, problems


def plan(scenes: list[Path], out: Path, times: list[float], ext: str,
         refdir: Path | None, size: tuple[int, int] | None = None,
         ref_times: bool = False) -> list[Job]:
    """A ``Job`` per scene: outputs named by the scene's stem (``_t<T>`` per time when
    there are several; the parent folder's name is prefixed when two stems collide, more
    folders where that is not enough, then a number: every output file's name is unique,
    also to a file system that ignores case).

    A one-line ``EngineError``, before anything is written, for an output that would land
    on an input (a scene, a reference), an ``out`` that holds ``refdir``, a ``refdir``
    where no reference is named like a scene, an output name the system refuses, and a
    ``size`` the format cannot hold. ``ref_times``: a scene whose references this engine
    made is rendered at their times (no ``--time`` given)."""
    from ..io import check_image_size

    labels = time_labels(times)
    stems = [s.stem for s in scenes]
    names = _names(scenes)
    references = _references(refdir, out, scenes) if refdir is not None else {}
    jobs = []
    taken: set[str] = set()
    # The longest ending an output name gets: names are cut to leave room for it (the
    # times of references this engine made are not known yet: room for a long label).
    ending = max([len(os.fsencode(f"_t{label}{ext}")) for label in labels] if len(times) > 1
                 else [len(os.fsencode(ext))])
    if refdir is not None:
        ending = max(ending, len(b"_diff.png"), len(os.fsencode(f"_t{'9' * 17}{ext}")))
    ending += len(b"_999")
    given = times
    for scene, stem, name in zip(scenes, stems, _fit_names(names, NAME_MAX - ending),
                                 strict=True):
        times = reference_times(references.get(stem, []), given, ref_times)
        labels = time_labels(times)
        base, k = name, 1
        while True:
            if len(times) == 1:
                outputs = [out / f"{name}{ext}"]
            else:
                outputs = [out / f"{name}_t{label}{ext}" for label in labels]
            diff = out / f"{name}_diff.png"
            files = outputs + ([diff] if refdir is not None else [])
            keys = {f.name.casefold() for f in files}
            if not keys & taken:
                break
            k += 1
            name = f"{base}_{k}"
        taken |= keys
        why = _refusal(scene)
        refs = references.get(stem, [])
        jobs.append(Job(scene, name, times, outputs, refs[0] if refs else None, diff,
                        references=refs,
                        error=None if why is None else f"{_short(scene)}: {why}"))
    inputs = {key: path for path in [*scenes, *(r for rs in references.values() for r in rs)]
              if (key := _file_key(path)) is not None}
    existing = {}
    for job in jobs:
        for f in [*job.outputs, *([job.diff] if job.diff is not None else [])]:
            key = _file_key(f)
            if key in inputs:
                raise EngineError(f"--out {out}: {f.name} would be written over the input "
                                  f"{inputs[key]}: choose another folder")
            if key is not None:
                existing[key] = f
    if existing:
        _check_scene_files(scenes, existing, out)
    if size is not None and jobs:
        try:
            check_image_size(jobs[0].outputs[0], *size)
        except EngineError as exc:
            raise EngineError(f"--size {size[0]}x{size[1]}: {exc}") from None
    return jobs


def time_labels(times: list[float]) -> list[str]:
    """The times as they name the outputs (``_t<T>``): ``%g``, with as many more digits as
    make them distinct (``1`` and ``1.0000001``: ``_t1`` and ``_t1.0000001``, never one file
    for two renders). The same time given twice is a one-line ``EngineError``."""
    seen: dict[float, int] = {}
    for k, t in enumerate(times):
        if t in seen:
            raise EngineError(f"--time: {t:g} is given twice (as the {_nth(seen[t] + 1)} and "
                              f"the {_nth(k + 1)} time): give each time once")
        seen[t] = k
    for digits in range(6, 18):
        labels = [f"{t:.{digits}g}" for t in times]
        if len(set(labels)) == len(labels):
            return labels
    return [repr(t) for t in times]   # distinct floats: their repr differ


def _nth(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def check_report_folder(report: Path, out: Path, jobs: list[Job], refdir: Path | None
                        ) -> None:
    """The rule of ``--out`` for ``--report DIR`` too, before any render: a one-line
    ``EngineError`` where DIR is, holds or is inside the references' folder (the report's
    pictures would be taken for references), where DIR or its ``img/`` is ``--out`` or the
    folder of an input (a scene, a reference, a model or texture a scene reads: the report
    would write among a submission's files, and over one named like its pictures)."""
    top = report.resolve()
    folders = {top, top / "img"}
    if refdir is not None:
        refs = refdir.resolve()
        if refs == top or refs.is_relative_to(top) or top.is_relative_to(refs):
            raise EngineError(f"--report {report}: is, holds or is inside the references "
                              f"of --compare {refdir}: choose another folder")
    if out.resolve() in folders - {top}:
        raise EngineError(f"--report {report}: its img/ folder is --out {out}: choose "
                          "another folder")
    if not top.exists():
        return   # nothing is in a folder still to be made
    inputs: list[Path] = []
    for job in jobs:
        inputs += [job.scene, *([job.reference] if job.reference is not None else [])]
    for path in inputs:
        _refuse_input_folder(report, path, folders)
    from ..scene import load_scene

    for job in jobs:
        try:
            scene = load_scene(job.scene, check_files=False)
        except EngineError:
            continue   # the job's own error
        for path in scene.file_lines:
            _refuse_input_folder(report, path, folders, f", read by {job.scene}")


def _refuse_input_folder(report: Path, path: Path, folders: set[Path], by: str = "") -> None:
    if Path(os.path.abspath(path)).resolve().parent in folders:
        raise EngineError(f"--report {report}: is the folder of the input {_short(path, 200)}"
                          f"{by} (the report would write among the inputs): choose another "
                          "folder")


def _check_scene_files(scenes: list[Path], existing: dict[tuple[int, int], Path],
                       out: Path) -> None:
    """A one-line ``EngineError`` where an output file that exists already (``existing``,
    by file key) is a model or texture one of ``scenes`` reads: ``earth.png`` beside
    ``earth.xml`` is a render's name and, often, the scene's own texture. Only run when some
    output exists (a rerun, an ``--out`` beside the scenes): the scenes are then parsed once
    more here (their XML only, the files they name not opened; a scene whose XML does not
    load is its job's error)."""
    from ..scene import load_scene

    for scene_path in scenes:
        try:
            # Paths resolved, not checked: a scene whose model is missing still names its
            # textures (its job fails on the model, another job's render must not land
            # on them).
            scene = load_scene(scene_path, check_files=False)
        except EngineError:
            continue
        for path in scene.file_lines:
            key = _file_key(path)
            if key in existing:
                raise EngineError(f"--out {out}: {existing[key].name} would be written over "
                                  f"{path}, read by {scene_path}: choose another folder")


def _file_key(path: Path) -> tuple[int, int] | None:
    """(device, inode) of an existing file: the same key is the same file (``samefile``)."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def reference_times(refs: list[Path], given: list[float], from_refs: bool) -> list[float]:
    """A scene's times: ``given``, or with ``from_refs`` the times its references this
    engine made were made at (their text chunks), in order, when it has such."""
    from ..errors import EngineError
    from ..provenance import read_look

    if not from_refs:
        return given
    found = []
    for ref in refs:
        try:
            look = read_look(ref)
        except EngineError:
            look = None
        if look is not None and look.time not in found:
            found.append(look.time)
    return sorted(found) or given


def _reference_key(ref: Path) -> str:
    """The scene stem a reference is for: its stem, without the ``_t<T>`` this engine's
    batch puts after it for a time when its text chunks give that time."""
    from ..provenance import read_look

    try:
        look = read_look(ref)
    except EngineError:
        return ref.stem
    suffix = "" if look is None else f"_t{look.time:g}"
    if suffix and ref.stem.endswith(suffix) and len(ref.stem) > len(suffix):
        return ref.stem[:-len(suffix)]
    return ref.stem


def _references(refdir: Path, out: Path, scenes: list[Path]) -> dict[str, list[Path]]:
    """Stem -> ``refdir/**/<stem>.png`` (the first in sorted order), and this engine's
    ``<stem>_t<T>.png`` (every one, each at its time). An ``out`` that is
    ``refdir`` or holds it is refused (the renders would replace the references and pass
    against themselves); an ``out`` inside ``refdir`` is left out of the search. A
    ``refdir`` where no reference is named like a scene is refused too (nothing would be
    compared)."""
    top, dest = refdir.resolve(), out.resolve()
    if top == dest or top.is_relative_to(dest):
        raise EngineError(f"--out {out}: holds the references of --compare {refdir} (the "
                          "renders would replace them): choose another folder")
    references: dict[str, list[Path]] = {}
    pngs = 0
    for ref in sorted(refdir.rglob("*.png")):
        if dest.is_relative_to(top) and ref.resolve().is_relative_to(dest):
            continue   # earlier renders in --out are no references
        pngs += 1
        key = _reference_key(ref)
        if key == ref.stem:
            references.setdefault(key, [])
            if not any(r.stem == key for r in references[key]):
                references[key].insert(0, ref)
        else:
            references.setdefault(key, []).append(ref)
    if not pngs:
        raise EngineError(f"--compare {refdir}: no .png reference in this folder (nothing "
                          "would be compared)")
    if not any(scene.stem in references for scene in scenes):
        wanted = ", ".join(f"{s.stem}.png for {s}" for s in scenes[:2])
        more = ", ..." if len(scenes) > 2 else ""
        raise EngineError(f"--compare {refdir}: none of its {pngs} .png references is named "
                          f"like a scene ({wanted}{more}): nothing would be compared")
    return references


def _fit_names(names: list[str], room: int) -> list[str]:
    """Each name cut to at most ``room`` bytes (a folder name of 248 characters before a
    stem is a legal folder but no legal file name): its start and its end (the scene's
    stem, mostly) around 8 hex digits of the whole name, so that cut names stay apart."""
    import zlib

    out = []
    for name in names:
        data = os.fsencode(name)
        if len(data) > room:
            tag = os.fsencode(f"~{zlib.crc32(data):08x}~")
            keep = max(room - len(tag), 2)
            tail = data[len(data) - keep // 2:]
            head = data[:keep - len(tail)]
            name = os.fsdecode(head + tag + tail)
        out.append(name)
    return out


def _names(scenes: list[Path]) -> list[str]:
    """Output names: the stem; where stems collide, the parent folders' names before it, as
    many as make it unique (submissions/g1/phase1/t.xml: g1_phase1_t); a number last where
    the folders' names are the same too."""
    from collections import Counter

    parts = [s.absolute().parent.parts[1:] for s in scenes]
    names = [s.stem for s in scenes]
    for depth in range(1, 1 + max(len(p) for p in parts)):
        count = Counter(names)
        if len(count) == len(names):
            return names
        names = [n if count[n] == 1 else "_".join([*p[-depth:], s.stem])
                 for n, p, s in zip(names, parts, scenes, strict=True)]
    seen: Counter = Counter()
    count = Counter(names)
    for i, n in enumerate(names):
        if count[n] > 1:
            seen[n] += 1
            names[i] = f"{n}_{seen[n]}"
    return names
