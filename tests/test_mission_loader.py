"""The mission loader: positions, diagnostics, overrides, profiles, plugins, safety.

Each file in ``tests/malformed/`` says what must be reported about it in ``# expect:``
header lines (``LINE:COL: dotted.path: message substring``); the loader must report exactly
those, at exactly those places, in one pass.
"""

from __future__ import annotations

import codecs
import os
import re
import tempfile
import textwrap
from pathlib import Path
from typing import Literal

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import Field

from missionkit.mission.base import StrictModel
from missionkit.mission.errors import Diagnostic, MissionInvalid
from missionkit.mission.loader import load_mission, load_profile, mission_model
from missionkit.mission.models import Mission, SonqlBehavior
from missionkit.mission.yamlsource import parse_text

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "missions"
SHIPPED = sorted(MISSIONS.glob("*.yaml"))
MALFORMED = sorted((ROOT / "tests" / "malformed").glob("*.yaml"))
EXPECT = re.compile(r"^# expect: (\d+):(\d+): (\S+): (.*)$")
#: ``tests/warnings/``: valid files, each with ``# warn:`` lines in the same form.
WARNED = sorted((ROOT / "tests" / "warnings").glob("*.yaml"))
WARN = re.compile(r"^# warn: (\d+):(\d+): (\S+): (.*)$")
PWNED = Path("/tmp/missionkit-pwned-5a1c")  # what tests/malformed/python_tag.yaml would create

#: A small valid vehicle (a URIS-like sphere without a camera), for the user-profile tests.
PROFILE = """\
name: blind
geometry: {diameter: 0.4}
dofs: [x, yaw]
max_velocity: {x: 0.3, yaw: 0.5}
behavior_period: 0.3
control_period: 0.1
sensors:
  positioning: {}
thrusters:
  - {name: port, position: [0.0, -0.2, 0.0], direction: [1.0, 0.0, 0.0], max_thrust: 10.0}
  - {name: starboard, position: [0.0, 0.2, 0.0], direction: [1.0, 0.0, 0.0], max_thrust: 10.0}
physics:
  mass: 30.0
  inertia_z: 0.5
  added_mass: {x: 15.0, yaw: 0.0}
  linear_damping: {x: 4.0, yaw: 0.3}
  quadratic_damping: {x: 24.0, yaw: 0.5}
  weight: 294.0
  buoyancy: 296.0
control:
  velocity:
    x: {kp: 150.0}
    yaw: {kp: 1.5}
"""

#: A mission for that vehicle: positioning-only state, activation 'always'.
BLIND_MISSION = """\
name: blind_test
vehicle: vehicles/blind.yaml
world:
  tank: {shape: box, length: 4.0, width: 3.0, depth: 1.0}
  vehicle: {position: [0.0, 0.0, 0.5]}
  target: {position: [1.0, 0.0, 0.5]}
behaviors:
  wall_avoidance: {type: repulsion}
  centering:
    type: sonql
    activation: {when: always}
    dofs:
      x:
        state: [x, u]
        reward:
          regions:
            - {variables: [x, u], center: [0.0, 0.0], radius: 0.2, reward: 1}
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
priority: [wall_avoidance, centering]
tasks:
  - name: learn_x
    learn: [centering.x]
    until: [{duration: 30}]
"""


def expectations(path: Path, pattern: re.Pattern[str] = EXPECT) -> list[tuple[int, int, str, str]]:
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    found = [m.groups() for line in lines if (m := pattern.match(line))]
    return sorted((int(a), int(b), "" if c == "<root>" else c, d) for a, b, c, d in found)


def assert_reported(got: list[Diagnostic], expected: list[tuple[int, int, str, str]]) -> None:
    """``got`` is exactly ``expected``: (line, col, dotted path, message substring) each."""
    shown = "\n".join(d.format() for d in got)
    assert len(got) == len(expected), shown
    for d, (line, col, dotted, message) in zip(got, expected, strict=True):
        assert (d.line, d.col, d.path) == (line, col, dotted), shown
        assert message in d.message, shown


def problems(path: str | Path, *overrides: str) -> list[Diagnostic]:
    with pytest.raises(MissionInvalid) as info:
        load_mission(path, overrides)
    return info.value.diagnostics


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


@pytest.fixture
def blind(tmp_path: Path) -> Path:
    """A mission using a user profile, by path relative to the mission's directory."""
    write(tmp_path / "vehicles" / "blind.yaml", PROFILE)
    return write(tmp_path / "blind.yaml", BLIND_MISSION)


# --------------------------------------------------------------------------- malformed files


def test_there_are_enough_malformed_files() -> None:
    assert len(MALFORMED) >= 25
    assert all(expectations(p) for p in MALFORMED)


@pytest.mark.parametrize("path", MALFORMED, ids=lambda p: p.stem)
def test_malformed_file_reports_exactly_its_expectations(path: Path) -> None:
    PWNED.unlink(missing_ok=True)
    given_as = str(path.relative_to(ROOT))
    got = problems(ROOT / given_as)
    assert_reported(got, expectations(path))
    assert all(d.file == str(ROOT / given_as) and d.severity == "error" for d in got)
    assert not PWNED.exists()


