"""Diagnostics: one problem at one place of one file, in the ``FILE:LINE:COL: path: message`` form.

Every way a mission can be wrong (bad bytes, bad YAML, a value the models reject, a cross
check) ends up as a :class:`Diagnostic`, so the CLI has one thing to print and editors and
scripts one format to parse.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from missionkit.mission.base import Path

#: How an empty path (the document itself) is printed, so the line keeps its four fields.
ROOT = "<root>"


def dotted(path: Path) -> str:
    """``('tasks', 0, 'timeout')`` -> ``'tasks.0.timeout'``."""
    return ".".join(str(p) for p in path)


def describe(value: Any) -> str:
    """How a YAML value reads in a message: ``the string 'fast'``, ``the number 3``, ..."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"the string {shown!r}"
    if value is None:
        return "nothing (null)"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return f"the {type(value).__name__} {value}"


Severity = Literal["error", "warning"]


@dataclass(frozen=True)
class Diagnostic:
    """A problem at a 1-based (line, col) of ``file``, about the node at dotted ``path``.

    An ``error`` stops the mission; a ``warning`` (shown as ``... path: warning: message``)
    does not, unless ``validate --strict`` is asked for."""

    file: str
    line: int
    col: int
    path: str
    message: str
    severity: Severity = "error"

    def format(self) -> str:
        kind = "warning: " if self.severity == "warning" else ""
        return f"{self.file}:{self.line}:{self.col}: {self.path or ROOT}: {kind}{self.message}"

    def to_dict(self) -> dict[str, str | int]:
        return {
            "file": self.file,
            "line": self.line,
            "col": self.col,
            "path": self.path,
            "message": self.message,
            "severity": self.severity,
        }

    def __str__(self) -> str:
        return self.format()


class MissionInvalid(Exception):
    """A mission (or a file it names) cannot be used; ``diagnostics`` says everything wrong."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        self.diagnostics = diagnostics
        super().__init__("\n".join(d.format() for d in diagnostics))

    def __reduce__(self) -> tuple[type[MissionInvalid], tuple[list[Diagnostic]]]:
        # From a sweep's worker process: rebuilt from the diagnostics, not the message.
        return (type(self), (self.diagnostics,))


class ProfileInvalid(MissionInvalid):
    """A vehicle profile file validated on its own cannot be used."""
