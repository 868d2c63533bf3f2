"""``missionkit validate`` and ``missionkit schema``: output, exit codes, the schema file."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from typer.testing import CliRunner

from missionkit.cli import app, schema_text

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "missions").glob("*.yaml"))
MALFORMED = sorted((ROOT / "tests" / "malformed").glob("*.yaml"))
SCHEMA_FILE = ROOT / "schemas" / "mission.schema.json"
PROFILE_SCHEMA_FILE = ROOT / "schemas" / "profile.schema.json"
PROFILES = sorted((ROOT / "missionkit" / "profiles").glob("*.yaml"))

runner = CliRunner()


def run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    # A traceback would be an exception other than the SystemExit of typer.Exit.
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result.exit_code, result.stdout, result.stderr


def test_shipped_missions_are_valid() -> None:
    code, out, _ = run("validate", *map(str, SHIPPED))
    assert code == 0, out
    lines = out.splitlines()
    assert len(lines) == len(SHIPPED)
    assert f"✓ {ROOT / 'missions' / 'uris_follow.yaml'}: valid (4 behaviors, 5 tasks)" in lines


def test_invalid_file_prints_one_plain_line_per_problem() -> None:
    path = ROOT / "tests" / "malformed" / "multiple_errors.yaml"
    code, out, err = run("validate", str(path))
    assert code == 2
    lines = out.splitlines()
    assert len(lines) == 5
    assert lines[1] == (
        f"{path}:25:18: behaviors.target_following.dofs.yaw.sonql.alpha: must be > 0 (got -0.1)"
    )
    assert "5 problems" in err


def test_every_malformed_file_exits_2_without_a_traceback() -> None:
    code, out, _ = run("validate", *map(str, MALFORMED))
    assert code == 2
    assert "Traceback" not in out
    assert not [line for line in out.splitlines() if line.startswith("✓")]


@pytest.mark.parametrize("path", MALFORMED, ids=lambda p: p.stem)
def test_each_malformed_file_alone_exits_2_with_located_problems(path: Path) -> None:
    code, out, _ = run("validate", str(path))
    assert code == 2 and "Traceback" not in out
    lines = out.splitlines()
    assert lines and all(line.startswith(f"{path}:") for line in lines), out


def test_one_invalid_file_among_valid_ones_exits_2() -> None:
    code, out, _ = run(
        "validate", str(SHIPPED[0]), str(ROOT / "tests" / "malformed" / "k_zero.yaml")
    )
    assert code == 2
    assert out.splitlines()[0].startswith("✓")


def test_json_format() -> None:
    bad = ROOT / "tests" / "malformed" / "k_zero.yaml"
    code, out, _ = run("validate", "--format", "json", str(SHIPPED[0]), str(bad), "nope.yaml")
    assert code == 2
    results = json.loads(out)
    assert [(r["file"], r["valid"]) for r in results] == [
        (str(SHIPPED[0]), True),
        (str(bad), False),
        ("nope.yaml", False),
    ]
    assert results[0]["diagnostics"] == []
    assert results[1]["diagnostics"] == [
        {
            "file": str(bad),
            "line": 26,
            "col": 32,
            "path": "coordinator.k",
            "message": "must be >= 1 (got 0)",
            "severity": "error",
        }
    ]
    assert results[0]["warnings"] == results[1]["warnings"] == []
    assert results[2]["diagnostics"][0]["message"] == "no such file"


WARNED = ROOT / "tests" / "warnings" / "reach.yaml"  # valid, with 2 warnings


def test_warnings_are_shown_and_exit_0() -> None:
    code, out, _ = run("validate", str(WARNED))
    assert code == 0, out
    lines = out.splitlines()
    assert len(lines) == 3
    assert all(line.startswith(f"{WARNED}:") and ": warning: " in line for line in lines[:2])
    assert lines[2] == f"✓ {WARNED}: valid (3 behaviors, 1 task), 2 warnings"


def test_strict_makes_warnings_errors() -> None:
    code, out, err = run("validate", "--strict", str(WARNED), str(SHIPPED[0]))
    assert code == 2
    assert sum(": warning: " in line for line in out.splitlines()) == 2
    assert f"✗ {WARNED}: 2 warnings (--strict)" in err
    assert f"✓ {SHIPPED[0]}: valid" in out


@pytest.mark.parametrize("strict", [False, True])
def test_json_format_lists_warnings(strict: bool) -> None:
    code, out, _ = run("validate", "--format", "json", *["--strict"] * strict, str(WARNED))
    assert code == (2 if strict else 0)
    (result,) = json.loads(out)
    assert result["valid"] is not strict
    assert result["diagnostics"] == []
    assert [w["severity"] for w in result["warnings"]] == ["warning", "warning"]
    assert [w["path"] for w in result["warnings"]] == [
        "behaviors.wall_avoidance.influence_distance",
        "tasks.0.events.0.target_motion.retreat",
    ]


def test_json_format_all_valid_exits_0() -> None:
    code, out, _ = run("validate", "--format", "json", *map(str, SHIPPED))
    assert code == 0 and all(r["valid"] for r in json.loads(out))


def test_bad_set_value_names_the_field() -> None:
    option = "behaviors.target_following.dofs.yaw.sonql.alpha=fast"
    code, out, _ = run("validate", str(ROOT / "missions" / "uris_follow.yaml"), "--set", option)
    assert code == 2
    assert out.splitlines() == [
        f"--set:1:{option.index('=') + 2}: behaviors.target_following.dofs.yaw.sonql.alpha: "
        "expected a number, got the string 'fast'"
    ]


def test_good_set_value() -> None:
    code, out, _ = run("validate", str(SHIPPED[0]), "--set", "tasks.0.timeout=60")
    assert code == 0, out


@pytest.mark.parametrize(
    "args", [["validate"], ["validate", "--bogus", "x.yaml"], ["validate", "--format", "xml", "x"]]
)
def test_usage_errors_exit_2(args: list[str]) -> None:
    code, _, _ = run(*args)
    assert code == 2


def test_a_profile_file_is_validated_as_a_profile(tmp_path: Path) -> None:
    code, out, _ = run("validate", *map(str, PROFILES), str(SHIPPED[0]))
    assert code == 0, out
    assert [line.split(": ", 1)[1] for line in out.splitlines()] == [
        "valid vehicle profile 'odin' (4 DOFs, 8 thrusters)",
        "valid vehicle profile 'uris' (3 DOFs, 4 thrusters)",
        "valid (3 behaviors, 4 tasks)",  # odin_follow
    ]
    code, out, _ = run("validate", "--format", "json", str(PROFILES[0]), str(SHIPPED[0]))
    assert [r["kind"] for r in json.loads(out)] == ["profile", "mission"]
    # Its problems at its own lines, --set included.
    mine = tmp_path / "mine.yaml"
    mine.write_text(PROFILES[1].read_text(encoding="utf-8").replace("mass: 22.2", "mass: -1"))
    code, out, _ = run("validate", str(mine), "--set", "behavior_period=fast")
    assert code == 2
    line = next(i for i, t in enumerate(mine.read_text().splitlines(), 1) if "mass: -1" in t)
    assert out.splitlines() == [
        "--set:1:17: behavior_period: expected a number, got the string 'fast'",  # first
        f"{mine}:{line}:9: physics.mass: must be > 0 (got -1)",
    ]
    # A mission's field set on it: still a profile, told the field is not one of its own.
    code, out, _ = run("validate", str(PROFILES[1]), "--set", "world.hold_depth=0.5")
    assert code == 2
    assert out.splitlines() == ["--set:1:1: world: unknown key 'world'"]


def test_a_terminal_width_of_zero_still_shows_the_output() -> None:
    """``COLUMNS=0`` (set by some CI runners) gave rich a width of 0: it printed nothing."""
    env = {**os.environ, "COLUMNS": "0"}
    done = subprocess.run(  # the tree is drawn by rich (validate's lines are plain prints)
        [sys.executable, "-m", "missionkit", "tree", str(SHIPPED[1])],
        capture_output=True,
        env=env,
    )
    assert done.returncode == 0
    shown = done.stdout.decode().splitlines()
    assert shown[0] == "uris_follow: hybrid coordinator, k=2; vehicle uris (x, z, yaw)"
    assert any("dominant: wall_avoidance (repulsion)" in line for line in shown)


def test_output_to_a_file_gets_whole_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    """Not a terminal and no COLUMNS: rich's 80 columns broke a report's words in a log."""
    import io

    from missionkit.cli import LOG_WIDTH, _Console

    monkeypatch.delenv("COLUMNS", raising=False)
    console = _Console(file=io.StringIO(), soft_wrap=True)
    assert console.width == LOG_WIDTH > 80
    monkeypatch.setenv("COLUMNS", "100")  # a width asked for is kept
    assert _Console(file=io.StringIO(), soft_wrap=True).width == 100


@pytest.mark.parametrize(
    ("offset", "warned"), [("[0.18, 0.0, 0.0]", False), ("[0.0, -180, 0]", True)]
)
def test_a_camera_mounted_beyond_the_hull_is_warned_of(
    tmp_path: Path, offset: str, warned: bool
) -> None:
    """An offset in centimeters, say, would have the camera see from meters away."""
    text = PROFILES[1].read_text(encoding="utf-8")  # uris: diameter 0.35, camera 0.18 ahead
    assert "offset: [0.18, 0.0, 0.0]" in text
    mine = tmp_path / "mine.yaml"
    mine.write_text(text.replace("offset: [0.18, 0.0, 0.0]", f"offset: {offset}"), "utf-8")
    code, out, _ = run("validate", str(mine))
    said = [line for line in out.splitlines() if ": warning: " in line]
    assert code == 0 and len(said) == warned, out
    if warned:
        assert "sensors.camera.offset: warning: the camera is 180 m from the vehicle's " in out


def test_a_weight_that_is_not_mass_times_g_is_warned_of(tmp_path: Path) -> None:
    """W = m g: a mass changed alone would leave the vehicle's net buoyancy as it was."""
    text = PROFILES[1].read_text(encoding="utf-8")  # uris: mass 22.2, weight 217.8
    assert "weight: 217.8 " in text
    mine = tmp_path / "mine.yaml"
    mine.write_text(text.replace("mass: 22.2", "mass: 30.0"), encoding="utf-8")
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("  weight:"))
    warning = (
        f"{mine}:{line}:11: physics.weight: warning: 217.8 N is not mass x g (30 kg x 9.81 "
        "m/s^2 = 294.3 N): the vehicle floats or sinks by buoyancy - weight, so a mass "
        "changed alone leaves that as it was"
    )
    code, out, _ = run("validate", str(mine))
    assert code == 0 and out.splitlines() == [
        warning,
        f"✓ {mine}: valid vehicle profile 'uris' (3 DOFs, 4 thrusters), 1 warning",
    ]
    code, out, _ = run("validate", "--strict", str(mine))
    assert code == 2 and out.splitlines() == [warning]
    mission = tmp_path / "m.yaml"  # a mission naming it shows it too, and still runs
    shipped = (ROOT / "missions" / "uris_follow.yaml").read_text(encoding="utf-8")
    mission.write_text(re.sub(r"(?m)^vehicle: uris\b", "vehicle: mine.yaml", shipped))
    code, out, _ = run("validate", str(mission))
    assert code == 0 and out.splitlines()[0] == warning
    within = ("--set", "physics.weight=294.3", "--set", "physics.buoyancy=296.7")  # 1%, trim
    code, out, _ = run("validate", str(mine), *within)
    assert code == 0 and out.splitlines() == [
        f"✓ {mine}: valid vehicle profile 'uris' (3 DOFs, 4 thrusters)"
    ]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
