"""Loading a mission file: YAML with positions, ``--set`` overrides, models, profile, checks.

:func:`load_mission` reports every problem it can find in one pass, each as a
:class:`~missionkit.mission.errors.Diagnostic` at the place of the offending node: pydantic's
errors are translated (their ``loc`` walked through the models so the tags pydantic inserts
for unions disappear from the dotted path) into human messages; the vehicle profile is loaded
as soon as the ``vehicle`` key is known to be good; the cross checks of
:mod:`missionkit.mission.checks` run once both validated.
"""

from __future__ import annotations

import dataclasses
import functools
import operator
import re
import types
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Annotated, Any, Literal, NamedTuple, TypeVar, Union, get_args, get_origin

from pydantic import BaseModel, Discriminator, Field, Tag, ValidationError, create_model
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails

from missionkit.mission.base import BEHAVIOR_ENTRY_POINTS as PLUGINS
from missionkit.mission.base import DOFS, NAME_PATTERN, Name, Path, Problem, did_you_mean
from missionkit.mission.checks import cross_check, priority_problems
from missionkit.mission.errors import (
    ROOT,
    Diagnostic,
    MissionInvalid,
    ProfileInvalid,
    Severity,
    describe,
    dotted,
)
from missionkit.mission.models import BUILTIN_BEHAVIORS, CONDITION_KEYS, Mission
from missionkit.mission.profile import VehicleProfile
from missionkit.mission.yamlsource import Mark, SourceMap, dump, parse_file, parse_text
from missionkit.profiles import BUILTIN_PROFILES, builtin_profile_path

M = TypeVar("M", bound=BaseModel)

#: The file name diagnostics about ``--set`` options carry.
OVERRIDE_FILE = "--set"


class Override(NamedTuple):
    """A ``PATH=VALUE`` override and where it was given, for its diagnostics: the option
    (``--set``, or ``--vary`` for one value of a parameter sweep) and the column at which
    its value starts in what was typed (None: right after the ``=``)."""

    text: str
    option: str = OVERRIDE_FILE
    value_col: int | None = None


#: The name under which a run directory keeps the mission's own vehicle profile file.
RUN_PROFILE_FILE = "vehicle.yaml"

#: Top-level keys only one of the two kinds of file has (``name``/``description``: both).
MISSION_ONLY_KEYS = frozenset(Mission.model_fields) - frozenset(VehicleProfile.model_fields)
PROFILE_ONLY_KEYS = frozenset(VehicleProfile.model_fields) - frozenset(Mission.model_fields)


@dataclass(frozen=True, eq=False)
class LoadedMission:
    """A validated mission with its vehicle, and the data it was validated from."""

    mission: Mission
    profile: VehicleProfile
    path: FsPath
    #: The resolved mission (aliases expanded, overrides applied) as YAML text.
    text: str
    #: The resolved data, as parsed (no defaults filled in).
    data: dict[str, Any]
    #: The text of the vehicle profile file, if the mission names one (None: built-in).
    profile_text: str | None = None
    #: What is legal but most likely not meant (the mission runs all the same).
    warnings: tuple[Diagnostic, ...] = ()

    def run_files(self, seed: int) -> dict[str, str]:
        """The files a run directory keeps of its input, name -> text: ``mission.yaml`` with
        the run's ``seed``, and the mission's own profile file as ``vehicle.yaml`` (which the
        resolved mission then names), so that ``missionkit run RUN/mission.yaml`` runs the
        same run again."""
        changes: dict[str, Any] = {"seed": seed}
        if self.profile_text is not None:
            changes["vehicle"] = RUN_PROFILE_FILE
        files = {"mission.yaml": _yaml_text({**self.data, **changes})}
        if self.profile_text is not None:
            files[RUN_PROFILE_FILE] = self.profile_text
        return files


# --------------------------------------------------------------------------- public API


@dataclass(frozen=True)
class LoadedProfile:
    """A vehicle profile file validated on its own, with its warnings (legal, most likely
    not meant)."""

    profile: VehicleProfile
    warnings: tuple[Diagnostic, ...] = ()