# --------------------------------------------------------------------------- warnings


@pytest.mark.parametrize("path", WARNED, ids=lambda p: p.stem)
def test_warned_file_loads_with_exactly_its_warnings(path: Path) -> None:
    expected = expectations(path, WARN)
    assert expected
    got = list(load_mission(path).warnings)
    assert_reported(got, expected)
    assert all(d.file == str(path) and d.severity == "warning" for d in got)


def test_shipped_missions_have_no_warnings() -> None:
    for path in SHIPPED:
        assert load_mission(path).warnings == (), path


def test_a_dof_started_from_a_checkpoint_needs_no_learning_task() -> None:
    path = ROOT / "tests" / "warnings" / "untrained.yaml"
    assert len(load_mission(path).warnings) == 1
    assert load_mission(path, trained={"target_following.x"}).warnings == ()
    assert len(load_mission(path, trained={"target_following.yaw"}).warnings) == 1


def test_a_dof_learned_first_or_idle_draws_no_warning() -> None:
    path = ROOT / "tests" / "warnings" / "untrained.yaml"
    for changes in (
        ["tasks.0.learn=[target_following.yaw, target_following.x]", "tasks.0.idle=[]"],
        ["tasks.1.idle=[target_following.x]"],
        [
            "tasks.0.learn=[target_following.yaw, target_following.x]",
            "tasks.0.idle=[]",
            "tasks.1.adapt=[target_following.x]",
        ],
    ):
        assert load_mission(path, changes).warnings == (), changes


def test_a_dof_adapting_before_any_task_learns_it_is_warned_of() -> None:
    """Adapting never explores: from the initial weights it can only refine a random policy."""
    path = ROOT / "tests" / "warnings" / "untrained.yaml"
    (got,) = load_mission(path, ["tasks.1.adapt=[target_following.x]"]).warnings
    assert got.path == "tasks.1.name"
    assert "'target_following.x' adapts (without exploring) in task 'follow'" in got.message
    assert (
        load_mission(
            path, ["tasks.1.adapt=[target_following.x]"], trained={"target_following.x"}
        ).warnings
        == ()
    )


def test_warnings_wait_for_the_errors() -> None:
    path = ROOT / "tests" / "warnings" / "untrained.yaml"
    got = problems(path, "coordinator.k=0")
    assert [d.path for d in got] == ["coordinator.k"]


def test_a_region_partly_outside_an_earlier_one_still_matches() -> None:
    path = ROOT / "tests" / "malformed" / "region_shadowed.yaml"
    load_mission(
        path,
        ("behaviors.target_following.dofs.yaw.reward.regions.1.interval=[-0.2, 0.5]",),
    )
    with pytest.raises(MissionInvalid):
        load_mission(
            path, ("behaviors.target_following.dofs.yaw.reward.regions.1.interval=[-0.4, 0.4]",)
        )


