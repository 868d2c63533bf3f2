"""The ``missionkit`` command line: one function per command on one typer app.

Exit codes (REFERENCE §5): 0 success, 1 the mission ran but failed, 2 invalid input, 130
interrupted. Bad input never shows a traceback: every problem is a ``FILE:LINE:COL: path:
message`` line. Anything heavy (the simulator, torch) is imported inside the command that
needs it, so ``validate`` and ``schema`` stay quick.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import logging
import os
import shlex
import sys
from collections.abc import Callable, Collection, Generator, Iterable, Iterator, Mapping, Sequence
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NamedTuple, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from missionkit.mission.base import plural
from missionkit.mission.errors import Diagnostic, MissionInvalid

if TYPE_CHECKING:
    from pydantic import BaseModel

    from missionkit.mission.loader import LoadedMission, Override

#: Invalid input: a bad file, a bad option (click's usage-error code too).
EXIT_INVALID = 2


def _no_type_for_flags() -> None:
    """Typer 0.2x's help shows an on/off flag as ``--quiet <bool>``, as if it took a value
    (``--quiet true`` is then refused): a flag's type column is left empty instead."""
    import typer.core

    option = typer.core.TyperOption
    shown = getattr(option, "display_type_rich", None)
    if shown is None or getattr(shown, "_flags_untyped", False):
        return  # a typer that shows none, or patched already

    def display_type_rich(self: typer.core.TyperOption, ctx: Any) -> str | None:
        return None if self.is_flag and not self.count else shown(self, ctx)

    display_type_rich._flags_untyped = True  # type: ignore[attr-defined]
    option.display_type_rich = display_type_rich  # type: ignore[method-assign]


_no_type_for_flags()

SCHEMA_ID_PREFIX = "urn:missionkit:schema:"

app = typer.Typer(
    name="missionkit",
    help="Declarative missions for behavior-based AUV control with online-learned behaviors.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
    rich_markup_mode="markdown",  # a docstring's line breaks are its source's, not the help's
)


def _version(value: bool) -> None:
    if value:
        from missionkit import __version__

        print(f"missionkit {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Declarative missions for behavior-based AUV control with online-learned behaviors."""


#: Columns of output to a file or a pipe (no terminal, no COLUMNS): a table as wide as it
#: needs, up to this, so that a log's lines are whole.
LOG_WIDTH = 200


class _Console(Console):
    """A console whose reader may go away (``missionkit run ... | head``): from then on its
    output is dropped, and the command carries on to its end and its own exit code. Rich's
    own exits 1 at once, which in a run is a crash and in this CLI means a task failed.
    Output that cannot be written (``> /dev/full``, a full disk) is dropped the same way, so
    that a run whose files are fine is not a crash, and kept in :attr:`lost` for ``main``
    to say at the end. A width of 0 (``COLUMNS=0``) is taken as none given; written to a
    file or a pipe with none given, the tables get :data:`LOG_WIDTH` (rich's 80 columns
    broke a report's words in a log)."""

    lost: OSError | None = None

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        given = os.environ.get("COLUMNS", "").strip() not in ("", "0")
        if not given and not self.is_terminal:
            self.width = LOG_WIDTH
        elif self.width < 1:  # COLUMNS=0: rich would print nothing at all
            self.width = 80

    def on_broken_pipe(self) -> None:
        self.quiet = True
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self.file.fileno())
        os.close(devnull)

    def on_write_error(self, e: OSError) -> None:
        """A write failed: the reader gone (said by nothing) or the output unwritable."""
        if isinstance(e, BrokenPipeError):
            self.on_broken_pipe()
            return
        self.lost = self.lost or e
        self.on_broken_pipe()  # what cannot be written goes nowhere from now on

    def _check_buffer(self) -> None:
        try:
            super()._check_buffer()
        except OSError as e:
            self.on_write_error(e)


# File names and messages are user text: no emoji codes, no highlighting, no wrapping.
out = _Console(soft_wrap=True, highlight=False, emoji=False)
err = _Console(stderr=True, soft_wrap=True, highlight=False, emoji=False)


class Format(StrEnum):
    text = "text"
    json = "json"


class Backend(StrEnum):
    process = "process"
    ray = "ray"


MissionFile = Annotated[str, typer.Argument(metavar="FILE", help="Mission file.")]

StrictOption = Annotated[
    bool,
    typer.Option(
        "--strict",
        help="Exit 1 also when a task's `expect` bar was not met (they are measures, and "
        "do not fail a task).",
    ),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="PATH=VALUE",
        help=(
            "Override a value before validation, e.g. tasks.0.timeout=30 or "
            "tasks[0].timeout=30 (repeatable)."
        ),
    ),
]


def print_plain(line: str, console: _Console = out) -> None:
    """A line exactly as given (diagnostics, JSON): rich would read markup into it."""
    if console.quiet:
        return
    try:
        print(line, file=console.file, flush=True)
    except OSError as e:
        console.on_write_error(e)


class _LibraryWarning(logging.Handler):
    """missionkit's log records (a learner that diverged) as this CLI's warnings: Python's
    last-resort handler wrote them raw to stderr, ``--quiet`` or not."""

    def emit(self, record: logging.LogRecord) -> None:
        print_plain(f"warning: {record.getMessage()}", err)


def _library_warnings(quiet: bool) -> None:
    """Show the library's warnings as the command's own, or none with ``--quiet`` (a
    sweep's pool workers, forked, inherit this)."""
    logger = logging.getLogger("missionkit")
    logger.handlers[:] = [logging.NullHandler() if quiet else _LibraryWarning(logging.WARNING)]
    logger.propagate = False


@app.command()
def validate(
    files: Annotated[
        list[str],
        typer.Argument(
            metavar="FILE", help="Mission or vehicle profile files, or directories of them."
        ),
    ],
    output_format: Annotated[
        Format, typer.Option("--format", help="text (one line per problem) or json.")
    ] = Format.text,
    overrides: SetOption = None,
    strict: Annotated[
        bool, typer.Option("--strict", help="Warnings count as errors (exit 2).")
    ] = False,
) -> None:
    """Check mission files (or vehicle profile files): every problem of each, one per line
    (exit 2 if any error; warnings, legal but most likely not meant, are shown too)."""
    from missionkit.mission.errors import ProfileInvalid
    from missionkit.mission.loader import LoadedProfile, load_file

    plugins = _plugin_specs()
    results: list[dict[str, Any]] = []
    for file in _expand_dirs(files):
        kind = "mission"
        warnings: list[Diagnostic] = []
        try:
            loaded = load_file(file, overrides or (), plugins)
            if isinstance(loaded, LoadedProfile):
                kind, p = "profile", loaded.profile
                what = (
                    f"vehicle profile '{p.name}' ({plural(len(p.dofs), 'DOF')}, "
                    f"{plural(len(p.thrusters), 'thruster')})"
                )
            else:
                m = loaded.mission
                what = f"({plural(len(m.behaviors), 'behavior')}, {plural(len(m.tasks), 'task')})"
            warnings = list(loaded.warnings)
            diagnostics: list[Diagnostic] = []
        except MissionInvalid as e:
            if isinstance(e, ProfileInvalid):
                kind = "profile"
            diagnostics = e.diagnostics
        except OSError as e:  # the loader reports unreadable files; this is a last resort
            diagnostics = [Diagnostic(file, 1, 1, "", f"cannot read: {_why(e)}")]
        results.append(
            {
                "file": file,
                "kind": kind,
                "valid": not diagnostics and not (strict and warnings),
                "diagnostics": [d.to_dict() for d in diagnostics],
                "warnings": [d.to_dict() for d in warnings],
            }
        )
        if output_format is Format.json:
            continue
        for d in diagnostics or warnings:
            print_plain(d.format())
        if diagnostics:
            err.print(f"[red]✗[/red] {escape(file)}: {plural(len(diagnostics), 'problem')}")
        elif strict and warnings:
            err.print(f"[red]✗[/red] {escape(file)}: {plural(len(warnings), 'warning')} (--strict)")
        else:
            note = f", {plural(len(warnings), 'warning')}" if warnings else ""
            out.print(f"[green]✓[/green] {escape(file)}: valid {escape(what)}{note}")
    if output_format is Format.json:
        print_plain(json.dumps(results, indent=2))
    if not all(r["valid"] for r in results):
        raise typer.Exit(EXIT_INVALID)


def _expand_dirs(files: list[str]) -> list[str]:
    """Each directory replaced by its :func:`~missionkit.mission.yamlsource.yaml_files`,
    others as given."""
    from missionkit.mission.yamlsource import yaml_files

    out: list[str] = []
    for file in files:
        try:
            found = yaml_files(Path(file))
        except OSError:  # not a directory, or unreadable: the loader says which
            found = []
        out += [str(p) for p in found] or [file]
    return out


