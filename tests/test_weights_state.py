"""``--weights`` and the state's names: a checkpoint records which variables its network
was trained on, and a mission that feeds it others (even the same number, swapped) is
refused; a checkpoint of an older missionkit, without the names, still loads."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest
import torch
from test_cli_run import invoke
from test_runner import LEARN_YAW, YAW

from missionkit.learning.sonql import SONQL, SONQLSettings

LEARNED = ["target_following.x", YAW]
SWAPPED = "behaviors.target_following.dofs.yaw.state=[df_y, f_y]"
SHORTER = "behaviors.target_following.dofs.yaw.state=[f_y]"


@pytest.fixture(scope="module")
def converged(tmp_path_factory: pytest.TempPathFactory, make_mission: Any) -> dict[str, Path]:
    """A run that learned yaw until it converged; its mission, its directory, and a copy of
    its checkpoints as an older missionkit wrote them (no state names)."""
    root = tmp_path_factory.mktemp("converged")
    path = make_mission(root, LEARN_YAW)
    first = root / "first"
    code, output = invoke("run", path, "--seed", "7", "--out", first, "--quiet")
    assert code == 0, output
    old = root / "old" / "weights"
    old.mkdir(parents=True)
    for ref in LEARNED:
        obj = torch.load(first / "weights" / f"{ref}.pt", weights_only=True)
        del obj["state"]
        torch.save(obj, old / f"{ref}.pt")
    return {"path": path, "dir": first, "old": old.parent}


def test_a_checkpoint_names_its_state_beside_its_settings(converged: dict[str, Path]) -> None:
    f = converged["dir"] / "weights" / f"{YAW}.pt"
    obj = torch.load(f, weights_only=True)
    assert obj["state"] == ["f_y", "df_y"]
    # not among the settings: an older missionkit's from_dict would refuse the key
    assert "state" not in obj["settings"]
    assert set(obj["settings"]) <= {f.name for f in dataclasses.fields(SONQLSettings)}
    assert SONQL.load(f).settings.state == ("f_y", "df_y")


def test_swapped_state_names_exit_2_naming_both(converged: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ("run", converged["path"], "--out", out, "--weights", converged["dir"], "--quiet")
    code, output = invoke(*args, "--set", SWAPPED)
    assert code == 2, output
    assert f"--weights: {YAW}: " in output
    assert "does not fit: state [f_y, df_y] (wanted [df_y, f_y])" in output
    assert not out.exists()
    code, output = invoke(*args, "--set", SHORTER)
    assert code == 2, output
    assert "state_dim 2 (wanted 1), state [f_y, df_y] (wanted [f_y])" in output


@pytest.mark.parametrize("which", ["named", "old"])
def test_a_fitting_checkpoint_skips_the_converged_learning(
    converged: dict[str, Path], tmp_path: Path, which: str
) -> None:
    """The mission's own state (or a checkpoint that cannot say): loaded, and the yaw that
    converged before converges again within a window of rewards and a few steps."""
    weights = converged["dir"] if which == "named" else converged["old"]
    out = tmp_path / "run"
    args = ("run", converged["path"], "--seed", "7", "--out", out, "--weights", weights)
    code, output = invoke(*args, "--quiet")
    assert code == 0, output
    saved = SONQL.load(out / "weights" / f"{YAW}.pt")  # written with the mission's names
    assert saved.settings.state == ("f_y", "df_y")
    s = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    first = json.loads((converged["dir"] / "summary.json").read_text(encoding="utf-8"))
    assert s["tasks"][0]["outcome"] == "success" and "converged" in s["tasks"][0]["reason"]
    assert s["steps"] < first["steps"] and s["steps"] <= 60


def test_an_old_checkpoint_is_checked_on_its_state_dim_alone(
    converged: dict[str, Path], tmp_path: Path
) -> None:
    args = ("run", converged["path"], "--weights", converged["old"], "--quiet")
    code, output = invoke(*args, "--out", tmp_path / "a", "--set", SHORTER)
    assert code == 2, output
    assert "does not fit: state_dim 2 (wanted 1)" in output and "state [" not in output
    # swapped names it cannot tell from the right ones: it loads, as it always did
    code, output = invoke(*args, "--out", tmp_path / "b", "--set", SWAPPED)
    assert code == 0, output


def test_state_names_are_settings_of_the_network(tmp_path: Path) -> None:
    named = SONQLSettings(state=["f_y", "df_y"])
    assert named.state == ("f_y", "df_y") and hash(named)
    assert named.to_dict()["state"] == ["f_y", "df_y"]
    assert SONQLSettings.from_dict(named.to_dict()) == named
    assert "state" not in SONQLSettings().to_dict()  # unnamed: written as before
    with pytest.raises(ValueError, match=r"state must name 2 variable\(s\), got \[f_y\]"):
        SONQLSettings(state=["f_y"])
    path = SONQL(named).save(tmp_path / "yaw.pt")
    swapped = dataclasses.replace(named, state=("df_y", "f_y"))
    with pytest.raises(ValueError, match=r"state \[f_y, df_y\] \(wanted \[df_y, f_y\]\)"):
        SONQL.load(path, swapped)
    # either side unnamed: nothing to compare but the number of variables
    assert SONQL.load(path, SONQLSettings()).settings.state is None
    unnamed = SONQL(SONQLSettings()).save(tmp_path / "old.pt")
    assert SONQL.load(unnamed, swapped).settings == swapped
    assert SONQL.load(unnamed).settings.state is None