def test_file_part_is_the_path_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = (MISSIONS / "uris_follow.yaml").read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    # The second learning rate of the file is the yaw DOF's.
    i = [n for n, line in enumerate(lines) if line.strip().startswith("alpha: 0.1")][1]
    lines[i] = lines[i].replace("alpha: 0.1", "alpha: -0.1")
    (tmp_path / "uris_follow.yaml").write_text("".join(lines), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    (d,) = problems("uris_follow.yaml")
    assert d.format() == (
        f"uris_follow.yaml:{i + 1}:18: behaviors.target_following.dofs.yaw.sonql.alpha: "
        "must be > 0 (got -0.1)"
    )


def test_undecodable_bytes(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"name: m\nvehicle: uris\ndescription: caf\xe9\n")
    (d,) = problems(path)
    assert (d.line, d.col, d.path) == (3, 17, "")
    assert "not UTF-8" in d.message and "0xe9" in d.message
    # a UTF-16 file (its BOM says so) with a lone surrogate: its place counted in its text
    text = "name: m\nvehicle: uris\ndescription: caf".encode("utf-16-le")
    path.write_bytes(codecs.BOM_UTF16_LE + text + b"\x00\xd8" + "x\n".encode("utf-16-le"))
    (d,) = problems(path)
    assert (d.line, d.col, d.path) == (3, 17, "")
    assert d.message.startswith("not UTF-16 (its BOM says so) text"), d.message
    # bytes that only start as a BOM does (no zero byte, as UTF-16's ASCII keys would have)
    path.write_bytes(codecs.BOM_UTF16_LE + b" garbage")
    (d,) = problems(path)
    assert (d.line, d.col) == (1, 1) and d.message == (
        "not UTF-16 text, though its first bytes are that encoding's byte-order mark "
        "(0xff 0xfe): not a text file?"
    )
    path.write_bytes("name: m\n".encode("utf-16"))  # real UTF-16 still reads
    assert all("UTF-16" not in d.message for d in problems(path))


def test_missing_file(tmp_path: Path) -> None:
    (d,) = problems(tmp_path / "nope.yaml")
    assert (d.file, d.line, d.col, d.message) == (str(tmp_path / "nope.yaml"), 1, 1, "no such file")


def test_directory(tmp_path: Path) -> None:
    (d,) = problems(tmp_path)
    assert (d.line, d.col) == (1, 1) and "is a directory" in d.message


def test_a_long_file_is_refused_where_it_passes_the_bound(tmp_path: Path) -> None:
    """Not after reading all of it: composition stops at the value past the bound (the
    alias bomb's is its own file in tests/malformed/)."""
    path = tmp_path / "long.yaml"
    path.write_text("name: m\njunk:\n" + "  - 0\n" * 150_000)
    (d,) = problems(path)
    assert d.message == "the file holds more than 100000 values: not a mission"
    assert 99_000 < d.line < 100_010  # about the 100000th value's line, far from the end


# --------------------------------------------------------------------------- positions


POSITIONS_DOC = """\
name: m
world:
  tank:
    shape: cylinder
    diameter: 4.5
behaviors:
  follow:
    dofs:
      yaw:
        sonql: {gamma: 0.9,
                alpha: 0.1}
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.4, 0.4], reward: 0}
priority: [wall, teleop, follow, recover]
"""


def test_positions_of_keys_values_and_items() -> None:
    _, source = parse_text(POSITIONS_DOC, "m.yaml")
    alpha = ("behaviors", "follow", "dofs", "yaw", "sonql", "alpha")
    assert (source.value(alpha).line, source.value(alpha).col) == (11, 24)
    assert (source.key(alpha).line, source.key(alpha).col) == (11, 17)
    item = ("priority", 2)
    assert (source.value(item).line, source.value(item).col) == (16, 26)
    region = ("behaviors", "follow", "dofs", "yaw", "reward", "regions", 1)
    assert (source.value(region).line, source.value(region).col) == (15, 15)
    # A block mapping is shown at the key that introduces it, not at its first child.
    assert (source.at(("world", "tank")).line, source.at(("world", "tank")).col) == (3, 3)
    assert source.value(("world", "tank")).line == 4


def test_yaml_features_anchors_merges_and_numbers() -> None:
    data, source = parse_text(
        "base: &b {alpha: 0.1, gamma: 0.9}\n"
        "dof:\n"
        "  <<: *b\n"
        "  gamma: 0.8\n"
        "small: 1e-3\n"
        "big: 1.5E+3\n",
        "f.yaml",
    )
    assert data["dof"] == {"alpha": 0.1, "gamma": 0.8}
    assert data["small"] == 0.001 and data["big"] == 1500.0
    assert source.value(("dof", "alpha")).line == 1  # where the merged value was written
    assert source.value(("dof", "gamma")).line == 4


@pytest.mark.parametrize(
    ("text", "line", "col", "path", "message"),
    [
        ("a: 2024-13-45\n", 1, 4, "a", "'2024-13-45' is not a valid !!timestamp (quote it"),
        ("a: !!int abc\n", 1, 4, "a", "'abc' is not a valid !!int"),
        ("x: " + "[" * 200 + "]" * 200 + "\n", 1, 103, "", "nested more than 100 levels deep"),
        ("a:\n\tb: 1\n", 2, 1, "", "(indent with spaces, not tabs)"),
        ("a:\tb\n", 1, 3, "", "cannot start any token (a space, not a tab)"),
        (
            "a:\n  b: [1]\n   c: 2\n",
            3,
            4,
            "",
            "this line is indented to no mapping's keys: the mapping at line 2 has its keys "
            "at column 3",
        ),
        (
            "tasks:\n  - name: x\n   until: []\n",
            3,
            4,
            "",
            "this line is indented to no mapping's keys: the list item at line 2 has its keys "
            "at column 5",
        ),
        (
            "a:\n  b: 1\n   c: 2\n",
            3,
            5,
            "",
            "a ':' inside a value (this line indented deeper than the keys above it, or a "
            "value holding ': ', to be quoted)",
        ),
        ("a: 1\n---\nb: 2\n", 2, 1, "", "found another document"),
        ("? [a]\n: 1\n", 1, 3, "", "a mapping key must be a plain value, not a list"),
        ("a: '\x01'\n", 1, 5, "", "control character 0x0001"),
        ("a: \udcff\n", 1, 4, "", "byte 0xff is not UTF-8 text"),  # from a command line
        ("a:\n  <<: 5\n", 2, 7, "a", "'<<' merges mappings only"),
        ("a: *nope\n", 1, 4, "", "found undefined alias 'nope'"),
    ],
)
def test_yaml_problems(text: str, line: int, col: int, path: str, message: str) -> None:
    with pytest.raises(MissionInvalid) as info:
        parse_text(text, "f.yaml")
    (d,) = info.value.diagnostics
    assert (d.file, d.line, d.col, d.path) == ("f.yaml", line, col, path)
    assert message in d.message


def test_nan_and_inf_reach_the_models_and_are_rejected() -> None:
    data, _ = parse_text("a: .nan\nb: -.inf\n", "f.yaml")
    assert data["a"] != data["a"] and data["b"] == float("-inf")


# --------------------------------------------------------------------------- shipped missions


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_missions_load(path: Path) -> None:
    loaded = load_mission(path)
    assert loaded.path == path
    assert loaded.profile.name == loaded.mission.vehicle
    # The resolved text is the same mission.
    assert yaml.safe_load(loaded.text) == loaded.data
    assert Mission.model_validate(loaded.data) == loaded.mission


# --------------------------------------------------------------------------- overrides


def test_overrides_are_applied_and_validated() -> None:
    loaded = load_mission(
        MISSIONS / "uris_follow.yaml",
        ["tasks.0.timeout=30", "behaviors.target_following.dofs.yaw.sonql.alpha=0.2"],
    )
    assert loaded.mission.tasks[0].timeout == 30
    spec = loaded.mission.behaviors["target_following"]
    assert isinstance(spec, SonqlBehavior) and spec.dofs["yaw"].sonql.alpha == 0.2
    assert loaded.data["tasks"][0]["timeout"] == 30
    assert "timeout: 30" in loaded.text


def test_override_paths_take_brackets_for_indices() -> None:
    dotted = load_mission(MISSIONS / "uris_follow.yaml", ["tasks.1.events.0.at=2.5"])
    bracketed = load_mission(MISSIONS / "uris_follow.yaml", ["tasks[1].events[0].at=2.5"])
    assert bracketed.data == dotted.data and bracketed.mission.tasks[1].events[0].at == 2.5
    option = "tasks[1].events[7].at=2.5"
    (d,) = problems(MISSIONS / "uris_follow.yaml", option)
    assert (d.col, d.path) == (option.index("7") + 1, "tasks.1.events.7")
    assert "expected an index 0..0, got '7'" in d.message


def test_override_diagnostics_point_at_the_option() -> None:
    option = "behaviors.target_following.dofs.yaw.sonql.alpha=fast"
    (d,) = problems(MISSIONS / "uris_follow.yaml", option)
    assert (d.file, d.line, d.col) == ("--set", 1, option.index("=") + 2)
    assert d.path == "behaviors.target_following.dofs.yaw.sonql.alpha"
    assert d.message == "expected a number, got the string 'fast'"


@pytest.mark.parametrize(
    ("value", "got"), [("1e17", "1e+17"), ("12.0", "12"), ("10.5", "10.5"), (".inf", None)]
)
def test_a_number_out_of_bounds_is_shown_as_written(value: str, got: str | None) -> None:
    (d,) = problems(MISSIONS / "uris_follow.yaml", f"tasks.4.events.0.target_motion.speed={value}")
    assert d.message == (
        "must be finite (got inf)" if got is None else f"must be <= 10 (got {got})"
    )


def test_override_of_an_unknown_key_says_did_you_mean() -> None:
    option = "behaviors.target_following.dofs.yaw.sonql.alpah=0.2"
    (d,) = problems(MISSIONS / "uris_follow.yaml", option)
    assert (d.file, d.col) == ("--set", option.index("alpah") + 1)
    assert d.message == "unknown key 'alpah' (did you mean 'alpha'?)"


def test_override_inside_a_flow_value() -> None:
    option = "world.target.position=[0.4, 0.0, .nan]"
    (d,) = problems(MISSIONS / "uris_follow.yaml", option)
    assert (d.file, d.col, d.path) == ("--set", option.index(".nan") + 1, "world.target.position.2")


def test_override_moves_a_cross_check_to_the_option() -> None:
    (d,) = problems(MISSIONS / "uris_follow.yaml", "world.target.position=[9.0, 0.0, 0.6]")
    assert (d.file, d.col, d.path) == ("--set", 23, "world.target.position")
    assert "outside the tank" in d.message


@pytest.mark.parametrize(
    ("option", "col", "path", "message"),
    [
        (
            "tasks.9.timeout=3",
            7,
            "tasks.9",
            "tasks is a list of 5: expected an index 0..4, got '9'",
        ),
        ("tasks.first.timeout=3", 7, "tasks.first", "expected an index 0..4, got 'first'"),
        ("tasks[-1].timeout=3", 7, "tasks.-1", "expected an index 0..4, got '-1'"),
        ("name.x=1", 6, "name.x", "cannot set 'x': name is not a mapping or a list"),
        ("timeout", 1, "", "expected PATH=VALUE"),
        ("tasks..timeout=3", 7, "tasks..timeout", "empty name"),
        ("tasks.0.timeout=[1", 19, "tasks.0.timeout", "expected ',' or ']'"),
        (
            "behaviors.recovery.yaw_rate=0.3",
            11,
            "behaviors.recovery",
            "the mission declares no behavior 'recovery' (did you mean 'target_recovery'?)",
        ),
        (
            "behaviors.x.gain=0.3",
            11,
            "behaviors.x",
            "(it declares wall_avoidance, teleoperation, target_following, target_recovery)",
        ),
    ],
)
def test_bad_overrides(option: str, col: int, path: str, message: str) -> None:
    got = problems(MISSIONS / "uris_follow.yaml", option)
    assert [(d.file, d.line, d.col, d.path) for d in got] == [("--set", 1, col, path)]
    assert message in got[0].message


@pytest.mark.parametrize(
    ("option", "path", "message"),
    [
        (
            "tasks.0.until.0.converged=5",
            "tasks.0.until.0.converged",
            "expected a string or a mapping, got the number 5",
        ),
        (
            "tasks.0.until.0.converged=target_following.sway",
            "tasks.0.until.0.converged",
            "must be 'behavior.dof' with dof one of x, y, z, yaw, got the string 'target_foll",
        ),
        (
            "tasks.0.until.0.converged={dof: target_following.yaw, threshold: 3}",
            "tasks.0.until.0.converged.threshold",
            "must be <= 1 (got 3)",
        ),
        (
            "tasks.0.until=[{collision: false}]",
            "tasks.0.until.0.collision",
            "must be true, got the boolean false",
        ),
        (
            "tasks.0.until=[{duration: 5, steps: 3}]",
            "tasks.0.until.0",
            "a condition is a mapping with exactly one of: duration, steps",
        ),
        ("tasks.4.events.0.foo=1", "tasks.4.events.0.foo", "unknown key 'foo'"),
        (
            "tasks.2.events.0.teleoperate.durat=1",
            "tasks.2.events.0.teleoperate.durat",
            "unknown key 'durat' (did you mean 'duration'?)",
        ),
        (
            "tasks.4.events.0.target_motion.type=circel",
            "tasks.4.events.0.target_motion.type",
            "unknown target motion type 'circel' (did you mean 'circle'?)",
        ),
        (
            "world.target.motion={type: circel}",
            "world.target.motion.type",
            "unknown motion type 'circel' (did you mean 'circle'?)",
        ),
        ("world.tank={diameter: 3, depth: 1}", "world.tank.shape", "missing required key 'shape'"),
        (
            "behaviors.target_following.dofs.x.reward.regions.0.interval=[1, a]",
            "behaviors.target_following.dofs.x.reward.regions.0.interval.1",
            "expected a number, got the string 'a'",
        ),
        (
            "behaviors.target_following.dofs.x.reward.regions.0=5",
            "behaviors.target_following.dofs.x.reward.regions.0",
            "expected a mapping, got the number 5",
        ),
        (
            "behaviors.bad-name={type: teleoperation}",
            "behaviors.bad-name",
            "must be a name of letters, digits and '_'",
        ),
        ("tasks.0.name=", "tasks.0.name", "expected a string, got nothing (null)"),
        ("world.current=[0, 0]", "world.current", "must have exactly 3 items (got 2)"),
        (
            "world.vehicle.position=[0, 0, 0, 0]",
            "world.vehicle.position",
            "must have exactly 3 items (got 4)",
        ),
        ("tasks=[]", "tasks", "must have at least 1 item (got 0)"),
        ("behaviors={}", "behaviors", "must have at least 1 entry (got 0)"),
        (
            "world.teleoperation=[{at: 0, duration: 1, action: {x: 2}}]",
            "world.teleoperation.0.action.x",
            "must be <= 1 (got 2)",
        ),
        ("tasks.0.learn=[target_following.q]", "tasks.0.learn.0", "must be 'behavior.dof'"),
        ("coordinator.k=2.5", "coordinator.k", "expected an integer, got the number 2.5"),
        ("seed=yes", "seed", "expected an integer, got the boolean true"),
    ],
)
def test_messages(option: str, path: str, message: str) -> None:
    got = problems(MISSIONS / "uris_follow.yaml", option)
    assert [(d.file, d.path) for d in got] == [("--set", path)], got
    assert message in got[0].message


def test_a_point_of_an_optional_field_has_exactly_three_items() -> None:
    got = problems(
        MISSIONS / "uris_follow.yaml",
        "behaviors.h={type: hover, position: [0, 0]}",
        "priority=[wall_avoidance, teleoperation, target_following, target_recovery, h]",
    )
    assert [(d.path, d.message) for d in got] == [
        ("behaviors.h.position", "must have exactly 3 items (got 2)")
    ]


def test_problems_of_the_mission_and_of_its_vehicle_in_one_pass() -> None:
    got = problems(MISSIONS / "uris_follow.yaml", "vehicle=urs", "coordinator.k=0")
    assert sorted((d.path, d.message[:24]) for d in got) == [
        ("coordinator.k", "must be >= 1 (got 0)"),
        ("vehicle", "unknown vehicle 'urs' (d"),
    ]


# --------------------------------------------------------------------------- profiles


def test_user_profile_by_path(blind: Path) -> None:
    loaded = load_mission(blind)
    assert loaded.profile.name == "blind" and loaded.profile.dofs == ["x", "yaw"]


def test_camera_is_needed_for_target_seen(blind: Path) -> None:
    text = blind.read_text().replace(
        "activation: {when: always}", "activation: {when: target_seen}"
    )
    blind.write_text(text)
    (d,) = problems(blind)
    assert (d.line, d.path) == (11, "behaviors.centering.activation.when")
    assert d.message == "'target_seen' needs a camera, and vehicle 'blind' has none"


def test_camera_variable_without_camera(blind: Path) -> None:
    blind.write_text(blind.read_text().replace("state: [x, u]", "state: [f_x, u]"))
    (d,) = problems(blind)
    assert d.path == "behaviors.centering.dofs.x.state.0"
    assert d.message == "'f_x' comes from a camera, and vehicle 'blind' has none"


def test_user_profile_errors_are_reported_in_the_profile_file(blind: Path) -> None:
    profile = blind.parent / "vehicles" / "blind.yaml"
    profile.write_text(PROFILE.replace("mass: 30.0", "mass: heavy"))
    got = problems(blind)
    assert [(d.file, d.line, d.col, d.path) for d in got] == [(str(profile), 13, 9, "physics.mass")]
    assert got[0].message == "expected a number, got the string 'heavy'"
    # Cross-field profile checks (profile.problems()) at the profile's own positions too.
    profile.write_text(PROFILE.replace("control_period: 0.1", "control_period: 0.5"))
    got = problems(blind)
    assert [(d.file, d.line, d.col, d.path) for d in got] == [
        (str(profile), 6, 17, "control_period")
    ]
    assert got[0].message == "must not exceed behavior_period (0.5 > 0.3)"


@pytest.mark.parametrize(
    ("changes", "needs"),
    [
        # The yaw inertia (and a yaw-rate gain its sampled loop takes: the next test)
        ([("inertia_z: 0.5", "inertia_z: 0.001"), ("yaw: {kp: 1.5}", "yaw: {kp: 0.2}")], "yaw"),
        ([("{x: 4.0, yaw: 0.3}", "{x: 4.0e4, yaw: 0.3}")], "surge"),  # the surge damping
        # sway, which this vehicle does not control: it slides as it turns all the same
        ([("{x: 4.0, yaw: 0.3}", "{x: 4.0, y: 4.0e4, yaw: 0.3}")], "sway"),
    ],
)
def test_physics_too_stiff_for_its_step_is_an_error(
    blind: Path, changes: list[tuple[str, str]], needs: str
) -> None:
    text = PROFILE
    for change in changes:
        text = text.replace(*change)
    profile = write(blind.parent / "vehicles" / "blind.yaml", text)
    (got,) = problems(blind)
    physics_line = PROFILE.splitlines().index("physics:") + 1  # dt is not in the file
    assert (got.file, got.line, got.path) == (str(profile), physics_line, "physics.dt")
    assert got.message.startswith(f"0.01 s is too long for the {needs} dynamics"), got.message
    # The step it proposes is below the bound, divides the control period and is enough
    # (test_sim checks the bound against the integration).
    bound = float(got.message.split("dt < ")[1].split(" ")[0])  # shown to 3 digits
    dt, steps = re.search(r"such as (\S+) s, (\d+) steps a control period", got.message).groups()
    assert float(dt) < bound * 1.005 and float(dt) * int(steps) == pytest.approx(0.1, rel=1e-4)
    write(profile, text.replace("physics:\n", f"physics:\n  dt: {dt}\n"))
    load_mission(blind)


def test_a_velocity_gain_the_sampled_loop_cannot_take_is_an_error(blind: Path) -> None:
    # mass 30 + 15 added, linear damping 4, at 0.1 s in 10 physics steps: a = (1 - 0.01 * 4
    # / 45) ** 10, so kp below 4 (1 + a) / (1 - a) = 899.606 (900.006 with a = exp(-0.4 / 45))
    profile = write(
        blind.parent / "vehicles" / "blind.yaml", PROFILE.replace("kp: 150.0", "kp: 900")
    )
    (got,) = problems(blind)
    assert got.path == "control.velocity.x.kp"
    assert (got.line, got.col) == (PROFILE.splitlines().index("    x: {kp: 150.0}") + 1, 13)
    assert "unstable" in got.message and "kp must be below 899.6" in got.message, got.message
    write(profile, PROFILE.replace("kp: 150.0", "kp: 899.5"))
    load_mission(blind)


def test_vertical_search_and_repulsion_need_heave(blind: Path) -> None:
    text = blind.read_text().replace(
        "wall_avoidance: {type: repulsion}", "wall_avoidance: {type: repulsion, vertical: true}"
    )
    text = text.replace(
        "priority: [wall_avoidance, centering]",
        "  search: {type: recovery, complement_of: centering, heave_amplitude: 0.2}\n"
        "priority: [wall_avoidance, centering, search]",
    )
    blind.write_text(text)
    got = problems(blind)
    assert [d.path for d in got] == [
        "behaviors.wall_avoidance.vertical",
        "behaviors.search.heave_amplitude",
    ]
    assert all(
        d.message == "vehicle 'blind' does not control DOF 'z' (heave): it controls x, yaw"
        for d in got
    )


#: PROFILE with a heave thruster and heave controlled, no depth hold.
HEAVE_PROFILE = (
    PROFILE.replace("dofs: [x, yaw]", "dofs: [x, z, yaw]")
    .replace("{x: 0.3, yaw: 0.5}", "{x: 0.3, z: 0.2, yaw: 0.5}")
    .replace("{x: 15.0, yaw: 0.0}", "{x: 15.0, z: 15.0, yaw: 0.0}")
    .replace("{x: 4.0, yaw: 0.3}", "{x: 4.0, z: 4.0, yaw: 0.3}")
    .replace("{x: 24.0, yaw: 0.5}", "{x: 24.0, z: 24.0, yaw: 0.5}")
    .replace("    yaw: {kp: 1.5}", "    z: {kp: 150.0}\n    yaw: {kp: 1.5}")
    .replace(
        "thrusters:\n",
        "thrusters:\n  - {name: lift, position: [0.0, 0.0, 0.0], "
        "direction: [0.0, 0.0, 1.0], max_thrust: 10.0}\n",
    )
)


def test_hold_depth_needs_heave_and_a_depth_controller(blind: Path) -> None:
    text = blind.read_text().replace(
        "  vehicle: {position: [0.0, 0.0, 0.5]}",
        "  hold_depth: 0.5\n  vehicle: {position: [0.0, 0.0, 0.5]}",
    )
    blind.write_text(text)
    (d,) = problems(blind)
    assert (d.line, d.col, d.path) == (5, 15, "world.hold_depth")
    assert d.message == "vehicle 'blind' does not control DOF 'z' (heave): it controls x, yaw"
    # Heave but no depth gains: the run would have nothing to hold the depth with.
    profile = blind.parent / "vehicles" / "blind.yaml"
    profile.write_text(HEAVE_PROFILE)
    got = problems(blind)
    assert [(d.line, d.path) for d in got] == [(5, "world.hold_depth")], got
    assert got[0].message == (
        "vehicle 'blind' has no depth controller to hold it: give its profile control.depth gains"
    )


def test_a_depth_hold_the_heave_loop_cannot_take_is_an_error(blind: Path) -> None:
    """The depth gains checked on the heave loop they drive (test_sim checks the bound
    against the simulated vehicle)."""
    profile = blind.parent / "vehicles" / "blind.yaml"
    text = HEAVE_PROFILE.replace(
        "    yaw: {kp: 1.5}\n", "    yaw: {kp: 1.5}\n  depth: {kp: 40.0}\n"
    )
    profile.write_text(text)
    (got,) = problems(blind)
    assert (got.file, got.path) == (str(profile), "control.depth.kp")
    assert (got.line, got.col) == (text.splitlines().index("  depth: {kp: 40.0}") + 1, 15)
    assert got.message.startswith("40 makes the depth hold unstable"), got.message
    bound = float(got.message.split("kp below ")[1])
    profile.write_text(text.replace("kp: 40.0}", f"kp: {0.99 * bound}}}"))
    load_mission(blind)


def test_steering_by_position_needs_a_positioning_sensor(tmp_path: Path) -> None:
    uris = yaml.safe_load((ROOT / "missionkit" / "profiles" / "uris.yaml").read_text())
    del uris["sensors"]["positioning"]
    (tmp_path / "nopos.yaml").write_text(yaml.safe_dump(uris))
    mission = (
        (MISSIONS / "uris_follow.yaml")
        .read_text()
        .replace("vehicle: uris ", "vehicle: nopos.yaml ")
    )
    (tmp_path / "m.yaml").write_text(mission)
    (d,) = problems(tmp_path / "m.yaml")
    assert d.path == "behaviors.wall_avoidance.type"
    assert d.message == (
        "a repulsion behavior steers by the vehicle's position in the tank, and vehicle "
        "'uris' has no positioning sensor"
    )


def test_missing_profile_file_is_reported_at_vehicle(blind: Path) -> None:
    blind.write_text(blind.read_text().replace("vehicles/blind.yaml", "vehicles/none.yaml"))
    (d,) = problems(blind)
    assert (d.file, d.line, d.col, d.path) == (str(blind), 2, 10, "vehicle")
    assert "profile file not found" in d.message


def test_a_profile_path_that_is_no_file_is_reported_at_vehicle(blind: Path) -> None:
    (blind.parent / "vehicles" / "adir").mkdir()
    os.mkfifo(blind.parent / "vehicles" / "pipe")  # reading it would wait for ever
    for name in ("adir", "pipe"):
        blind.write_text(blind.read_text().replace("vehicles/blind.yaml", f"vehicles/{name}"))
        (d,) = problems(blind)
        assert (d.file, d.line, d.col, d.path) == (str(blind), 2, 10, "vehicle")
        assert d.message.endswith("is not a profile file (not a regular file)")
        blind.write_text(blind.read_text().replace(f"vehicles/{name}", "vehicles/blind.yaml"))


def test_a_loop_no_integral_gain_can_save_says_so(blind: Path) -> None:
    # no damping and no proportional gain: a pole at 1 whatever ki is (0 included), so
    # the bound is not "ki below 0", which validation would refuse in turn
    text = PROFILE.replace("linear_damping: {x: 4.0,", "linear_damping: {x: 0.0,")
    write(blind.parent / "vehicles" / "blind.yaml", text.replace("{kp: 150.0}", "{kp: 0, ki: 10}"))
    (got,) = problems(blind)
    assert got.path == "control.velocity.x.ki"
    assert got.message.endswith(
        "with kp 0: no ki makes it stable, not even 0: the rest of the loop (kp, the damping, "
        "the loop beneath) must change"
    ), got.message


def test_periods_each_a_whole_number_of_the_next(blind: Path) -> None:
    profile = blind.parent / "vehicles" / "blind.yaml"
    for old, new, path, message in (
        (
            "control_period: 0.1",
            "control_period: 0.07",
            "control_period",
            "must divide behavior_period (0.3 s) a whole number of times (got 0.07 s: 4.286 "
            "times; 0.075 would do)",
        ),
        (
            "  mass: 30.0",
            "  dt: 0.03\n  mass: 30.0",
            "physics.dt",
            "must divide control_period (0.1 s) a whole number of times (got 0.03 s: 3.333 "
            "times; 0.0333333 would do)",
        ),
    ):
        profile.write_text(PROFILE.replace(old, new))
        (d,) = problems(blind)
        assert (d.file, d.path, d.message) == (str(profile), path, message)


def test_load_profile() -> None:
    assert load_profile("odin", MISSIONS).dofs == ["x", "y", "z", "yaw"]
    with pytest.raises(MissionInvalid) as info:
        load_profile("odn", MISSIONS)
    (d,) = info.value.diagnostics
    assert d.path == "vehicle" and "unknown vehicle 'odn' (did you mean 'odin'?)" in d.message


# --------------------------------------------------------------------------- plugins


class Orbit(StrictModel):
    """A third-party behavior: circle a point."""

    type: Literal["orbit"]
    radius: float = Field(gt=0)


def test_plugin_behaviors_are_validated_like_built_in_ones(tmp_path: Path) -> None:
    text = (MISSIONS / "uris_wall.yaml").read_text(encoding="utf-8")
    text = text.replace(
        "behaviors:\n", "behaviors:\n  orbit: {type: orbit, radius: -1.0, radus: 2}\n", 1
    ).replace("priority: [", "priority: [orbit, ")
    path = write(tmp_path / "m.yaml", text)
    (d,) = problems(path)
    assert d.path == "behaviors.orbit.type" and "unknown behavior type 'orbit'" in d.message
    with pytest.raises(MissionInvalid) as info:
        load_mission(path, extra_behaviors={"orbit": Orbit})
    assert [(d.path, d.message) for d in info.value.diagnostics] == [
        ("behaviors.orbit.radius", "must be > 0 (got -1)"),
        ("behaviors.orbit.radus", "unknown key 'radus' (did you mean 'radius'?)"),
    ]
    path.write_text(text.replace("radius: -1.0, radus: 2", "radius: 1.0"))
    loaded = load_mission(path, extra_behaviors={"orbit": Orbit})
    assert isinstance(loaded.mission.behaviors["orbit"], Orbit)
    assert mission_model({"orbit": Orbit}) is mission_model({"orbit": Orbit})


def test_plugin_models_must_declare_their_type() -> None:
    with pytest.raises(TypeError, match="Literal\\['orb'\\]"):
        mission_model({"orb": Orbit})
    with pytest.raises(ValueError, match="built in"):
        mission_model({"sonql": Orbit})


# --------------------------------------------------------------------------- never a crash


def test_diagnostic_format() -> None:
    d = Diagnostic("m.yaml", 3, 7, "", "the file is empty")
    assert d.format() == "m.yaml:3:7: <root>: the file is empty"
    assert d.to_dict() == {
        "file": "m.yaml",
        "line": 3,
        "col": 7,
        "path": "",
        "message": d.message,
        "severity": "error",
    }
    assert str(MissionInvalid([d])) == d.format()
    w = Diagnostic("m.yaml", 3, 7, "tasks.0", "odd", "warning")
    assert w.format() == "m.yaml:3:7: tasks.0: warning: odd"


_TEXT = (MISSIONS / "uris_follow.yaml").read_text(encoding="utf-8")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(_TEXT) - 1), st.text(max_size=8))
def test_any_edit_gives_a_mission_or_diagnostics(at: int, insert: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.yaml"
        path.write_text(_TEXT[:at] + insert + _TEXT[at + 1 :], encoding="utf-8")
        try:
            load_mission(path)
        except MissionInvalid as e:
            assert e.diagnostics
            assert all(d.line >= 1 and d.col >= 1 for d in e.diagnostics)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["tasks.0.timeout", "world.tank", "name", "priority.1", "coordinator"]),
    st.text(max_size=12),
)
def test_any_override_gives_a_mission_or_diagnostics(path: str, value: str) -> None:
    try:
        load_mission(MISSIONS / "uris_wall.yaml", [f"{path}={value}"])
    except MissionInvalid as e:
        assert e.diagnostics


def test_a_vertical_repulsion_without_a_ramp_under_a_depth_hold_is_one_error() -> None:
    """Its activation's ramp (safety to influence distance) is empty: the hold's warning,
    which reads the ramp, divided by zero."""
    path = ROOT / "tests" / "warnings" / "vertical_held.yaml"
    got = problems(path, "behaviors.wall.safety_distance=0.55")
    assert [(d.path, d.severity) for d in got] == [("behaviors.wall.safety_distance", "error")]