@pytest.mark.parametrize("args", [["schema"], ["validate", str(SHIPPED[0])]])
def test_output_that_cannot_be_written_is_said_not_a_traceback(args: list[str]) -> None:
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "missionkit", *args], stdout=full, stderr=subprocess.PIPE
        )
    stderr = done.stderr.decode()
    assert done.returncode == 1, stderr
    assert stderr == "missionkit: cannot write its output: No space left on device\n"


def test_schema_out_never_overwrites_what_is_not_a_schema(tmp_path: Path) -> None:
    mission = tmp_path / "mine.yaml"
    mission.write_text(SHIPPED[0].read_text(encoding="utf-8"), encoding="utf-8")
    code, _, err = run("schema", "--out", str(mission))
    assert code == 2 and err == (
        f"{mission}: exists and is not a JSON Schema of missionkit's: not overwritten\n"
    )
    assert mission.read_text(encoding="utf-8") == SHIPPED[0].read_text(encoding="utf-8")
    other = tmp_path / "other.schema.json"  # a schema, but another tool's
    other.write_text('{"$schema": "https://json-schema.org/draft/2020-12/schema"}')
    code, _, _ = run("schema", "--out", str(other))
    assert code == 2 and "$id" not in other.read_text(encoding="utf-8")
    old = tmp_path / "s.json"  # missionkit's, written before: brought up to date
    old.write_text('{"$id": "urn:missionkit:schema:mission", "title": "old"}')
    link = tmp_path / "link.json"
    link.symlink_to(old)
    code, _, _ = run("schema", "--out", str(link))
    assert code == 0 and old.read_text(encoding="utf-8") == schema_text()
    assert link.is_symlink()
    assert run("schema", "--out", "/dev/null")[0] == 2  # a device is never read
    code, _, err = run("schema", "--profile", "--out", str(old))  # the other kind's
    assert (
        code == 2
        and err == f"{old}: holds the mission schema, not the profile one: not overwritten\n"
    )
    assert old.read_text(encoding="utf-8") == schema_text()


