"""SONQL learner and its sample database (REFERENCE §3, §5).

The last tests are the acceptance test: with the papers' parameters the learner must
learn a 1-D regulation task through a lagged velocity command within 300 iterations.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from missionkit.learning import SONQL, LearnerDiverged, SampleDatabase, SONQLSettings, sonql

State = np.ndarray
Policy = Callable[[State], float]


def far_apart_samples(n: int) -> list[tuple[list[float], float, float, list[float]]]:
    """n samples pairwise >= 0.05 apart in (s, a, r) space."""
    ps = np.linspace(-1.0, 1.0, n)
    return [([float(p), 0.0], float(-p), 0.0, [float(p), 0.1]) for p in ps]


def fill(agent: SONQL, n: int = 30, seed: int = 0) -> None:
    """Observe n random samples (enough for learning to move the weights)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        s = rng.uniform(-1, 1, 2)
        agent.observe(
            s, float(rng.choice(agent.actions)), float(rng.integers(-1, 2)), rng.uniform(-1, 1, 2)
        )


GRID = np.stack(np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 9)), -1).reshape(-1, 2)
GRID_A = np.resize(np.linspace(-1, 1, 7), len(GRID))


# ---------------------------------------------------------------------------- database
def test_database_density_removes_near_samples_and_keeps_far_ones() -> None:
    db = SampleDatabase(state_dim=2, capacity=10, density=0.1)
    db.add([0.0, 0.0], 0.0, 1.0, [0.1, 0.0])
    db.add([0.5, 0.0], 0.0, 1.0, [0.5, 0.0])  # far in s
    db.add([0.0, 0.0], 0.0, 0.0, [0.0, 0.0])  # same s, a but r differs by 1: far
    assert len(db) == 3
    # Near the first sample in (s, a, r) (distance 0.05); s_next does not count.
    removed = db.add([0.03, 0.0], 0.04, 1.0, [-0.9, 0.9])
    assert removed == 1
    assert len(db) == 3
    assert db.sequence.tolist() == [1, 2, 3]  # oldest first, the new one last
    np.testing.assert_array_equal(db.states[-1], [0.03, 0.0])
    np.testing.assert_array_equal(db.next_states[-1], [-0.9, 0.9])
    assert db.actions[-1] == 0.04 and db.rewards[-1] == 1.0
    # One sample can replace several at once; exactly at the density it is kept.
    db2 = SampleDatabase(1, 10, 0.5)
    for x in (0.0, 0.2, -0.2, 0.5):
        db2.add([x], 0.0, 0.0, [x])
    assert len(db2) == 2  # 0.2 replaced 0.0, -0.2 is 0.4 from 0.2: replaced it too
    db2.add([0.0], 0.0, 0.0, [0.0])
    assert db2.states[:, 0].tolist() == [0.5, 0.0]  # 0.5 is exactly 0.5 away: kept
    assert db2.replaced == 3 and db2.added == 5


def test_database_cap_drops_oldest() -> None:
    db = SampleDatabase(state_dim=1, capacity=3, density=0.0)
    for i in range(5):
        db.add([float(i)], 0.0, 0.0, [float(i)])
    assert len(db) == 3
    assert db.sequence.tolist() == [2, 3, 4]
    assert db.states[:, 0].tolist() == [2.0, 3.0, 4.0]
    assert db.evicted == 2
    # Density 0 keeps even identical samples (a plain FIFO).
    db.add([4.0], 0.0, 0.0, [4.0])
    assert db.states[:, 0].tolist() == [3.0, 4.0, 4.0]


@pytest.mark.parametrize(
    ("s", "a", "r", "s2", "match"),
    [
        ([0.0, math.nan], 0.0, 0.0, [0.0, 0.0], "state must be finite"),
        ([0.0, 0.0], 0.0, math.inf, [0.0, 0.0], "reward must be finite"),
        ([0.0, 0.0], math.nan, 0.0, [0.0, 0.0], "action must be finite"),
        ([0.0, 0.0], 0.0, 0.0, [0.0, -math.inf], "next state must be finite"),
        ([0.0], 0.0, 0.0, [0.0, 0.0], "state must have 2"),
        ([0.0, 0.0], "x", 0.0, [0.0, 0.0], "action must be a number"),
    ],
)
def test_bad_samples_raise_and_change_nothing(
    s: list[float], a: object, r: float, s2: list[float], match: str
) -> None:
    agent = SONQL.from_settings(seed=0)
    agent.observe([0.5, 0.5], 0.0, 1.0, [0.5, 0.5])
    with pytest.raises(ValueError, match=match):
        agent.observe(s, a, r, s2)  # type: ignore[arg-type]
    assert len(agent.database) == 1 and agent.iterations == 1


def sample_rows(width: int, most: int) -> st.SearchStrategy[list[list[float]]]:
    """Lists of database rows of ``width`` values in [-1, 1]."""
    row = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * width).map(list)
    return st.lists(row, min_size=1, max_size=most)