def mission_schema(
    profile: bool = False, plugins: Mapping[str, type[BaseModel]] | None = None
) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a mission file, or of a vehicle profile file;
    ``plugins`` (type -> spec) adds behavior types to the mission's (the shipped
    ``schemas/`` hold the built-in ones only)."""
    from missionkit.mission.loader import mission_model
    from missionkit.mission.profile import VehicleProfile

    model: type[BaseModel] = VehicleProfile if profile else mission_model(plugins or {})
    kind = "profile" if profile else "mission"
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"{SCHEMA_ID_PREFIX}{kind}",
        **model.model_json_schema(),
        "title": f"missionkit {'vehicle profile' if profile else 'mission'}",
    }


def schema_text(profile: bool = False, plugins: Mapping[str, type[BaseModel]] | None = None) -> str:
    """:func:`mission_schema` as the text ``schemas/{mission,profile}.schema.json`` holds."""
    return json.dumps(mission_schema(profile, plugins), indent=2, ensure_ascii=False) + "\n"


@app.command()
def schema(
    out_file: Annotated[
        str | None, typer.Option("--out", metavar="FILE", help="Write it here instead.")
    ] = None,
    profile: Annotated[
        bool, typer.Option("--profile", help="The schema of a vehicle profile file instead.")
    ] = False,
) -> None:
    """Print the JSON Schema of a mission file (for editors and other tools), with the
    behavior types of installed plug-ins."""
    from missionkit.atomic import write_atomic

    text = schema_text(profile, None if profile else _plugin_specs())
    if out_file is None:
        print_plain(text.removesuffix("\n"))
        return
    refused = _not_replaceable(out_file, "profile" if profile else "mission")
    if refused:
        print_plain(f"{out_file}: {refused}", err)
        raise typer.Exit(EXIT_INVALID)
    try:
        write_atomic(Path(out_file).resolve(), text.encode("utf-8"))  # a link's file
    except OSError as e:
        print_plain(f"{out_file}: cannot write: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None


def _not_replaceable(out: str, kind: str) -> str | None:
    """Why writing the ``kind`` schema to ``out`` would lose something, or None: there is no
    file there, or missionkit's schema of that kind (written before, to be brought up to
    date). A device or a pipe is not read."""
    from missionkit.telemetry import read_text

    path = Path(out)
    if path.is_dir():
        return f"is a directory: give the file's name, such as {path / f'{kind}.schema.json'}"
    if out.endswith(("/", os.sep)):
        return "names a directory (it ends with '/'): give the file's name"
    if not path.exists() and not path.is_symlink():
        return None
    try:
        data = json.loads(read_text(path))
    except (OSError, UnicodeDecodeError, ValueError):  # another kind of file
        data = None
    found = str(data.get("$id", "")) if isinstance(data, dict) else ""
    if not found.startswith(SCHEMA_ID_PREFIX):
        return "exists and is not a JSON Schema of missionkit's: not overwritten"
    if found != f"{SCHEMA_ID_PREFIX}{kind}":
        other = found.removeprefix(SCHEMA_ID_PREFIX)
        return f"holds the {other} schema, not the {kind} one: not overwritten"
    return None


def _plugin_specs() -> dict[str, Any]:
    """Spec models of installed behavior plug-ins; a broken one is a warning, not a crash."""
    import importlib.metadata

    from missionkit.mission.base import BEHAVIOR_ENTRY_POINTS

    if not importlib.metadata.entry_points(group=BEHAVIOR_ENTRY_POINTS):
        return {}  # none installed: no need to import the behavior library (and numpy)
    from missionkit.behaviors.registry import plugin_errors, plugin_specs

    for problem in plugin_errors():
        print_plain(f"warning: {problem}", err)
    return dict(plugin_specs(strict=False))


class TreeFormat(StrEnum):
    text = "text"
    dot = "dot"


def _load_or_exit(
    file: str,
    overrides: Sequence[str | Override] | None = None,
    trained: Collection[str] = (),
    context: str = "",
) -> Any:
    """The validated mission, or its diagnostics on stderr and exit 2 (never a traceback):
    the output of the command that wanted it (a tree's dot file) stays clean. ``context``
    follows the count of problems (which variant of a sweep had them)."""
    from missionkit.mission.loader import load_mission

    plugins = _plugin_specs()
    try:
        return load_mission(file, overrides or (), plugins, trained)
    except MissionInvalid as e:
        for d in e.diagnostics:
            print_plain(d.format(), err)
        problems = plural(len(e.diagnostics), "problem")
        err.print(f"[red]✗[/red] {escape(file)}: {problems}{escape(context)}")
    except OSError as e:
        print_plain(f"{file}:1:1: cannot read: {_why(e)}", err)
    raise typer.Exit(EXIT_INVALID)


@app.command()
def tree(
    file: MissionFile,
    task: Annotated[
        str | None, typer.Option("--task", help="The tree of one task's active behaviors.")
    ] = None,
    output_format: Annotated[
        TreeFormat, typer.Option("--format", help="text (a tree) or dot (Graphviz).")
    ] = TreeFormat.text,
) -> None:
    """Show the compiled coordinator tree, highest priority first."""
    loaded = _load_or_exit(file)
    from missionkit.treeview import tree_dot, tree_renderable

    try:
        if output_format is TreeFormat.dot:
            sys.stdout.write(tree_dot(loaded.mission, loaded.profile, task))
        else:
            out.print(tree_renderable(loaded.mission, loaded.profile, task), soft_wrap=False)
    except ValueError as e:
        print_plain(f"{file}: --task: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None


@app.command()
def run(
    file: MissionFile,
    seed: Annotated[
        int | None,
        typer.Option("--seed", min=0, help="Seed of the run (default: the mission's)."),
    ] = None,
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out", metavar="DIR", help="Run directory (default `runs/<mission>-<time>`)."
        ),
    ] = None,
    realtime: Annotated[
        bool,
        typer.Option("--realtime", help="Pace by the wall clock; learn in background."),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", help="No live display, no summary, no warnings.")
    ] = False,
    overrides: SetOption = None,
    weights: Annotated[
        Path | None,
        typer.Option(
            "--weights", metavar="DIR", help="Start learned DOFs from an earlier run's weights."
        ),
    ] = None,
    strict: StrictOption = False,
) -> None:
    """Run a mission in the simulated tank (exit 0 success, 1 failed task or, with
    `--strict`, a bar not met, 2 invalid input, 130 interrupted)."""
    from missionkit.behaviors.layer import checkpoint_refs

    trained = checkpoint_refs(weights) if weights is not None else ()
    loaded = _load_or_exit(file, overrides, trained)
    for d in () if quiet else loaded.warnings:  # it runs all the same
        print_plain(d.format(), err)
    replay = None if quiet else _replay_warning(Path(file), loaded)
    if replay is not None:
        print_plain(f"{file}: warning: {replay}", err)
    _library_warnings(quiet)
    from missionkit.runner import EXIT_CODES, MissionRun, RunOptions, WeightsError

    if weights is not None and not weights.is_dir():
        what = "is not a run directory" if weights.exists() else "does not exist"
        print_plain(f"--weights: {weights} {what}", err)
        raise typer.Exit(EXIT_INVALID)
    target, made = _claim_out(out_dir, loaded.mission.name, "run")
    # Building the learners loads their compiled kernels; the first time on a machine
    # numba compiles them (~15 s), and a person should see why nothing moves yet.
    preparing = "preparing the run (the first run on a machine compiles the learner)"
    try:  # a signal while it compiles ends it too, as Ctrl-C does
        with (
            _on_signals(_interrupted),
            contextlib.nullcontext() if quiet else out.status(preparing),
        ):
            options = RunOptions(seed, target, realtime, weights, out_claimed=True)
            mission_run = MissionRun(loaded, options)
    except BaseException as e:
        _unclaim(target, made)  # claimed above and still empty: a run never started leaves none
        if isinstance(e, KeyboardInterrupt):
            raise typer.Exit(EXIT_CODES["interrupted"]) from None
        if not isinstance(e, OSError | ValueError):
            raise
        print_plain(f"--weights: {e}" if isinstance(e, WeightsError) else f"{file}: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None
    for note in () if quiet else mission_run.weights_notes:  # it runs all the same
        print_plain(f"--weights: warning: {note}", err)
    # SIGINT and SIGTERM end the run cleanly; after it, one more does not cut its summary
    with _on_signals(lambda signum, frame: mission_run.request_stop(), last=True):
        try:
            result = _run_viewed(mission_run, quiet)
        except OSError as e:
            if mission_run.final_summary is not None and not quiet:  # shown, if not saved
                _print_summary(mission_run.final_summary, target)
            print_plain(f"{target}: writing the run's files failed: {_why(e)}", err)
            raise typer.Exit(EXIT_CODES["failure"]) from None
        except Exception as e:  # a bug (a behavior plug-in's, or missionkit's): say all of it
            import traceback

            if mission_run.final_summary is not None and not quiet:
                _print_summary(mission_run.final_summary, target)
            print_plain("".join(traceback.format_exception(e)).rstrip(), err)
            print_plain(f"missionkit: the run crashed: {mission_run.error}", err)
            raise typer.Exit(EXIT_CODES["failure"]) from None
        if not quiet:
            _print_summary(result.summary, target)
    code = result.exit_code
    if strict and code == 0:
        from missionkit.display import number
        from missionkit.sweep import unmet

        missed = unmet(result.summary)
        for measure, value in missed:
            print_plain(f"--strict: not met: {measure} ({number(value, '.3f')})", err)
        code = EXIT_CODES["failure"] if missed else code
    raise typer.Exit(code)


def _replay_warning(file: Path, loaded: LoadedMission) -> str | None:
    """A run directory's ``mission.yaml`` run again by other code than made the run: what
    the file does not say (a default, a behavior's code) may have changed, and the run
    with it."""
    from missionkit.provenance import mission_code
    from missionkit.telemetry import lookup, read_text

    if file.name != "mission.yaml" or not (file.parent / "telemetry.csv").is_file():
        return None
    try:
        summary = json.loads(read_text(file.parent / "summary.json"))
    except (OSError, ValueError):
        return None  # a run cut short before its summary: nothing says which code
    made, now = lookup(summary, "code", "sha256"), mission_code(loaded.mission.behaviors.values())
    if made == now["sha256"]:
        return None
    by = (
        f"missionkit {lookup(summary, 'code', 'missionkit')} (code {str(made)[:12]})"
        if made is not None
        else "a missionkit that did not record its code"
    )
    return (
        f"its run was made by {by}, this is missionkit {now['missionkit']} (code "
        f"{now['sha256'][:12]}): run again, it may differ where the file leaves a default"
    )


def _interrupted(signum: int, frame: object) -> None:
    """SIGTERM as SIGINT is: a KeyboardInterrupt (before a run has begun to write)."""
    raise KeyboardInterrupt


def _claim_out(out_dir: Path | None, default_name: str, what: str) -> tuple[Path, Path]:
    """The new directory of a run or a sweep, made now (so that two started at once never
    share one): ``--out``'s, or ``runs/<default_name>-<timestamp>/``; and the topmost
    directory made for it (the directory itself, or a parent made with it). Exit 2 when
    ``--out`` exists already or cannot be made."""
    import os

    from missionkit.runner import default_run_dir

    wanted = out_dir or Path("runs")
    top = next((p for p in [*reversed(wanted.parents), wanted] if not os.path.lexists(p)), None)
    try:
        if out_dir is None:
            target = default_run_dir(default_name)
        else:
            out_dir.mkdir(parents=True)
            target = out_dir
        return target, top or target
    except OSError as e:
        if out_dir is not None and isinstance(e, FileExistsError) and os.path.lexists(out_dir):
            again = "; --resume goes on with it" * (out_dir / SWEEP_RECORD).is_file()
            print_plain(
                f"--out: {out_dir} already exists; a {what} never overwrites one{again}", err
            )
        else:
            where = out_dir or "runs/ (where a run goes without --out)"
            print_plain(f"--out: cannot create {where}: {_why(e)}", err)
    raise typer.Exit(EXIT_INVALID)


def _unclaim(target: Path, top: Path) -> None:
    """Remove ``target`` and the parents :func:`_claim_out` made for it, up to ``top``,
    each only if still empty."""
    with contextlib.suppress(OSError):
        for d in (target, *target.parents):
            d.rmdir()
            if d == top:
                break


#: A sweep's directory's record of what it runs, written as it starts: ``--resume`` reads
#: it to tell that it goes on with the same sweep.
SWEEP_RECORD = "sweep.json"


def _sweep_record(
    mission: str, file: str, variants: list[Variant], each: list[LoadedMission]
) -> dict[str, Any]:
    """What a sweep runs: each variant's overrides and the fingerprint of the mission they
    give (the resolved mission and its vehicle file, of which with the seed a run is a
    pure function)."""
    import hashlib

    from missionkit.provenance import mission_code

    shown = [
        {
            "overrides": v.overrides,
            "mission_sha256": hashlib.sha256(
                f"{m.text}\0{m.profile_text or ''}".encode()
            ).hexdigest(),
        }
        for v, m in zip(variants, each, strict=True)
    ]
    specs = [spec for m in each for spec in m.mission.behaviors.values()]
    code = mission_code(specs)["sha256"]
    return {"mission": mission, "file": file, "variants": shown, "code_sha256": code}


def _write_record(target: Path, record: dict[str, Any]) -> None:
    from missionkit.atomic import write_atomic

    try:
        write_atomic(target / SWEEP_RECORD, json.dumps(record, indent=1) + "\n")
    except OSError as e:  # the sweep runs all the same: it only cannot be resumed
        print_plain(f"{target / SWEEP_RECORD}: cannot write: {_why(e)}", err)


def _resumable(out_dir: Path | None, record: dict[str, Any]) -> Path:
    """``--out``'s directory, a sweep of the missions ``record`` says (exit 2 if not)."""
    from missionkit.telemetry import read_text

    def refuse(why: str) -> NoReturn:
        print_plain(f"--resume: {why}", err)
        raise typer.Exit(EXIT_INVALID)

    if out_dir is None:
        refuse("give the directory of the sweep to go on with, as --out DIR")
    if not out_dir.is_dir():
        refuse(f"{out_dir} is not a directory: no sweep to go on with")
    try:
        was = json.loads(read_text(out_dir / SWEEP_RECORD))
    except FileNotFoundError:
        refuse(
            f"{out_dir} has no {SWEEP_RECORD}: not a sweep's directory, or one made by a "
            "missionkit without --resume"
        )
    except (OSError, UnicodeDecodeError, ValueError) as e:
        refuse(f"{out_dir / SWEEP_RECORD}: cannot read: {_why(e) if isinstance(e, OSError) else e}")
    ran = was.get("variants") if isinstance(was, dict) else None
    if not isinstance(ran, list) or not all(isinstance(v, dict) for v in ran):
        refuse(f"{out_dir / SWEEP_RECORD} is not a sweep's record")
    if len(ran) != len(record["variants"]):
        refuse(
            f"{out_dir} ran {plural(len(ran), 'variant')}, these options give "
            f"{len(record['variants'])} (its --vary: as it was given)"
        )
    if was.get("code_sha256") != record["code_sha256"]:
        refuse(
            f"{out_dir} was swept by other code (missionkit's, or a behavior plug-in's the "
            "mission uses, has changed since): the runs would not be of one program; start "
            "a new sweep"
        )
    for i, (old, new) in enumerate(zip(ran, record["variants"], strict=True)):
        if old.get("mission_sha256") != new["mission_sha256"]:
            which = f"variant-{i + 1}'s mission" if len(ran) > 1 else "its mission"
            refuse(
                f"{out_dir} ran another mission: {which} is not the one these options give "
                f"(the file, its vehicle file, --set or --vary changed; it ran with "
                f"{', '.join(map(str, old.get('overrides') or [])) or 'no --set'})"
            )
    return out_dir


@contextlib.contextmanager
def _sweep_lock(target: Path, resume: bool) -> Iterator[None]:
    """An exclusive lock on the sweep's directory while it runs, so that ``--resume`` does
    not go on with a sweep that is still going (both would write its files). Exit 2 if
    another process holds it; no lock where the system has none to give (not POSIX)."""
    try:
        import fcntl
    except ImportError:  # Windows
        yield
        return
    fd = os.open(target, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            how = "--resume" if resume else "--out"
            print_plain(f"{how}: {target} is being swept by another process", err)
            raise typer.Exit(EXIT_INVALID) from None
        yield
    finally:
        os.close(fd)


def _runs_before(directory: Path, seeds: list[int]) -> list[dict[str, Any]]:
    """The summaries a sweep resumed has in ``directory`` (exit 2 if one is of a seed
    ``--seeds`` leaves out: the report would count runs the options do not name)."""
    from missionkit.telemetry import read_json_lines

    path = directory / "summaries.jsonl"
    try:
        runs = read_json_lines(path) if path.exists() else []
    except (OSError, UnicodeDecodeError) as e:
        print_plain(f"--resume: {path}: cannot read: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None
    wanted = set(seeds)
    outside = sorted({r["seed"] for r in runs} - wanted)
    if outside:
        shown = ", ".join(map(str, outside[:5])) + (", ..." if len(outside) > 5 else "")
        print_plain(f"--resume: {path} has runs of seeds --seeds leaves out ({shown})", err)
        raise typer.Exit(EXIT_INVALID)
    return runs


def _resume_in(
    dirs: list[Path],
    before: list[list[dict[str, Any]]],
    seeds: list[int],
    keep_runs: bool,
    quiet: bool,
) -> None:
    """Ready each variant's directory to go on: its ``summaries.jsonl`` cut to the runs
    read (a line cut short by what stopped it goes), the directory of a run cut short
    (``--keep-runs``) moved aside as ``seed-N.cut``, not written over."""
    from missionkit.atomic import write_atomic
    from missionkit.sweep import run_dir

    for d, runs in zip(dirs, before, strict=True):
        write_atomic(d / "summaries.jsonl", "".join(json.dumps(r) + "\n" for r in runs))
        done = {r["seed"] for r in runs}
        for seed in seeds if keep_runs else ():
            cut = run_dir(d / "runs", seed)
            if seed in done or not os.path.lexists(cut):
                continue
            names = (f"{cut.name}.cut" + (f"-{k}" if k > 1 else "") for k in itertools.count(1))
            aside = next(p for name in names if not os.path.lexists(p := cut.with_name(name)))
            cut.rename(aside)
            if not quiet:
                print_plain(f"{cut}: a run cut short, kept as {aside.name}", err)
    if not quiet:
        n, total = sum(map(len, before)), len(seeds) * len(dirs)
        where = dirs[0].parent if len(dirs) > 1 else dirs[0]
        print_plain(f"going on with {where}: {n} of {total} runs done, {total - n} to run", err)


#: The most seeds one sweep takes (~4 days of URIS runs on two cores): a range past it is
#: a typo, not a sweep, and building its list would exhaust the memory first.
MAX_SEEDS = 1_000_000

#: What a report's ``stopped`` says of a sweep that ended before its last seed.
INTERRUPTED = "interrupted"
WORKER_DIED = "a worker process died"
WRITE_FAILED = "writing its files failed"


def parse_seeds(text: str) -> list[int]:
    """'0-15', '3,7,9', '0-9,100-109': the seeds a sweep runs (ValueError if malformed)."""
    seeds: dict[int, None] = {}  # in order, each once
    for part in text.split(","):
        lo, dash, hi = part.strip().partition("-")
        if not lo.isdigit() or (dash and not hi.isdigit()):
            raise ValueError(f"'{part.strip()}' is not a seed or a range of seeds like 0-15")
        first, last = int(lo), int(hi) if dash else int(lo)
        if last < first:
            raise ValueError(f"'{part.strip()}' is an empty range")
        if last - first + 1 <= MAX_SEEDS:  # checked before building it
            seeds.update(dict.fromkeys(range(first, last + 1)))
        if last - first + 1 > MAX_SEEDS or len(seeds) > MAX_SEEDS:
            raise ValueError(f"more than {MAX_SEEDS:,} seeds (up to '{part.strip()}')")
    return list(seeds)


@app.command()
def sweep(
    file: MissionFile,
    seeds_text: Annotated[
        str, typer.Option("--seeds", metavar="SEEDS", help="Seeds: 0-15, 3,7,9 or 0-9,100-109.")
    ] = "0-15",
    workers: Annotated[
        int | None,
        typer.Option("--workers", min=1, help="Processes (default: one per CPU)."),
    ] = None,
    focus: Annotated[
        str | None,
        typer.Option(
            "--focus",
            metavar="TASK",
            help="The task whose mean rewards, wall distance and time out of view the report "
            "shows (default: the last that declares `expect`, else the last).",
        ),
    ] = None,
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Where the summaries go (default `runs/<mission>-sweep-<time>`).",
        ),
    ] = None,
    overrides: SetOption = None,
    output_format: Annotated[
        Format, typer.Option("--format", help="text (a table) or json (the report's rows).")
    ] = Format.text,
    quiet: Annotated[
        bool, typer.Option("--quiet", help="No progress display, no warnings.")
    ] = False,
    strict: StrictOption = False,
    keep_runs: Annotated[
        bool,
        typer.Option(
            "--keep-runs",
            help="Keep each run's directory too, as `DIR/runs/seed-N` (for `show`, "
            "`plot`, `--weights`; slower, and ~1 MB a URIS run; on a Ray cluster, on the "
            "disk of the node that ran it).",
        ),
    ] = False,
    backend: Annotated[
        Backend,
        typer.Option(
            "--backend",
            help="Where the runs go: this machine's processes, or Ray (a local instance of "
            "--workers CPUs, or the cluster at --address; `pip install 'missionkit[ray]'`).",
        ),
    ] = Backend.process,
    address: Annotated[
        str | None,
        typer.Option(
            "--address",
            metavar="ADDR",
            help="With --backend ray: the cluster's address (auto: the one this machine is "
            "part of).",
        ),
    ] = None,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary",
            metavar="PATH=V1,V2",
            help="Also sweep these values of a field, each a variant run on the same seeds "
            "(repeatable: every combination), e.g. tasks.1.timeout=300,1200; the first "
            "values are the baseline the others are compared with. A field also given by "
            "--set takes the varied values. Each variant's sweep is DIR/variant-N.",
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume",
            help="Go on with the sweep in --out DIR (stopped by Ctrl-C, a worker that died, "
            "a machine lost): run only the seeds it has no summary of, keep the others, "
            "and report them all; the mission, --set and --vary must give the missions it "
            "ran, with the same missionkit; --seeds may add seeds.",
        ),
    ] = False,
) -> None:
    """Run a mission once per seed on a process pool (or Ray) and report across the seeds;
    with `--vary`, once per seed and variant, the variants side by side (exit 0 when every
    run succeeds, 1 when one did not, a worker died or, with `--strict`, a run missed a bar,
    2 invalid input, 130 interrupted)."""
    from missionkit.mission.loader import Override, override_path

    seeds, axes = _sweep_options(seeds_text, vary, address, backend)
    varied = {override_path(f"{p}=") for p in axes}
    base = [o for o in overrides or [] if override_path(o) not in varied]  # the varied win
    loaded = _load_or_exit(file, base)
    for d in () if quiet else loaded.warnings:  # it runs all the same
        print_plain(d.format(), err)
    # a run's warning names no seed, over the progress line: the report names the runs
    _library_warnings(quiet=True)
    variants = grid_variants(base, axes)  # no field varied: the one, as given
    each = [loaded] if not axes else []
    for v in variants if axes else ():  # each loaded now, so that a bad one exits 2 at once
        labelled = [Override(f"{p}={x}", "--vary", axes[p][x]) for p, x in v.values.items()]
        each.append(
            _load_or_exit(file, [*base, *labelled], context=f" (--vary {_label(v.values)})")
        )
    tasks = [t.name for t in loaded.mission.tasks]
    focus = loaded.mission.focus_task() if focus is None else focus
    if focus not in tasks:
        print_plain(
            f"--focus: the mission has no task '{focus}' (its tasks: {', '.join(tasks)})", err
        )
        raise typer.Exit(EXIT_INVALID)
    import os

    from missionkit.sweep import BackendUnavailable, iter_grid, unmet

    record = _sweep_record(loaded.mission.name, file, variants, each)
    if resume:
        target = top = _resumable(out_dir, record)
    else:
        target, top = _claim_out(out_dir, f"{loaded.mission.name}-sweep", "sweep")
    with _sweep_lock(target, resume):  # held to the end: one sweep at a time in it
        dirs = [target] if not axes else [target / f"variant-{i + 1}" for i in range(len(variants))]
        before = [_runs_before(d, seeds) for d in dirs] if resume else [[] for _ in dirs]
        interrupt = _Interrupt()
        with _on_signals(interrupt, last=True):
            if not resume:
                _write_record(target, record)
            for d in dirs:
                d.mkdir(exist_ok=True)
            if resume:
                try:
                    _resume_in(dirs, before, seeds, keep_runs, quiet)
                except OSError as e:
                    print_plain(f"--resume: cannot go on in {target}: {_why(e)}", err)
                    raise typer.Exit(EXIT_INVALID) from None
            pool = workers or os.cpu_count() or 1
            results = iter_grid(
                file,
                seeds,
                [v.overrides for v in variants],
                pool,
                [d / "runs" if keep_runs else None for d in dirs],
                backend.value,
                address,
                [[r["seed"] for r in runs] for runs in before],
            )
            try:
                runs, stopped = _sweep_into(dirs, results, len(seeds), quiet, interrupt, before)
            except BackendUnavailable as e:  # before any run (Ray missing, no cluster): none kept
                if not resume:  # else the files hold the runs before
                    for d in dirs:
                        (d / "summaries.jsonl").unlink(missing_ok=True)
                    (target / SWEEP_RECORD).unlink(missing_ok=True)
                    for d in dirs:
                        _unclaim(d, top)
                print_plain(f"--backend {backend.value}: {e}", err)
                raise typer.Exit(EXIT_INVALID) from None
            position = {s: i for i, s in enumerate(seeds)}
            for variant_runs in runs:  # the runs before, then the new ones: in seed order
                variant_runs.sort(key=lambda r: position[r["seed"]])
            interrupt.disarm()  # the runs are over: another signal does not cut their report short
            what = {
                "mission": loaded.mission.name,
                "file": file,
                "overrides": base,
                "vary": {p: list(vs) for p, vs in axes.items()},
            }
            what |= {
                "backend": backend.value,
                "focus": focus,
                "interrupted": stopped == INTERRUPTED,
            }
            what["stopped"] = stopped
            doc, written = _write_reports(what, variants, dirs, runs)
            if output_format is Format.json:
                print_plain(json.dumps(doc, indent=1))
            else:
                (_print_grid if axes else _print_sweep)(doc, target)
        if stopped == INTERRUPTED:
            raise typer.Exit(130)
        every = [r for variant in runs for r in variant]
        ok = stopped is None and written and all(r["outcome"] == "success" for r in every)
        raise typer.Exit(0 if ok and not (strict and any(map(unmet, every))) else 1)