def load_mission(
    path: str | FsPath,
    overrides: Sequence[str | Override] = (),
    extra_behaviors: Mapping[str, type[BaseModel]] = types.MappingProxyType({}),
    trained: Collection[str] = (),
) -> LoadedMission:
    """Load, override, validate and cross-check the mission file at ``path``.

    ``overrides``: ``dotted.path=value`` strings (the CLI's ``--set``), or
    :class:`Override` saying where one was given, applied before validation.
    ``extra_behaviors``: behavior ``type`` name -> spec model from plugins.
    ``trained``: the learned DOFs (``behavior.dof``) a run starts from checkpoints, which
    need no task to learn them. Raises :class:`MissionInvalid` with every error found; the
    warnings are the result's ``warnings``.
    """
    parsed = _parsed(path, overrides)
    if parsed.profile:
        raise MissionInvalid(
            [
                Diagnostic(
                    str(path),
                    1,
                    1,
                    ROOT,
                    "this is a vehicle profile, not a mission: a mission names it in "
                    "'vehicle: PATH' (`missionkit validate` checks it as a profile)",
                )
            ]
        )
    return _mission(path, parsed, extra_behaviors, trained)


def load_file(
    path: str | FsPath,
    overrides: Sequence[str | Override] = (),
    extra_behaviors: Mapping[str, type[BaseModel]] = types.MappingProxyType({}),
) -> LoadedMission | LoadedProfile:
    """A mission file as :func:`load_mission` loads it, or a vehicle profile file (one whose
    top level has a profile's keys and none of a mission's), validated on its own; the
    file is read once. Raises :class:`MissionInvalid` with every error found
    (:class:`ProfileInvalid` for a profile file)."""
    parsed = _parsed(path, overrides)
    if not parsed.profile:
        return _mission(path, parsed, extra_behaviors, ())
    profile, diagnostics = _profile_from(parsed)
    errors = _errors(diagnostics)
    if errors or profile is None:
        raise ProfileInvalid(_ordered(errors, str(path)))
    return LoadedProfile(profile, tuple(_ordered(diagnostics, str(path))))


def is_profile_data(data: Mapping[str, Any]) -> bool:
    """A file's top level is a vehicle profile's: vehicle keys, none of a mission's own."""
    return not MISSION_ONLY_KEYS.intersection(data) and bool(PROFILE_ONLY_KEYS.intersection(data))


def _mission(
    path: str | FsPath,
    parsed: _Parsed,
    extra_behaviors: Mapping[str, type[BaseModel]],
    trained: Collection[str],
) -> LoadedMission:
    file, data, source = str(path), parsed.data, parsed.source
    diagnostics = list(parsed.diagnostics)
    mission, errors = validate_data(mission_model(extra_behaviors), data, source)
    diagnostics += errors
    profile: VehicleProfile | None = None
    profile_text: str | None = None
    vehicle = data.get("vehicle")
    if isinstance(vehicle, str) and vehicle and not any(d.path == "vehicle" for d in errors):
        at = source.at(("vehicle",))
        profile, profile_errors, profile_text = _load_profile(vehicle, FsPath(path).parent, at)
        diagnostics += profile_errors
    if mission is not None and profile is not None:
        diagnostics += [_at(source, p) for p in cross_check(mission, profile, trained)]
    else:  # the names can be checked all the same
        diagnostics += [_at(source, p) for p in _raw_priority_problems(data)]
    errors = _errors(diagnostics)
    if errors:  # the warnings wait: what they say may change with the fix
        raise MissionInvalid(_ordered(errors, file))
    assert mission is not None and profile is not None
    warnings = tuple(_ordered(diagnostics, file))
    text = _yaml_text(data)
    return LoadedMission(mission, profile, FsPath(path), text, data, profile_text, warnings)


def load_profile(ref: str, base_dir: FsPath, *, at: Mark | None = None) -> VehicleProfile:
    """The vehicle profile ``ref`` names: a built-in (``uris``, ``odin``) or a YAML file path
    relative to ``base_dir`` (the mission's directory).

    Problems of a profile file are reported at its own positions; those of the reference
    itself (unknown name, missing file, a broken built-in) at ``at`` (the mission's
    ``vehicle`` value). Raises :class:`MissionInvalid`.
    """
    profile, diagnostics, _ = _load_profile(ref, base_dir, at or Mark(ref, 1, 1))
    errors = _errors(diagnostics)
    if errors or profile is None:
        raise MissionInvalid(errors)
    return profile


