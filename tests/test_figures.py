"""``missionkit plot`` and the figures behind it: what each figure draws is read back from
the figure objects and checked against the run's own files."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from matplotlib.colors import to_hex
from test_cli_run import invoke, summary

from missionkit.figures import (
    CURVE_WINDOW,
    POLICY_GRID,
    RUN_COLUMNS,
    RunData,
    UnknownTask,
    converged_at,
    convergence_figure,
    draw_run,
    learning_curve,
    learning_figure,
    policy_figure,
    trajectory_figure,
)
from missionkit.learning import SONQL

YAW, X = "target_following.yaw", "target_following.x"

#: Yaw learns until it converges, then X learns a little, then both hold: a run with a
#: convergence, a DOF that did not converge, and three tasks.
TASKS = [
    {
        "name": "learn_yaw",
        "learn": [YAW],
        "idle": [X],
        "until": [{"converged": {"dof": YAW, "window": 20}}],
        "timeout": 60,
    },
    {"name": "learn_x", "learn": [X], "until": [{"duration": 15.0}]},
    {"name": "hold", "until": [{"duration": 1.5}]},
]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory, make_mission: Any) -> Path:
    root = tmp_path_factory.mktemp("plotted")
    out = root / "run"
    code, output = invoke("run", make_mission(root, TASKS), "--seed", "1", "--out", out, "--quiet")
    assert code == 0, output
    return out


def figure_files(directory: Path) -> set[str]:
    return {p.name for p in directory.iterdir()}


def test_plot_draws_every_figure_of_a_run_into_its_figures_directory(run_dir: Path) -> None:
    code, output = invoke("plot", run_dir)
    assert code == 0, output
    names = {
        "trajectory.png",
        *(
            f"{kind}_{ref}.png"
            for kind in ("learning", "policy", "convergence")
            for ref in (X, YAW)
        ),
    }
    assert figure_files(run_dir / "figures") == names
    for name in names:
        data = (run_dir / "figures" / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
        assert str(run_dir / "figures" / name) in output.replace("\n", "")


def test_drawing_a_run_again_gives_the_same_files(run_dir: Path, tmp_path: Path) -> None:
    for fmt in ("png", "svg", "pdf"):
        first, second = tmp_path / f"a{fmt}", tmp_path / f"b{fmt}"
        for out in (first, second):
            code, output = invoke("plot", run_dir, "--out", out, "--format", fmt)
            assert code == 0, output
        assert figure_files(first) == figure_files(second)
        assert all(p.suffix == f".{fmt}" for p in first.iterdir())
        for name in figure_files(first):
            assert (first / name).read_bytes() == (second / name).read_bytes(), name


def test_the_convergence_curve_counts_iterations_as_the_summary_does(run_dir: Path) -> None:
    run = RunData.read(run_dir)
    learning = summary(run_dir)["learning"]
    for ref in (X, YAW):
        curve = learning_curve(run, ref)
        assert curve.size == learning[ref]["learning_iterations"] > CURVE_WINDOW
        assert converged_at(curve) == learning[ref]["iterations_to_converge"]
    assert learning[YAW]["iterations_to_converge"] is not None  # yaw's task ended on it
    rewards = [
        float(r)
        for r, m in zip(run.columns[f"{YAW}.reward"], run.columns[f"{YAW}.mode"], strict=True)
        if m == "learning" and r
    ]
    assert learning_curve(run, YAW)[-1] == pytest.approx(np.mean(rewards[-CURVE_WINDOW:]))


def test_the_curve_starts_over_where_a_retry_relearns(write_mission: Any, tmp_path: Path) -> None:
    learn = {**TASKS[0], "timeout": 6.5, "retries": 1, "relearn": True}
    out = tmp_path / "run"
    invoke("run", write_mission([learn]), "--out", out, "--quiet")
    s = summary(out)
    assert [t["attempt"] for t in s["tasks"]] == [1, 2]  # the first timed out
    assert s["learning"][YAW]["relearned"] == 1
    run = RunData.read(out)
    learned_rows = sum(
        1
        for m, r in zip(run.columns[f"{YAW}.mode"], run.columns[f"{YAW}.reward"], strict=True)
        if m == "learning" and r
    )
    curve = learning_curve(run, YAW)
    assert curve.size == s["learning"][YAW]["learning_iterations"] < learned_rows


def test_the_trajectory_draws_a_task_alone(run_dir: Path) -> None:
    run = RunData.read(run_dir)
    rows = run.rows_of("learn_x")
    fig = trajectory_figure(run, "learn_x")
    lines = {line.get_label(): line for line in fig.axes[0].lines}
    assert set(lines) >= {"learn_x", "target", "target start", "vehicle start", "vehicle end"}
    assert "learn_yaw" not in lines and "hold" not in lines
    vehicle = lines["learn_x"]
    # east right, north up; the task's rows and the next task's first point
    assert np.array_equal(vehicle.get_xdata(), run.floats("y")[rows[0] : rows[-1] + 2])
    assert np.array_equal(vehicle.get_ydata(), run.floats("x")[rows[0] : rows[-1] + 2])
    assert np.array_equal(lines["target"].get_ydata(), run.floats("target_x")[rows])
    # the 4.5 m tank's wall and where the 0.6 m repulsion begins
    radii = sorted(p.get_radius() for p in fig.axes[0].patches)
    assert radii == pytest.approx([2.25 - 0.6, 2.25])


def test_the_learning_figure_shows_the_proposed_and_the_coordinated_action(run_dir: Path) -> None:
    run = RunData.read(run_dir)
    fig = learning_figure(run, X)
    state, action, active, reward = fig.axes
    behaviors = ["wall_avoidance", "teleoperation", "target_following", "target_recovery"]
    assert [line.get_label() for line in active.lines] == behaviors  # the priority order
    for line, name in zip(active.lines, behaviors, strict=True):
        assert np.array_equal(line.get_ydata(), run.floats(f"{name}.activation"))
    by_label = {line.get_label(): line for line in action.lines}
    assert np.array_equal(
        by_label["target_following action"].get_ydata(),
        run.floats("target_following.x"),
        equal_nan=True,
    )
    assert np.array_equal(
        by_label["coordinated action"].get_ydata(), run.floats("coordinated.x"), equal_nan=True
    )
    explored = sum(v == "1" for v in run.columns[f"{X}.explore"])
    assert explored > 0 and len(by_label["exploratory"].get_xdata()) == explored
    assert [line.get_label() for line in state.lines] == ["f_x", "df_x"]
    # the target out of view for a while: no state then, a gap rather than the row's value
    run.columns["target_seen"][10:20] = ["0"] * 10
    unseen = run.floats("target_seen") == 0
    f_x = learning_figure(run, X).axes[0].lines[0].get_ydata()
    assert np.isnan(f_x[unseen]).all() and unseen.sum() == 10
    assert np.array_equal(f_x[~unseen], run.floats(f"{X}.s0")[~unseen])
    # the reward region of the mission, shaded on f_x's axes
    spans = [p.get_extents() for p in state.patches]
    assert len(spans) >= 1
    assert len(reward.lines[0].get_ydata()) == len(run)


def test_the_policy_map_is_the_learners_greedy_action() -> None:
    learner = SONQL.from_settings(state_dim=2, seed=5)
    rng = np.random.default_rng(0)
    for _ in range(30):
        s = rng.uniform(-1, 1, 2)
        learner.observe(s, float(rng.uniform(-1, 1)), float(rng.choice([-1, 0, 1])), s * 0.9)
    learner.learn(200)
    fig = policy_figure(learner, "b.d", ["f", "df"])
    mesh = fig.axes[0].collections[0]
    values = np.asarray(mesh.get_array()).reshape(POLICY_GRID, POLICY_GRID)
    axis = np.linspace(-1, 1, POLICY_GRID)  # the samples lie in the camera's -1..1
    for i, j in rng.integers(0, POLICY_GRID, (25, 2)):
        assert values[j, i] == learner.greedy_action([axis[i], axis[j]])  # row: the 2nd
    assert len(set(values.ravel().tolist())) > 1  # not one colour
    one = SONQL.from_settings(state_dim=1, seed=2)
    one.observe([0.2], 0.5, 1.0, [0.1])
    line = policy_figure(one, "b.d", ["f"]).axes[0].lines[0]
    for s, a in zip(line.get_xdata()[::10], line.get_ydata()[::10], strict=True):
        assert a == one.greedy_action([s])


def test_several_runs_draw_their_convergence_side_by_side(
    run_dir: Path, make_mission: Any, tmp_path: Path
) -> None:
    other = tmp_path / "other"
    code, output = invoke(
        "run", make_mission(tmp_path, TASKS), "--seed", "2", "--out", other, "--quiet"
    )
    assert code == 0, output
    out = tmp_path / "figs"
    code, output = invoke("plot", run_dir, other, "--out", out)
    assert code == 0, output
    assert figure_files(out) == {f"convergence_{X}.png", f"convergence_{YAW}.png"}
    assert "note:" not in output
    renamed = tmp_path / "renamed"  # the same run, said to be another mission's
    shutil.copytree(other, renamed)
    text = (renamed / "mission.yaml").read_text(encoding="utf-8")
    name = yaml.safe_load(text)["name"]
    (renamed / "mission.yaml").write_text(text.replace(f"name: {name}", "name: another", 1))
    code, output = invoke("plot", run_dir, renamed, "--out", tmp_path / "figs2")
    assert code == 0 and f"note: the runs are of 2 missions: {name}, another" in output
    runs = [RunData.read(run_dir), RunData.read(other)]
    curves = [learning_curve(r, YAW) for r in runs]
    lines = {line.get_label(): line for line in convergence_figure(runs, YAW).axes[0].lines}
    average = lines["average of 2 (each held at its last mean once it stops)"].get_ydata()
    short, long = sorted(curves, key=len)
    assert len(short) < len(long) and len(average) == len(long)  # to the longest run's end
    held = np.concatenate([short, np.full(len(long) - len(short), short[-1])])
    assert average == pytest.approx((held + long) / 2)  # the shorter held at its last mean
    assert {"seed 1", "seed 2"} <= set(lines)


def test_a_run_cut_short_is_drawn_from_what_it_wrote(run_dir: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut"
    shutil.copytree(run_dir, cut, ignore=shutil.ignore_patterns("figures"))
    (cut / "summary.json").unlink()  # killed before it was written
    text = (cut / "telemetry.csv").read_text(encoding="utf-8")
    (cut / "telemetry.csv").write_text(text[: len(text) // 2], encoding="utf-8")  # a row cut
    code, output = invoke("plot", cut)
    assert code == 0, output
    assert "trajectory.png" in figure_files(cut / "figures")
    assert RunData.read(cut).label() == "cut"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        ("missing", "does not exist"),
        ("empty", "no telemetry.csv: not a run"),
        ("sweep", "a sweep that kept its runs' summaries only"),
        ("not_csv", "not the telemetry of a run of missionkit"),
    ],
)
def test_plot_of_something_else_exits_2(tmp_path: Path, make: str, message: str) -> None:
    target = tmp_path / "x"
    if make != "missing":
        target.mkdir()
    if make == "sweep":
        (target / "summaries.jsonl").write_text(json.dumps({"seed": 0}) + "\n", encoding="utf-8")
    if make == "not_csv":
        (target / "telemetry.csv").write_text("a,b\n1,2\n", encoding="utf-8")
    code, output = invoke("plot", target)
    assert code == 2
    assert message in output


def test_plot_of_a_task_the_run_did_not_run_exits_2(run_dir: Path, tmp_path: Path) -> None:
    code, output = invoke("plot", run_dir, "--task", "follow", "--out", tmp_path / "f")
    assert code == 2
    assert (
        f"{run_dir}: --task: the run has no task 'follow' (it ran: learn_yaw, learn_x, hold)"
        in (" ".join(output.split()))
    )
    assert not (tmp_path / "f").exists()


def test_draw_run_refuses_a_task_the_run_did_not_run(run_dir: Path, tmp_path: Path) -> None:
    """From Python as from the CLI: a typo drew empty axes into seven files."""
    run = RunData.read(str(run_dir))  # a path as a string, too
    with pytest.raises(UnknownTask, match="has no task 'follow_circel' \\(it ran: learn_yaw"):
        draw_run(run, str(tmp_path / "f"), task="follow_circel")
    with pytest.raises(UnknownTask, match="'learn_xx' \\(did you mean 'learn_x'\\?\\)"):
        draw_run(run, str(tmp_path / "f"), task="learn_xx")
    assert not (tmp_path / "f").exists()
    assert draw_run(run, str(tmp_path / "f"), task="learn_yaw")[0].parent == tmp_path / "f"
    assert draw_run(str(run_dir), tmp_path / "g", task="learn_yaw")  # the directory will do


def test_a_tasks_figures_go_apart_from_the_whole_runs(run_dir: Path, tmp_path: Path) -> None:
    import shutil

    run = shutil.copytree(run_dir, tmp_path / "run")
    assert invoke("plot", run)[0] == 0
    whole = {p.name: p.read_bytes() for p in (run / "figures").glob("*.png")}
    code, output = invoke("plot", run, "--task", "hold")
    assert code == 0, output
    assert {p.name for p in (run / "figures" / "hold").iterdir()} <= set(whole)
    assert (run / "figures" / "hold" / "trajectory.png").is_file()
    assert {p.name: p.read_bytes() for p in (run / "figures").glob("*.png")} == whole


def test_plot_of_several_runs_takes_no_task(run_dir: Path, tmp_path: Path) -> None:
    code, output = invoke("plot", run_dir, run_dir, "--task", "hold", "--out", tmp_path / "f")
    assert code == 2
    assert "--task: draws one run's part" in output


def test_plot_into_a_place_it_cannot_write_exits_2(run_dir: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory", encoding="utf-8")
    code, output = invoke("plot", run_dir, "--out", blocker / "figures")
    assert code == 2
    assert "cannot write" in output


def test_plot_of_a_run_with_a_damaged_checkpoint_exits_2(run_dir: Path, tmp_path: Path) -> None:
    damaged = tmp_path / "damaged"
    shutil.copytree(run_dir, damaged, ignore=shutil.ignore_patterns("figures"))
    (damaged / "weights" / f"{X}.pt").write_bytes(b"not a checkpoint")
    code, output = invoke("plot", damaged)
    assert code == 2
    assert f"{damaged}: cannot draw: " in output.replace("\n", "")


def test_a_box_tank_is_drawn_as_its_rectangle(run_dir: Path) -> None:
    run = RunData.read(run_dir)
    run.mission["world"]["tank"] = {"shape": "box", "length": 6.0, "width": 4.0, "depth": 2.0}
    patches = trajectory_figure(run).axes[0].patches
    # north (x, the length) up, east (y, the width) right; the repulsion 0.6 m inside
    widths = sorted(p.get_width() for p in patches)  # type: ignore[attr-defined]
    heights = sorted(p.get_height() for p in patches)  # type: ignore[attr-defined]
    assert widths == pytest.approx([4.0 - 1.2, 4.0]) and heights == pytest.approx([6.0 - 1.2, 6.0])


@pytest.mark.parametrize(
    "tank",
    [
        {"shape": "cylinder", "diameter": 4.0, "depth": 2.0},
        {"shape": "box", "length": 6.0, "width": 4.0, "depth": 2.0},
    ],
)
def test_a_repulsion_that_acts_everywhere_draws_no_line_of_where_it_starts(
    run_dir: Path, tank: dict[str, Any]
) -> None:
    """Its line was a circle of radius 2 - 1e9 m, whose dashes had not been drawn after
    half an hour (found by fuzzing the missions' fields)."""
    run = RunData.read(run_dir)
    run.mission["world"]["tank"] = tank
    run.mission["behaviors"]["wall_avoidance"]["influence_distance"] = 1e9
    (tank_patch,) = trajectory_figure(run).axes[0].patches
    assert tank_patch.get_linestyle() == "solid"
    run.mission["behaviors"]["wall_avoidance"]["influence_distance"] = 2.0  # the center only
    assert len(trajectory_figure(run).axes[0].patches) == 1
    run.mission["behaviors"]["wall_avoidance"]["influence_distance"] = 1.9
    assert len(trajectory_figure(run).axes[0].patches) == 2


def test_a_vehicle_that_changes_depth_gets_its_depths_below(run_dir: Path) -> None:
    run = RunData.read(run_dir)
    assert len(trajectory_figure(run).axes) == 1  # URIS holds its depth
    run.columns["z"] = [f"{0.3 + 0.01 * (i % 80):.3f}" for i in range(len(run))]  # ODIN's dives
    _, depth = trajectory_figure(run).axes
    lines = {line.get_label(): line for line in depth.lines}
    assert np.array_equal(lines["vehicle"].get_ydata(), run.floats("z"))
    assert np.array_equal(lines["target"].get_ydata(), run.floats("target_z"))
    assert depth.get_ylim() == (1.2, 0.0)  # the tank's depth, down


@pytest.mark.parametrize(
    ("header", "missing"),
    [
        ("t,task,x", "missing columns: y, z, target_x, target_y, target_z"),
        ("telemetry without one", f"missing column: {YAW}.mean20"),
    ],
)
def test_plot_of_a_telemetry_missing_columns_names_them_and_exits_2(
    run_dir: Path, tmp_path: Path, header: str, missing: str
) -> None:
    damaged = tmp_path / "damaged"
    shutil.copytree(run_dir, damaged, ignore=shutil.ignore_patterns("figures"))
    csv = damaged / "telemetry.csv"
    if header.startswith("t,"):
        csv.write_text(f"{header}\n1,2,3\n", encoding="utf-8")
    else:  # a learned DOF's column gone, the run's others all there
        lines = [row.split(",") for row in csv.read_text(encoding="utf-8").splitlines()]
        gone = lines[0].index(f"{YAW}.mean20")
        csv.write_text("".join(",".join(r[:gone] + r[gone + 1 :]) + "\n" for r in lines))
    code, output = invoke("plot", damaged)
    assert code == 2
    assert f"{csv}: not the telemetry of a run of missionkit ({missing})" in output
    assert not (damaged / "figures").exists()  # refused before drawing anything


def test_several_runs_that_learned_nothing_say_so_and_exit_2(
    make_mission: Any, tmp_path: Path
) -> None:
    hold = tmp_path / "hold"
    code, output = invoke("run", make_mission(tmp_path, [TASKS[2]]), "--out", hold, "--quiet")
    assert code == 0, output
    assert RunData.read(hold).learned  # sonql DOFs in the telemetry, but no iteration
    code, output = invoke("plot", hold, hold, "--out", tmp_path / "figs")
    assert code == 2
    text = " ".join(output.split())
    assert "the runs: cannot draw: several runs, or a sweep's, draw only the convergence" in text
    assert "these 2 runs learned none (no learning iteration)" in text
    assert not (tmp_path / "figs").exists()


def test_a_run_stopped_at_once_is_drawn_without_empty_legends(
    run_dir: Path, tmp_path: Path
) -> None:
    empty = tmp_path / "empty"
    shutil.copytree(run_dir, empty, ignore=shutil.ignore_patterns("figures", "weights"))
    header = (run_dir / "telemetry.csv").read_text(encoding="utf-8").splitlines()[0]
    (empty / "telemetry.csv").write_text(header + "\n", encoding="utf-8")
    run = RunData.read(empty)
    assert len(run) == 0 and set(RUN_COLUMNS) <= set(run.columns)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib warns of a legend with nothing in it
        trajectory = trajectory_figure(run)
        state, _, _, reward = learning_figure(run, X).axes
        code, output = invoke("plot", empty)
    assert code == 0, output
    assert trajectory.axes[0].get_legend() is None  # nothing was drawn, nothing named
    assert state.get_legend() is not None  # its variables named, if without values
    # no reward at all: the papers' -1..1 and a word, not the threshold close up
    assert reward.get_ylim() == (-1.05, 1.05)
    assert [text.get_text() for text in reward.texts] == ["no reward in these steps"]


#: The yaw learned a little, then a check that cannot succeed and sends the mission back
#: to it twice: each task has three passes, the other's between.
PASSES = [
    {"name": "learn_yaw", "learn": [YAW], "idle": [X], "until": [{"duration": 3.0}]},
    {
        "name": "check",
        "until": [{"wall_distance_below": 0.05}],
        "timeout": 1.5,
        "on_failure": {"restart_from": "learn_yaw", "times": 2},
    },
]


def test_a_task_run_several_times_is_drawn_pass_by_pass(make_mission: Any, tmp_path: Path) -> None:
    out = tmp_path / "run"
    code, output = invoke("run", make_mission(tmp_path, PASSES), "--out", out, "--quiet")
    assert code == 1, output  # the check fails every time
    run = RunData.read(out)
    passes = [s for s in run.tasks() if s.name == "check"]
    assert len(passes) == 3
    rows = run.rows_of("check")
    t_of = run.floats("t")
    t = t_of[rows]
    # a frame seen alone between unseen ones, in the second pass
    second = slice(passes[1].start, passes[1].stop)
    alone = passes[1].start + 2
    run.columns["target_seen"][second] = ["0"] * (second.stop - second.start)
    run.columns["target_seen"][alone] = "1"
    run.columns[f"{YAW}.reward"] = [""] * len(run)  # and no reward in the task
    state, action, active, reward = learning_figure(run, YAW, "check").axes
    for line in [*state.lines, *action.lines, *active.lines, reward.lines[1]]:
        x = np.asarray(line.get_xdata(), dtype=float)
        # a break (NaN) where each pass ends and the next begins, the passes' rows between
        assert np.isnan(x).sum() == 2, line.get_label()
        assert np.array_equal(x[~np.isnan(x)], t)
        breaks = np.flatnonzero(np.isnan(x))
        assert list(breaks) == [
            passes[0].stop - passes[0].start,
            len(x) - (passes[2].stop - passes[2].start) - 1,
        ]
    activation = np.asarray(active.lines[0].get_ydata(), dtype=float)
    assert np.array_equal(
        activation[~np.isnan(activation)], run.floats("wall_avoidance.activation")[rows]
    )
    # the frame seen alone: a dot of each state variable's color, where a line draws nothing
    assert len(state.collections) == len(state.lines) == 2
    for i, (line, dots) in enumerate(zip(state.lines, state.collections, strict=True)):
        at = np.asarray(dots.get_offsets())
        in_second = at[(at[:, 0] >= t_of[second.start]) & (at[:, 0] < t_of[second.stop])]
        assert in_second.tolist() == [[t_of[alone], run.floats(f"{YAW}.s{i}")[alone]]]
        color = np.asarray(dots.get_facecolor())[0]
        assert to_hex(tuple(color)) == to_hex(line.get_color())
    # each pass shaded: other tasks ran in the gaps
    assert len(active.patches) == 3
    assert reward.get_ylim() == (-1.05, 1.05)
    assert [text.get_text() for text in reward.texts] == ["no reward in these steps"]
    target = {line.get_label(): line for line in trajectory_figure(run, "check").axes[0].lines}
    assert np.isnan(np.asarray(target["target"].get_xdata(), dtype=float)).sum() == 2
    code, output = invoke("plot", out, "--task", "check", "--out", tmp_path / "figs")
    assert code == 0, output
