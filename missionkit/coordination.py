"""Behavior coordination: responses, the HHCN node, the compiled tree and its baselines.

A behavior response is ``(a, v)``: an activation in [0, 1] and a normalized action vector
over the vehicle's controlled DOFs (``profile.dofs`` order) with ``|v| <= 1``
(REFERENCE §2). A coordinator turns the responses of one behavior step into one response.

* ``hybrid``: the HHCN tree ``N(b1, N(b2, ... N(b_{n-1}, b_n)))`` of the priority list,
  higher priority dominant (a single behavior needs no node: its response passes through).
* ``competitive``: the highest-priority behavior with activation > 0 wins; the output is
  its response unchanged, activation included (the layer's output then still says how
  much the winner wanted control, which is what telemetry wants to see).
* ``cooperative``: the activation-weighted mean of the actions, ``sum(a_i v_i) / sum(a_i)``,
  with activation ``min(1, sum(a_i))`` (the saturated sum, as in an HHCN node). A mean of
  vectors of norm <= 1 has norm <= 1, so no rescaling is ever needed. (REFERENCE §2 says
  "activation-weighted sum": the weights are normalized here, as an HHCN node's are.)

The baselines compile to a tree of one node over every behavior, so one evaluator serves
all three and the tree view draws them from the same data. The hot path is plain numpy on
vectors of 2-4 elements: no pydantic, no allocation beyond the result vectors.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from missionkit.mission import models
from missionkit.mission.base import did_you_mean

__all__ = [
    "CoordinationTree",
    "Coordinator",
    "NodeKind",
    "NodeTrace",
    "Response",
    "TreeCoordinator",
    "TreeNode",
    "build_coordinator",
    "competitive",
    "compile_tree",
    "cooperative",
    "find_task",
    "hhcn",
    "priority_for",
]

FloatArray = NDArray[np.float64]
NodeKind = Literal["hhcn", "competitive", "cooperative"]

# Activations within this of [0, 1] are rounding, not bugs: they are clipped silently.
_ACTIVATION_SLACK = 1e-9


def _limit_norm(v: FloatArray, n2: float | None = None) -> FloatArray:
    """``v`` rescaled to norm 1 if longer, else ``v`` itself (``n2``: ``v @ v`` if known)."""
    if n2 is None:
        n2 = float(v.dot(v))
    if n2 > 1.0:
        v = v / math.sqrt(n2)
    return v


@dataclass(frozen=True, slots=True, eq=False)
class Response:
    """``(activation, action)`` of a behavior or a coordination node.

    ``activation`` must be finite and in [0, 1] (tiny rounding excursions are clipped);
    ``action`` becomes a read-only float64 vector, rescaled to norm 1 if longer.
    Equality is exact (same activation, same action elements).
    """

    activation: float
    action: FloatArray

    def __post_init__(self) -> None:
        if isinstance(self.activation, str | bytes | bool | np.bool_):
            raise ValueError(f"activation must be a number in [0, 1], got {self.activation!r}")
        a = float(self.activation)
        if not (-_ACTIVATION_SLACK <= a <= 1.0 + _ACTIVATION_SLACK):  # NaN fails too
            raise ValueError(f"activation must be in [0, 1], got {self.activation!r}")
        v = np.array(self.action, dtype=np.float64)
        if v.ndim == 0:  # a single DOF's action given as a number
            v = v.reshape(1)
        if v.ndim != 1 or v.size == 0:
            raise ValueError(f"action must be a vector of one or more DOFs, got {v.tolist()}")
        n2 = float(v.dot(v))  # NaN or inf in v makes it non-finite: one op checks both
        if not math.isfinite(n2):
            if not np.isfinite(v).all():
                raise ValueError(f"action must be finite, got {v.tolist()}")
            v = v / np.abs(v).max()  # finite but |v|^2 overflowed: scale first
            n2 = float(v.dot(v))
        self._set(min(1.0, max(0.0, a)), _limit_norm(v, n2))

    def _set(self, activation: float, action: FloatArray) -> None:
        action.setflags(write=False)
        object.__setattr__(self, "activation", activation)
        object.__setattr__(self, "action", action)

    @classmethod
    def _trusted(cls, activation: float, action: FloatArray) -> Response:
        """A response from values already known valid (the coordinators' outputs)."""
        r = object.__new__(cls)
        r._set(activation, action)
        return r

    @classmethod
    def inactive(cls, n_dofs: int) -> Response:
        """Activation 0, zero action: what a behavior that does not want control returns.

        One shared instance per size (responses are immutable).
        """
        r = _INACTIVE.get(n_dofs)
        if r is None:
            r = _INACTIVE[n_dofs] = cls._trusted(0.0, np.zeros(n_dofs))
        return r

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Response):
            return NotImplemented
        return self.activation == other.activation and bool(
            np.array_equal(self.action, other.action)
        )

    def __hash__(self) -> int:
        # + 0.0 makes -0.0 0.0, which compare equal: equal responses hash alike
        return hash((self.activation, (self.action + 0.0).tobytes()))

    def __repr__(self) -> str:
        return f"Response(activation={self.activation:.6g}, action={self.action.tolist()})"


