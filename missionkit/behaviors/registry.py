"""YAML ``type`` -> behavior class: the built-ins, ``register()``-ed classes and plug-ins.

A plug-in is a distribution with an entry point in the group ``missionkit.behaviors``::

    [project.entry-points."missionkit.behaviors"]
    sweep = "my_package.behaviors:Sweep"

whose object is a :class:`~missionkit.behaviors.base.Behavior` subclass carrying its
pydantic spec model as ``Spec`` (with a field ``type: Literal["sweep"]``; the entry point's
name must be that type). Entry points are loaded on first need, never on import, so a
broken plug-in cannot break ``import missionkit``: it gives a :class:`PluginError` naming
the entry point.
"""

from __future__ import annotations

import functools
import importlib.metadata
import typing
from typing import Any

from pydantic import BaseModel, ConfigDict

from missionkit.behaviors.base import Behavior
from missionkit.behaviors.learned import LearnedBehavior
from missionkit.behaviors.preprogrammed import (
    Hover,
    Navigation,
    Recovery,
    Repulsion,
    Stroll,
    Teleoperation,
    Transit,
)
from missionkit.mission.base import BEHAVIOR_ENTRY_POINTS, did_you_mean
from missionkit.mission.profile import VehicleProfile

__all__ = [
    "BUILTIN_CLASSES",
    "ENTRY_POINT_GROUP",
    "PluginError",
    "behavior_class",
    "create",
    "plugin_error",
    "plugin_errors",
    "plugin_specs",
    "plugins",
    "register",
    "spec_type_name",
    "unregister",
]

ENTRY_POINT_GROUP = BEHAVIOR_ENTRY_POINTS
BehaviorClass = type[Behavior[Any]]

BUILTIN_CLASSES: dict[str, BehaviorClass] = {
    "sonql": LearnedBehavior,
    "repulsion": Repulsion,
    "teleoperation": Teleoperation,
    "recovery": Recovery,
    "transit": Transit,
    "hover": Hover,
    "stroll": Stroll,
    "navigation": Navigation,
}

_registered: dict[str, BehaviorClass] = {}
#: (the usable plug-ins by type, and (type, why) for each entry point that is not)
_discovered: tuple[dict[str, BehaviorClass], list[tuple[str, str]]] | None = None


class PluginError(RuntimeError):
    """A behavior plug-in (entry point) that cannot be used; the message names it."""


def spec_type_name(spec: type[BaseModel]) -> str:
    """The single value of a spec model's ``type: Literal[...]`` field (ValueError if none)."""
    info = spec.model_fields.get("type")
    args = typing.get_args(info.annotation) if info is not None else ()
    if info is None or typing.get_origin(info.annotation) is not typing.Literal or len(args) != 1:
        raise ValueError(f"{spec.__name__} needs a field `type: Literal['<name>']`")
    if not isinstance(args[0], str):
        raise ValueError(f"{spec.__name__}.type must be a string literal, got {args[0]!r}")
    return args[0]


def _check_class(cls: object, type_name: str) -> BehaviorClass:
    """``cls`` as a behavior class whose ``Spec`` declares ``type_name`` (ValueError if not)."""
    if not (isinstance(cls, type) and issubclass(cls, Behavior)):
        raise ValueError(f"{cls!r} is not a subclass of missionkit.behaviors.Behavior")
    spec = getattr(cls, "Spec", None)
    if not (isinstance(spec, type) and issubclass(spec, BaseModel)):
        raise ValueError(f"{cls.__name__} has no pydantic model as its `Spec` class attribute")
    declared = spec_type_name(spec)
    if declared != type_name:
        raise ValueError(f"{cls.__name__}.Spec declares type '{declared}', not '{type_name}'")
    return cls


def register(type_name: str, cls: BehaviorClass) -> None:
    """Make ``cls`` the behavior of ``type: type_name`` (for code that is not a plug-in)."""
    if type_name in BUILTIN_CLASSES:
        raise ValueError(f"'{type_name}' is a built-in behavior type")
    _registered[type_name] = _check_class(cls, type_name)


