"""HHCN against REFERENCE §2, the compiled tree, the baselines and the trace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missionkit.coordination import (
    Coordinator,
    Response,
    build_coordinator,
    competitive,
    compile_tree,
    cooperative,
    hhcn,
)
from missionkit.mission import models


def R(a: float, *v: float) -> Response:
    return Response(a, np.array(v, dtype=float))


def approx(r: Response, a: float, v: list[float]) -> None:
    assert r.activation == pytest.approx(a, abs=1e-12)
    np.testing.assert_allclose(r.action, v, atol=1e-12)


# --------------------------------------------------------------------------- Response


def test_response_validates_and_rescales() -> None:
    r = Response(0.5, [3.0, 4.0])
    np.testing.assert_allclose(r.action, [0.6, 0.8])
    assert r.action.dtype == np.float64
    with pytest.raises(ValueError):
        r.action[0] = 1.0  # read-only
    assert Response(1.0 + 1e-12, [0.0]).activation == 1.0
    assert Response(-1e-12, [0.0]).activation == 0.0
    for bad in (1.5, -0.1, math.nan):
        with pytest.raises(ValueError, match="activation"):
            Response(bad, [0.0])
    with pytest.raises(ValueError, match="finite"):
        Response(0.5, [math.nan, 0.0])
    assert Response(0.5, [0.1, 0.2]) == R(0.5, 0.1, 0.2)
    assert Response(0.5, [0.1, 0.2]) != R(0.5, 0.1, 0.3)
    assert hash(R(0.2, 1.0)) == hash(R(0.2, 1.0))
    assert Response.inactive(3) == R(0.0, 0.0, 0.0, 0.0)
    # equal responses hash alike (sets, dicts): -0.0 == 0.0
    assert R(0.0, -0.0) == R(0.0, 0.0) and hash(R(0.0, -0.0)) == hash(R(0.0, 0.0))
    assert len({R(0.5, -0.0, 1.0), R(0.5, 0.0, 1.0)}) == 1
    assert Response(0.5, 0.25) == R(0.5, 0.25)  # one DOF's action as a number
    for action in ([[0.1, 0.2], [0.3, 0.4]], []):  # a matrix was flattened to 4 DOFs
        with pytest.raises(ValueError, match="action must be a vector of one or more DOFs"):
            Response(0.5, action)
    for activation in ("0.5", True):
        with pytest.raises(ValueError, match="activation must be a number"):
            Response(activation, [0.0])  # type: ignore[arg-type]


# --------------------------------------------------------------------------- hhcn


def test_fully_active_dominant_is_competitive() -> None:
    d, n = R(1.0, 0.3, -0.4), R(0.9, -1.0, 0.0)
    for k in (1, 2, 3):
        out = hhcn(d, n, k)
        assert out == d  # exactly


def test_inactive_dominant_passes_the_nondominant_through() -> None:
    d, n = R(0.0, 1.0, 0.0), R(0.37, 0.1, -0.7)
    for k in (1, 2, 3):
        assert hhcn(d, n, k) == n  # exactly


@pytest.mark.parametrize(
    ("k", "a", "v"),
    [
        # a_n' = 0.8 * 0.5^k; a = 0.5 + a_n'; v = (0.5 v_d + a_n' v_n) / a
        (1, 0.9, [5 / 9, 4 / 9]),
        (2, 0.7, [5 / 7, 2 / 7]),
        (3, 0.6, [5 / 6, 1 / 6]),
    ],
)
def test_partial_dominant_blends(k: int, a: float, v: list[float]) -> None:
    approx(hhcn(R(0.5, 1.0, 0.0), R(0.8, 0.0, 1.0), k), a, v)


def test_activation_reaches_but_never_exceeds_one() -> None:
    # a_d + a_n (1 - a_d)^k <= 1 for valid inputs: k = 1 with a_n = 1 meets the bound.
    out = hhcn(R(0.5, 1.0, 0.0), R(1.0, 0.0, 1.0), k=1)
    approx(out, 1.0, [0.5, 0.5])
    rng = np.random.default_rng(0)
    for _ in range(200):
        a_d, a_n = rng.random(2)
        out = hhcn(Response(a_d, rng.uniform(-1, 1, 3) / 2), Response(a_n, [0.1, 0.2, 0.3]))
        assert 0.0 <= out.activation <= 1.0
        assert float(np.linalg.norm(out.action)) <= 1.0 + 1e-12


def test_norm_rescaling_of_the_node_output() -> None:
    # With valid inputs v is a convex combination (|v| <= 1); the rescale is the guard for
    # inputs that bypassed validation, as REFERENCE §2 writes it.
    big = Response._trusted(0.5, np.array([3.0, 0.0]))
    out = hhcn(big, R(0.5, 0.0, 1.0), k=1)
    # a = 0.75; v = (2/3)[3, 0] + (1/3)[0, 1] = [2, 1/3] -> rescaled to norm 1
    np.testing.assert_allclose(out.action, np.array([2.0, 1 / 3]) / math.hypot(2.0, 1 / 3))
    assert out.activation == pytest.approx(0.75)


def test_no_activation_gives_zero_action() -> None:
    out = hhcn(R(0.0, 1.0, 0.0), R(0.0, 0.0, 1.0))
    assert out == R(0.0, 0.0, 0.0)


def test_bad_k_and_sizes() -> None:
    for k in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="k must"):
            hhcn(R(0.5, 1.0), R(0.5, 1.0), k)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="sizes"):
        hhcn(R(0.5, 1.0), R(0.5, 1.0, 0.0))


# --------------------------------------------------------------------------- tree


FOUR = {
    "a": R(0.5, 1.0, 0.0),
    "b": R(0.5, 0.0, 1.0),
    "c": R(1.0, -1.0, 0.0),
    "d": R(1.0, 0.0, -1.0),
}


def test_chain_of_four_equals_hand_computation() -> None:
    coord = build_coordinator(models.Coordinator(type="hybrid", k=2), list(FOUR), 2)
    out = coord.coordinate(FOUR)
    # N3 = hhcn(c, d) = c (fully active); N2 = hhcn(b, N3): a_n' = 0.25, a = 0.75,
    # v = [-1/3, 2/3]; N1 = hhcn(a, N2): a_n' = 0.75 * 0.25 = 0.1875, a = 0.6875 = 11/16,
    # v = (8/11)[1, 0] + (3/11)[-1/3, 2/3] = [7/11, 2/11].
    approx(out, 11 / 16, [7 / 11, 2 / 11])
    assert out == hhcn(FOUR["a"], hhcn(FOUR["b"], hhcn(FOUR["c"], FOUR["d"])))


@pytest.mark.parametrize("k", [1, 3])
def test_the_missions_k_reaches_every_node(k: int) -> None:
    """The coordinator block's k, not the default 2: the same chain, other outputs."""
    coord = build_coordinator(models.Coordinator(type="hybrid", k=k), list(FOUR), 2)
    out = coord.coordinate(FOUR)
    a, b, c, d = (FOUR[n] for n in "abcd")
    assert out == hhcn(a, hhcn(b, hhcn(c, d, k=k), k=k), k=k)
    assert out != hhcn(a, hhcn(b, hhcn(c, d)))  # k = 2 gives another action here