def test_schema_out_names_a_file_not_a_directory(tmp_path: Path) -> None:
    code, _, err = run("schema", "--out", str(tmp_path))
    hint = tmp_path / "mission.schema.json"
    assert (
        code == 2 and err == f"{tmp_path}: is a directory: give the file's name, such as {hint}\n"
    )
    code, _, err = run("schema", "--out", f"{tmp_path}/new/")  # a directory meant, not there
    assert code == 2 and err.endswith(
        "names a directory (it ends with '/'): give the file's name\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_profile_whose_thrusters_cannot_drive_a_dof() -> None:
    odin = next(p for p in PROFILES if p.stem == "odin")
    # Three of the four horizontal thrusters turned to push down: surge, sway and yaw
    # can no longer be driven one at a time (heave still can).
    flags = [f"--set=thrusters.{i}.direction=[0.0, 0.0, 1.0]" for i in range(3)]
    code, out, _ = run("validate", str(odin), *flags)
    assert code == 2
    assert [line.split(": ", 2)[1:] for line in out.splitlines()] == [
        [
            f"dofs.{i}",
            f"no combination of the thrusters gives a pure {what}: the vehicle "
            f"cannot be controlled in '{dof}'",
        ]
        for i, dof, what in (
            (0, "x", "surge force"),
            (1, "y", "sway force"),
            (3, "yaw", "yaw moment"),
        )
    ]


def test_a_camera_whose_range_window_is_empty() -> None:
    uris = next(p for p in PROFILES if p.stem == "uris")
    code, out, _ = run("validate", str(uris), "--set=sensors.camera.min_range=5")
    assert code == 2
    assert out.splitlines()[0] == (
        "--set:1:26: sensors.camera.min_range: must be less than max_range (5 >= 3): the "
        "camera would never see the target"
    )


def test_a_profile_is_not_a_mission_to_run() -> None:
    code, out, stderr = run("tree", str(PROFILES[0]))
    assert code == 2 and out == ""  # a tree's output (a dot file) gets no diagnostics
    assert stderr.startswith(f"{PROFILES[0]}:1:1: <root>: this is a vehicle profile, not a mission")


def test_missing_file_and_directory(tmp_path: Path) -> None:
    code, out, _ = run("validate", "does/not/exist.yaml", str(tmp_path))
    assert code == 2
    assert out.splitlines() == [
        "does/not/exist.yaml:1:1: <root>: no such file",
        f"{tmp_path}:1:1: <root>: is a directory with no .yaml or .yml file in it",
    ]
    (tmp_path / "old.yaml").mkdir()  # neither a directory named so nor a bare '.yaml' counts
    (tmp_path / ".yaml").write_text("name: m\n")
    code, out, _ = run("validate", str(tmp_path))
    assert code == 2
    assert out == f"{tmp_path}:1:1: <root>: is a directory with no .yaml or .yml file in it\n"
    (tmp_path / "m.yaml").write_text("name: m\n")
    code, _, stderr = run("tree", str(tmp_path))  # one mission wanted: a directory is not one
    assert code == 2
    assert stderr.startswith(f"{tmp_path}:1:1: <root>: is a directory, not a mission file")


def test_a_directory_stands_for_its_yaml_files(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "deeper.yaml").write_text("name: [\n")  # not looked at
    (tmp_path / "notes.txt").write_text("name: [\n")  # nor is this
    (tmp_path / "b.yml").write_text(SHIPPED[0].read_text(encoding="utf-8"))
    (tmp_path / "a.yaml").write_text(PROFILES[0].read_text(encoding="utf-8"))
    code, out, _ = run("validate", str(tmp_path), str(SHIPPED[1]))
    assert code == 0, out
    assert [line.split(": ", 1)[0] for line in out.splitlines()] == [
        f"✓ {tmp_path / 'a.yaml'}",
        f"✓ {tmp_path / 'b.yml'}",
        f"✓ {SHIPPED[1]}",
    ]


def test_user_text_is_printed_as_is(tmp_path: Path) -> None:
    bad = tmp_path / "[bold]:smile:m.yaml"
    bad.write_text("name: '[red]x[/red] :smile:'\n", encoding="utf-8")
    good = tmp_path / "[red]:smile:ok.yaml"
    good.write_text((ROOT / "missions" / "uris_wall.yaml").read_text(encoding="utf-8"))
    code, out, _ = run("validate", str(bad), str(good))
    assert code == 2
    lines = out.splitlines()
    (name,) = [line for line in lines if line.startswith(f"{bad}:1:7: name: must be a name")]
    assert name.endswith("got the string '[red]x[/red] :smile:'")
    assert lines[-1] == f"✓ {good}: valid (3 behaviors, 3 tasks)"


# --------------------------------------------------------------------------- schema


SCHEMAS = {"mission": (SCHEMA_FILE, ()), "profile": (PROFILE_SCHEMA_FILE, ("--profile",))}


@pytest.mark.parametrize("kind", SCHEMAS)
def test_schema_file_is_up_to_date(kind: str) -> None:
    path, flags = SCHEMAS[kind]
    code, out, _ = run("schema", *flags)
    assert code == 0
    assert out == path.read_text(encoding="utf-8"), (
        f"schemas/{path.name} is stale: run `missionkit schema {' '.join(flags)} --out "
        f"schemas/{path.name}`"
    )
    assert out == schema_text(kind == "profile")  # deterministic


def test_schema_out(tmp_path: Path) -> None:
    code, out, _ = run("schema", "--out", str(tmp_path / "s.json"))
    assert code == 0 and out == ""
    assert (tmp_path / "s.json").read_text(encoding="utf-8") == SCHEMA_FILE.read_text(
        encoding="utf-8"
    )


@pytest.mark.parametrize("kind", SCHEMAS)
def test_schema_is_draft_2020_12(kind: str) -> None:
    schema = json.loads(SCHEMAS[kind][0].read_text(encoding="utf-8"))
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] == f"urn:missionkit:schema:{kind}" and schema["title"]
    jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize(
    "path",
    [*SHIPPED, *PROFILES],
    ids=lambda p: f"{p.parent.name}/{p.stem}",
)
def test_shipped_files_match_their_schema(path: Path) -> None:
    schema_file = PROFILE_SCHEMA_FILE if path in PROFILES else SCHEMA_FILE
    validator = jsonschema.Draft202012Validator(json.loads(schema_file.read_text(encoding="utf-8")))
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    assert [e.message for e in validator.iter_errors(data)] == []
    # The first line names the schema for editors, relative to the file.
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first.startswith("# yaml-language-server: $schema=")
    assert (path.parent / first.split("=", 1)[1]).resolve() == schema_file.resolve()


