"""The compiled coordinator tree of a mission (or of one task), as a rich tree or Graphviz dot.

Both views draw the same :class:`~missionkit.coordination.CoordinationTree` the runner
coordinates with, so what ``missionkit tree`` shows is what runs: highest priority first,
each node labelled with its kind, each behavior with its type and settings.
"""

from __future__ import annotations

from collections.abc import Callable

from pydantic import BaseModel
from rich.text import Text
from rich.tree import Tree

from missionkit.coordination import CoordinationTree, compile_tree, find_task, priority_for
from missionkit.mission import models
from missionkit.mission.profile import VehicleProfile

__all__ = ["tree_dot", "tree_renderable"]


def _num(x: float) -> str:
    return f"{x:g}"


def _vec(v: list[float]) -> str:
    return "[" + ", ".join(_num(c) for c in v) + "]"


def _summary(spec: BaseModel) -> str:
    """One line of a behavior's settings (empty when there is nothing to say)."""
    if isinstance(spec, models.RepulsionBehavior):
        return (
            f"safety {_num(spec.safety_distance)} m, influence {_num(spec.influence_distance)} m,"
            f" gain {_num(spec.gain)}"
            + (f", looking {_num(spec.lookahead)} s ahead" if spec.lookahead else "")
        )
    if isinstance(spec, models.RecoveryBehavior):
        when = (
            f"1 - activation of {spec.complement_of}"
            if spec.complement_of
            else spec.activation.when
        )
        parts = [f"activation {when}", f"yaw {_num(spec.yaw_rate)}"]
        if spec.surge:
            parts.append(f"surge {_num(spec.surge)}")
        if spec.heave_amplitude:
            parts.append(f"heave {_num(spec.heave_amplitude)} every {_num(spec.heave_period)} s")
        return ", ".join(parts)
    if isinstance(spec, models.SonqlBehavior):
        return f"activation {spec.activation.when}"
    if isinstance(spec, models.TransitBehavior):
        return f"goal {_vec(spec.goal)}, speed {_num(spec.speed)}"
    if isinstance(spec, models.HoverBehavior):
        where = _vec(spec.position) if spec.position is not None else "start position"
        return f"hold {where}, gain {_num(spec.gain)}"
    if isinstance(spec, models.StrollBehavior):
        return f"speed {_num(spec.speed)}, turn every {_num(spec.turn_interval)} s"
    if isinstance(spec, models.NavigationBehavior):
        loop = ", loop" if spec.loop else ""
        return f"{len(spec.waypoints)} way-point(s), speed {_num(spec.speed)}{loop}"
    return ""


def _dof_lines(
    name: str, spec: models.SonqlBehavior, profile: VehicleProfile, task: models.Task | None
) -> list[str]:
    """One line per learned DOF: state, actions, network, database, parameters, mode."""
    out = []
    for dof, d in spec.dofs.items():
        s = d.sonql
        lo, hi = d.action.range
        line = (
            f"{dof}: state [{', '.join(d.state)}] · {d.action.resolution} actions in"
            f" [{_num(lo)}, {_num(hi)}] · hidden {list(s.hidden)} · database"
            f" {s.database.size} (density {_num(s.database.density)}) ·"
            f" α={_num(s.alpha)} γ={_num(s.gamma)} ε={_num(s.epsilon)}"
        )
        if task is not None:
            line += f" · {task.dof_mode(f'{name}.{dof}')}"
        if dof not in profile.dofs:
            line += f" · not controlled by {profile.name}"
        out.append(line)
    return out


def _leaf_lines(
    name: str, mission: models.Mission, profile: VehicleProfile, task: models.Task | None
) -> tuple[str, list[str]]:
    """A behavior's heading (name, type, summary) and its detail lines."""
    spec = mission.behaviors.get(name)
    if spec is None:
        return f"{name} (undeclared)", []
    kind = str(getattr(spec, "type", type(spec).__name__))
    summary = _summary(spec)
    head = f"{name} ({kind})" + (f": {summary}" if summary else "")
    if isinstance(spec, models.SonqlBehavior):
        return head, _dof_lines(name, spec, profile, task)
    return head, []


def _compile(
    mission: models.Mission, task: str | None
) -> tuple[CoordinationTree, models.Task | None]:
    t = find_task(mission, task) if task is not None else None
    c = mission.coordinator
    return compile_tree(c.type, priority_for(mission, t), c.k), t


def _title(mission: models.Mission, profile: VehicleProfile, t: models.Task | None) -> str:
    c = mission.coordinator
    coord = f"hybrid coordinator, k={c.k}" if c.type == "hybrid" else f"{c.type} coordinator"
    scope = f", task {t.name}" if t is not None else ""
    return f"{mission.name}{scope}: {coord}; vehicle {profile.name} ({', '.join(profile.dofs)})"


def _walk(
    tree: CoordinationTree,
    ref: str,
    visit: Callable[[str, str | None, str | None], None],
    parent: str | None = None,
    role: str | None = None,
) -> None:
    """Calls ``visit(ref, parent, role)`` for every node and leaf, parents first, in order."""
    visit(ref, parent, role)
    node = tree.node(ref)
    if node is not None:
        for i, child in enumerate(node.children):
            _walk(tree, child, visit, ref, node.role(i))


def tree_renderable(
    mission: models.Mission, profile: VehicleProfile, task: str | None = None
) -> Tree:
    """The coordinator tree as a ``rich`` Tree, highest priority first.

    ``task``: only that task's active behaviors (priority order kept); an unknown name
    raises ValueError with a did-you-mean.
    """
    tree, t = _compile(mission, task)
    root = Tree(Text(_title(mission, profile, t), style="bold"))
    if tree.root is None:
        root.add(Text("no behaviors", style="dim"))
        return root
    branches: dict[str, Tree] = {}

    def visit(ref: str, parent: str | None, role: str | None) -> None:
        into = root if parent is None else branches[parent]
        label = Text()
        if role is not None:
            label.append(f"{role}: ", style="dim")
        node = tree.node(ref)
        if node is not None:
            label.append(node.label, style="bold cyan")
            branches[ref] = into.add(label)
            return
        head, details = _leaf_lines(ref, mission, profile, t)
        label.append(head, style="green")
        leaf = into.add(label)
        for line in details:
            leaf.add(Text(line))

    _walk(tree, tree.root, visit)
    return root


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def tree_dot(mission: models.Mission, profile: VehicleProfile, task: str | None = None) -> str:
    """The coordinator tree as Graphviz dot: nodes are ellipses, behaviors boxes, and each
    edge is labelled with the child's role (dominant / non-dominant, or priority n)."""
    tree, t = _compile(mission, task)
    lines = [
        f"digraph {_quote(mission.name)} {{",
        f"  graph [rankdir=TB, labelloc=t, label={_quote(_title(mission, profile, t))}];",
        '  node [fontname="Helvetica"];',
        '  edge [fontname="Helvetica", fontsize=10];',
    ]

    def visit(ref: str, parent: str | None, role: str | None) -> None:
        node = tree.node(ref)
        if node is not None:
            lines.append(f"  {_quote(ref)} [shape=ellipse, label={_quote(node.label)}];")
        else:
            head, details = _leaf_lines(ref, mission, profile, t)
            label = "\n".join([head, *details])
            lines.append(f"  {_quote(ref)} [shape=box, label={_quote(label)}];")
        if parent is not None and role is not None:
            lines.append(f"  {_quote(parent)} -> {_quote(ref)} [label={_quote(role)}];")

    if tree.root is not None:
        _walk(tree, tree.root, visit)
    lines.append("}")
    return "\n".join(lines) + "\n"