def unregister(type_name: str) -> None:
    """Undo :func:`register` (tests)."""
    _registered.pop(type_name, None)


def _discover() -> tuple[dict[str, BehaviorClass], list[tuple[str, str]]]:
    found: dict[str, BehaviorClass] = {}
    origin: dict[str, str] = {}
    errors: list[tuple[str, str]] = []
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        where = f"behavior plug-in '{ep.name} = {ep.value}' (entry point group {ENTRY_POINT_GROUP})"
        try:
            cls = _check_class(ep.load(), ep.name)
        except Exception as exc:
            errors.append((ep.name, f"{where}: {type(exc).__name__}: {exc}"))
            continue
        if ep.name in BUILTIN_CLASSES:
            errors.append((ep.name, f"{where}: '{ep.name}' is a built-in behavior type"))
        elif ep.name in found:
            also = f"{where}: type '{ep.name}' is also provided by {origin[ep.name]}"
            errors.append((ep.name, also))
        else:
            found[ep.name] = cls
            origin[ep.name] = ep.value
    return found, errors


def _discovery(refresh: bool) -> tuple[dict[str, BehaviorClass], list[tuple[str, str]]]:
    global _discovered
    if _discovered is None or refresh:
        _discovered = _discover()
    return _discovered


def plugins(refresh: bool = False, strict: bool = True) -> dict[str, BehaviorClass]:
    """The plug-in behavior classes by type (entry points loaded once, then cached).

    ``strict``: raise :class:`PluginError` listing every broken plug-in; else skip them
    (see :func:`plugin_errors`).
    """
    found, errors = _discovery(refresh)
    if errors and strict:
        raise PluginError("\n".join(why for _, why in errors))
    return dict(found)


def plugin_errors(refresh: bool = False) -> list[str]:
    """Why each broken plug-in cannot be used (empty when all load)."""
    return [why for _, why in _discovery(refresh)[1]]


def plugin_error(type_name: str) -> str | None:
    """Why the plug-in entry point named ``type_name`` cannot be used (None if none is
    broken): a mission naming the type is told that, not that the type is unknown."""
    return next((why for name, why in _discovery(False)[1] if name == type_name), None)


def plugin_specs(refresh: bool = False, strict: bool = True) -> dict[str, type[BaseModel]]:
    """Spec models of the non-built-in types (plug-ins and registered), for the loader,
    each refusing keys it does not declare (:func:`_closed`)."""
    classes = {**plugins(refresh, strict), **_registered}
    return {name: _closed(cls.Spec) for name, cls in classes.items()}


@functools.cache
def _closed(spec: type[BaseModel]) -> type[BaseModel]:
    """``spec``, or a subclass of it that refuses unknown keys, as the built-in specs do: a
    plain ``BaseModel`` ignores them, so a misspelt field ran on its default unsaid. The
    subclass's instances are the plug-in's spec all the same (``isinstance`` holds)."""
    if spec.model_config.get("extra") == "forbid":
        return spec
    config = ConfigDict(**{**spec.model_config, "extra": "forbid"})
    return type(spec.__name__, (spec,), {"model_config": config, "__module__": spec.__module__})


def behavior_class(type_name: str) -> BehaviorClass:
    """The class of a behavior type: built-in, registered, else a plug-in."""
    cls = BUILTIN_CLASSES.get(type_name) or _registered.get(type_name)
    if cls is not None:
        return cls
    found, errors = _discovery(False)
    if type_name in found:
        return found[type_name]
    known = [*BUILTIN_CLASSES, *_registered, *found]
    msg = f"unknown behavior type '{type_name}'{did_you_mean(type_name, known)}"
    if errors:
        msg += "; broken plug-ins:\n" + "\n".join(why for _, why in errors)
    raise ValueError(msg)


def create(name: str, spec: BaseModel, profile: VehicleProfile, seed: int = 0) -> Behavior[Any]:
    """The behavior ``name`` of a validated spec, for ``profile``."""
    type_name = spec_type_name(type(spec))
    return behavior_class(type_name)(name, spec, profile, seed)
