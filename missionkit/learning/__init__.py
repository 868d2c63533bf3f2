"""Online learning of behaviors: SONQL and its sample database (REFERENCE §3).

Importing this package does not import torch: :class:`SampleDatabase` needs only numpy
and numba, and :class:`SONQL` (with its settings and errors) is loaded on first attribute
access, so the CLI's validate/schema commands stay fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from missionkit.learning.database import SampleDatabase

if TYPE_CHECKING:
    from missionkit.learning.sonql import SONQL, LearnerDiverged, SONQLSettings

__all__ = ["SONQL", "LearnerDiverged", "SONQLSettings", "SampleDatabase"]

_LAZY = {"SONQL", "LearnerDiverged", "SONQLSettings"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from missionkit.learning import sonql

        return getattr(sonql, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