def test_the_profile_schema_rejects_what_the_loader_rejects() -> None:
    validator = jsonschema.Draft202012Validator(
        json.loads(PROFILE_SCHEMA_FILE.read_text(encoding="utf-8"))
    )
    data = yaml.safe_load(PROFILES[0].read_text(encoding="utf-8"))
    data["physics"]["mass"] = "heavy"
    data["dofs"] = ["x", "surge"]
    assert len(list(validator.iter_errors(data))) == 2


# --------------------------------------------------------------------------- processes


@pytest.mark.parametrize("mission", [SHIPPED[0], ROOT / "tests" / "warnings" / "current.yaml"])
def test_validate_does_not_import_torch_or_numba(mission: Path) -> None:
    code = (
        "import sys, missionkit.cli as c\n"
        "try:\n"
        f"    c.app(['validate', {str(mission)!r}])\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        "assert 'torch' not in sys.modules and 'numba' not in sys.modules\n"
        "print('ok')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith("ok")


def test_python_dash_m() -> None:
    bad = ROOT / "tests" / "malformed" / "python_tag.yaml"
    done = subprocess.run(
        [sys.executable, "-m", "missionkit", "validate", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stdout + done.stderr
    assert "unsupported YAML tag '!!python/object/apply:os.system'" in done.stdout


def test_no_help_text_is_lost_to_its_markup() -> None:
    """The help is rendered as markdown, so that a docstring's line breaks do not break it;
    there a bare `<word>` is an HTML tag and `*x*` an emphasis, and would vanish: every
    command's and option's text is shown whole."""
    import typer.core
    import typer.main

    group = typer.main.get_command(app)
    assert isinstance(group, typer.core.TyperGroup)
    for name, command in group.commands.items():
        result = CliRunner().invoke(app, [name, "--help"], terminal_width=100)
        shown = " ".join(re.sub("[│╭╮╰╯─]", " ", result.output).split())
        texts = [command.help or ""]
        texts += [
            p.help for p in command.params if isinstance(p, typer.core.TyperOption) and p.help
        ]
        for text in texts:
            assert " ".join(text.replace("`", "").split()) in shown, (name, text)


def test_the_help_shows_a_flag_without_a_value() -> None:
    """``--quiet <bool>`` read as an option that takes a value; ``--quiet true`` is refused."""
    import typer.core
    import typer.main

    group = typer.main.get_command(app)
    assert isinstance(group, typer.core.TyperGroup)
    for name, command in group.commands.items():
        result = CliRunner().invoke(app, [name, "--help"], terminal_width=100)
        rows = {line.split()[1]: line for line in result.output.splitlines() if "│ --" in line}
        for p in command.params:
            if not isinstance(p, typer.core.TyperOption) or p.hidden:
                continue
            row = rows[p.opts[0]]
            if p.is_flag:
                assert "<bool>" not in row, (name, row)
            elif p.metavar:
                assert p.metavar in row, (name, row)
    assert "<bool>" not in CliRunner().invoke(app, ["--help"]).output


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (
            "physics.buoyancy=240",
            "--set:1:18: physics.buoyancy: buoyancy exceeds weight by 22.2 N, more than the 20 N "
            "of heave the thrusters give: the vehicle rises to the surface with them at full and "
            "cannot hold a depth",
        ),
        (
            "physics.buoyancy=190",
            "--set:1:18: physics.buoyancy: weight exceeds buoyancy by 27.8 N, more than the 20 N "
            "of heave the thrusters give: the vehicle sinks to the floor with them at full and "
            "cannot hold a depth",
        ),
    ],
)
def test_a_net_buoyancy_the_thrusters_cannot_cancel_is_an_error(value: str, expected: str) -> None:
    """URIS's two 10 N vertical thrusters hold at most 20 N of buoyancy - weight; beyond it
    the run would end at its first touch of the surface (or floor), read as a collision."""
    code, out, _ = run("validate", str(PROFILES[1]), "--set", value)
    assert code == 2 and out.splitlines() == [expected]
    code, out, _ = run("validate", str(PROFILES[1]), "--set", "physics.buoyancy=237")  # 19.2 N
    assert code == 0, out


def test_a_net_buoyancy_without_heave_control_is_warned_of() -> None:
    text = PROFILES[1].read_text(encoding="utf-8")
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("  buoyancy:"))
    code, out, _ = run("validate", str(PROFILES[1]), "--set", "dofs=[x, yaw]")
    assert code == 0 and out.splitlines()[0] == (
        f"{PROFILES[1]}:{line}:13: physics.buoyancy: warning: buoyancy exceeds weight by 2.4 N and "
        "heave ('z') is not controlled: the vehicle rises to the surface"
    )