def mission_model(extra_behaviors: Mapping[str, type[BaseModel]]) -> type[Mission]:
    """The Mission model whose ``behaviors`` also accept the plugins' behavior types."""
    if not extra_behaviors:
        return Mission
    for name, spec in extra_behaviors.items():
        if name in BUILTIN_BEHAVIORS:
            raise ValueError(f"behavior type '{name}' is built in: a plugin cannot redefine it")
        type_field = spec.model_fields.get("type")
        annotation = None if type_field is None else type_field.annotation
        if get_origin(annotation) is not Literal or get_args(annotation) != (name,):
            raise TypeError(
                f"{spec.__name__}, the spec of behavior type '{name}', needs a field "
                f"`type: Literal['{name}']`"
            )
    return _extended_mission(tuple(sorted(extra_behaviors.items())))


def validate_data(
    model: type[M], data: Any, source: SourceMap
) -> tuple[M | None, list[Diagnostic]]:
    """``model`` validated from ``data``, or None and every error at its source position."""
    try:
        return model.model_validate(data), []
    except ValidationError as e:
        return None, _translate(e.errors(include_url=False), model, data, source)


# --------------------------------------------------------------------------- helpers


@functools.cache
def _extended_mission(extra: tuple[tuple[str, type[BaseModel]], ...]) -> type[Mission]:
    members = [*BUILTIN_BEHAVIORS.values(), *(spec for _, spec in extra)]
    spec_union: Any = Annotated[
        functools.reduce(operator.or_, members), Field(discriminator="type")
    ]
    behaviors: Any = (dict[Name, spec_union], Field(min_length=1))
    return create_model(
        "Mission", __base__=Mission, __module__=Mission.__module__, behaviors=behaviors
    )


def _raw_priority_problems(data: Any) -> list[Problem]:
    """:func:`priority_problems` of a file whose fields do not validate, when its priority
    and behaviors' names are there to check (otherwise the field errors say what is wrong).
    A behavior whose name is invalid has its own error and is left out of the check."""
    if not isinstance(data, dict):
        return []
    priority, behaviors = data.get("priority"), data.get("behaviors")
    if not isinstance(priority, list) or not isinstance(behaviors, dict):
        return []
    names = [*priority, *behaviors]
    if not priority or not behaviors or not all(isinstance(n, str) for n in names):
        return []
    invalid = {("behaviors", n) for n in behaviors if not re.fullmatch(NAME_PATTERN, n)}
    return [p for p in priority_problems(priority, behaviors) if p.path not in invalid]