def _sweep_options(
    seeds_text: str, vary: list[str] | None, address: str | None, backend: Backend
) -> tuple[list[int], dict[str, dict[str, int]]]:
    """The seeds and the fields varied (path -> each value and its column in the option) a
    sweep's options give, or exit 2 saying which option is wrong."""
    try:
        seeds = parse_seeds(seeds_text)
    except ValueError as e:
        print_plain(f"--seeds: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None
    try:
        axes = dict(parse_vary(text) for text in vary or ())
        if len(axes) < len(vary or ()):
            raise ValueError("a field varied twice: give its values in one --vary")
        if "seed" in axes:
            raise ValueError("seed: each run's seed is one of --seeds, which varies it")
    except ValueError as e:
        print_plain(f"--vary: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None
    if address is not None and backend is not Backend.ray:
        print_plain("--address: a Ray cluster's address, for --backend ray", err)
        raise typer.Exit(EXIT_INVALID)
    return seeds, axes


class Variant(NamedTuple):
    """One variant of a sweep (``--vary``): its overrides, the ``--set`` ones then one per
    field varied, and the values it gives those fields (none: the mission as it is)."""

    overrides: list[str]
    values: dict[str, str]


def grid_variants(base: list[str], axes: Mapping[str, Iterable[str]]) -> list[Variant]:
    """Every combination of the values of each field varied (``axes``), the first values
    first (the baseline), the last field's changing fastest; with none varied, the one
    variant of the mission as ``base`` gives it."""
    import itertools

    paths = list(axes)
    combos = itertools.product(*axes.values())
    chosen = [dict(zip(paths, c, strict=True)) for c in combos]
    return [Variant([*base, *(f"{p}={v}" for p, v in c.items())], c) for c in chosen]


def parse_vary(text: str) -> tuple[str, dict[str, int]]:
    """'PATH=V1,V2' as (PATH, {V1: its column, V2: ...}) (ValueError if malformed); commas
    inside brackets, braces or quotes belong to their value, as in a YAML flow value:
    ``a=[1, 2],[3, 4]``. A value's 1-based column in ``text`` places its diagnostics."""
    path, eq, rest = text.partition("=")
    if not eq or not path.strip():
        raise ValueError(f"'{text}' is not PATH=V1,V2 (a field's path, its values)")
    pieces, depth, quote, start = [], 0, "", 0
    for i, c in enumerate(rest):
        if quote:
            quote = "" if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            pieces.append((start, rest[start:i]))
            start = i + 1
    pieces.append((start, rest[start:]))
    first = len(path) + 2  # the column of rest's first character
    values = {p.strip(): first + at + len(p) - len(p.lstrip()) for at, p in pieces}
    if any(not v for v in values):
        raise ValueError(f"'{text}': an empty value (values are separated by commas)")
    if len(values) < len(pieces):
        raise ValueError(f"'{text}': a value given twice")
    return path.strip(), values


def _sweep_doc(what: dict[str, Any], runs: list[dict[str, Any]], focus: str) -> dict[str, Any]:
    """A sweep's report.json: ``what`` was swept and how it ended, then the report of its
    runs: the counts, the runs that did not succeed, the bars missed."""
    from missionkit.sweep import counts, failed, poor, report

    doc = {k: what[k] for k in ("mission", "file", "overrides", "backend")}
    doc["seeds"] = [r["seed"] for r in runs]
    doc |= {k: what[k] for k in ("focus", "interrupted", "stopped")}
    doc |= {"report": dict(report(runs, focus)), "failed": failed(runs)}
    # the report's counts as numbers, for scripts (its cells are text to read)
    doc["counts"] = {m: {"passed": k, "runs": n} for m, (k, n) in counts(runs, focus).items()}
    doc["poor"] = poor(runs, focus)
    return doc


def _grid_doc(
    what: dict[str, Any],
    variants: list[Variant],
    dirs: list[Path],
    docs: list[dict[str, Any]],
    runs: list[list[dict[str, Any]]],
) -> dict[str, Any]:
    """A ``--vary`` sweep's own report.json: ``what`` was swept; each variant's values, its
    report in brief and its runs to look at (its sweep directory has the whole report); and
    each variant against the first, seed for seed (:func:`~missionkit.sweep.compare`; no
    rows where either has no run yet)."""
    from missionkit.sweep import brief, compare

    focus = what["focus"]
    doc = {k: what[k] for k in ("mission", "file", "overrides", "vary", "backend")}
    doc |= {k: what[k] for k in ("focus", "interrupted", "stopped")}
    doc["variants"] = [
        {"dir": d.name, "values": v.values, "overrides": v.overrides, "seeds": len(r)}
        | {"brief": brief(r, focus), "failed": vdoc["failed"], "poor": vdoc["poor"]}
        for v, d, vdoc, r in zip(variants, dirs, docs, runs, strict=True)
    ]
    doc["against_first"] = {  # what differs; None where a side has no run yet
        d.name: [list(row) for row in compare(runs[0], r, focus, changed_only=True)]
        if runs[0] and r
        else None
        for d, r in zip(dirs[1:], runs[1:], strict=True)
    }
    return doc


def _write_reports(
    what: dict[str, Any], variants: list[Variant], dirs: list[Path], runs: list[list[Any]]
) -> tuple[dict[str, Any], bool]:
    """Each variant's report.json in its sweep directory and, for a ``--vary`` sweep, the
    grid's own in the directory above; the report the sweep shows (the grid's, or the one
    sweep's), and whether every file was written (one that was not is said, and the
    report is shown all the same)."""
    docs = [
        _sweep_doc(what | {"overrides": v.overrides}, r, what["focus"])
        for v, r in zip(variants, runs, strict=True)
    ]
    shown = docs[0]
    written = [_write_report(d, doc) for d, doc in zip(dirs, docs, strict=True)]
    if what["vary"]:
        shown = _grid_doc(what, variants, dirs, docs, runs)
        written.append(_write_report(dirs[0].parent, shown))
    return shown, all(written)


def _write_report(directory: Path, doc: dict[str, Any]) -> bool:
    """``doc`` as ``directory/report.json``, whole or not at all; False (said) if it failed."""
    from missionkit.atomic import write_atomic

    path = directory / "report.json"
    try:
        write_atomic(path, json.dumps(doc, indent=1) + "\n")
    except OSError as e:
        print_plain(f"{path}: cannot write: {_why(e)}", err)
        return False
    return True


def _sweep_into(
    dirs: list[Path],
    results: Generator[tuple[int, dict[str, Any]], None, None],
    n_seeds: int,
    quiet: bool,
    interrupt: _Interrupt,
    before: list[list[dict[str, Any]]],
) -> tuple[list[list[dict[str, Any]]], str | None]:
    """Each variant's summaries, ``before``'s (a sweep resumed) then ``iter_grid``'s
    (started by the first), each appended to the ``summaries.jsonl`` of the variant's
    directory in ``dirs`` as it comes, and what stopped the sweep before its last run:
    None, :data:`INTERRUPTED` (a signal, taken by ``interrupt``, the handler of SIGINT and
    SIGTERM) or a worker process that died."""
    from missionkit.sweep import WorkerDied, after_interrupt

    total = n_seeds * len(dirs)
    progress = contextlib.nullcontext() if quiet else out.status("")
    with contextlib.ExitStack() as stack:
        # unbuffered: a write that fails (a full disk) leaves nothing for close() to retry
        files = [stack.enter_context((d / "summaries.jsonl").open("ab", buffering=0)) for d in dirs]
        kept = _Kept(dirs, files, interrupt, before)
        stack.callback(kept.say_cut)
        status = stack.enter_context(progress)
        # closed on the way out, whatever ends it: the runs not started are cancelled at once
        stack.enter_context(contextlib.closing(results))
        try:
            for variant, summary in results:
                kept.record(variant, summary)
                if status is not None:
                    status.update(f"{kept.done}/{total} runs done, {kept.bad} did not succeed")
        except KeyboardInterrupt:  # the runs started end, and are kept: none starts
            if status is not None:
                status.update(
                    f"{kept.done}/{total} runs done; stopping: the runs started end first"
                )
            try:
                for variant, summary in after_interrupt(results):
                    kept.record(variant, summary)
            except OSError as e:  # as below: said, and the runs so far reported
                print_plain(f"the sweep stopped after {kept.done} of {total} runs: {_why(e)}", err)
            except WorkerDied:  # killed meanwhile (SIGKILL after the SIGTERM): what came, kept
                pass
            return kept.runs, INTERRUPTED
        except WorkerDied as e:  # a worker killed (out of memory, kill -9, its SIGTERM)
            said = f"{WORKER_DIED} ({e})"
            print_plain(f"the sweep stopped after {kept.done} of {total} runs: {said}", err)
            return kept.runs, WORKER_DIED
        except OSError as e:  # summaries.jsonl (a full disk): the runs so far are reported
            print_plain(f"the sweep stopped after {kept.done} of {total} runs: {_why(e)}", err)
            return kept.runs, WRITE_FAILED
    return kept.runs, None


class _Kept:
    """A sweep's runs as they come: each variant's summaries, in the report and its
    ``summaries.jsonl`` alike, but those a SIGTERM in their worker cut short, which no
    report counts (not the mission's outcome: said, by seed; with ``--keep-runs`` each
    directory is whole, its summary ``interrupted``)."""

    def __init__(
        self,
        dirs: list[Path],
        files: list[Any],
        interrupt: _Interrupt,
        before: list[list[dict[str, Any]]],
    ) -> None:
        self.dirs, self.files, self.interrupt = dirs, files, interrupt
        self.runs: list[list[dict[str, Any]]] = [list(runs) for runs in before]
        self.cut: list[str] = []  # "seed N", or "variant-V seed N" when there are variants
        self.done = sum(map(len, before))
        self.bad = sum(r["outcome"] != "success" for runs in before for r in runs)

    def record(self, variant: int, summary: dict[str, Any]) -> None:
        if summary["outcome"] == "interrupted":
            named = f"{self.dirs[variant].name} " * (len(self.dirs) > 1)
            self.cut.append(f"{named}seed {summary['seed']}")
            return
        # the report and the file count the same runs: a signal waits till both have it
        with self.interrupt.held():
            self.runs[variant].append(summary)
            # a run done is a run kept, whatever comes next
            self.files[variant].write((json.dumps(summary) + "\n").encode("utf-8"))
        self.done += 1
        self.bad += summary["outcome"] != "success"

    def say_cut(self) -> None:
        if self.cut:
            runs = ", ".join(self.cut)
            print_plain(f"not counted, cut short by SIGTERM in their worker: {runs}", err)


@contextlib.contextmanager
def _on_signals(handler: Callable[[int, object], None], *, last: bool = False) -> Iterator[None]:
    """SIGINT and SIGTERM go to ``handler`` inside the block (the previous handlers after),
    also in a process started with SIGINT ignored (a background job of a shell). ``last``:
    the command's work ends with the block, and in the missionkit program (:func:`main`)
    they are ignored after it: restored, Python's handler would raise a KeyboardInterrupt
    anywhere on the way out (a Ctrl-C pressed again as a sweep reported was a traceback)."""
    import signal

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, restore in previous.items():
            signal.signal(s, signal.SIG_IGN if last and _program.running else restore)


class _Interrupt:
    """A signal handler that stops a sweep between runs (those done are kept and reported)
    by raising KeyboardInterrupt, held back while :meth:`held` keeps a run's record whole
    (a signal reaches Python in the main thread whichever thread the OS gives it to, so
    masking it there would not hold it). It raises once: a second Ctrl-C would cut short
    the pool's shutdown, leaving its workers running."""

    def __init__(self) -> None:
        self._holding = False
        self._pending = False
        self._raised = False

    def __call__(self, signum: int, frame: object) -> None:
        if self._holding:
            self._pending = True
        elif not self._raised:
            self._raise()

    def _raise(self) -> None:
        self.disarm()
        raise KeyboardInterrupt

    def disarm(self) -> None:
        """Raise no more: signals from now on are taken and dropped."""
        self._raised = True

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        self._holding = True
        try:
            yield
        finally:
            self._holding = False
        if self._pending and not self._raised:
            self._pending = False
            self._raise()


def _print_sweep(doc: dict[str, Any], target: Path) -> None:
    """A sweep's report table, the runs to look at (with the command that replays each) and
    where its summaries are."""
    seeds = doc["seeds"]
    stopped = doc.get("stopped", INTERRUPTED if doc["interrupted"] else None)  # older reports
    span = plural(len(seeds), "seed") + (f" ({stopped})" if stopped else "")
    table = _report_table(f"{doc['mission']}: {span}", ["value"])
    for measure, value in doc["report"].items():
        table.add_row(escape(measure), escape(value))
    out.print(table)
    _print_to_look_at(doc, doc["file"], doc["focus"])
    out.print(f"summaries: {escape(str(target / 'summaries.jsonl'))}")


def _print_grid(doc: dict[str, Any], target: Path) -> None:
    """A ``--vary`` sweep's report: the variants' counts side by side, what differs from
    the first (each difference with its 95% interval, the seeds that fail on one side
    only), the runs to look at, and where each variant's whole sweep is."""
    variants = doc["variants"]
    stopped = f" ({doc['stopped']})" if doc["stopped"] else ""
    seeds = max(v["seeds"] for v in variants)
    title = (
        f"{doc['mission']}: {plural(len(variants), 'variant')}, {plural(seeds, 'seed')}{stopped}"
    )
    table = _report_table(title, [str(i + 1) for i in range(len(variants))])
    for m in dict.fromkeys(m for v in variants for m in v["brief"]):
        table.add_row(escape(m), *(escape(v["brief"].get(m, "-")) for v in variants))
    out.print(table)
    for i, v in enumerate(variants):
        out.print(f"{i + 1}: {escape(v['dir'])}, {escape(_label(v['values']))}")
    first = variants[0]["dir"]
    for name, rows in doc["against_first"].items():
        same = (
            " no runs to compare" if rows is None else " the same counts, failing on the same seeds"
        )
        out.print(f"[bold]{escape(name)} (B) against {escape(first)} (A)[/bold]:", end="")
        out.print("" if rows else same)
        for measure, a, b, change, moved in rows or ():
            out.print(f"  {escape(measure)}: {escape(b)} against {escape(a)}, {escape(change)}")
            out.print(f"    {escape(moved)}")
    for v in variants:
        if v["failed"] or v["poor"]:
            out.print(f"[bold]{escape(v['dir'])}[/bold] ({escape(_label(v['values']))}):")
            _print_to_look_at(v, doc["file"], doc["focus"])
    dirs = ",".join(v["dir"] for v in variants)
    out.print(f"each variant's sweep (show, compare, plot): {escape(str(target))}/{{{dirs}}}")


def _label(values: dict[str, str]) -> str:
    return " ".join(f"{path}={value}" for path, value in values.items())


def _report_table(title: str, columns: list[str]) -> Any:
    from rich import box
    from rich.table import Table

    table = Table(title=escape(title), title_justify="left", box=box.SIMPLE_HEAD)
    table.add_column("measure", no_wrap=len(columns) == 1, overflow="fold")
    for c in columns:  # a sweep's long values fold; the variants' short cells do not
        table.add_column(escape(c), overflow="fold", no_wrap=len(columns) > 1)
    return table


def _print_to_look_at(doc: dict[str, Any], file: str, focus: str) -> None:
    """The runs of a sweep's report (``doc``) that failed or missed a bar, each with the
    command that replays it (``doc``'s overrides on it)."""
    from missionkit.display import number
    from missionkit.mission.models import mean_reward_measure, task_measure
    from missionkit.sweep import GOOD_MEAN_REWARD

    head = f"missionkit run {shlex.quote(file)} --seed "
    sets = "".join(f" --set {shlex.quote(o)}" for o in doc["overrides"])

    def replay(seed: object) -> str:
        return f"[dim]{escape(f'{head}{seed}{sets}')}[/dim]"

    for line in doc["failed"][:20]:
        out.print(f"{escape(line)}   {replay(line.split(':', 1)[0].removeprefix('seed '))}")
    if len(doc["failed"]) > 20:
        out.print(f"... and {len(doc['failed']) - 20} more (report.json)")
    for measure, low in doc["poor"].items():
        worst = ", ".join(f"{seed} ({number(v, '.3f')})" for seed, v in low[:8])
        more = ", ..." if len(low) > 8 else ""
        if " " not in measure:  # a report from before `expect`: keyed by the DOF (b.dof)
            measure = task_measure(mean_reward_measure(measure, GOOD_MEAN_REWARD), focus)
        out.print(f"not met: {escape(measure)}, in {plural(len(low), 'run')}: seeds {worst}{more}")
        out.print(f"  the worst: {replay(low[0][0])}")


@app.command()
def show(
    run_dir: Annotated[
        Path,
        typer.Argument(
            metavar="DIR", help="A run or sweep directory (or its summary.json, report.json)."
        ),
    ],
    with_events: Annotated[
        bool, typer.Option("--events", help="Also the run's events, as a timeline.")
    ] = False,
    with_policy: Annotated[
        bool,
        typer.Option(
            "--policy",
            help="Also what each learned DOF does at the end: its greedy action over its "
            "state, and where its samples are.",
        ),
    ] = False,
) -> None:
    """Show an earlier run's summary or sweep's report, as `run` and `sweep` do at their end
    (exit 2 if there is none)."""
    from missionkit.telemetry import read_text

    path = run_dir
    if run_dir.is_dir():
        sweep_report = run_dir / "report.json"
        path = sweep_report if sweep_report.exists() else run_dir / "summary.json"
    elif run_dir.exists() and run_dir.suffix != ".json":
        print_plain(f"{run_dir}: not a run or sweep directory, nor a summary or report", err)
        raise typer.Exit(EXIT_INVALID)
    try:
        summary = json.loads(read_text(path))
    except FileNotFoundError:
        print_plain(_not_found(run_dir, "summary.json", "run"), err)
        raise typer.Exit(EXIT_INVALID) from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        print_plain(f"{path}: cannot read: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None
    try:
        if isinstance(summary, dict) and ("report" in summary or "variants" in summary):
            if with_events or with_policy:
                option = "--events" if with_events else "--policy"
                kept = path.parent / "runs"
                where = (
                    f"the runs it kept are {kept}/seed-N"
                    if kept.is_dir()
                    else "the command its report gives replays a run, with its files"
                )
                print_plain(f"{option}: {path.parent} is a sweep, not a run ({where})", err)
                raise typer.Exit(EXIT_INVALID)
            (_print_grid if "variants" in summary else _print_sweep)(summary, path.parent)
        else:
            if with_events:
                _print_events(path.parent / "events.jsonl")
            if with_policy:
                _print_policies(path.parent)
            _print_summary(summary, path.parent)
    except (AttributeError, KeyError, TypeError, ValueError):
        print_plain(f"{path}: not a summary written by missionkit run", err)
        raise typer.Exit(EXIT_INVALID) from None


@app.command()
def compare(
    first: Annotated[
        Path,
        typer.Argument(metavar="A", help="A sweep directory, or its report.json (the baseline)."),
    ],
    second: Annotated[
        Path, typer.Argument(metavar="B", help="Another sweep directory, or its report.json.")
    ],
    focus: Annotated[
        str | None,
        typer.Option(
            "--focus",
            metavar="TASK",
            help="The task whose mean rewards count when the runs record no `expect` "
            "(default: the sweep's own).",
        ),
    ] = None,
) -> None:
    """Compare two sweeps' counts, each difference with its 95% interval, and the seeds
    that fail in one only (exit 2 if a directory is not a sweep's)."""
    from rich import box
    from rich.table import Table

    from missionkit.sweep import compare as compare_runs

    sweeps = [_read_sweep(d) for d in (first, second)]
    tasks = {t["name"] for _, runs in sweeps for r in runs for t in r["tasks"]}
    if focus is not None and focus not in tasks:
        shown = ", ".join(sorted(tasks))
        print_plain(f"--focus: neither sweep's runs have a task '{focus}' (theirs: {shown})", err)
        raise typer.Exit(EXIT_INVALID)
    focus = focus or sweeps[0][0].get("focus")  # the sweep's own, reached by its runs or not
    table = Table(box=box.SIMPLE_HEAD, title_justify="left")
    table.title = f"A {first} ({len(sweeps[0][1])} runs)  B {second} ({len(sweeps[1][1])} runs)"
    for name in ("measure", "A", "B", "B - A (95% interval)", "the seeds both ran"):
        table.add_column(name, overflow="fold")
    try:
        rows = compare_runs(sweeps[0][1], sweeps[1][1], focus)
    except (AttributeError, KeyError, TypeError, ValueError):  # summaries edited by hand
        print_plain(f"{first} or {second}: runs that missionkit sweep did not write", err)
        raise typer.Exit(EXIT_INVALID) from None
    for row in rows:
        table.add_row(*(escape(cell) for cell in row))
    out.print(table)
    missions = [str(report.get("mission")) for report, _ in sweeps]
    if missions[0] != missions[1]:  # allowed (a variant renamed), but most likely a slip
        print_plain(f"note: A is a sweep of '{missions[0]}', B of '{missions[1]}'", err)
    codes = [{json.dumps(r.get("code"), sort_keys=True) for r in runs} for _, runs in sweeps]
    if codes[0] != codes[1] and "null" not in codes[0] | codes[1]:  # (older runs: unknown)
        print_plain(
            "note: A and B ran different code (missionkit's or a plug-in's, the summaries' "
            "`code`): a difference may be the code's as well as the missions'",
            err,
        )


class FigureFormat(StrEnum):
    png = "png"
    svg = "svg"
    pdf = "pdf"


@app.command()
def plot(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(
            metavar="RUN",
            help="Run directories (of `missionkit run`), or a sweep that kept its runs.",
        ),
    ],
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="DIR",
            help="Where the figures go (default: the run's `figures/`; with several runs, "
            "`figures/` here).",
        ),
    ] = None,
    task: Annotated[
        str | None,
        typer.Option("--task", metavar="TASK", help="Only this task's part of the run."),
    ] = None,
    fmt: Annotated[FigureFormat, typer.Option("--format", help="File format.")] = FigureFormat.png,
) -> None:
    """Draw a run's figures as the papers draw theirs: the trajectory in the tank, and per
    learned DOF its states, actions and rewards, its policy and its convergence; with
    several runs (or a sweep's), their convergence side by side (exit 2 if a directory is
    not a run's)."""
    from missionkit.figures import NotARun, RunData, UnknownTask, draw_convergence, draw_run

    _not_a_grid(run_dirs, "plot one of them")
    dirs = _runs_to_plot(run_dirs)
    one_sweep = len(run_dirs) == 1 and dirs != run_dirs
    if one_sweep:  # its figures beside its report
        out_dir = out_dir or run_dirs[0] / "figures"
    try:
        runs = [RunData.read(d) for d in dirs]
    except NotARun as e:
        print_plain(str(e), err)
        raise typer.Exit(EXIT_INVALID) from None
    if task is not None and (len(runs) > 1 or one_sweep):
        print_plain("--task: draws one run's part; several runs draw their convergence", err)
        raise typer.Exit(EXIT_INVALID)
    missions = dict.fromkeys(str(r.mission.get("name")) for r in runs)
    if len(missions) > 1:  # allowed (a variant renamed), but most likely a slip, as in compare
        print_plain(f"note: the runs are of {len(missions)} missions: {', '.join(missions)}", err)
    try:
        if len(runs) == 1 and not one_sweep:
            # one task's figures apart from the whole run's, which have the same names
            default = runs[0].path / "figures" / (task or "")
            written = draw_run(runs[0], out_dir or default, fmt.value, task)
        else:
            written = draw_convergence(runs, out_dir or Path("figures"), fmt.value)
    except OSError as e:  # where the figures go
        print_plain(f"{e.filename or out_dir or 'figures'}: cannot write: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None
    except UnknownTask as e:  # said as tree says a mission's: the place, the option, what
        print_plain(f"{run_dirs[0]}: --task: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None
    except ValueError as e:  # a run's file holds what no run of missionkit writes
        print_plain(f"{run_dirs[0] if len(runs) == 1 else 'the runs'}: cannot draw: {e}", err)
        raise typer.Exit(EXIT_INVALID) from None
    for path in written:
        out.print(escape(str(path)), highlight=False)


def _runs_to_plot(given: list[Path]) -> list[Path]:
    """The run directories ``plot`` was given, a sweep standing for the runs it kept (exit
    2 for one that kept none yet)."""
    from missionkit.figures import sweep_runs

    dirs: list[Path] = []
    for path in given:
        kept = sweep_runs(path)
        if kept == []:
            print_plain(f"{path}: the sweep kept no run yet", err)
            raise typer.Exit(EXIT_INVALID)
        dirs += [path] if kept is None else kept
    return dirs


def _read_sweep(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A sweep directory's (or its ``report.json``'s) report and its runs' summaries, or
    exit 2 saying why not."""
    from missionkit.telemetry import read_json_lines, read_text

    directory = path.parent if path.name == "report.json" and path.is_file() else path
    _not_a_grid([directory], "compare two of them, or read its report with `missionkit show`")
    if directory.exists() and not directory.is_dir():
        print_plain(f"{path}: not a sweep directory, nor its report.json", err)
        raise typer.Exit(EXIT_INVALID)
    try:
        report = json.loads(read_text(directory / "report.json"))
        runs = read_json_lines(directory / "summaries.jsonl")
    except FileNotFoundError as e:
        print_plain(_not_found(directory, Path(str(e.filename)).name, "sweep"), err)
        raise typer.Exit(EXIT_INVALID) from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        print_plain(f"{directory}: cannot read the sweep: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None
    if (
        not isinstance(report, dict)
        or not isinstance(report.get("focus"), str | None)
        or not all(map(_is_summary, runs))
    ):
        print_plain(f"{directory}: not a sweep written by missionkit sweep", err)
        raise typer.Exit(EXIT_INVALID)
    if not runs:
        print_plain(
            f"{directory}: the sweep stopped before its first run ended: none to compare", err
        )
        raise typer.Exit(EXIT_INVALID)
    return report, runs


def _not_a_grid(directories: list[Path], instead: str) -> None:
    """Exit 2 if one of ``directories`` is a ``--vary`` sweep's, whose runs are in its
    variants' sweep directories, saying which they are and what to do ``instead``."""
    from missionkit.telemetry import read_text

    for directory in directories:
        try:
            doc = json.loads(read_text(directory / "report.json"))
            names = [v["dir"] for v in doc["variants"]]
        except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError):
            continue
        where = ", ".join(str(directory / n) for n in names)
        print_plain(
            f"{directory}: a sweep of {plural(len(names), 'variant')}, each a sweep ({where}): "
            f"{instead}",
            err,
        )
        raise typer.Exit(EXIT_INVALID)


def _not_found(directory: Path, name: str, kind: str) -> str:
    """Why ``directory`` has no ``name``, for a command that wants a ``kind`` directory."""
    if not directory.exists():
        return f"{directory}: does not exist"
    if (directory / "summaries.jsonl").exists() and not (directory / "report.json").exists():
        top = next((d for d in (directory, directory.parent) if (d / SWEEP_RECORD).is_file()), None)
        again = f"; `sweep FILE --out {top} --resume`, with its options, goes on with it"
        return (
            f"{directory}: a sweep with no report.json yet (running, or stopped before "
            f"writing it): its runs so far are in summaries.jsonl{again if top else ''}"
        )
    if (directory / "telemetry.csv").exists() and not (directory / "summary.json").exists():
        return (
            f"{directory}: a run with no summary.json yet (running, or killed before writing "
            "it): what it did so far is in telemetry.csv and events.jsonl"
        )
    return f"{directory}: no {name}: not a {kind} directory"


def _is_summary(run: Any) -> bool:
    """Whether ``run`` has the parts of a run's summary that a sweep's report reads."""
    keys = ("seed", "outcome", "tasks", "learning", "safety")
    return (
        isinstance(run, dict)
        and all(k in run for k in keys)
        and isinstance(run["tasks"], list)
        and all(isinstance(t, dict) and "name" in t for t in run["tasks"])
    )


def _print_events(path: Path) -> None:
    """The run's events as a timeline (a line cut by a crash ends it)."""
    from missionkit.display import events_timeline
    from missionkit.telemetry import read_json_lines

    try:
        events = read_json_lines(path)
    except FileNotFoundError:
        print_plain(f"{path}: no events: not a run directory", err)
        raise typer.Exit(EXIT_INVALID) from None
    except (OSError, ValueError) as e:  # unreadable, or not UTF-8
        print_plain(f"{path}: cannot read: {_why(e)}", err)
        raise typer.Exit(EXIT_INVALID) from None
    try:
        timeline = events_timeline(events)
    except (AttributeError, KeyError, TypeError, ValueError):
        print_plain(f"{path}: not the events of a run of missionkit", err)
        raise typer.Exit(EXIT_INVALID) from None
    out.print(timeline)


def _print_policies(run_dir: Path) -> None:
    """Each checkpoint of the run's ``weights/``, as :func:`~missionkit.display.policy_table`
    shows it, its state named from the run's ``mission.yaml``."""
    from missionkit.display import policy_table
    from missionkit.learning.sonql import SONQL
    from missionkit.telemetry import read_mission_data, state_names

    mission = read_mission_data(run_dir / "mission.yaml")
    files = sorted((run_dir / "weights").glob("*.pt"))
    if not files:  # a note: the summary still follows
        print_plain(f"{run_dir / 'weights'}: no checkpoints: the run learned nothing", err)
    for f in files:
        try:
            learner = SONQL.load(f)
        except ValueError as e:
            print_plain(str(e), err)
            raise typer.Exit(EXIT_INVALID) from None
        names = state_names(mission, f.stem, learner.settings.state_dim)
        out.print(policy_table(f.stem, learner, names))


def _why(e: Exception) -> str:
    """Why a file could not be read or written, in a few words: the system's reason, not
    Python's "[Errno 2] ..." nor a decoder's byte offsets."""
    if isinstance(e, OSError):
        return e.strerror or str(e)
    if isinstance(e, UnicodeDecodeError):
        return "not UTF-8 text"
    return "not JSON" if isinstance(e, ValueError) else str(e)


def _print_summary(summary: dict[str, Any], run_dir: Path) -> None:
    """A run's summary table and where its files are (the table is built before printing)."""
    from missionkit.display import summary_table

    table = summary_table(summary)
    out.print(table)
    out.print(f"run directory: {escape(str(run_dir))}")
    out.print(f"its figures: missionkit plot {escape(shlex.quote(str(run_dir)))}", highlight=False)


def _run_viewed(mission_run: Any, quiet: bool) -> Any:
    """The run, with the live view on a terminal and the task log on a pipe (unless quiet)."""
    if quiet:
        return mission_run.run()
    from missionkit.display import LiveView, TaskLog

    view = LiveView(out, mission_run) if out.is_terminal else TaskLog(out)
    with view:
        return mission_run.run(on_step=view)


def _ignore_signals() -> None:
    """Ignore SIGINT and SIGTERM from here on. A press that reaches Python's handler while
    this runs (before the C handler is swapped) raises a KeyboardInterrupt here: taken for
    what it is, one more press to ignore."""
    import signal

    while True:
        try:
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, signal.SIG_IGN)
            return
        except KeyboardInterrupt:
            continue


