"""Cross checks: what relates two places of a mission, or a mission and its vehicle.

The models check each value on its own; here a priority name must be a declared behavior, a
learned DOF one the vehicle controls, a state variable one its sensors provide, the start
positions inside the tank. Each problem is reported at the path of the offending node, so
the loader can point at its line.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from typing import cast

from pydantic import BaseModel

from missionkit.mission.base import DOF_NAMES, Dof, Path, Problem, closest, did_you_mean
from missionkit.mission.errors import dotted
from missionkit.mission.models import (
    BUILTIN_BEHAVIORS,
    Activation,
    AllCond,
    ApproachMotion,
    BoxTank,
    CircleMotion,
    CircleRegion,
    CollisionCond,
    ConvergedCond,
    CylinderTank,
    DoneCond,
    DurationCond,
    HoverBehavior,
    IntervalRegion,
    Mission,
    NavigationBehavior,
    RandomWalkMotion,
    RecoveryBehavior,
    RepulsionBehavior,
    RestartFrom,
    RewardSpec,
    SonqlBehavior,
    SonqlDof,
    StaticMotion,
    StepsCond,
    StrollBehavior,
    TargetLostCond,
    TargetMotionEvent,
    TargetSeenCond,
    Task,
    TeleopCommand,
    TeleoperationBehavior,
    TeleopEvent,
    TransitBehavior,
    WallDistanceCond,
    WaypointMotion,
)
from missionkit.mission.profile import CAMERA_VARIABLES, VehicleProfile, camera_eye


def _g(v: float) -> str:
    return f"{v:g}"


def _vec(v: Sequence[float]) -> str:
    return "[" + ", ".join(_g(c) for c in v) + "]"


def cross_check(
    mission: Mission, profile: VehicleProfile, trained: Collection[str] = ()
) -> list[Problem]:
    """Every problem that relates two places of ``mission``, or it and its vehicle, errors
    and warnings. ``trained``: learned DOFs a run starts from checkpoints."""
    return _Checker(mission, profile, trained).run()


def priority_problems(priority: Sequence[str], behaviors: Collection[str]) -> list[Problem]:
    """The priority list against the declared behaviors: a name not declared or listed twice,
    a behavior not listed (unless a misspelt name in the list is taken for it).

    Needs only the names, so the loader also runs it on a file whose fields do not validate:
    the most common slip, a behavior renamed in one place only, shows with the field errors.
    """
    problems: list[Problem] = []
    first: dict[str, int] = {}
    misspelt: set[str] = set()  # behaviors a misspelt name of priority stands for
    for i, name in enumerate(priority):
        if name not in behaviors:
            problems.append(Problem(("priority", i), _undeclared(name, behaviors)))
            misspelt.add(closest(name, behaviors) or name)
        elif name in first:
            message = f"'{name}' is listed twice (first at priority.{first[name]})"
            problems.append(Problem(("priority", i), message))
        first.setdefault(name, i)
    for name in behaviors:  # one a misspelling stands for is said in its "did you mean"
        if name not in priority and name not in misspelt:
            message = (
                f"behavior '{name}' is not in priority: add it to the priority list "
                "(highest priority first)"
            )
            problems.append(Problem(("behaviors", name), message))
    return problems


def _covers(first: BaseModel, then: BaseModel) -> bool:
    """Whether every point of region ``then`` is in region ``first`` (so, checked first,
    ``first`` leaves ``then`` nothing to match)."""
    if isinstance(first, IntervalRegion) and isinstance(then, IntervalRegion):
        (a, b), (c, d) = first.interval, then.interval
        return first.variable == then.variable and c < d and a <= c and d <= b
    if isinstance(first, CircleRegion) and isinstance(then, CircleRegion):
        if first.variables != then.variables or then.radius <= 0:
            return False
        if len(first.center) != len(first.variables) or len(then.center) != len(then.variables):
            return False  # reported on its own
        return math.dist(first.center, then.center) + then.radius <= first.radius
    return False


#: The camera's normalized image coordinates, each in [-1, 1].
_IMAGE_VARIABLES = ("f_x", "f_y", "f_z")

#: Built-in behaviors that read the vehicle's pose (the walls' distance, a goal's bearing).
_STEERS_BY_POSITION = (
    RepulsionBehavior,
    TransitBehavior,
    HoverBehavior,
    StrollBehavior,
    NavigationBehavior,
)


def _runs(task: Task, behavior: str) -> bool:
    """Whether ``behavior`` is among ``task``'s active behaviors (all, unless it lists them)."""
    return task.behaviors is None or behavior in task.behaviors


def _goals(spec: BaseModel) -> list[tuple[Path, str, Sequence[float], float]]:
    """The points a guided behavior steers to: (path in the spec, what, point, how close
    it has to come)."""
    if isinstance(spec, TransitBehavior):
        return [(("goal",), "the goal", spec.goal, spec.tolerance)]
    if isinstance(spec, NavigationBehavior):
        return [
            (("waypoints", k), f"way-point {k}", p, spec.tolerance)
            for k, p in enumerate(spec.waypoints)
        ]
    if isinstance(spec, HoverBehavior) and spec.position is not None:
        return [(("position",), "the position to hold", spec.position, 0.0)]
    return []


def _view_rewards(reward: RewardSpec) -> list[float]:
    """The rewards a DOF can earn while its behavior is active: its regions' and default."""
    return [*(r.reward for r in reward.regions), reward.default]


def _best_interval(reward: RewardSpec) -> IntervalRegion | None:
    """The region a DOF earns its best reward in, if one interval alone gives it (None if
    the default or several regions give it too, or the best is a circle)."""
    top = max(_view_rewards(reward))
    bests = [r for r in reward.regions if r.reward == top]
    if len(bests) != 1 or not isinstance(bests[0], IntervalRegion) or reward.default == top:
        return None
    return bests[0]


def _rewards(reward: RewardSpec) -> list[float]:
    """Every reward a DOF can earn: its regions', its default and its ``lost``."""
    return _view_rewards(reward) + ([] if reward.lost is None else [reward.lost])


#: The largest reward magnitude SONQL learns well with: ``alpha`` (Table 1's 0.1) steps
#: the weights for rewards of about 1 (the papers' -1, 0 and 1). Measured on uris_follow,
#: yaw's rewards scaled, seeds 0-7: missions 8/8 at +-10, 6/8 at +-30, 5/8 at +-100, and
#: at +-1e6 the learner diverges.
_REWARD_SCALE = 10.0


#: The activation of a higher-priority repulsion at which it holds a guided behavior's
#: vehicle off its point (measured on uris_tour: reached at 0.57, not at 0.66).
_HELD_OFF = 0.6