def _errors(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    """The errors among ``diagnostics`` (the warnings wait: what they say may change with
    the errors' fix)."""
    return [d for d in diagnostics if d.severity == "error"]


def _at(source: SourceMap, problem: Problem) -> Diagnostic:
    mark = source.at(problem.path)
    severity: Severity = "warning" if problem.warning else "error"
    path = dotted(problem.path)
    return Diagnostic(mark.file, mark.line, mark.col, path, problem.message, severity)


def _ordered(diagnostics: Iterable[Diagnostic], main_file: str) -> list[Diagnostic]:
    """Unique diagnostics, ``--set``'s first (the change just made, most likely the cause of
    the others), then the mission file's, then others', by place."""
    unique = dict.fromkeys(diagnostics)
    return sorted(unique, key=lambda d: (_rank(d.file, main_file), d.file, d.line, d.col))


def _rank(file: str, main_file: str) -> int:
    """The options' diagnostics first, then the mission file's, then other files'."""
    return 0 if file.startswith("--") else 1 if file == main_file else 2


def _yaml_text(data: Mapping[str, Any]) -> str:
    """A resolved mission as the run directory keeps it (keys in the file's order)."""
    return dump(dict(data))


class _Parsed(NamedTuple):
    """A file read and parsed, the overrides applied: what validation starts from."""

    text: str
    data: dict[str, Any]
    source: SourceMap
    diagnostics: list[Diagnostic]  # the overrides' own problems
    #: Whether the file, as written, is a vehicle profile's (an override cannot change it).
    profile: bool


def _parsed(path: str | FsPath, overrides: Sequence[str | Override]) -> _Parsed:
    """The text, data and marks of the file, with the overrides applied, and their problems."""
    if isinstance(overrides, str):  # a str is a Sequence[str] too: of its characters
        raise TypeError("overrides is a list of PATH=VALUE strings, not one string")
    text, data, source = parse_file(FsPath(path), str(path))
    profile = is_profile_data(data)
    diagnostics: list[Diagnostic] = []
    for option in overrides:
        try:
            given = option if isinstance(option, Override) else Override(option)
            diagnostics += _apply_override(data, source, _parse_override(given))
        except MissionInvalid as e:
            diagnostics += e.diagnostics
    return _Parsed(text, data, source, diagnostics, profile)


def _load_profile(
    ref: str, base_dir: FsPath, at: Mark
) -> tuple[VehicleProfile | None, list[Diagnostic], str | None]:
    """The profile ``ref`` names, the problems, and the text of a profile file (None for a
    built-in)."""

    def here(message: str) -> list[Diagnostic]:
        return [Diagnostic(at.file, at.line, at.col, "vehicle", message)]

    def broken(d: Diagnostic) -> Diagnostic:  # missionkit's bug: shown at the mission's vehicle
        return here(f"built-in profile '{ref}' is invalid: {d.path or ROOT}: {d.message}")[0]

    if ref in BUILTIN_PROFILES:
        builtin = builtin_profile_path(ref)
        if not builtin.is_file():
            return None, here(f"built-in profile '{ref}' is missing from this installation"), None
        profile, diagnostics, _ = _profile_file(builtin)
        return profile, [broken(d) for d in diagnostics], None
    fs_path = base_dir / ref
    try:
        exists = fs_path.exists()
    except (OSError, ValueError):  # e.g. a NUL in the name
        exists = False
    if not exists:
        if FsPath(ref).suffix or "/" in ref or "\\" in ref:
            return None, here(f"profile file not found: {fs_path}"), None
        names = ", ".join(BUILTIN_PROFILES)
        unknown = (
            f"unknown vehicle '{ref}'{did_you_mean(ref, BUILTIN_PROFILES)}: the built-in "
            f"profiles are {names}; a profile file is named by its path"
        )
        return None, here(unknown), None
    if not fs_path.is_file():  # a directory, a pipe that would never end
        return None, here(f"{fs_path} is not a profile file (not a regular file)"), None
    return _profile_file(fs_path, named_at=at)


def _profile_file(
    path: str | FsPath, named_at: Mark | None = None
) -> tuple[VehicleProfile | None, list[Diagnostic], str | None]:
    """The profile in the file at ``path``, its problems, and the file's text (a mission
    file instead is one problem, at ``named_at``, the mission's ``vehicle`` naming it)."""
    try:
        parsed = _parsed(path, ())
    except MissionInvalid as e:
        return None, e.diagnostics, None
    if named_at is not None and MISSION_ONLY_KEYS.intersection(parsed.data):
        message = "this file is a mission, not a vehicle profile: name a profile file here"
        return (
            None,
            [Diagnostic(named_at.file, named_at.line, named_at.col, "vehicle", message)],
            None,
        )
    return (*_profile_from(parsed), parsed.text)


def _profile_from(parsed: _Parsed) -> tuple[VehicleProfile | None, list[Diagnostic]]:
    """A parsed profile file validated, with its cross-field checks."""
    profile, errors = validate_data(VehicleProfile, parsed.data, parsed.source)
    diagnostics = [*parsed.diagnostics, *errors]
    if profile is not None:
        diagnostics += [_at(parsed.source, p) for p in profile.problems()]
    return profile, diagnostics


# --------------------------------------------------------------------------- overrides


@dataclass(frozen=True)
class _Override:
    option: str
    path: tuple[str, ...]
    cols: tuple[int, ...]  # 1-based column of each path segment in the option text
    value: Any
    source: SourceMap


_INDEXED = re.compile(r"([^\[\]]+)((?:\[-?\d+\])+)")  # tasks[1][0]: a name, then indices
_INDEX = re.compile(r"\[(-?\d+)\]")


def _parse_override(given: Override) -> _Override:
    text, option = given.text, given.option
    if "=" not in text:
        example = "tasks.0.timeout=30 or tasks[0].timeout=30"
        message = f"expected PATH=VALUE (e.g. {example}), got {text!r}"
        raise MissionInvalid(_fail(option, 1, (), message))
    path_text, value_text = text.split("=", 1)
    placed = _path_segments(path_text)
    if isinstance(placed, int):
        message = f"empty name in the path '{path_text}'"
        raise MissionInvalid(_fail(option, placed, (path_text,), message))
    segments, cols = placed
    try:
        offset = len(path_text) + 1 if given.value_col is None else given.value_col - 1
        value, source = parse_text(value_text, option, document=False, col_offset=offset)
    except MissionInvalid as e:  # the value is not YAML: say which field it was for
        raise MissionInvalid(
            [dataclasses.replace(d, path=".".join(segments)) for d in e.diagnostics]
        ) from None
    return _Override(option, tuple(segments), tuple(cols), value, source)


def override_path(text: str) -> str | None:
    """The field a ``PATH=VALUE`` override sets, dotted (``tasks[1].x`` is ``tasks.1.x``),
    or None if it names none: two overrides of one field are told apart from others."""
    path_text, eq, _ = text.partition("=")
    placed = _path_segments(path_text)
    return ".".join(placed[0]) if eq and not isinstance(placed, int) else None


def _path_segments(path_text: str) -> tuple[list[str], list[int]] | int:
    """An override's path as its segments and each one's 1-based column, or the column of
    an empty segment."""
    segments: list[str] = []
    cols: list[int] = []
    col = 1
    for raw in path_text.split("."):
        segment = raw.strip()
        start = col + len(raw) - len(raw.lstrip())
        if not segment:
            return col
        # tasks[1] is tasks.1, as a diagnostic's path would be written in Python
        indexed = _INDEXED.fullmatch(segment)
        if indexed:
            name = indexed.group(1)
            segments.append(name)
            cols.append(start)
            at = start + len(name)
            for m in _INDEX.finditer(indexed.group(2)):
                segments.append(m.group(1))
                cols.append(at + m.start() + 1)
        else:
            segments.append(segment)
            cols.append(start)
        col += len(raw) + 1
    return segments, cols


def _apply_override(data: dict[str, Any], source: SourceMap, ov: _Override) -> list[Diagnostic]:
    """Set ``ov.value`` at ``ov.path`` in ``data``; the marks there become the option's.

    Missing mappings on the way are created, so that a misspelt key is reported by
    validation as an unknown key, with the model's did-you-mean; a behavior's name, which
    no model knows, is checked here.
    """
    node: Any = data
    done: Path = ()
    for i, (segment, col) in enumerate(zip(ov.path, ov.cols, strict=True)):
        key: str | int = segment
        if isinstance(node, list):
            if not _is_index(segment) or int(segment) >= len(node):
                where = f"{_list_where(done, node)}, got '{segment}'"
                return _fail(ov.option, col, (*done, segment), where)
            key = int(segment)
        elif isinstance(node, dict):
            if segment not in node and _is_index(segment) and int(segment) in node:
                key = int(segment)
        else:
            where = dotted(done) or "the mission"
            message = f"cannot set '{segment}': {where} is not a mapping or a list"
            return _fail(ov.option, col, (*done, segment), message)
        here: Path = (*done, key)
        mark = Mark(ov.option, 1, col)
        if i == len(ov.path) - 1:
            node[key] = ov.value
            source.graft(here, ov.source, mark)
            return []
        if isinstance(node, dict) and key not in node:
            if done == ("behaviors",):
                names = [str(k) for k in node]
                hint = did_you_mean(str(key), names) or f" (it declares {', '.join(names)})"
                return _fail(
                    ov.option,
                    col,
                    here,
                    f"the mission declares no behavior '{key}'{hint}: --set changes a "
                    "declared behavior; declare a new one in the file",
                )
            node[key] = {}
            source.graft(here, SourceMap(values={(): mark}), mark)
        node = node[key]
        done = here
    return []


def _is_index(segment: str) -> bool:
    return segment.isascii() and segment.isdigit()


def _list_where(path: Path, items: list[Any]) -> str:
    if not items:
        return f"{dotted(path)} is an empty list: no index exists"
    return f"{dotted(path)} is a list of {len(items)}: expected an index 0..{len(items) - 1}"


def _fail(option: str, col: int, path: Path, message: str) -> list[Diagnostic]:
    return [Diagnostic(option, 1, col, dotted(path), message)]


# --------------------------------------------------------------------------- pydantic errors


@dataclass
class _Where:
    """Where a pydantic error's ``loc`` points in the document, found by walking the models."""

    path: list[str | int] = field(default_factory=list)
    #: The model that owns the last path segment (for "did you mean" among its fields).
    model: type[BaseModel] | None = None
    #: The annotation the loc ends at.
    leaf: Any = None
    #: The error is about a mapping key, not its value.
    on_key: bool = False
    #: The last path segment is a key of a dict (e.g. a behavior name), not a field.
    in_dict: bool = False
    #: The path of the first smart (untagged) union the loc passes through.
    union: Path | None = None


_UNION_TYPES = (Union, types.UnionType)


def _unwrap(tp: Any, disc: Any = None) -> tuple[Any, Any]:
    """Strip ``Annotated`` and ``Optional`` (neither adds to a loc), keeping a discriminator."""
    while True:
        if get_origin(tp) is Annotated:
            base, *metadata = get_args(tp)
            for m in metadata:
                if isinstance(m, Discriminator):
                    disc = m
                elif isinstance(m, FieldInfo) and m.discriminator is not None:
                    disc = m.discriminator
            tp = base
        elif get_origin(tp) in _UNION_TYPES:
            members = [a for a in get_args(tp) if a is not type(None)]
            if len(members) != 1:
                return tp, disc
            tp = members[0]
        else:
            return tp, disc


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _union_member(tp: Any, disc: Any, segment: str | int) -> Any:
    """The member of union ``tp`` that pydantic's loc segment (a tag or a label) names."""
    members = [a for a in get_args(tp) if a is not type(None)]
    for member in members:
        tags = [m.tag for m in get_args(member)[1:] if isinstance(m, Tag)]
        base, _ = _unwrap(member)
        if segment in tags:
            return base
        if isinstance(disc, str) and _is_model(base):
            field_info = base.model_fields.get(disc)
            if field_info is not None and segment in get_args(field_info.annotation):
                return base
        if disc is None and _is_model(base) and base.__name__ == segment:
            return base
    if disc is None:  # a label of a non-model member ('str', 'constrained-str', ...)
        return next((m for m in members if not _is_model(_unwrap(m)[0])), None)
    return None


def _walk(root: type[BaseModel], loc: tuple[str | int, ...]) -> _Where:
    where = _Where()
    tp: Any = root
    disc: Any = None
    i = 0
    while i < len(loc):
        segment = loc[i]
        tp, disc = _unwrap(tp, disc)
        if get_origin(tp) in _UNION_TYPES:
            member = _union_member(tp, disc, segment)
            if disc is None and where.union is None:
                where.union = tuple(where.path)
            i += 1
            tp, disc = (member if member is not None else Any), None
            continue
        if _is_model(tp):
            where.model, where.in_dict = tp, False
            where.path.append(segment)
            field_info = tp.model_fields.get(segment) if isinstance(segment, str) else None
            tp, disc = (
                (Any, None)
                if field_info is None
                else (field_info.annotation, field_info.discriminator)
            )
            i += 1
            continue
        origin = get_origin(tp)
        if origin in (dict, Mapping):
            key_type, value_type = get_args(tp) or (Any, Any)
            where.path.append(segment)
            where.in_dict = True
            i += 1
            if i < len(loc) and loc[i] == "[key]":
                where.on_key = True
                tp, disc = key_type, None
                i += 1
            else:
                tp, disc = value_type, None
            continue
        if origin in (list, tuple, set, frozenset, Sequence):
            args = get_args(tp)
            where.path.append(segment)
            where.in_dict = False
            tp, disc = (args[0] if args else Any), None
            i += 1
            continue
        where.path.extend(loc[i:])  # past what the walk understands: keep the rest verbatim
        break
    where.leaf = _unwrap(tp, disc)[0]
    return where


def _value_at(data: Any, path: Iterable[str | int]) -> Any:
    for p in path:
        try:
            data = data[p]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def _num(v: Any) -> str:
    """2.0 as 2, 1e17 as 1e+17 (not 100000000000000000), 0.1 as 0.1."""
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


def _show(value: Any) -> str:
    """A literal value as YAML spells it."""
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value) if isinstance(value, str) else _num(value)