class _Program:
    """Whether this process is the missionkit program (:func:`main`), whose signals are its
    own to its end, rather than a caller of the CLI's functions (a test's CliRunner)."""

    running = False


_program = _Program()


def main() -> None:
    """Console-script entry point."""
    _program.running = True
    for name in ("stdout", "stderr"):  # closed (`>&-`): Python has no stream, we write nowhere
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115
    for stream in (sys.stdout, sys.stderr):
        # A file name or a message the terminal cannot encode must not become a traceback.
        if isinstance(stream, io.TextIOWrapper):
            stream.reconfigure(errors="replace")
    code: int | str | None = 0
    try:
        app(prog_name="missionkit")
    except SystemExit as e:
        code = e.code
    except OSError as e:  # what the commands do not take: their output (stdout on a full disk)
        out.on_write_error(e)  # what is left in its buffer goes nowhere
        code = 1
    finally:
        # The command is over, its files written: a Ctrl-C pressed again as it exits must
        # not end it in a traceback (the run and sweep commands take them until here).
        _ignore_signals()
    if out.lost is not None:  # said once, at the end: the command itself ran to its end
        with contextlib.suppress(OSError):
            print(f"missionkit: cannot write its output: {_why(out.lost)}", file=sys.stderr)
        code = code or 1
    raise SystemExit(code)