def test_tree_shape() -> None:
    tree = compile_tree("hybrid", ["a", "b", "c", "d"], 3)
    assert [n.id for n in tree.nodes] == ["hhcn.1", "hhcn.2", "hhcn.3"]
    assert [n.children for n in tree.nodes] == [("a", "hhcn.2"), ("b", "hhcn.3"), ("c", "d")]
    assert tree.root == "hhcn.1"
    assert tree.nodes[0].label == "HHCN k=3"
    assert tree.nodes[0].role(0) == "dominant"
    assert tree.nodes[0].role(1) == "non-dominant"
    assert tree.node("a") is None
    single = compile_tree("hybrid", ["only"])
    assert single.nodes == () and single.root == "only"
    assert compile_tree("hybrid", []).root is None
    with pytest.raises(ValueError, match="twice"):
        compile_tree("hybrid", ["a", "b", "a"])
    with pytest.raises(ValueError, match="coordinator type"):
        compile_tree("voting", ["a"])


def test_trace_holds_every_node() -> None:
    coord = build_coordinator(models.Coordinator(), list(FOUR), 2)
    out = coord.coordinate(FOUR)
    trace = coord.trace
    assert [t.node for t in trace] == ["hhcn.1", "hhcn.2", "hhcn.3"]
    assert [t.label for t in trace] == ["HHCN k=2"] * 3
    assert [name for name, _ in trace[0].inputs] == ["a", "hhcn.2"]
    assert trace[0].inputs[0][1] == FOUR["a"]
    assert trace[0].inputs[1][1] == trace[1].output
    assert trace[1].inputs[1][1] == trace[2].output
    assert trace[2].inputs == (("c", FOUR["c"]), ("d", FOUR["d"]))
    assert trace[0].output == out
    approx(trace[1].output, 0.75, [-1 / 3, 2 / 3])
    assert coord.node_outputs() == tuple((t.node, t.output) for t in trace)
    assert Coordinator.node_outputs(coord) == coord.node_outputs()  # the base class's way