_EXPECTED = {
    "float_type": "a number",
    "int_type": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "a list",
    "tuple_type": "a list",
    "set_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "dataclass_type": "a mapping",
    "none_required": "nothing (null)",
}
_BOUNDS = {
    "greater_than": (">", "gt"),
    "greater_than_equal": (">=", "ge"),
    "less_than": ("<", "lt"),
    "less_than_equal": ("<=", "le"),
}
#: Custom-discriminator error types of the models: (what it is, the keys that make one).
_KEYED: dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]] = {
    "condition": ("condition", CONDITION_KEYS, ()),
    "event": ("event", ("teleoperate", "target_motion"), ("at",)),
}
_DOF_NAMES = {"surge": "x", "sway": "y", "heave": "z"}
_QUOTED = re.compile(r"'((?:[^'\\]|\\.)*)'")


@dataclass
class _Found:
    """One translated error: message, document path, and which mark of the node to use."""

    message: str
    path: Path
    mark: Literal["at", "key", "value", "parent"] = "at"


def _literal_message(where: _Where, err: ErrorDetails) -> str:
    value = err["input"]
    if get_origin(where.leaf) is Literal:
        allowed = list(get_args(where.leaf))
    else:
        allowed = _QUOTED.findall(str(err.get("ctx", {}).get("expected", "")))
    if allowed == [True]:
        return f"must be true, got {describe(value)}"
    if set(allowed) == set(DOFS):
        near = _DOF_NAMES.get(value) if isinstance(value, str) else None
        hint = f"did you mean '{near}'? " if near else ""
        return f"unknown DOF {_show(value)} ({hint}the DOFs are x surge, y sway, z heave, yaw)"
    hint = (
        did_you_mean(value, [a for a in allowed if isinstance(a, str)])
        if isinstance(value, str)
        else ""
    )
    shown = ", ".join(_show(a) for a in allowed)
    if where.on_key:
        return f"unknown key {_show(value)}{hint}: expected one of {shown}"
    return f"must be one of {shown}, got {describe(value)}{hint}"