def _undeclared(name: str, behaviors: Collection[str]) -> str:
    return f"'{name}' is not a declared behavior{did_you_mean(name, behaviors)}"


class _Checker:
    def __init__(self, mission: Mission, profile: VehicleProfile, trained: Collection[str]) -> None:
        self.m = mission
        self.p = profile
        self.trained = trained
        self.problems: list[Problem] = []
        self.variables = profile.sensors.variables()
        self.has_camera = profile.sensors.camera is not None
        self.has_positioning = profile.sensors.positioning is not None
        self.hull = profile.geometry.diameter / 2
        self.task_names = [t.name for t in mission.tasks]

    def run(self) -> list[Problem]:
        self.priority()
        coordinator = self.m.coordinator
        if coordinator.type != "hybrid" and "k" in coordinator.model_fields_set:
            self.warn(
                ("coordinator", "k"),
                f"k is the HHCN nodes' reduction: a {coordinator.type} coordinator has none, "
                "and ignores it",
            )
        for name, spec in self.m.behaviors.items():
            self.behavior(name, spec)
        names: dict[str, int] = {}
        for i, task in enumerate(self.m.tasks):
            if task.name in names:
                self.add(
                    ("tasks", i, "name"),
                    f"task name '{task.name}' is already used by tasks.{names[task.name]}",
                )
            names.setdefault(task.name, i)
            self.task(("tasks", i), task)
            self.restart(i, task)
        world = [
            (("world", "teleoperation", j), c) for j, c in enumerate(self.m.world.teleoperation)
        ]
        for at, command in world:
            self.teleop(at, command)
        self.overlaps(world)
        self.world()
        self.never_active()
        self.untrained()
        return self.problems

    def add(self, path: Path, message: str) -> None:
        self.problems.append(Problem(path, message))

    def warn(self, path: Path, message: str) -> None:
        self.problems.append(Problem(path, message, warning=True))

    # ----------------------------------------------------------------- names

    def declared(self, name: str, path: Path) -> bool:
        if name in self.m.behaviors:
            return True
        self.add(path, _undeclared(name, self.m.behaviors))
        return False

    def priority(self) -> None:
        self.problems += priority_problems(self.m.priority, self.m.behaviors)

    def dof_ref(self, ref: str, path: Path) -> bool:
        """``behavior.dof`` of a learn/idle list or a ``converged`` condition: whether it names
        a DOF of a declared sonql behavior."""
        name, dof = ref.rsplit(".", 1)
        if not self.declared(name, path):
            return False
        spec = self.m.behaviors[name]
        if not isinstance(spec, SonqlBehavior):
            kind = getattr(spec, "type", type(spec).__name__)
            self.add(path, f"'{name}' is a {kind} behavior: only sonql behaviors learn")
            return False
        if dof not in spec.dofs:
            self.add(path, f"'{name}' learns no DOF '{dof}' (it declares {', '.join(spec.dofs)})")
            return False
        return True

    def active_in(self, task: Task, ref: str, path: Path) -> bool:
        """Whether the behavior of ``ref`` runs in ``task`` (a DOF learns only if it does)."""
        name = ref.rsplit(".", 1)[0]
        if _runs(task, name):
            return True
        self.add(
            path,
            f"'{name}' is not among this task's behaviors ({', '.join(task.behaviors or ())}): "
            f"add it there, or '{ref}' never acts",
        )
        return False

    # ----------------------------------------------------------------- vehicle

    def controlled(self, dof: str, path: Path) -> None:
        if dof not in self.p.dofs:
            self.add(
                path,
                f"vehicle '{self.p.name}' does not control DOF '{dof}' ({DOF_NAMES[dof]}): "
                f"it controls {', '.join(self.p.dofs)}",
            )

    def heave(self, path: Path, consequence: str, error: bool = False) -> None:
        """A heave command while ``world.hold_depth`` holds the depth: the depth controller
        drives heave, and every behavior's z is ignored."""
        hold = self.m.world.hold_depth
        if hold is None or "z" not in self.p.dofs:
            return
        message = f"world.hold_depth keeps the vehicle at {_g(hold)} m whatever z says: "
        (self.add if error else self.warn)(path, message + consequence)

    def held_vertical(self, spec: RepulsionBehavior, path: Path) -> None:
        """A vertical repulsion under ``world.hold_depth``: its push does nothing, and if
        the held depth is within its reach of the surface or the floor, its activation
        still takes its share of every behavior below it, all over the tank."""
        hold = self.m.world.hold_depth
        if hold is None:
            return
        clearance = min(hold, self.m.world.tank.depth - hold) - self.hull
        a = spec.activation_at(clearance)
        if a == 0.0:
            self.heave(path, "its push off the surface and the floor does nothing")
            return
        self.heave(
            path,
            f"its push off the surface and the floor does nothing, and at that depth, "
            f"{_g(round(clearance, 3))} m from the nearer of them, within influence_distance "
            f"{_g(spec.influence_distance)}, its activation stays at {a:.2f}: "
            "the behaviors below it are held back by that much all over the tank",
        )

    def variable(self, name: str, path: Path) -> None:
        if name in self.variables:
            return
        if name in CAMERA_VARIABLES and not self.has_camera:
            self.add(path, f"'{name}' comes from a camera, and vehicle '{self.p.name}' has none")
            return
        hint = did_you_mean(name, self.variables)
        if not hint:
            provided = ", ".join(self.variables) or "nothing: it has no sensors"
            hint = f" (they provide {provided})"
        self.add(path, f"'{name}' is not a variable the vehicle's sensors provide{hint}")

    def camera(self, when: str, path: Path) -> None:
        if not self.has_camera:
            self.add(path, f"'{when}' needs a camera, and vehicle '{self.p.name}' has none")

    # ----------------------------------------------------------------- behaviors

    def recovery_unused(self, spec: RecoveryBehavior, path: Path) -> None:
        """A recovery's settings that another of its settings makes do nothing."""
        given = spec.model_fields_set
        unused = [
            (
                "activation",
                spec.complement_of is not None,
                f"with complement_of, its activation is 1 minus that of '{spec.complement_of}'",
            ),
            ("back_off_time", spec.back_off == 0, "back_off is 0: it never backs off"),
            ("heave_period", spec.heave_amplitude == 0, "heave_amplitude is 0: no vertical sweep"),
        ]
        for field, holds, because in unused:
            if holds and field in given:
                self.warn((*path, field), f"does nothing: {because}")

    def complement_cycle(self, name: str, at: Path) -> None:
        """Recoveries that are each other's complement (a -> b -> a): none has an activation
        of its own to take the complement of. Said once, at the first declared of them."""
        chain = [name]
        spec = self.m.behaviors[name]
        while isinstance(spec, RecoveryBehavior) and spec.complement_of in self.m.behaviors:
            nxt = spec.complement_of
            if nxt in chain:
                cycle = chain[chain.index(nxt) :]
                if nxt == name and name == min(cycle, key=list(self.m.behaviors).index):
                    shown = " -> ".join([*cycle, nxt])
                    self.add(
                        at,
                        f"the complements go round in a cycle, {shown}: one of them "
                        "needs an activation of its own",
                    )
                return
            chain.append(nxt)
            spec = self.m.behaviors[nxt]

    def behavior(self, name: str, spec: BaseModel) -> None:
        path: Path = ("behaviors", name)
        activation = getattr(spec, "activation", None)
        own_activation = not (isinstance(spec, RecoveryBehavior) and spec.complement_of)
        if (
            isinstance(activation, Activation)
            and activation.when in ("target_seen", "target_lost")
            and own_activation
        ):
            self.camera(activation.when, (*path, "activation", "when"))
        if isinstance(spec, RecoveryBehavior):
            self.recovery_unused(spec, path)
        if isinstance(spec, RecoveryBehavior) and spec.complement_of is not None:
            at = (*path, "complement_of")
            if spec.complement_of == name:
                self.add(at, "a behavior cannot be its own complement")
            elif self.declared(spec.complement_of, at):
                self.complement_cycle(name, at)
        if isinstance(spec, _STEERS_BY_POSITION) and not self.has_positioning:
            self.add(
                (*path, "type"),
                f"a {spec.type} behavior steers by the vehicle's position in the tank, and "
                f"vehicle '{self.p.name}' has no positioning sensor",
            )
        for at, what, point, tolerance in _goals(spec):
            self.goal((*path, *at), what, point, tolerance)
            self.repelled(name, (*path, *at), what, point, tolerance)
        if isinstance(spec, RecoveryBehavior) and spec.heave_amplitude > 0:
            self.controlled("z", (*path, "heave_amplitude"))
            self.heave((*path, "heave_amplitude"), "its vertical sweep does nothing")
        if isinstance(spec, RepulsionBehavior):
            if spec.vertical:
                self.controlled("z", (*path, "vertical"))
                self.held_vertical(spec, (*path, "vertical"))
            if spec.safety_distance >= spec.influence_distance:
                self.add(
                    (*path, "safety_distance"),
                    f"must be less than influence_distance ({_g(spec.safety_distance)} >= "
                    f"{_g(spec.influence_distance)}): the activation rises from 0 at the one "
                    "to 1 at the other",
                )
            elif spec.influence_distance >= (reach := self.half_width() - self.hull):
                self.warn(
                    (*path, "influence_distance"),
                    f"{_g(spec.influence_distance)} m reaches every point of the tank (the "
                    f"hull is never more than {_g(reach)} m from the wall): the repulsion "
                    "acts everywhere",
                )
            box = isinstance(self.m.world.tank, BoxTank)
            if box and spec.lookahead == 0.0 and "y" not in self.p.dofs:
                self.warn(
                    (*path, "lookahead"),
                    f"0 in a box, with a vehicle that cannot push sideways ('{self.p.name}' "
                    "controls no sway): turning away from one wall at a corner it slides on "
                    "into the other (URIS strolling in a box collided in 61 of 256 runs with "
                    "0, in none with the default 2 s)",
                )
        if isinstance(spec, SonqlBehavior):
            for dof, learned in spec.dofs.items():
                self.controlled(dof, (*path, "dofs", dof))
                self.sonql_dof((*path, "dofs", dof), learned)
            if "z" in spec.dofs:
                self.heave(
                    (*path, "dofs", "z"),
                    "a learned z never acts, so it never learns: remove world.hold_depth or "
                    "this DOF",
                    error=True,
                )
            self.sees_target(path, spec)

    def sees_target(self, path: Path, spec: SonqlBehavior) -> None:
        """A learned DOF reading the camera has a state only while the target is in view;
        an activation rule that holds otherwise leaves it acting with nothing to act on."""
        when = spec.activation.when
        reads = [d for d, dof in spec.dofs.items() if dof.reads_target()]
        if when == "target_seen" or not reads:
            return
        what = (
            "active (1) while the target is out of view, when they have no state and propose "
            "nothing: the behaviors below it get no share of the action"
            if when == "always"
            else "active only while the target is out of view: they never have a state, and "
            "never act or learn"
        )
        self.warn(
            (*path, "activation", "when"),
            f"'{when}', and DOF(s) {', '.join(reads)} read the camera's view of the target: "
            f"{what} (activation: {{when: target_seen}}, as in the papers)",
        )

    def goal(self, path: Path, what: str, point: Sequence[float], tolerance: float) -> None:
        """A point a guided behavior steers to: one its hull can come within ``tolerance``
        of, and at the depth the depth hold keeps (it steers in depth too, but the hold has
        the heave)."""
        margin = max(0.0, self.hull - tolerance)
        reason = self.outside(point, margin)
        if reason is not None:
            within = f", less the tolerance {_g(tolerance)} m" if tolerance else ""
            self.add(
                path,
                f"{what} {_vec(point)} is out of the vehicle's reach: {reason} (its hull keeps "
                f"its center {_g(self.hull)} m from the tank's sides{within})",
            )
        hold = self.m.world.hold_depth
        if hold is not None and "z" in self.p.dofs and abs(point[2] - hold) > tolerance + 1e-9:
            never = f"comes within {_g(tolerance)} m of it" if tolerance else "gets there"
            self.warn(
                path,
                f"{what} is at a depth of {_g(point[2])} m, and world.hold_depth keeps the "
                f"vehicle at {_g(hold)} m: it never {never}",
            )

    def repelled(
        self, name: str, path: Path, what: str, point: Sequence[float], tolerance: float
    ) -> None:
        """A point so near the wall that a repulsion of higher priority, running beside
        the guided behavior ``name``, is at least ``_HELD_OFF`` active even at its nearest
        point within ``tolerance`` toward the center: the repulsion holds the vehicle off
        it. On uris_tour, a way-point whose nearest point has the wall's activation at 0.57
        is reached (4/4 seeds), one at 0.66 is not (0/4)."""
        # (sim.world.TankGeometry's clearance, written here: validation does not import
        # the simulator, whose compiled physics take a second to load)
        tank, (x, y, _) = self.m.world.tank, point
        if isinstance(tank, CylinderTank):
            clearance = tank.diameter / 2 - math.hypot(x, y)
        else:
            clearance = min(tank.length / 2 - abs(x), tank.width / 2 - abs(y))
        best = min(clearance - self.hull + tolerance, self.half_width() - self.hull)
        order = self.m.priority
        for other in order[: order.index(name)] if name in order else ():
            spec = self.m.behaviors.get(other)
            together = any(_runs(t, other) and _runs(t, name) for t in self.m.tasks)
            if not isinstance(spec, RepulsionBehavior) or not together:
                continue
            a = spec.activation_at(best)
            if a >= _HELD_OFF:
                self.warn(
                    path,
                    f"{what} is {_g(round(max(clearance, 0.0), 3))} m from the wall: within "
                    f"{_g(tolerance)} m of it the hull is at best {_g(round(best, 3))} m from "
                    f"the wall, where '{other}' (of higher priority) is {a:.0%} active: it "
                    f"holds the vehicle off the point",
                )

    def sonql_dof(self, path: Path, spec: SonqlDof) -> None:
        for k, name in enumerate(spec.state):
            if name in spec.state[:k]:
                self.add((*path, "state", k), f"'{name}' is already in the state")
            else:
                self.variable(name, (*path, "state", k))
        lo, hi = spec.action.range
        if lo >= hi:
            self.add(
                (*path, "action", "range"), f"must have lo < hi (got {_vec(spec.action.range)})"
            )
        elif lo < -1 or hi > 1:
            self.add(
                (*path, "action", "range"),
                f"must lie within [-1, 1]: actions are normalized (got {_vec(spec.action.range)})",
            )
        elif lo > 0 or hi < 0:  # (uris_follow's yaw with [0.1, 1]: 0/8 missions learnt it)
            self.warn(
                (*path, "action", "range"),
                f"{_vec(spec.action.range)} has no 0: the DOF can never hold still, every "
                f"action {'turns' if path[-1] == 'yaw' else 'moves'} the vehicle one way",
            )
        below = spec.sonql.adapt_below
        given = "adapt_below" in spec.sonql.model_fields_set
        ref = f"{path[1]}.{path[-1]}"  # ("behaviors", name, "dofs", dof)
        if below is not None and (given or any(ref in t.adapt for t in self.m.tasks)):
            worst, best = min(_rewards(spec.reward)), max(_rewards(spec.reward))
            if below > best or below <= worst:
                never = "sweeps at every step" if below > best else "never sweeps"
                self.warn(
                    (*path, "sonql", "adapt_below"),
                    f"{_g(below)}{'' if given else ' (the default)'} is outside the DOF's "
                    f"rewards ({_g(worst)} to {_g(best)}): adapting, it {never}"
                    + (" (as null does)" if below > best else ""),
                )
        largest = max(abs(r) for r in _rewards(spec.reward))
        if largest > _REWARD_SCALE:
            self.warn(
                (*path, "reward"),
                f"rewards as large as {_g(largest)}: SONQL's alpha is sized for rewards of "
                "about 1 (the papers' -1, 0 and 1), and learning stalls or diverges with "
                f"rewards beyond {_g(_REWARD_SCALE)} (scale them to [-1, 1])",
            )
        lost, worst_view = spec.reward.lost, min(_view_rewards(spec.reward))
        if lost is not None and lost >= 0 > worst_view:
            self.warn(
                (*path, "reward", "lost"),
                f"losing the target earns {_g(lost)}, a poor view {_g(worst_view)}: the "
                "learner can learn to lose the target (uris_follow with lost 0 failed to "
                "learn yaw in 45 of 256 seeds, none with -1 or -0.5): make it negative",
            )
        regions = spec.reward.regions
        for r, region in enumerate(regions):
            at: Path = (*path, "reward", "regions", r)
            cover = next((i for i in range(r) if _covers(regions[i], region)), None)
            if cover is not None:
                self.add(
                    at,
                    f"never matches: regions.{cover} comes first and covers it (the first "
                    "region that matches gives the reward)",
                )
            if isinstance(region, IntervalRegion):
                self.variable(region.variable, (*at, "variable"))
                lo, hi = region.interval
                if lo >= hi:
                    self.add((*at, "interval"), f"must have lo < hi (got {_vec(region.interval)})")
                elif region.variable in _IMAGE_VARIABLES and (hi < -1 or lo > 1):
                    self.add(
                        (*at, "interval"),
                        f"never matches: {region.variable} lies in [-1, 1] (got "
                        f"{_vec(region.interval)})",
                    )
            elif isinstance(region, CircleRegion):
                for k, name in enumerate(region.variables):
                    self.variable(name, (*at, "variables", k))
                if region.radius <= 0:
                    self.add((*at, "radius"), f"must be > 0 (got {_g(region.radius)})")
                if len(region.center) != len(region.variables):
                    self.add(
                        (*at, "center"),
                        f"has {len(region.center)} coordinate{'s' * (len(region.center) != 1)} "
                        f"for {len(region.variables)} variables",
                    )

    # ----------------------------------------------------------------- tasks

    def task(self, path: Path, task: Task) -> None:
        """A task's behaviors, DOF lists and conditions (then :meth:`events`)."""
        if not task.until and task.timeout is None:
            self.add(
                (*path, "name"),
                f"task '{task.name}' never ends: give it 'until' conditions or a 'timeout'",
            )
        elif not task.until and task.on_failure != "continue":
            self.warn(
                (*path, "timeout"),
                f"task '{task.name}' has no 'until' conditions, so only its timeout ends it, "
                "and a timeout fails it: for a task that lasts a while, "
                f"'until: [{{duration: {_g(task.timeout or 0.0)}}}]'",
            )
        self.failure_handling(path, task)
        if task.behaviors is not None:
            for j, name in enumerate(task.behaviors):
                if name in task.behaviors[:j]:
                    self.add((*path, "behaviors", j), f"'{name}' is already in this list")
                else:  # one not in priority is said once, at its declaration
                    self.declared(name, (*path, "behaviors", j))
        listed_in: dict[str, str] = {}  # DOF ref -> the first mode list naming it
        for key in ("learn", "adapt", "idle"):
            refs = getattr(task, key)
            for j, ref in enumerate(refs):
                if ref in refs[:j]:
                    self.add((*path, key, j), f"'{ref}' is already in this list")
                    continue
                if self.dof_ref(ref, (*path, key, j)) and key != "idle":
                    self.active_in(task, ref, (*path, key, j))
                other = listed_in.setdefault(ref, key)
                if other != key:
                    self.add(
                        (*path, key, j), f"'{ref}' is in both '{other}' and '{key}' of this task"
                    )
        for key in ("until", "abort"):
            for j, cond in enumerate(getattr(task, key)):
                self.condition((*path, key, j), task, cond, listed_in)
        if task.timeout is not None:
            for j, cond in enumerate(task.until):
                self.reachable(cond, task.timeout, (*path, "until", j))
        self.expect(path, task, listed_in)
        self.events(path, task)

    def failure_handling(self, path: Path, task: Task) -> None:
        """What a task says to do when it fails: only a timeout or a required bar missed
        fails a task, only a retry or a restart through the task relearns, and only the DOFs
        it learns."""
        restarted = self.restarted(path)
        if not task.can_fail():
            for key in ("retries", "on_failure", "relearn"):
                if key in task.model_fields_set and not (key == "relearn" and restarted):
                    self.warn(
                        (*path, key),
                        f"task '{task.name}' has no timeout (nor a bar it requires), so it "
                        f"never fails: '{key}' never applies",
                    )
            runs_again = restarted
        else:
            runs_again = bool(task.retries) or restarted
            if task.relearn and not runs_again:
                self.warn(
                    (*path, "relearn"),
                    "the task never runs again (no 'retries', and no 'on_failure' restarts "
                    "from it or a task before it): it never applies",
                )
        if task.relearn and runs_again and not task.learn:
            self.warn((*path, "relearn"), "the task learns no DOF ('learn'): nothing to relearn")

    def restarted(self, path: Path) -> bool:
        """Whether a failure may run the task at ``path`` again by a restart: its own or a
        later task's ``on_failure`` restarts from it or from a task before it."""
        index = cast(int, path[-1])
        names = self.task_names
        return any(
            isinstance(t.on_failure, RestartFrom)
            and t.can_fail()
            and t.on_failure.restart_from in names[: index + 1]
            for t in self.m.tasks[index:]
        )

    def restart(self, i: int, task: Task) -> None:
        """``on_failure: {restart_from: ...}`` goes back to this task (``tasks.i``) or an
        earlier one."""
        if not isinstance(task.on_failure, RestartFrom):
            return
        name = task.on_failure.restart_from
        names = self.task_names
        if name in names[: i + 1]:
            return
        self.add(
            ("tasks", i, "on_failure", "restart_from"),
            f"'{name}' comes after this task: restart_from goes back to this task or an earlier one"
            if name in names
            else f"no task '{name}'{did_you_mean(name, names[: i + 1])}",
        )

    def condition(self, at: Path, task: Task, cond: BaseModel, listed_in: dict[str, str]) -> None:
        """One end condition: what it names exists and runs in the task, and can hold.
        ``listed_in``: the task's DOF refs and the mode list naming each."""
        if isinstance(cond, ConvergedCond):
            ref, at = (
                (cond.converged, (*at, "converged"))
                if isinstance(cond.converged, str)
                else (cond.converged.dof, (*at, "converged", "dof"))
            )
            if self.acting(task, ref, at, listed_in, "its learning"):
                self.threshold(cond, at)
        elif isinstance(cond, TargetSeenCond):
            self.camera("target_seen", (*at, "target_seen"))
        elif isinstance(cond, TargetLostCond):
            self.camera("target_lost", (*at, "target_lost"))
        elif isinstance(cond, DoneCond):
            self.finisher(task, cond.done, (*at, "done"))
        elif isinstance(cond, AllCond):
            for k, part in enumerate(cond.all):
                self.condition((*at, "all", k), task, part, listed_in)
        elif isinstance(cond, WallDistanceCond):
            most = self.half_width() - self.hull
            if cond.wall_distance_below > most:
                self.warn(
                    (*at, "wall_distance_below"),
                    f"holds at every step: the hull is never {_g(cond.wall_distance_below)} m "
                    f"from the wall (at most {_g(round(most, 3))} m, at the tank's center)",
                )
        elif (
            isinstance(cond, CollisionCond)
            and at[-2] == "until"
            and any(isinstance(c, CollisionCond) for c in task.abort)
        ):
            self.warn(
                (*at, "collision"),
                "the task's abort conditions hold at the same step (a collision, "
                f"{'its default' if 'abort' not in task.model_fields_set else 'in abort'})"
                " and come first: it aborts, never succeeds on it (give it 'abort: []')",
            )

    def acting(self, task: Task, ref: str, at: Path, listed_in: dict[str, str], what: str) -> bool:
        """Whether ``ref`` names a sonql DOF that acts in ``task``, so that its rewards there
        say something of ``what``."""
        if not (self.dof_ref(ref, at) and self.active_in(task, ref, at)):
            return False
        if listed_in.get(ref) == "idle":
            self.add(
                at,
                f"'{ref}' is idle in this task: it proposes nothing, so its rewards say "
                f"nothing of {what}",
            )
            return False
        return True

    def expect(self, path: Path, task: Task, listed_in: dict[str, str]) -> None:
        """What a task expects can be met: each DOF acts in it (earns rewards there), and no
        bar is beyond what the DOF's rewards or the tank allow."""
        if task.expect is None:
            return
        bars = task.expect.mean_rewards()
        if not bars and task.expect.min_wall_distance is None:
            focus = ", yet a sweep focuses on it" if self.m.focus_task() == task.name else ""
            self.warn(
                (*path, "expect"),
                f"it expects nothing{focus}: give it 'mean_reward' or 'min_wall_distance'",
            )
        for ref, bar in bars.items():
            at = (*path, "expect", "mean_reward", *ref.split("."))
            if self.acting(task, ref, at, listed_in, "the task"):
                self.earnable(ref, bar, at, "the bar")
        farthest = self.half_width() - self.hull
        least = task.expect.min_wall_distance
        if least is not None and least >= farthest:
            self.add(
                (*path, "expect", "min_wall_distance"),
                f"can never be met: the hull is at most {_g(farthest)} m from the wall of this "
                "tank (at its center)",
            )

    def events(self, path: Path, task: Task) -> None:
        """A task's scripted events: each what it carries, and not after the task's end."""
        last = self.last_step(task)
        for j, event in enumerate(task.events):
            if isinstance(event, TeleopEvent):  # acts in a step: one must start after it
                at_s, where = event.teleoperate.at, (*path, "events", j, "teleoperate", "at")
                bound = None if last is None else (last, "its last step starts")
            else:  # taken after each step, the last included: the motion goes on after it
                at_s, where = event.at, (*path, "events", j, "at")
                bound = None if last is None else (last + self.p.behavior_period, "it ends")
            if bound is not None and at_s > bound[0] + 1e-9:
                self.add(
                    where,
                    f"at {_g(at_s)} s the task has ended ({bound[1]} at {_g(bound[0])} s at "
                    "the latest): the event never happens",
                )
            if isinstance(event, TeleopEvent):
                self.teleop((*path, "events", j, "teleoperate"), event.teleoperate, task)
            elif isinstance(event, TargetMotionEvent):
                self.motion((*path, "events", j, "target_motion"), event.target_motion)
        commands = [
            ((*path, "events", j, "teleoperate"), e.teleoperate)
            for j, e in enumerate(task.events)
            if isinstance(e, TeleopEvent)
        ]
        self.overlaps(commands)

    def last_step(self, task: Task) -> float | None:
        """When the task's last step can start at the latest (task time, s): the step that
        reaches a ``duration``, the ``timeout`` or the ``steps`` count ends it (None: no
        bound). Events are taken at the start of a step."""
        period = self.p.behavior_period
        ends = [c.duration for c in task.until if isinstance(c, DurationCond)]
        ends += [] if task.timeout is None else [task.timeout]
        starts = [(math.ceil(end / period - 1e-9) - 1) * period for end in ends]
        starts += [(c.steps - 1) * period for c in task.until if isinstance(c, StepsCond)]
        return max(0.0, min(starts)) if starts else None

    def overlaps(self, commands: Sequence[tuple[Path, TeleopCommand]]) -> None:
        """Operator commands on one clock whose windows overlap: only the first listed acts
        while both would (they do not combine), which is most likely not what was meant."""
        for k, (at, command) in enumerate(commands):
            for earlier_at, earlier in commands[:k]:
                start = max(command.at, earlier.at)
                end = min(command.at + command.duration, earlier.at + earlier.duration)
                if start < end - 1e-9:
                    self.warn(
                        at,
                        f"overlaps the command of {dotted(earlier_at)} from {_g(start)} s to "
                        f"{_g(end)} s: there only the first listed acts (commands do not "
                        "combine; split them, or give one command both DOFs)",
                    )
                    break

    def finisher(self, task: Task, name: str, path: Path) -> None:
        """The behavior of a ``done`` condition: declared, able to finish, run by the task."""
        if not self.declared(name, path):
            return
        spec = self.m.behaviors[name]
        if not getattr(type(spec), "finishes", False):  # plug-in specs may not say
            kinds = ", ".join(t for t, cls in BUILTIN_BEHAVIORS.items() if cls.finishes)
            kind = getattr(spec, "type", type(spec).__name__)
            self.add(path, f"'{name}' is a {kind} behavior: it is never done ({kinds} are)")
        elif isinstance(spec, NavigationBehavior) and spec.loop:
            self.add(path, f"'{name}' loops over its way-points: it is never done")
        elif not _runs(task, name):  # one not in priority is said at its declaration
            self.add(path, f"'{name}' does not run in this task: it is never done")

    def threshold(self, cond: ConvergedCond, path: Path) -> None:
        """A convergence threshold above the DOF's best reward can never be reached."""
        spec = cond.spec
        if "threshold" in spec.model_fields_set:
            path = (*path[:-1], "threshold")
        self.earnable(spec.dof, spec.threshold, path, "the threshold")

    def earnable(self, ref: str, mean: float, path: Path, what: str) -> None:
        """A mean reward above the best reward of the DOF ``ref`` can never be earned."""
        name, dof = ref.rsplit(".", 1)
        behavior = self.m.behaviors[name]
        assert isinstance(behavior, SonqlBehavior)  # dof_ref said so
        reward = behavior.dofs[cast(Dof, dof)].reward
        best = max(_rewards(reward))
        if mean > best:
            self.add(
                path,
                f"the mean reward can never reach {what} {_g(mean)}: '{ref}' earns at most "
                f"{_g(best)}",
            )
            return
        noisy = self.noisy_best(reward)
        if noisy is not None and mean > noisy[0]:
            most, why = noisy
            self.warn(
                path,
                f"{why}: '{ref}' earns {_g(round(most, 2))} on average at best, below {what} "
                f"{_g(mean)}",
            )

    def noisy_best(self, reward: RewardSpec) -> tuple[float, str] | None:
        """The best mean reward a DOF can earn when the sensor reading its best region is
        noisy (a target held at the region's middle still reads outside it: with Gaussian
        noise of std s, a half-width h holds erf(h / (s sqrt 2)) of the readings), and why;
        None where no noise bounds it (one best region, bounded, on a noisy variable).
        Measured on uris_follow, seeds 0-31: with URIS's pixel_noise at 0.1 every mission
        succeeds, at 0.15 (X's bound 0.68) and 0.2 (yaw's 0.68) none does."""
        region = _best_interval(reward)
        if region is None:
            return None
        (lo, hi), top = region.interval, region.reward
        noise, source = self.noise(region.variable)
        if noise == 0.0 or (region.variable in _IMAGE_VARIABLES and (lo <= -1 or hi >= 1)):
            return None  # (a reading clipped to the image's edge stays in the region)
        share = math.erf((hi - lo) / 2 / (noise * math.sqrt(2)))
        rest = max(r for r in _view_rewards(reward) if r != top)
        most = share * top + (1 - share) * rest
        why = (
            f"with the profile's {source} {_g(noise)}, {region.variable} held at the middle "
            f"of [{_g(lo)}, {_g(hi)}] (reward {_g(top)}) reads inside it {share:.0%} of the "
            f"steps, else earning {_g(rest)} at most"
        )
        return most, why

    def noise(self, variable: str) -> tuple[float, str]:
        """The standard deviation of the noise on a sensor variable, and its field."""
        camera, positioning = self.p.sensors.camera, self.p.sensors.positioning
        if camera is not None and variable in _IMAGE_VARIABLES:
            return camera.pixel_noise, "sensors.camera.pixel_noise"
        if positioning is None:
            return 0.0, ""
        for names, field in (
            (("x", "y", "z"), "position_noise"),
            (("yaw",), "yaw_noise"),
            (("u", "v", "w", "r"), "velocity_noise"),
        ):
            if variable in names:
                return getattr(positioning, field), f"sensors.positioning.{field}"
        return 0.0, ""

    def reachable(self, cond: BaseModel, timeout: float, path: Path) -> None:
        """An ``until`` condition that needs longer than the task's timeout can never hold
        (an ``all`` one, if any of its parts does)."""
        period = self.p.behavior_period
        if isinstance(cond, AllCond):
            for k, part in enumerate(cond.all):
                self.reachable(part, timeout, (*path, "all", k))
            return
        if isinstance(cond, DurationCond):
            need, what = cond.duration, f"a duration of {_g(cond.duration)} s"
        elif isinstance(cond, StepsCond | TargetSeenCond | TargetLostCond | ConvergedCond):
            ((key, steps),) = cond.model_dump().items()  # the one field: a count of steps
            if isinstance(cond, ConvergedCond):
                steps = cond.spec.window  # a window of rewards, one a step
            need, what = (
                steps * period,
                f"{steps} steps ({_g(steps * period)} s at {_g(period)} s a step)",
            )
            path = (*path, key)
        else:
            return
        if need > timeout + 1e-9:
            self.add(
                path,
                f"needs {what}, more than the task's timeout of {_g(timeout)} s: it can never hold",
            )

    def teleop(self, path: Path, command: TeleopCommand, task: Task | None = None) -> None:
        """An operator command: its DOFs, and a teleoperation behavior to carry it (in
        ``task``, for a task's event)."""
        for dof in command.action:
            self.controlled(dof, (*path, "action", dof))
        if command.action.get("z"):
            self.heave((*path, "action", "z"), "the command's z does nothing")
        carriers = [n for n, b in self.m.behaviors.items() if isinstance(b, TeleoperationBehavior)]
        if not carriers:
            self.add(path, "no behavior of type teleoperation carries this command: declare one")
        elif task is not None and not any(
            _runs(task, n) and n in self.m.priority for n in carriers
        ):
            self.add(
                path,
                f"no teleoperation behavior runs in this task ({', '.join(carriers)} is not "
                "among its behaviors): add it there, or the command is never carried out",
            )

    # ----------------------------------------------------------------- world

    def outside(self, position: Sequence[float], margin: float) -> str | None:
        """Why ``position`` (with a body of radius ``margin``) is not inside the tank, or None."""
        tank = self.m.world.tank
        x, y, z = position
        if isinstance(tank, CylinderTank):
            rho, limit = math.hypot(x, y), tank.diameter / 2 - margin
            if rho > limit:
                return f"it is {_g(rho)} m from the tank axis, farther than {_g(limit)} m"
        elif isinstance(tank, BoxTank):
            for axis, c, size in (("x", x, tank.length), ("y", y, tank.width)):
                if abs(c) > size / 2 - margin:
                    return f"|{axis}| = {_g(abs(c))} m is more than {_g(size / 2 - margin)} m"
        if z < margin:
            return f"its depth {_g(z)} m is less than {_g(margin)} m"
        if z > tank.depth - margin:
            return f"its depth {_g(z)} m is more than {_g(tank.depth - margin)} m"
        return None

    def inside(self, path: Path, what: str, position: Sequence[float], margin: float = 0.0) -> None:
        reason = self.outside(position, margin)
        if reason is not None:
            if margin:
                reason += f" (its hull radius {_g(margin)} m included)"
            self.add(path, f"{what} {_vec(position)} is outside the tank: {reason}")

    def half_width(self) -> float:
        """The farthest a point of the tank's floor plan can be from its wall (m)."""
        tank = self.m.world.tank
        if isinstance(tank, CylinderTank):
            return tank.diameter / 2
        return min(tank.length, tank.width) / 2

    def span(self) -> float:
        """The farthest the target can be from the vehicle's center, horizontally (m)."""
        tank, hull = self.m.world.tank, self.hull
        if isinstance(tank, CylinderTank):
            return tank.diameter - hull
        return math.hypot(tank.length - hull, tank.width - hull)

    def motion(self, path: Path, motion: BaseModel) -> None:
        speed = getattr(motion, "speed", None)
        top = {d: v for d, v in self.p.max_velocity.items() if d in ("x", "y")}
        # (a target that only comes at the vehicle, an approach without retreat, is not followed)
        followed = not (isinstance(motion, ApproachMotion) and motion.retreat is None)
        if followed and top and isinstance(speed, float) and speed > math.hypot(*top.values()):
            fastest = ", ".join(f"{d} {_g(v)} m/s" for d, v in top.items())
            self.warn(
                (*path, "speed"),
                f"the target moves at {_g(speed)} m/s, faster than the vehicle can (its "
                f"max_velocity: {fastest}): following it, the vehicle falls behind and loses it",
            )
        if isinstance(motion, ApproachMotion):
            if motion.retreat is not None and motion.retreat <= motion.distance:
                self.add(
                    (*path, "retreat"),
                    f"retreat ({_g(motion.retreat)} m) must be more than distance "
                    f"({_g(motion.distance)} m)",
                )
            for key in ("distance", "retreat"):
                far = getattr(motion, key)
                if far is not None and far >= self.span():
                    self.warn(
                        (*path, key),
                        f"the target can never be {_g(far)} m from the vehicle: in this tank "
                        f"it is at most {_g(self.span())} m from the vehicle's center",
                    )
        elif isinstance(motion, RandomWalkMotion):
            half = self.half_width()
            if motion.margin >= 0.9 * half:  # the walk would keep to its center: clamped
                self.add(
                    (*path, "margin"),
                    f"must be less than {_g(0.9 * half)} m, 0.9 of the {_g(half)} m from this "
                    f"tank's center to its wall (got {_g(motion.margin)}): the walk keeps this "
                    "far from the wall",
                )
        elif isinstance(motion, WaypointMotion):
            for k, point in enumerate(motion.points):
                self.inside((*path, "points", k), "the way-point", point)
        elif isinstance(motion, CircleMotion):
            if motion.lead and "clockwise" in motion.model_fields_set:
                self.add(
                    (*path, "clockwise"),
                    "a circle with lead: true takes its sense from the vehicle's position: "
                    "drop clockwise",
                )
            tank = self.m.world.tank
            cx, cy = motion.center
            if isinstance(tank, CylinderTank):
                leaves = math.hypot(cx, cy) + motion.radius > tank.diameter / 2
            else:
                leaves = abs(cx) + motion.radius > tank.length / 2 or (
                    abs(cy) + motion.radius > tank.width / 2
                )
            if leaves:
                self.add(
                    (*path, "radius"),
                    f"the circle (center {_vec(motion.center)}, radius {_g(motion.radius)} m) "
                    "leaves the tank",
                )

    def current(self) -> None:
        """A current whose drag on the vehicle holding still is more than its thrusters can
        cancel at any heading: it is carried away."""
        down = self.m.world.current[2]
        if down != 0.0 and (held := self.p.heave_margin(down)) < 1.0:
            where = "floor" if down > 0 else "surface"
            how = (
                "heave is not controlled"
                if "z" not in self.p.dofs
                else f"the heave thrust cancels at most {held:.0%} of its drag and the net buoyancy"
            )
            self.warn(
                ("world", "current"),
                f"a vertical current of {_g(abs(down))} m/s carries the vehicle to the "
                f"{where}: {how}",
            )
        speed = math.hypot(*self.m.world.current[:2])
        if speed == 0.0:
            return
        margin = self.p.current_margin(speed)
        if margin < 1.0:
            self.warn(
                ("world", "current"),
                f"a {_g(speed)} m/s current drags the vehicle more than its thrusters can "
                f"cancel, whichever way it faces (at best {margin:.0%} of the drag): it is "
                "carried away",
            )

    def never_active(self) -> None:
        """A behavior that no task runs (each task lists its behaviors, none this one)."""
        for k, name in enumerate(self.m.priority):
            if name in self.m.behaviors and not any(_runs(t, name) for t in self.m.tasks):
                self.warn(
                    ("priority", k),
                    f"'{name}' is in no task's behaviors: it never runs",
                )

    def untrained(self) -> None:
        """A learned DOF that acts greedily (or adapts, which never explores) before any
        task has learned it acts from its initial (random) weights: most likely a learning
        task is missing or comes later."""
        for ref in (r for r in self.m.learned_dofs() if r not in self.trained):
            name = ref.rsplit(".", 1)[0]
            modes = (
                (i, task.dof_mode(ref)) for i, task in enumerate(self.m.tasks) if _runs(task, name)
            )
            i, first = next(((i, m) for i, m in modes if m != "idle"), (0, "idle"))
            if first in ("greedy", "adapting"):
                how = "acts greedily" if first == "greedy" else "adapts (without exploring)"
                self.warn(
                    ("tasks", i, "name"),
                    f"'{ref}' {how} in task '{self.m.tasks[i].name}' but no task "
                    "before learns it: it acts from its initial (random) weights (learn it "
                    "first, make it idle here, or start the run from --weights)",
                )

    def in_view_range(self) -> None:
        """A target the camera cannot see from the start, for its range, when behaviors
        learn from the camera and nothing moves the target in the first task: a recovery
        turns to find it and never comes nearer, so the task may wait for a target out of
        view."""
        camera, world = self.p.sensors.camera, self.m.world
        learns_from_it = any(
            v in CAMERA_VARIABLES
            for b in self.m.behaviors.values()
            if isinstance(b, SonqlBehavior)
            for d in b.dofs.values()
            for v in d.state
        )
        moves = not isinstance(world.target.motion, StaticMotion) or any(
            isinstance(e, TargetMotionEvent) and not isinstance(e.target_motion, StaticMotion)
            for e in self.m.tasks[0].events
        )
        if camera is None or not learns_from_it or moves:
            return
        x, y, z = world.vehicle.position
        yaw = math.radians(world.vehicle.yaw_deg)
        eye = camera_eye(camera.offset, x, y, z, math.cos(yaw), math.sin(yaw))
        d = math.dist(eye, world.target.position)
        if not camera.min_range <= d <= camera.max_range:
            side, limit = (
                ("beyond its max_range", camera.max_range)
                if d > camera.max_range
                else ("within its min_range", camera.min_range)
            )
            self.warn(
                ("world", "target", "position"),
                f"the camera cannot see the still target from the start: {_g(d)} m from it, "
                f"{side} {_g(limit)} m, until something brings the vehicle within range",
            )

    def depth_in_view(self) -> None:
        """A target at another depth than the one ``world.hold_depth`` keeps leaves the
        camera's vertical field of view as the vehicle comes near, the nearer the farther
        apart: from a range of |dz| / sin(fov_v / 2) in. A DOF rewarded for holding the
        target closer than that (its best region of f_x) is rewarded where it loses it
        (uris_follow's target 0.28 m above the camera: 12/16 missions of seeds 0-15 succeed,
        the target out of view 20 s of the follow task's 180 in the median run)."""
        hold, camera = self.m.world.hold_depth, self.p.sensors.camera
        if hold is None or camera is None:
            return
        dz = self.m.world.target.position[2] - (hold + camera.offset[2])
        side, dz = ("above" if dz < 0 else "below"), abs(dz)
        nearest = dz / math.sin(math.radians(camera.fov_v_deg / 2))
        for name, behavior in self.m.behaviors.items():
            if not isinstance(behavior, SonqlBehavior):
                continue
            for dof, spec in behavior.dofs.items():
                best = _best_interval(spec.reward)
                if best is None or best.variable != "f_x":
                    continue
                band = best.interval
                near, far = (camera.range_ref + f * camera.range_scale for f in band)
                if nearest > near:
                    self.warn(
                        ("world", "target", "position"),
                        f"the target is {_g(round(dz, 3))} m {side} the camera at the "
                        f"depth world.hold_depth keeps: it is out of the camera's view from "
                        f"{_g(round(nearest, 3))} m in, and '{name}.{dof}' is rewarded most for "
                        f"holding it {_g(round(near, 3))}-{_g(round(far, 3))} m away (f_x in "
                        f"{_vec(band)})",
                    )

    def world(self) -> None:
        world = self.m.world
        hull = self.hull
        room = (2 * self.half_width(), world.tank.depth)  # across, deep
        if min(room) <= 2 * hull:
            self.add(
                ("world", "tank"),
                f"the tank ({_g(room[0])} m across, {_g(room[1])} m deep) has no room for the "
                f"vehicle's hull ({_g(2 * hull)} m across)",
            )
        else:
            self.inside(
                ("world", "vehicle", "position"), "the vehicle start", world.vehicle.position, hull
            )
        self.inside(("world", "target", "position"), "the target start", world.target.position)
        apart = math.dist(world.vehicle.position, world.target.position)
        if apart <= hull < min(room) / 2:  # (a tank too small is the one problem)
            self.add(
                ("world", "target", "position"),
                f"the target starts inside the vehicle's hull ({_g(apart)} m from its center, "
                f"its radius {_g(hull)} m)",
            )
        self.motion(("world", "target", "motion"), world.target.motion)
        self.in_view_range()
        self.depth_in_view()
        self.current()
        depth = world.tank.depth
        if world.hold_depth is not None:
            at: Path = ("world", "hold_depth")
            if not hull < world.hold_depth < depth - hull:
                self.add(
                    at,
                    f"must keep the hull off the surface and the floor: between {_g(hull)} and "
                    f"{_g(depth - hull)} m (the tank {_g(depth)} m deep, the hull's radius "
                    f"{_g(hull)} m; got {_g(world.hold_depth)})",
                )
            self.controlled("z", at)
            if "z" in self.p.dofs and self.p.control.depth is None:
                self.add(
                    at,
                    f"vehicle '{self.p.name}' has no depth controller to hold it: give its "
                    "profile control.depth gains",
                )
