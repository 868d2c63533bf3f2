"""Which code made a run: missionkit's version and a fingerprint of the code that runs.

A run is a pure function of (mission, seed) for one program; the fingerprint says which
program, so that a resumed sweep or a comparison of two sweeps can tell runs of other code.
"""

from __future__ import annotations

import functools
import hashlib
import sys
from collections.abc import Iterable
from pathlib import Path

from pydantic import BaseModel

__all__ = ["code_sha256", "mission_code"]


def code_sha256(behavior_types: Iterable[str] = ()) -> str:
    """A fingerprint of missionkit's modules and built-in profiles, and of the package of
    each plug-in (or registered) behavior class of ``behavior_types``."""
    return _fingerprint(frozenset(behavior_types))


@functools.cache
def _fingerprint(behavior_types: frozenset[str]) -> str:
    import missionkit
    from missionkit.behaviors.registry import BUILTIN_CLASSES, behavior_class

    roots = [Path(missionkit.__file__).parent]
    for name in sorted(behavior_types - set(BUILTIN_CLASSES)):
        try:
            cls = behavior_class(name)
        except ValueError:  # a plug-in gone since the mission was loaded: nothing to read
            continue
        root = _package_root(cls.__module__)
        if root is not None:  # (a class defined in an interactive session has none)
            roots.append(root)
    digest = hashlib.sha256()
    for root in dict.fromkeys(roots):
        files = [root] if root.is_file() else root.rglob("*")
        for path in sorted(p for p in files if p.suffix in (".py", ".yaml")):
            digest.update(f"{path.relative_to(root.parent).as_posix()}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _package_root(module: str) -> Path | None:
    """The directory (or file) of the outermost package of ``module`` that has files of
    its own: its top-level package, or below a namespace package (which has no
    ``__file__`` and may span distributions) the first package or module with one."""
    parts = module.split(".")
    for depth in range(1, len(parts) + 1):
        file = getattr(sys.modules.get(".".join(parts[:depth])), "__file__", None)
        if file is not None:
            path = Path(file)
            return path.parent if path.name == "__init__.py" else path
    return None


def mission_code(behaviors: Iterable[BaseModel]) -> dict[str, str]:
    """A summary's ``code``: missionkit's version and the fingerprint of the code a mission
    with these behavior specs runs."""
    from missionkit import __version__
    from missionkit.behaviors.registry import spec_type_name

    types = (spec_type_name(type(spec)) for spec in behaviors)
    return {"missionkit": __version__, "sha256": code_sha256(types)}