def _pattern_message(pattern: str, value: Any) -> str:
    if pattern == NAME_PATTERN:
        return (
            "must be a name of letters, digits and '_' that does not start with a digit, "
            f"got {describe(value)}"
        )
    if pattern.endswith(r"\.(x|y|z|yaw)$"):
        return f"must be 'behavior.dof' with dof one of x, y, z, yaw, got {describe(value)}"
    return f"must match the pattern {pattern}, got {describe(value)}"


def _declared_lengths(where: _Where) -> tuple[int | None, int | None]:
    """The (min, max) lengths declared on the field the loc ends at: a ``Len`` in its
    metadata or in the ``Annotated`` layers of its type (under an Optional)."""
    name = where.path[-1] if where.path else None
    fields = where.model.model_fields if where.model is not None else {}
    if not isinstance(name, str) or name not in fields:
        return None, None
    metadata = list(fields[name].metadata)
    layers: list[Any] = [fields[name].annotation]
    while layers:
        layer = layers.pop()
        if get_origin(layer) is Annotated:
            metadata += layer.__metadata__
            layers.append(get_args(layer)[0])
        elif get_origin(layer) in (Union, types.UnionType):
            layers += get_args(layer)
    lengths = [m for m in metadata if hasattr(m, "min_length") and hasattr(m, "max_length")]
    return (lengths[0].min_length, lengths[0].max_length) if lengths else (None, None)