CAPACITIES = st.integers(1, 12)
DENSITIES = st.sampled_from([0.0, 0.1, 0.4])


@settings(max_examples=40, deadline=None)
@given(sample_rows(4, 60), CAPACITIES, DENSITIES)
def test_database_invariants(rows: list[list[float]], capacity: int, density: float) -> None:
    """Stored samples stay pairwise >= density apart, capped, newest last, oldest first."""
    db = SampleDatabase(state_dim=1, capacity=capacity, density=density)
    for i, (s, a, r, s2) in enumerate(rows):
        db.add([s], a, r, [s2])
        assert 1 <= len(db) <= capacity
        assert db.sequence[-1] == i
        assert (np.diff(db.sequence) > 0).all()
        key = db.matrix[:, :3]
        d = np.sqrt(((key[:, None, :] - key[None, :, :]) ** 2).sum(-1))
        assert (d[~np.eye(len(db), dtype=bool)] >= density).all()


def squared_distance(p: list[float], q: list[float]) -> float:
    total = 0.0
    for x, y in zip(p, q, strict=True):
        total += (x - y) * (x - y)
    return total


@settings(max_examples=40, deadline=None)
@given(sample_rows(6, 80), CAPACITIES, DENSITIES)
def test_database_is_the_plain_replacement_rule(
    rows: list[list[float]], capacity: int, density: float
) -> None:
    """The compiled insert against the rule written plainly, sample by sample."""
    db = SampleDatabase(state_dim=2, capacity=capacity, density=density)
    kept: list[tuple[int, list[float]]] = []  # (sequence number, row), oldest first
    replaced = evicted = 0
    for i, row in enumerate(rows):
        near = [k for k in kept if squared_distance(k[1][:4], row[:4]) < density * density]
        kept = [k for k in kept if k not in near]
        replaced += len(near)
        if len(kept) == capacity:
            kept, evicted = kept[1:], evicted + 1
        kept.append((i, row))
        assert db.add(row[:2], row[2], row[3], row[4:]) == len(near)
        assert db.sequence.tolist() == [k[0] for k in kept]
        assert db.matrix.tolist() == [k[1] for k in kept]
    assert (db.replaced, db.evicted, db.added) == (replaced, evicted, len(rows))


def test_database_state_dict_round_trip() -> None:
    db = SampleDatabase(2, 5, 0.1)
    for s, a, r, s2 in far_apart_samples(8):
        db.add(s, a, r, s2)
    back = SampleDatabase.from_state_dict(db.state_dict())
    np.testing.assert_array_equal(back.matrix, db.matrix)
    np.testing.assert_array_equal(back.sequence, db.sequence)
    assert (back.added, back.replaced, back.evicted) == (db.added, db.replaced, db.evicted)


