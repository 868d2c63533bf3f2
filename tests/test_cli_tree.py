"""`missionkit tree`: the compiled coordinator tree of a mission, as text and as Graphviz dot."""

from __future__ import annotations

import re
from pathlib import Path

from typer.testing import CliRunner

from missionkit.cli import app

MISSION = str(Path(__file__).resolve().parent.parent / "missions" / "uris_follow.yaml")
ORDER = ["wall_avoidance", "teleoperation", "target_following", "target_recovery"]


def run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output


def test_tree_text_lists_behaviors_highest_priority_first() -> None:
    code, out = run("tree", MISSION)
    assert code == 0, out
    positions = [out.index(name) for name in ORDER]
    assert positions == sorted(positions)
    assert out.count("HHCN k=2") == 3  # n - 1 nodes for n behaviors
    assert "sonql" in out and "hidden [6]" in out
    # Lines longer than the output's width wrap, never lose their ends (80 columns here).
    assert "ε=0.3" in out and "activation of target_following, yaw 0.5" in out


def test_tree_dot_is_a_digraph_with_dominant_edges() -> None:
    code, out = run("tree", MISSION, "--format", "dot")
    assert code == 0, out
    assert out.lstrip().startswith("digraph") and out.rstrip().endswith("}")
    # each node's higher-priority input dominant, the rest of the chain not
    edges = re.findall(r'"([^"]+)" -> "([^"]+)" \[label="((?:non-)?dominant)"\]', out)
    assert edges == [
        ("hhcn.1", ORDER[0], "dominant"),
        ("hhcn.1", "hhcn.2", "non-dominant"),
        ("hhcn.2", ORDER[1], "dominant"),
        ("hhcn.2", "hhcn.3", "non-dominant"),
        ("hhcn.3", ORDER[2], "dominant"),
        ("hhcn.3", ORDER[3], "non-dominant"),
    ]


def test_tree_of_one_task_and_an_unknown_task() -> None:
    code, out = run("tree", MISSION, "--task", "learn_x")
    assert code == 0 and "target_following" in out
    code, out = run("tree", MISSION, "--task", "learn_z")
    assert code == 2
    assert "learn_x" in out or "learn_yaw" in out  # did you mean
    assert "Traceback" not in out


def test_tree_of_an_invalid_mission_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(Path(MISSION).read_text().replace("alpha: 0.1", "alpha: fast", 1))
    code, out = run("tree", str(bad))
    assert code == 2 and "sonql.alpha" in out and "Traceback" not in out


def test_version() -> None:
    from missionkit import __version__

    code, out = run("--version")
    assert code == 0 and out.strip() == f"missionkit {__version__}"