def _translate_one(err: ErrorDetails, where: _Where) -> _Found:
    kind = err["type"]
    ctx: dict[str, Any] = dict(err.get("ctx") or {})
    value = err["input"]
    path = tuple(where.path)
    if kind == "missing":
        return _Found(f"missing required key '{path[-1]}'", path, "parent")
    if kind == "extra_forbidden":
        fields = list(where.model.model_fields) if where.model else []
        hint = did_you_mean(str(path[-1]), fields)
        return _Found(f"unknown key {_show(path[-1])}{hint}", path, "key")
    if kind in _EXPECTED:
        return _Found(f"expected {_EXPECTED[kind]}, got {describe(value)}", path)
    if kind in _BOUNDS:
        op, name = _BOUNDS[kind]
        return _Found(f"must be {op} {_num(ctx[name])} (got {_num(value)})", path)
    if kind == "finite_number":
        return _Found(f"must be finite (got {_num(value)})", path)
    if kind in ("too_short", "too_long"):
        one, many = (
            ("entry", "entries") if ctx.get("field_type") == "Dictionary" else ("item", "items")
        )
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        if bound is not None and _declared_lengths(where) == (bound, bound):
            word = "exactly"  # a point's [x, y, z]: pydantic names only the bound it broke
        noun = one if bound == 1 else many
        return _Found(f"must have {word} {bound} {noun} (got {ctx.get('actual_length')})", path)
    if kind == "string_too_short":
        n = ctx.get("min_length", 1)
        return _Found("must not be empty" if n == 1 else f"must be at least {n} characters", path)
    if kind == "string_too_long":
        return _Found(f"must be at most {ctx.get('max_length')} characters", path)
    if kind == "string_pattern_mismatch":
        message = _pattern_message(str(ctx.get("pattern")), value)
        return _Found(message, path, "key" if where.on_key else "at")
    if kind == "literal_error":
        return _Found(_literal_message(where, err), path, "key" if where.on_key else "at")
    if kind == "union_tag_invalid":
        disc = str(ctx.get("discriminator", "")).strip("'")
        tags = _QUOTED.findall(str(ctx.get("expected_tags", "")))
        owner = str(path[-2] if where.in_dict and len(path) > 1 else path[-1] if path else "")
        noun = (owner[:-1] if where.in_dict and owner.endswith("s") else owner).replace("_", " ")
        tag = ctx.get("tag", value)
        hint = did_you_mean(str(tag), tags) or f" (expected one of: {', '.join(tags)})"
        message = f"unknown {noun} {disc} {_show(tag)}{hint}".replace("  ", " ")
        broken = _broken_plugin(str(tag)) if owner == "behaviors" else None
        if broken is not None:
            message = f"behavior type {_show(tag)} cannot be used: {broken}"
        if disc.endswith("()"):  # a callable discriminator names no key
            return _Found(message, path)
        return _Found(message, (*path, disc), "value")
    if kind == "union_tag_not_found":
        disc = str(ctx.get("discriminator", "")).strip("'")
        if disc.endswith("()") or not isinstance(value, dict):
            return _Found(f"expected a mapping, got {describe(value)}", path)
        return _Found(f"missing required key '{disc}'", (*path, disc), "parent")
    if kind in _KEYED:
        noun, keys, others = _KEYED[kind]
        if not isinstance(value, dict):
            return _Found(f"{err['msg']}, got {describe(value)}", path)
        unknown = [k for k in value if k not in keys and k not in others]
        if len(unknown) == 1 and not any(k in keys for k in value):
            (key,) = unknown
            hint = did_you_mean(str(key), keys) or f" (expected one of: {', '.join(keys)})"
            return _Found(f"unknown {noun} {_show(key)}{hint}", (*path, key), "key")
        shown = f"the keys {', '.join(_show(k) for k in value)}" if value else "an empty mapping"
        return _Found(f"{err['msg']}; got {shown}", path)
    if kind in ("value_error", "assertion_error") and "error" in ctx:
        return _Found(str(ctx["error"]), path)
    message = err["msg"][:1].lower() + err["msg"][1:]
    # a custom message quotes the words it takes: a misspelt one gets its suggestion
    hint = did_you_mean(value, _QUOTED.findall(message)) if isinstance(value, str) else ""
    return _Found(f"{message} (got {describe(value)}){hint}", path)


