"""The problems found in one scene file, for both ways of reading it.

Rendering stops at the first error (``SceneError("file:LINE: what")``) and keeps the
warnings; ``vkengine check`` collects every error and warning with its column. The loader
reports through one ``Diagnostics`` object either way, so both see the same problems.

Output stays bounded: after ``SHOWN_PER_KIND`` problems of one kind (say, unknown
attributes) the rest are only counted, and one line says how many were not shown.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from vkengine.errors import SceneError

SHOWN_PER_KIND = 10


@dataclass(frozen=True, slots=True)
class Problem:
    severity: str  # "error" or "warning"
    line: int
    col: int
    message: str


class Diagnostics:
    """``collect`` False: ``error`` raises; True: everything is kept (``vkengine check``)."""

    def __init__(self, source: str, collect: bool) -> None:
        self.source = source
        self.collect = collect
        self.problems: list[Problem] = []
        self.hidden: Counter[tuple[str, str]] = Counter()
        self._shown: Counter[tuple[str, str]] = Counter()
        self.errors = 0
        self.warnings = 0

    def wants(self, severity: str, kind: str) -> bool:
        """Whether a problem of this kind would still be shown (else it is only counted)."""
        if severity == "error" and not self.collect:
            return True
        return self._shown[(severity, kind)] < SHOWN_PER_KIND

    def error(self, line: int, col: int, message: str, kind: str = "") -> None:
        """Raises SceneError when not collecting; otherwise records the error."""
        if not self.collect:
            raise SceneError(f"{self.source}:{line}: {message}")
        self.errors += 1
        self._add("error", line, col, message, kind or message)

    def warning(self, line: int, col: int, message: str, kind: str = "") -> None:
        self.warnings += 1
        self._add("warning", line, col, message, kind or message)

    def count(self, severity: str, kind: str) -> None:
        """One more problem that ``wants`` said would not be shown."""
        if severity == "error":
            self.errors += 1
        else:
            self.warnings += 1
        self.hidden[(severity, kind)] += 1

    def _add(self, severity: str, line: int, col: int, message: str, kind: str) -> None:
        key = (severity, kind)
        if self._shown[key] >= SHOWN_PER_KIND:
            self.hidden[key] += 1
            return
        self._shown[key] += 1
        self.problems.append(Problem(severity, line, col, message))

    def _hidden_lines(self, severity: str) -> list[str]:
        return [
            f"{self.source}: {n:,} more {severity}s like \"{kind}\" (not shown)"
            for (sev, kind), n in self.hidden.items()
            if sev == severity
        ]

    def warning_lines(self) -> list[str]:
        """The warnings as ``file:LINE: what`` (the form ``Scene.warnings`` keeps)."""
        shown = [
            f"{self.source}:{p.line}: {p.message}" for p in self.problems if p.severity == "warning"
        ]
        return shown + self._hidden_lines("warning")

    def report_lines(self) -> list[str]:
        """Every problem as ``file:LINE:COL: error|warning: what``, in file order."""
        ordered = sorted(self.problems, key=lambda p: (p.line, p.col))
        lines = [
            f"{self.source}:{p.line}:{p.col}: {p.severity}: {p.message}" if p.line
            else f"{self.source}: {p.severity}: {p.message}"
            for p in ordered
        ]
        return lines + self._hidden_lines("error") + self._hidden_lines("warning")

    def summary(self) -> str:
        def n(count: int, word: str) -> str:
            return f"{count:,} {word}{'' if count == 1 else 's'}"

        if not self.errors and not self.warnings:
            return f"{self.source}: no problems found"
        return f"{self.source}: {n(self.errors, 'error')}, {n(self.warnings, 'warning')}"