_INACTIVE: dict[int, Response] = {}


def _check_pair(d: Response, n: Response) -> None:
    if d.action.shape != n.action.shape:
        raise ValueError(
            f"responses have different sizes: {d.action.size} and {n.action.size} DOFs"
        )


def _check_k(k: object) -> int:
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
        raise ValueError(f"k must be an integer >= 1, got {k!r}")
    return int(k)


def hhcn(dominant: Response, nondominant: Response, k: int = 2) -> Response:
    """One hierarchical hybrid coordination node, exactly as REFERENCE §2.

    ``a_n' = a_n (1 - a_d)^k``; ``a = min(1, a_d + a_n')``;
    ``v = (a_d / a) v_d + (a_n' / a) v_n`` (0 when ``a == 0``), rescaled if ``|v| > 1``.
    """
    _check_pair(dominant, nondominant)
    return _hhcn(dominant, nondominant, _check_k(k))


def _hhcn(dominant: Response, nondominant: Response, k: int) -> Response:
    """:func:`hhcn` on inputs already checked (the coordinator checks them once)."""
    a_d = dominant.activation
    a_n = nondominant.activation * (1.0 - a_d) ** k
    # The formula gives one input back exactly when the other weighs nothing (the common
    # case with on/off activations), so skip its arithmetic then.
    if a_n == 0.0:
        return dominant if a_d > 0.0 else Response.inactive(dominant.action.size)
    if a_d == 0.0:
        return nondominant
    a = min(1.0, a_d + a_n)
    v = (a_d / a) * dominant.action + (a_n / a) * nondominant.action
    return Response._trusted(a, _limit_norm(v))


def _check_sizes(responses: Sequence[Response], n_dofs: int) -> None:
    """Every response over ``n_dofs`` DOFs: numpy would broadcast a 1-DOF one over them."""
    for i, r in enumerate(responses):
        if r.action.shape != (n_dofs,):
            raise ValueError(f"response {i} has {r.action.size} DOFs, expected {n_dofs}")


def competitive(responses: Sequence[Response], n_dofs: int) -> Response:
    """The first (highest-priority) response with activation > 0, unchanged; else inactive."""
    _check_sizes(responses, n_dofs)
    return _competitive(responses, n_dofs)


def cooperative(responses: Sequence[Response], n_dofs: int) -> Response:
    """Activation-weighted mean of the actions; activation ``min(1, sum of activations)``."""
    _check_sizes(responses, n_dofs)
    return _cooperative(responses, n_dofs)


def _competitive(responses: Sequence[Response], n_dofs: int) -> Response:
    """:func:`competitive` on inputs already checked (the coordinator checks them once)."""
    for r in responses:
        if r.activation > 0.0:
            return r
    return Response.inactive(n_dofs)