def _broken_plugin(type_name: str) -> str | None:
    """Why the installed plug-in of behavior type ``type_name`` cannot be used, if there is
    one (the registry, which imports the behavior library, is read only then)."""
    import importlib.metadata

    if all(ep.name != type_name for ep in importlib.metadata.entry_points(group=PLUGINS)):
        return None
    from missionkit.behaviors.registry import plugin_error

    return plugin_error(type_name)


def _translate(
    errors: list[ErrorDetails], model: type[BaseModel], data: Any, source: SourceMap
) -> list[Diagnostic]:
    walked = [(err, _walk(model, tuple(err["loc"]))) for err in errors]
    found = [_translate_one(err, where) for err, where in walked if where.union is None]
    found += _smart_unions([(e, w) for e, w in walked if w.union is not None], data)
    out: list[Diagnostic] = []
    for f in found:
        if f.mark == "key":
            mark = source.key(f.path)
        elif f.mark == "value":
            mark = source.value(f.path)
        elif f.mark == "parent":
            mark = source.at(f.path[:-1])
        else:
            mark = source.at(f.path)
        out.append(Diagnostic(mark.file, mark.line, mark.col, dotted(f.path), f.message))
    return out


def _smart_unions(walked: list[tuple[ErrorDetails, _Where]], data: Any) -> list[_Found]:
    """Errors inside untagged unions, where pydantic reports every member's.

    The members that accepted the input's type (their errors are about its content) are
    the ones the author meant; when none did, one problem says what the union accepts.
    """
    sites: dict[Path, list[tuple[ErrorDetails, _Where]]] = {}
    for err, where in walked:
        assert where.union is not None
        sites.setdefault(where.union, []).append((err, where))
    out: list[_Found] = []
    for site, members in sites.items():
        content = [
            (e, w) for e, w in members if e["type"] not in _EXPECTED or tuple(w.path) != site
        ]
        if content:
            out += [_translate_one(e, w) for e, w in content]
        else:
            expected = " or ".join(dict.fromkeys(_EXPECTED[e["type"]] for e, _ in members))
            out.append(_Found(f"expected {expected}, got {describe(_value_at(data, site))}", site))
    return out