def test_node_outputs_before_the_first_step_and_without_nodes() -> None:
    assert build_coordinator(models.Coordinator(), list(FOUR), 2).node_outputs() == ()
    single = build_coordinator(models.Coordinator(), ["b"], 2)
    single.coordinate(FOUR)
    assert single.node_outputs() == single.trace == ()


def test_single_and_no_behavior() -> None:
    coord = build_coordinator(models.Coordinator(), ["b"], 2)
    assert coord.coordinate(FOUR) is FOUR["b"]
    assert coord.trace == ()
    empty = build_coordinator(models.Coordinator(), [], 3)
    assert empty.coordinate({}) == R(0.0, 0.0, 0.0, 0.0)


def test_missing_or_misshapen_response() -> None:
    coord = build_coordinator(models.Coordinator(), ["a", "b"], 2)
    with pytest.raises(KeyError, match="'b'"):
        coord.coordinate({"a": FOUR["a"]})
    with pytest.raises(ValueError, match="expected 2"):
        coord.coordinate({"a": FOUR["a"], "b": R(1.0, 0.0, 0.0, 1.0)})


# --------------------------------------------------------------------------- baselines


def test_competitive() -> None:
    rs = {"a": R(0.0, 1.0, 0.0), "b": R(0.3, 0.0, 0.5), "c": R(1.0, -1.0, 0.0)}
    coord = build_coordinator(models.Coordinator(type="competitive"), list(rs), 2)
    assert coord.coordinate(rs) == rs["b"]  # highest active, its own activation, as is
    (node,) = coord.trace
    assert node.node == "competitive.1" and [n for n, _ in node.inputs] == ["a", "b", "c"]
    assert competitive([R(0.0, 1.0), R(0.0, -1.0)], 1) == R(0.0, 0.0)
    with pytest.raises(ValueError, match="response 0 has 1 DOFs, expected 3"):
        competitive([R(0.5, 1.0)], 3)  # was a 1-DOF response for 3 DOFs


def test_cooperative() -> None:
    rs = {"a": R(0.5, 1.0, 0.0), "b": R(0.25, 0.0, 1.0), "c": R(0.0, -1.0, -1.0)}
    coord = build_coordinator(models.Coordinator(type="cooperative"), list(rs), 2)
    approx(coord.coordinate(rs), 0.75, [2 / 3, 1 / 3])
    approx(cooperative([R(1.0, 1.0, 0.0), R(1.0, 0.0, 1.0)], 2), 1.0, [0.5, 0.5])
    assert cooperative([R(0.0, 1.0, 0.0)], 2) == R(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="response 0 has 1 DOFs, expected 2"):
        cooperative([R(0.5, 1.0), R(0.5, 0.2, 0.3)], 2)  # was broadcast over both DOFs
    assert coord.tree.nodes[0].label == "cooperative"