def _cooperative(responses: Sequence[Response], n_dofs: int) -> Response:
    """:func:`cooperative` on inputs already checked."""
    total = 0.0
    v = np.zeros(n_dofs)
    for r in responses:
        if r.activation > 0.0:
            v += r.activation * r.action
            total += r.activation
    if total == 0.0:
        return Response.inactive(n_dofs)
    return Response._trusted(min(1.0, total), _limit_norm(v / total))


# --------------------------------------------------------------------------- the tree


@dataclass(frozen=True, slots=True)
class TreeNode:
    """One coordination node. ``children`` are behavior names or node ids, in input order:
    ``(dominant, non-dominant)`` for an HHCN node, priority order for a baseline node."""

    id: str
    kind: NodeKind
    children: tuple[str, ...]
    k: int = 2

    @property
    def label(self) -> str:
        return f"HHCN k={self.k}" if self.kind == "hhcn" else self.kind

    def role(self, position: int) -> str:
        """How the child at ``position`` enters this node (for edges and the tree view)."""
        if self.kind == "hhcn":
            return "dominant" if position == 0 else "non-dominant"
        return f"priority {position + 1}"


@dataclass(frozen=True, slots=True)
class CoordinationTree:
    """A compiled coordinator: its nodes (root first) over the behaviors (leaves).

    Node ids contain a dot (``hhcn.1``), which a behavior name cannot, so a reference is
    unambiguously a node or a behavior. ``root`` is None only without behaviors.
    """

    kind: str
    k: int
    behaviors: tuple[str, ...]
    nodes: tuple[TreeNode, ...]
    root: str | None
    _by_id: Mapping[str, TreeNode] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_id", {n.id: n for n in self.nodes})

    def node(self, ref: str) -> TreeNode | None:
        """The node ``ref`` names, or None when ``ref`` is a behavior."""
        return self._by_id.get(ref)


def compile_tree(kind: str, priority: Sequence[str], k: int = 2) -> CoordinationTree:
    """The coordinator tree of a priority list (highest first); see the module docstring."""
    names = tuple(priority)
    dupes = sorted({b for b in names if names.count(b) > 1})
    if dupes:
        raise ValueError(f"behavior(s) listed twice in the priority: {', '.join(dupes)}")
    if kind not in ("hybrid", "competitive", "cooperative"):
        raise ValueError(f"unknown coordinator type '{kind}'")
    k = _check_k(k)
    nodes: list[TreeNode] = []
    if len(names) > 1:
        if kind == "hybrid":
            last = len(names) - 1
            for i in range(last):
                below = names[last] if i == last - 1 else f"hhcn.{i + 2}"
                nodes.append(TreeNode(f"hhcn.{i + 1}", "hhcn", (names[i], below), k))
        else:
            baseline: NodeKind = "competitive" if kind == "competitive" else "cooperative"
            nodes.append(TreeNode(f"{kind}.1", baseline, names, k))
    root = nodes[0].id if nodes else (names[0] if names else None)
    return CoordinationTree(kind, k, names, tuple(nodes), root)


# --------------------------------------------------------------------------- coordinators


@dataclass(frozen=True, slots=True)
class NodeTrace:
    """What one node did in the last step: its inputs (by name, in input order), its output."""

    node: str
    label: str
    inputs: tuple[tuple[str, Response], ...]
    output: Response


class Coordinator(ABC):
    """Turns one step's behavior responses into the response sent to the low-level control."""

    tree: CoordinationTree
    n_dofs: int

    @abstractmethod
    def coordinate(self, responses: Mapping[str, Response]) -> Response:
        """The coordinated response; ``responses`` must hold every behavior of the tree."""

    @property
    @abstractmethod
    def trace(self) -> tuple[NodeTrace, ...]:
        """Every node's inputs and output in the last :meth:`coordinate` (root first)."""

    def node_outputs(self) -> tuple[tuple[str, Response], ...]:
        """(node id, output) of every node in the last :meth:`coordinate`, root first: the
        trace without its inputs, which the telemetry writes at every step."""
        return tuple((t.node, t.output) for t in self.trace)