def test_package_import_does_not_import_torch() -> None:
    code = (
        "import sys, missionkit.learning as m; assert 'torch' not in sys.modules;"
        " m.SampleDatabase(2, 3, 0.1); assert 'torch' not in sys.modules;"
        " m.SONQL; assert 'torch' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ---------------------------------------------------------------------------- settings
def test_settings_round_trip_and_validation() -> None:
    agent = SONQL.from_settings(hidden=[6, 3], action_range=[-2, 2], seed=3)
    st_ = agent.settings
    assert st_.hidden == (6, 3) and st_.action_range == (-2.0, 2.0)
    d = st_.to_dict()
    assert d["hidden"] == [6, 3] and d["action_range"] == [-2.0, 2.0]
    assert SONQLSettings.from_dict(d) == st_
    # the batch step, the default, is not written: checkpoints load in versions without it
    assert "update" not in d
    papers = SONQLSettings(update="per_sample")
    assert papers.to_dict()["update"] == "per_sample"
    assert SONQLSettings.from_dict(papers.to_dict()) == papers
    with pytest.raises(ValueError, match="update"):
        SONQLSettings(update="sgd")
    with pytest.raises(ValueError, match="gamma") as info:
        SONQLSettings(gamma=1.0, epsilon=2.0)
    assert "epsilon" in str(info.value)  # every problem in one message
    with pytest.raises(ValueError, match="hidden"):
        SONQLSettings(hidden=())
    with pytest.raises(TypeError):
        SONQL.from_settings(learning_rate=0.1)


def test_numpy_settings_become_plain_values_and_their_checkpoint_loads(tmp_path: Path) -> None:
    """Settings from np.linspace or rng.integers (a parameter study's) are numpy scalars:
    kept so, the checkpoint ``save`` wrote was refused by ``load`` (torch's weights_only)."""
    agent = SONQL.from_settings(
        alpha=np.linspace(0.05, 0.1, 2)[0],
        gamma=np.float32(0.9),
        state_dim=np.int64(2),
        database_size=np.int64(50),
        action_resolution=np.int64(21),
        hidden=np.array([6]),
        seed=np.int64(3),
    )
    st_ = agent.settings
    for name in ("alpha", "gamma", "state_dim", "database_size", "action_resolution", "seed"):
        assert type(getattr(st_, name)) in (int, float), name
    assert st_.hidden == (6,) and type(st_.hidden[0]) is int
    assert st_ == SONQLSettings(alpha=0.05, gamma=float(np.float32(0.9)), seed=3)
    agent.observe([0.0, 0.0], 0.0, 1.0, [0.0, 0.0])
    agent.learn()
    loaded = SONQL.load(agent.save(tmp_path / "np.pt"))
    assert loaded.settings == st_


@pytest.mark.parametrize(
    ("wrong", "message"),
    [
        ({"state_dim": 2.0}, "state_dim must be an integer, got 2.0"),
        ({"database_size": 50.5}, "database_size must be an integer, got 50.5"),
        ({"seed": None}, "seed must be an integer, got None"),
        ({"epsilon": None}, "epsilon must be a number, got None"),
        ({"alpha": "0.1"}, "alpha must be a number, got '0.1'"),
        ({"alpha": True}, "alpha must be a number, got True"),
        ({"hidden": 6}, "hidden must be a list of layer sizes (e.g. [6]), got 6"),
        ({"hidden": "66"}, "hidden must be a list of layer sizes (e.g. [6]), got '66'"),
        ({"hidden": [6.7]}, "hidden must be a list of layer sizes (e.g. [6]), got [6.7]"),
        ({"state": "ab"}, "state must be a list of variable names, got 'ab'"),
        ({"action_range": [-1, 0, 1]}, "two numbers (low, high), got [-1, 0, 1]"),
        ({"action_range": (-1, "1")}, "action_range must be a list of two numbers (low, high)"),
        ({"torch_threads": 1.5}, "torch_threads must be an integer, got 1.5"),
        ({"seed": -1}, "seed must be in [0, 2**63), got -1"),
        ({"seed": 2**70}, f"seed must be in [0, 2**63), got {2**70}"),
    ],
)
def test_settings_of_the_wrong_type_are_said(wrong: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match="invalid SONQL settings") as info:
        SONQL.from_settings(**wrong)
    assert message in str(info.value)


def test_what_is_no_settings_or_size_is_said() -> None:
    with pytest.raises(TypeError, match="settings must be SONQLSettings, got dict"):
        SONQL({"state_dim": 1})  # type: ignore[arg-type]
    for args, message in [
        ((2.7, 50, 0.1), "state_dim must be an integer, got 2.7"),  # it was cut to 2
        ((2, 50.9, 0.1), "capacity must be an integer, got 50.9"),
        ((2, 50, "0.1"), "density must be a number, got '0.1'"),
    ]:
        with pytest.raises(TypeError, match=re.escape(message)):
            SampleDatabase(*args)  # type: ignore[arg-type]
    agent = SONQL.from_settings(seed=1)
    with pytest.raises(ValueError, match=r"state dict without hidden\.0\.weight, "):
        agent.load_state_dict({})


# ---------------------------------------------------------------------------- acting, q
def test_q_is_batched() -> None:
    agent = SONQL.from_settings(seed=1)
    q = agent.q(GRID, GRID_A)
    assert q.shape == (len(GRID),) and q.dtype == np.float64 and np.isfinite(q).all()
    assert agent.q([0.1, 0.2], [0.5]).shape == (1,)
    one = agent.q(GRID[3:4], GRID_A[3:4])
    assert one[0] == pytest.approx(q[3], abs=1e-12)
    assert agent.q_values([0.1, 0.2]).shape == (21,)
    with pytest.raises(ValueError, match="shape"):
        agent.q(np.zeros((4, 3)), np.zeros(4))
    with pytest.raises(ValueError, match="actions"):
        agent.q(np.zeros((4, 2)), np.zeros(3))
    # one state over every action (the q_values of a state), one action over every state
    np.testing.assert_allclose(agent.q([[0.1, 0.2]], agent.actions), agent.q_values([0.1, 0.2]))
    across = agent.q(GRID, 0.5)
    assert across.tolist() == agent.q(GRID, np.full(len(GRID), 0.5)).tolist()
    for bad in ([[math.nan, 0.0]], [[math.inf, 0.0]]):  # act() refuses them: so does q()
        with pytest.raises(ValueError, match="finite"):
            agent.q(bad, [0.0])


def test_learn_and_act_refuse_what_they_cannot_mean() -> None:
    agent = SONQL.from_settings(seed=1)
    agent.observe([0.0, 0.0], 0.0, 1.0, [0.0, 0.0])
    for updates in (-3, 2.7, "3", True):  # were 0, 2 and 3 sweeps, and 1
        with pytest.raises(ValueError, match="updates must be an integer >= 0 or None"):
            agent.learn(updates)  # type: ignore[arg-type]
    assert agent.learn(np.int64(2)) == 2 and agent.learn(0) == 0
    with pytest.raises(ValueError, match="state must be numeric, got None"):
        agent.act(None)  # type: ignore[arg-type]


def test_action_grid() -> None:
    agent = SONQL.from_settings(action_range=(-1.0, 1.0), action_resolution=21)
    np.testing.assert_allclose(agent.actions, np.linspace(-1, 1, 21))
    assert agent.actions[0] == -1.0 and agent.actions[-1] == 1.0
    with pytest.raises(ValueError):
        agent.actions[0] = 5.0  # read-only


def test_epsilon_zero_is_greedy_argmax_of_q() -> None:
    agent = SONQL.from_settings(epsilon=0.0, seed=4)
    fill(agent)
    agent.learn(20)
    rng = np.random.default_rng(0)
    for s in rng.uniform(-1, 1, (25, 2)):
        a, random_ = agent.act_info(s)
        assert not random_ and not agent.last_action_was_random
        qs = agent.q(np.repeat(s[None], 21, 0), agent.actions)
        assert a == agent.actions[int(np.argmax(qs))]
        assert a == agent.greedy_action(s) == agent.act(s, greedy=True)
        assert a in agent.actions


def test_greedy_ties_pick_lowest_index() -> None:
    agent = SONQL.from_settings(seed=0)
    agent.load_state_dict({k: torch.zeros_like(v) for k, v in agent.state_dict().items()})
    assert agent.greedy_action([0.3, -0.2]) == -1.0


def test_epsilon_one_is_random_and_seeded() -> None:
    a1 = SONQL.from_settings(epsilon=1.0, seed=7)
    a2 = SONQL.from_settings(epsilon=1.0, seed=7)
    a3 = SONQL.from_settings(epsilon=1.0, seed=8)
    s = [0.2, 0.0]
    seq1 = [a1.act(s) for _ in range(300)]
    assert a1.last_action_was_random
    assert seq1 == [a2.act(s) for _ in range(300)]
    assert seq1 != [a3.act(s) for _ in range(300)]
    assert set(seq1) <= set(a1.actions.tolist())
    assert len(set(seq1)) == 21  # every grid action shows up
    # greedy=True never explores, whatever epsilon says.
    assert len({a1.act(s, greedy=True) for _ in range(20)}) == 1
    assert not a1.last_action_was_random


def test_act_rejects_bad_state() -> None:
    agent = SONQL.from_settings()
    with pytest.raises(ValueError, match="finite"):
        agent.act([math.nan, 0.0])
    with pytest.raises(ValueError, match="2 element"):
        agent.act([0.0, 0.0, 0.0])


# ---------------------------------------------------------------------------- learning
def autograd_sweep(agent: SONQL) -> dict[str, torch.Tensor]:
    """One sweep as the reference implementation: autograd + plain SGD on 0.5*MSE, over the
    whole database (``batch``) or one sample at a time, in order (``per_sample``)."""
    st_ = agent.settings
    params = {k: v.clone() for k, v in agent.state_dict().items()}
    names = [f"hidden.{i}" for i in range(len(st_.hidden))] + ["output"]

    def net(x: torch.Tensor, p: dict[str, torch.Tensor]) -> torch.Tensor:
        for name in names[:-1]:
            x = torch.tanh(x @ p[f"{name}.weight"].T + p[f"{name}.bias"])
        return (x @ p["output.weight"].T + p["output.bias"]).view(-1)

    db = agent.database
    s = torch.from_numpy(db.states.copy())
    a = torch.from_numpy(db.actions.copy())
    r = torch.from_numpy(db.rewards.copy())
    s2 = torch.from_numpy(db.next_states.copy())
    grid = torch.from_numpy(agent.actions.copy())
    res = len(grid)

    def step(p: dict[str, torch.Tensor], rows: slice) -> dict[str, torch.Tensor]:
        p = {k: v.detach().clone().requires_grad_(True) for k, v in p.items()}
        n = len(r[rows])
        with torch.no_grad():
            xn = torch.cat([s2[rows].repeat_interleave(res, 0), grid.repeat(n)[:, None]], 1)
            target = r[rows] + st_.gamma * net(xn, p).view(n, res).max(1).values
        loss = 0.5 * ((net(torch.cat([s[rows], a[rows, None]], 1), p) - target) ** 2).mean()
        loss.backward()
        return {k: (v - st_.alpha * v.grad).detach() for k, v in p.items()}  # type: ignore[operator]

    if st_.update == "batch":
        return step(params, slice(None))
    for i in range(len(db)):
        params = step(params, slice(i, i + 1))
    return params


@pytest.mark.parametrize("update", ["batch", "per_sample"])
@pytest.mark.parametrize(
    ("hidden", "state_dim", "size"), [([6], 2, 50), ([6], 2, 7), ([4, 3], 3, 20), ([1], 1, 50)]
)
def test_sweep_matches_autograd_reference(
    hidden: list[int], state_dim: int, size: int, update: str
) -> None:
    """Every sweep of a learner acting and observing, several on one database, against
    autograd; the greedy action is one of highest Q under the reference network."""
    agent = SONQL.from_settings(
        hidden=hidden, state_dim=state_dim, database_size=size, density=0.05, seed=4, update=update
    )
    rng = np.random.default_rng(2)
    s = rng.uniform(-1, 1, state_dim)
    for step in range(40):
        a = agent.act(s)
        s2 = np.clip(s + rng.normal(0.0, 0.3, state_dim), -1, 1)
        agent.observe(s, a, float(rng.integers(-1, 2)), s2)
        for _ in range(1 + step % 3):
            expected = autograd_sweep(agent)
            assert agent.learn(1) == 1
            got = agent.state_dict()
            for k, v in expected.items():
                torch.testing.assert_close(got[k], v, rtol=1e-10, atol=1e-12)
        q_ref = reference_q(agent, np.tile(s2, (len(agent.actions), 1)), agent.actions)
        np.testing.assert_allclose(agent.q_values(s2), q_ref, rtol=1e-12, atol=1e-12)
        best = agent.greedy_action(s2)
        assert q_ref[list(agent.actions).index(best)] >= q_ref.max() - 1e-12
        s = s2
    assert agent.sweeps == sum(1 + step % 3 for step in range(40))
    assert math.isfinite(agent.last_loss)


def reference_q(agent: SONQL, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Q from the state dict with plain numpy (tanh hidden layers, linear output)."""
    params = {k: v.numpy() for k, v in agent.state_dict().items()}
    x = np.column_stack([states, actions])
    for i in range(len(agent.settings.hidden)):
        x = np.tanh(x @ params[f"hidden.{i}.weight"].T + params[f"hidden.{i}.bias"])
    return (x @ params["output.weight"].T + params["output.bias"]).reshape(-1)


@pytest.mark.parametrize("scale", [1.0, 40.0, 400.0, 4000.0])
def test_q_over_the_grid_holds_for_large_weights(scale: float) -> None:
    """The grid's factored tanh, and its fallback where exp(2x) could overflow."""
    agent = SONQL.from_settings(hidden=[6], seed=5)
    agent.load_state_dict({k: v * scale for k, v in agent.state_dict().items()})
    for s in np.random.default_rng(3).uniform(-1, 1, (20, 2)):
        q = agent.q_values(s)
        q_ref = reference_q(agent, np.tile(s, (len(agent.actions), 1)), agent.actions)
        np.testing.assert_allclose(q, q_ref, rtol=1e-12, atol=1e-12 * scale)
        assert np.all(np.isfinite(q))


def test_learn_counts_and_empty_database() -> None:
    agent = SONQL.from_settings(sweeps_per_step=7)
    assert agent.learn() == 0 and agent.sweeps == 0  # nothing to learn from yet
    fill(agent, 5)
    assert agent.learn() == 7 and agent.learn(2) == 2 and agent.sweeps == 9
    assert agent.iterations == 5


def run_calls(seed: int) -> tuple[list[float], np.ndarray]:
    agent = SONQL.from_settings(seed=seed)
    rng = np.random.default_rng(99)  # the caller's environment: same for both
    actions = []
    s = np.zeros(2)
    for _ in range(60):
        a = agent.act(s)
        s2 = np.clip(s + rng.normal(0, 0.2, 2), -1, 1)
        agent.observe(s, a, float(rng.integers(-1, 2)), s2)
        agent.learn()
        actions.append(a)
        s = s2
    return actions, agent.q(GRID, GRID_A)


def test_deterministic_mode_is_bit_for_bit_reproducible() -> None:
    acts1, q1 = run_calls(5)
    acts2, q2 = run_calls(5)
    assert acts1 == acts2
    assert np.array_equal(q1, q2)  # bit for bit, not approximately
    acts3, q3 = run_calls(6)
    assert not np.array_equal(q1, q3) and acts3 != acts1


# ---------------------------------------------------------------------------- checkpoints
def test_checkpoint_round_trip_and_continuation(tmp_path: Path) -> None:
    agent = SONQL.from_settings(seed=11, hidden=[6, 3], database_size=20)
    fill(agent, 40)
    agent.learn(15)
    agent.act([0.1, 0.1])
    path = agent.save(tmp_path / "w" / "x.pt")
    assert path.exists()
    back = SONQL.load(path)
    assert back.settings == agent.settings
    assert np.array_equal(back.q(GRID, GRID_A), agent.q(GRID, GRID_A))
    np.testing.assert_array_equal(back.database.matrix, agent.database.matrix)
    assert (back.iterations, back.sweeps, back.last_loss) == (
        agent.iterations,
        agent.sweeps,
        agent.last_loss,
    )
    # Continuing the loaded learner is the same as continuing the original.
    for ag in (agent, back):
        fill(ag, 10, seed=3)
        ag.learn(5)
    assert [agent.act([0.3, 0.0]) for _ in range(30)] == [back.act([0.3, 0.0]) for _ in range(30)]
    assert np.array_equal(back.q(GRID, GRID_A), agent.q(GRID, GRID_A))


def test_checkpoint_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    agent = SONQL.from_settings(seed=1)
    fill(agent)
    path = tmp_path / "ckpt.pt"
    agent.save(path)
    before = path.read_bytes()
    q_before = agent.q(GRID, GRID_A)
    agent.learn(10)

    def broken_save(obj: object, fh: object) -> None:
        fh.write(b"partial garbage")  # type: ignore[attr-defined]
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        agent.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before  # the old checkpoint is untouched
    assert sorted(os.listdir(tmp_path)) == ["ckpt.pt"]  # and no temp file is left
    assert np.array_equal(SONQL.load(path).q(GRID, GRID_A), q_before)
    agent.save(path)  # a good save replaces it
    assert sorted(os.listdir(tmp_path)) == ["ckpt.pt"]
    assert np.array_equal(SONQL.load(path).q(GRID, GRID_A), agent.q(GRID, GRID_A))


def test_load_rejects_other_files(tmp_path: Path) -> None:
    torch.save({"weights": torch.zeros(3)}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not a SONQL checkpoint"):
        SONQL.load(tmp_path / "other.pt")
    (tmp_path / "garbage.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a SONQL checkpoint"):
        SONQL.load(tmp_path / "garbage.pt")
    good = SONQL.from_settings().save(tmp_path / "good.pt")
    (tmp_path / "cut.pt").write_bytes(good.read_bytes()[:200])
    with pytest.raises(ValueError, match="not a SONQL checkpoint"):
        SONQL.load(tmp_path / "cut.pt")
    (tmp_path / "empty.pt").write_bytes(b"")
    with pytest.raises(ValueError, match=r"empty.pt: cannot be read \(it ends too soon\)"):
        SONQL.load(tmp_path / "empty.pt")


def test_load_under_new_settings_keeps_the_network_and_takes_the_rest(tmp_path: Path) -> None:
    """A run started from earlier weights learns under its mission's settings."""
    agent = SONQL.from_settings(seed=11, hidden=[6, 3], database_size=20, epsilon=0.3)
    fill(agent, 40)
    agent.learn(15)
    path = agent.save(tmp_path / "x.pt")
    new = SONQLSettings(
        hidden=(6, 3), database_size=8, density=0.2, epsilon=0.05, action_resolution=5, seed=3
    )
    back = SONQL.load(path, new)
    assert back.settings == new and back.actions.tolist() == [-1.0, -0.5, 0.0, 0.5, 1.0]
    assert np.array_equal(back.q(GRID, GRID_A), agent.q(GRID, GRID_A))
    np.testing.assert_array_equal(back.database.matrix, agent.database.matrix[-8:])  # newest
    assert back.database.capacity == 8 and back.database.density == 0.2
    assert (back.iterations, back.sweeps) == (agent.iterations, agent.sweeps)
    # Exploration is the new seed's, not the checkpoint's.
    fresh = SONQL(new)

    def explored(learner: SONQL) -> list[float | None]:
        picks = [learner.act_info([0.3, 0.0]) for _ in range(200)]
        return [a if random else None for a, random in picks]

    picked = explored(back)
    assert picked == explored(fresh) and any(a is not None for a in picked)
    for key, value in (("hidden", (6,)), ("state_dim", 3), ("action_range", (-0.5, 0.5))):
        with pytest.raises(ValueError, match=f"does not fit: {key}"):
            SONQL.load(path, dataclasses.replace(new, **{key: value}))


# ---------------------------------------------------------------------------- divergence
def assert_sane(agent: SONQL) -> None:
    for v in agent.state_dict().values():
        assert torch.isfinite(v).all()
    for s in GRID[::7]:
        a = agent.act(s)
        assert math.isfinite(a) and a in agent.actions


def test_divergence_guard_with_huge_learning_rate() -> None:
    agent = SONQL.from_settings(alpha=1.0e4, seed=0)
    fill(agent)
    done = agent.learn(100)
    assert agent.diverged and done < 100
    assert "restored" in agent.divergence_reason
    assert_sane(agent)
    with pytest.raises(LearnerDiverged, match="sweep"):
        agent.raise_if_diverged()
    q = agent.q(GRID, GRID_A)
    fill(agent, 5, seed=1)  # observing still works, learning does nothing
    assert agent.learn(10) == 0
    assert np.array_equal(agent.q(GRID, GRID_A), q)


def test_divergence_guard_restores_last_good_weights(monkeypatch: pytest.MonkeyPatch) -> None:
    agent = SONQL.from_settings(seed=3)
    fill(agent)
    agent.learn(4)
    good = agent.state_dict()
    sweeps = agent.sweeps
    real_sweep = sonql.sweep

    def poisoned(data: np.ndarray, w: np.ndarray, *rest: object) -> tuple[float, float, float]:
        _, q_peak, _ = real_sweep(data, w, *rest)
        w[:] = math.nan  # a sweep gone wrong: NaN weights and loss
        return math.nan, q_peak, math.nan

    monkeypatch.setitem(sonql.UPDATES, "batch", poisoned)
    assert agent.learn(3) == 0
    assert agent.diverged and agent.sweeps == sweeps
    for k, v in agent.state_dict().items():
        assert torch.equal(v, good[k])
    assert_sane(agent)
    monkeypatch.undo()
    assert agent.learn(3) == 0  # stopped for good
    assert agent.diverged


def test_diverged_flag_survives_checkpoint(tmp_path: Path) -> None:
    agent = SONQL.from_settings(alpha=1.0e4)
    fill(agent)
    agent.learn(50)
    back = SONQL.load(agent.save(tmp_path / "d.pt"))
    assert back.diverged and back.divergence_reason == agent.divergence_reason
    assert back.learn(5) == 0
    retry = SONQL.load(tmp_path / "d.pt", dataclasses.replace(agent.settings, alpha=0.1))
    assert retry.diverged and retry.learn(5) == 0  # new settings keep the flag


def test_a_learner_that_diverged_learns_again_once_told(monkeypatch: pytest.MonkeyPatch) -> None:
    agent = SONQL.from_settings(seed=3)
    fill(agent)
    agent.learn(4)
    monkeypatch.setitem(sonql.UPDATES, "batch", lambda *a: (math.nan, 0.0, 0.0))  # one bad sweep
    assert agent.learn(1) == 0 and agent.diverged
    monkeypatch.undo()
    agent.clear_divergence()
    assert not agent.diverged and agent.divergence_reason == ""
    assert agent.learn(5) == 5 and not agent.diverged  # from the weights the guard restored


# ---------------------------------------------------------------------------- thread mode
def test_background_thread_learns_and_loses_no_sample() -> None:
    agent = SONQL.from_settings(seed=0, density=0.01, database_size=50)
    q0 = agent.q(GRID, GRID_A)
    samples = far_apart_samples(40)
    agent.start_background(idle_sleep=0.001)
    agent.start_background()  # idempotent
    try:
        assert agent.background_running
        for s, a, r, s2 in samples:
            agent.observe(s, a, r, s2)
            assert math.isfinite(agent.act(s))
            time.sleep(0.001)
        deadline = time.monotonic() + 10.0
        while agent.sweeps < 50 and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        agent.stop_background()
    agent.stop_background()  # idempotent
    assert not agent.background_running
    assert not any(t.name == "sonql-learner" for t in threading.enumerate())
    assert agent.background_error is None
    assert agent.sweeps >= 50
    assert len(agent.database) == 40 and agent.database.sequence.tolist() == list(range(40))
    assert not np.array_equal(agent.q(GRID, GRID_A), q0)
    frozen = agent.sweeps
    time.sleep(0.05)
    assert agent.sweeps == frozen  # really stopped


def test_background_context_manager_and_learn_together() -> None:
    agent = SONQL.from_settings(seed=0)
    fill(agent)
    with agent.background(pause=0.0005) as ag:
        assert ag.background_running
        assert agent.learn(5) == 5  # learn() serializes with the thread: no race
        path_ok = all(math.isfinite(agent.act(s)) for s in GRID[:10])
    assert path_ok and not agent.background_running


def test_save_while_background_runs(tmp_path: Path) -> None:
    agent = SONQL.from_settings(seed=0)
    fill(agent)
    with agent.background():
        time.sleep(0.02)
        path = agent.save(tmp_path / "bg.pt")
    back = SONQL.load(path)
    assert np.isfinite(back.q(GRID, GRID_A)).all()
    assert back.sweeps <= agent.sweeps


# ---------------------------------------------------------------------------- acceptance
class Regulation1D:
    """A 1-D regulation task like the papers' target following, through a lagged actuator.

    State ``(p, dp)``: p is the normalized target position in [-1, 1] (the camera's
    field of view: clipped there, and the motion stops at the edge), dp its Euler
    derivative scaled by 10 so that it also spans [-1, 1]. The action is a velocity
    command that the vehicle only follows with a lag (v += 0.5 (a - v)), so the effect
    of an action shows over several steps. Reward from the papers' yaw table: 1 for
    |p| < 0.2, 0 for |p| < 0.4, else -1. Episodes restart at a random position every 40
    steps (the continuing task's samples stay valid across a restart).

    What it demands: finding, from rewards alone, which way to push in every part of
    the state space (a wrong push at an edge pins the target there for good). The lag is
    mild: a bang-bang "push toward 0" also passes, so it does not demand damping.
    """

    def __init__(self, seed: int, episode: int = 40) -> None:
        self.rng = np.random.default_rng(10_000 + seed)
        self.episode = episode
        self.reset()

    def reset(self, p: float | None = None) -> None:
        self.p = float(self.rng.uniform(-1, 1)) if p is None else p
        self.v = 0.0
        self.dp = 0.0
        self.t = 0

    @property
    def state(self) -> State:
        return np.array([self.p, self.dp])

    def step(self, a: float) -> float:
        self.v += 0.5 * (a - self.v)
        p2 = min(1.0, max(-1.0, self.p + 0.1 * self.v))
        if abs(p2) >= 1.0:
            self.v = 0.0
        self.dp = 10.0 * (p2 - self.p)
        self.p = p2
        self.t += 1
        return 1.0 if abs(p2) < 0.2 else 0.0 if abs(p2) < 0.4 else -1.0


STARTS = np.linspace(-0.9, 0.9, 7)


def regulates(policy: Policy, settle: int = 30, horizon: int = 100) -> bool:
    """From every start in [-0.9, 0.9], |p| < 0.2 from step ``settle`` until ``horizon``."""
    for p0 in STARTS:
        env = Regulation1D(0)
        env.reset(float(p0))
        for t in range(horizon):
            env.step(policy(env.state))
            if t >= settle and abs(env.p) >= 0.2:
                return False
    return True


PAPERS = dict(
    alpha=0.1,
    gamma=0.9,
    epsilon=0.3,
    database_size=50,
    hidden=[6],
    action_resolution=21,
    action_range=(-1.0, 1.0),
)
# The papers leave the density to the designer. 0.3 keeps the 50 samples spread over
# more of the state space than 0.1 does, so the far edges are not forgotten between
# episodes (measured with 10 sweeps per step: 58 of 60 seeds learn with 0.3, 24 of 30
# with 0.1, which would fail this test with 7 of seeds 0-9).
DENSITY = 0.3


def learn_task(seed: int, iterations: int = 300) -> SONQL:
    agent = SONQL.from_settings(**PAPERS, density=DENSITY, seed=seed)
    env = Regulation1D(seed)
    for _ in range(iterations):
        if env.t >= env.episode:
            env.reset()
        s = env.state
        a = agent.act(s)
        r = env.step(a)
        agent.observe(s, a, r, env.state)
        agent.learn()
    return agent


def test_the_task_is_a_real_test() -> None:
    """Random, idle, wrong-way and untrained policies fail; a PD controller passes."""
    grid = np.linspace(-1, 1, 21)
    for seed in range(10):
        rng = np.random.default_rng(seed)
        assert not regulates(lambda s, rng=rng: float(rng.choice(grid)))  # type: ignore[misc]
    assert not regulates(lambda s: 0.0)
    assert not regulates(lambda s: 1.0 if s[0] > 0 else -1.0)  # pushes the wrong way
    assert not regulates(lambda s: 1.0)  # one-sided
    assert regulates(lambda s: float(np.clip(-2.0 * s[0] - 0.3 * s[1], -1, 1)))
    assert not regulates(SONQL.from_settings(**PAPERS, seed=0).greedy_action)  # untrained


def test_acceptance_learns_regulation_in_300_iterations() -> None:
    results = {}
    for seed in range(10):
        agent = learn_task(seed)
        assert not agent.diverged, agent.divergence_reason
        assert agent.iterations == 300 and len(agent.database) <= 50
        results[seed] = regulates(agent.greedy_action)
    wins = sum(results.values())
    print(f"SONQL acceptance: {wins}/10 seeds learned the task: {results}")
    assert wins >= 9, f"only {wins}/10 seeds learned the task: {results}"


def test_evaluator_starts_everywhere() -> None:
    """The evaluator runs every start for the full horizon (no accidental early exit)."""
    seen: list[float] = []

    def policy(s: State) -> float:
        seen.append(float(s[0]))
        return float(np.clip(-2.0 * s[0] - 0.3 * s[1], -1, 1))

    assert regulates(policy)
    assert len(seen) == len(STARTS) * 100
    np.testing.assert_allclose(seen[::100], STARTS)


# A learner in the state fill() and five sweeps leave it in, its weights printed as JSON.
_LEARNED_WEIGHTS = """
import json, sys
sys.path.insert(0, {tests!r})
from test_learning import fill
from missionkit.learning import SONQL
for hidden in ([6], [4, 3]):
    agent = SONQL.from_settings(hidden=hidden, seed=7)
    fill(agent, 40)
    agent.learn(5)
    q = agent.q_values([0.2, -0.3]).tolist()
    print(json.dumps([q, {{k: v.tolist() for k, v in agent.state_dict().items()}}]))
"""


def test_the_kernels_run_as_plain_python_too() -> None:
    """NUMBA_DISABLE_JIT=1 (numba's debugging switch) runs the same learning, uncompiled."""
    code = _LEARNED_WEIGHTS.format(tests=str(Path(__file__).parent))
    outputs = []
    for disable in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, done.stderr
        outputs.append([json.loads(line) for line in done.stdout.splitlines()])
    for (q_jit, w_jit), (q_py, w_py) in zip(*outputs, strict=True):
        np.testing.assert_allclose(q_py, q_jit, rtol=1e-12, atol=1e-12)
        for k in w_jit:
            np.testing.assert_allclose(w_py[k], w_jit[k], rtol=1e-12, atol=1e-12)
