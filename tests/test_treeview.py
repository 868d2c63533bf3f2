"""The coordinator tree views (rich and dot) of the shipped missions."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from rich.console import Console

from missionkit.mission.loader import LoadedMission, load_mission
from missionkit.treeview import tree_dot, tree_renderable

ROOT = Path(__file__).resolve().parents[1]
URIS_FOLLOW = ROOT / "missions" / "uris_follow.yaml"
ORDER = ["wall_avoidance", "teleoperation", "target_following", "target_recovery"]


def render(loaded: LoadedMission, task: str | None = None) -> str:
    console = Console(record=True, width=240, color_system=None)
    console.print(tree_renderable(loaded.mission, loaded.profile, task))
    return console.export_text()


def positions(text: str, names: list[str]) -> list[int]:
    return [text.index(f"{n} (") for n in names]


@pytest.fixture(scope="module")
def uris() -> LoadedMission:
    return load_mission(URIS_FOLLOW)


LOOK = "behaviors.wall_avoidance.lookahead=1.5"


def test_tree_of_uris_follow(uris: LoadedMission) -> None:
    text = render(uris)
    pos = positions(text, ORDER)
    assert pos == sorted(pos)  # highest priority first
    assert text.count("HHCN k=2") == 3
    assert "uris_follow: hybrid coordinator, k=2; vehicle uris (x, z, yaw)" in text
    wall = uris.mission.behaviors["wall_avoidance"]
    assert (
        f"dominant: wall_avoidance (repulsion): safety {wall.safety_distance:g} m, "  # type: ignore[union-attr]
        f"influence {wall.influence_distance:g} m" in text  # type: ignore[union-attr]
    )
    assert "ahead" not in text  # the papers' repulsion: the position alone
    looking = render(load_mission(URIS_FOLLOW, [LOOK]))
    assert "influence 0.55 m, gain 1, looking 1.5 s ahead" in looking
    assert "non-dominant: target_recovery (recovery)" in text
    assert "1 - activation of target_following" in text
    for detail in (
        "x: state [f_x, df_x]",
        "yaw: state [f_y, df_y]",
        "hidden [6]",
        "database 50",
        "α=0.1 γ=0.9 ε=0.3",
    ):
        assert detail in text
    # The deepest node holds the two lowest priorities.
    lines = text.splitlines()
    depth = {
        n: next(len(ln) - len(ln.lstrip("│ ├└─")) for ln in lines if f"{n} (" in ln) for n in ORDER
    }
    assert depth["wall_avoidance"] < depth["teleoperation"] < depth["target_following"]
    assert depth["target_following"] == depth["target_recovery"]


def test_dot_of_uris_follow(uris: LoadedMission) -> None:
    dot = tree_dot(uris.mission, uris.profile)
    assert dot.startswith('digraph "uris_follow" {') and dot.rstrip().endswith("}")
    assert len(re.findall(r'\[shape=ellipse, label="HHCN k=2"\]', dot)) == 3
    assert '"hhcn.1" -> "wall_avoidance" [label="dominant"];' in dot
    assert '"hhcn.1" -> "hhcn.2" [label="non-dominant"];' in dot
    assert '"hhcn.3" -> "target_following" [label="dominant"];' in dot
    assert '"hhcn.3" -> "target_recovery" [label="non-dominant"];' in dot
    assert dot.count(" -> ") == 6
    assert dot.count("shape=box") == 4


def test_task_tree_and_unknown_task(uris: LoadedMission) -> None:
    text = render(uris, "learn_yaw")
    assert "task learn_yaw" in text
    assert re.search(r"yaw: state .* · learning", text)
    assert re.search(r"x: state .* · idle", text)
    text = render(uris, "learn_x")  # yaw, learned, acts greedily
    assert re.search(r"yaw: state .* · greedy", text)
    assert re.search(r"x: state .* · learning", text)
    text = render(uris, "follow_circle")
    assert len(re.findall(r"(x|yaw): state .* · adapting", text)) == 2
    assert "·" in render(uris) and "learning" not in render(uris)  # no task: no modes
    with pytest.raises(ValueError, match="no task 'learn_yw' \\(did you mean 'learn_yaw'\\?\\)"):
        render(uris, "learn_yw")
    with pytest.raises(ValueError, match="did you mean"):
        tree_dot(uris.mission, uris.profile, "recovr")


def test_task_with_a_subset_keeps_the_priority_order(tmp_path: Path) -> None:
    text = URIS_FOLLOW.read_text().replace(
        "  - name: recover ",
        "  - name: recover\n    behaviors: [target_recovery, wall_avoidance]\n   ",
    )
    path = tmp_path / "subset.yaml"
    path.write_text(text)
    loaded = load_mission(path)
    out = render(loaded, "recover")
    assert out.count("HHCN k=2") == 1
    assert out.index("dominant: wall_avoidance") < out.index("non-dominant: target_recovery")
    assert "teleoperation (" not in out


def test_adding_a_behavior_by_priority_needs_no_code(tmp_path: Path) -> None:
    text = URIS_FOLLOW.read_text()
    text = text.replace("\nbehaviors:\n", "\nbehaviors:\n  explore:\n    type: stroll\n", 1)
    old = "priority: [wall_avoidance, teleoperation, target_following, target_recovery]"
    assert old in text
    text = text.replace(
        old, "priority: [wall_avoidance, teleoperation, explore, target_following, target_recovery]"
    )
    path = tmp_path / "uris_explore.yaml"
    path.write_text(text)
    loaded = load_mission(path)
    out = render(loaded)
    order = [*ORDER[:2], "explore", *ORDER[2:]]
    pos = positions(out, order)
    assert pos == sorted(pos)
    assert "dominant: explore (stroll): speed 0.4, turn every 5 s" in out
    assert out.count("HHCN k=2") == 4
    assert tree_dot(loaded.mission, loaded.profile).count('label="HHCN k=2"') == 4


def test_baseline_coordinators_are_one_node(tmp_path: Path) -> None:
    text = URIS_FOLLOW.read_text().replace("  type: hybrid\n", "  type: competitive\n")
    path = tmp_path / "competitive.yaml"
    path.write_text(text)
    loaded = load_mission(path)
    out = render(loaded)
    assert "competitive coordinator" in out and "HHCN" not in out
    for i, name in enumerate(ORDER, start=1):
        assert f"priority {i}: {name} (" in out
    dot = tree_dot(loaded.mission, loaded.profile)
    assert dot.count('label="competitive"') == 1
    assert '"competitive.1" -> "target_recovery" [label="priority 4"];' in dot


def test_every_shipped_mission_renders() -> None:
    for path in sorted((ROOT / "missions").glob("*.yaml")):
        loaded = load_mission(path)
        n = len(loaded.mission.priority)
        assert render(loaded).count("HHCN k=") == n - 1, path.name
        assert tree_dot(loaded.mission, loaded.profile).count("shape=ellipse") == n - 1