class TreeCoordinator(Coordinator):
    """Evaluates a :class:`CoordinationTree` bottom-up; serves all three coordinator types."""

    def __init__(self, tree: CoordinationTree, n_dofs: int) -> None:
        if n_dofs < 1:
            raise ValueError(f"n_dofs must be >= 1, got {n_dofs}")
        self.tree = tree
        self.n_dofs = n_dofs
        self._bottom_up = tuple(reversed(tree.nodes))
        self._trace: tuple[NodeTrace, ...] | None = ()
        self._values: dict[str, Response] = {}

    @property
    def trace(self) -> tuple[NodeTrace, ...]:
        # Made from the last step's values when asked for (the display does, the loop not).
        if self._trace is None:
            self._trace = tuple(
                NodeTrace(
                    node.id,
                    node.label,
                    tuple((c, self._values[c]) for c in node.children),
                    self._values[node.id],
                )
                for node in self.tree.nodes
            )
        return self._trace

    def node_outputs(self) -> tuple[tuple[str, Response], ...]:
        # Straight from the last step's values: building the trace costs ~10x more.
        values = self._values
        return tuple((node.id, values[node.id]) for node in self.tree.nodes) if values else ()

    def coordinate(self, responses: Mapping[str, Response]) -> Response:
        shape = (self.n_dofs,)
        values: dict[str, Response] = {}
        for name in self.tree.behaviors:
            r = responses.get(name)
            if r is None:
                known = list(responses)
                raise KeyError(f"no response for behavior '{name}'{did_you_mean(name, known)}")
            if r.action.shape != shape:
                raise ValueError(
                    f"behavior '{name}': action has {r.action.size} element(s), "
                    f"expected {self.n_dofs}"
                )
            values[name] = r
        if self.tree.root is None:
            self._trace = ()
            return Response.inactive(self.n_dofs)
        for node in self._bottom_up:
            if node.kind == "hhcn":
                dominant, nondominant = node.children
                out = _hhcn(values[dominant], values[nondominant], node.k)
            elif node.kind == "competitive":
                out = _competitive([values[c] for c in node.children], self.n_dofs)
            else:
                out = _cooperative([values[c] for c in node.children], self.n_dofs)
            values[node.id] = out
        self._values, self._trace = values, None
        return values[self.tree.root]


def build_coordinator(
    spec: models.Coordinator, priority: Sequence[str], n_dofs: int
) -> Coordinator:
    """The coordinator a mission's ``coordinator`` block asks for, over ``priority``."""
    return TreeCoordinator(compile_tree(spec.type, priority, spec.k), n_dofs)


# --------------------------------------------------------------------------- missions


def find_task(mission: models.Mission, name: str) -> models.Task:
    """The task called ``name``; ValueError with a did-you-mean otherwise."""
    for task in mission.tasks:
        if task.name == name:
            return task
    names = [t.name for t in mission.tasks]
    raise ValueError(
        f"mission '{mission.name}' has no task '{name}'{did_you_mean(name, names)}"
        f" (tasks: {', '.join(names)})"
    )


def priority_for(mission: models.Mission, task: models.Task | str | None = None) -> list[str]:
    """The behaviors coordinated in ``task`` (all of ``priority`` without one), highest first.

    A task's ``behaviors`` keep the mission's priority order (names the priority does not
    list are not coordinated; the loader reports them).
    """
    if task is None:
        return list(mission.priority)
    t = find_task(mission, task) if isinstance(task, str) else task
    if t.behaviors is None:
        return list(mission.priority)
    wanted = set(t.behaviors)
    return [b for b in mission.priority if b in wanted]
