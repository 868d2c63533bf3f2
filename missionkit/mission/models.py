"""Mission models: everything a mission file declares (REFERENCE §5), as strict pydantic models.

The models check each value on its own; checks that relate two places of a mission (a
priority name is a declared behavior, a state variable is one the vehicle's sensors provide)
live in :mod:`missionkit.mission.checks`, which reports each at its own path.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Discriminator, Field, Tag

from missionkit.mission.base import (
    Current,
    Dof,
    Extent,
    FiniteFloat,
    Name,
    NonNegFloat,
    PosFloat,
    PosInt,
    Speed,
    StrictModel,
    Vec2,
    Vec3,
)
from missionkit.mission.profile import TARGET_VARIABLES

# --------------------------------------------------------------------------- world


class CylinderTank(StrictModel):
    """A round tank; the origin is its center at the surface, z points down."""

    shape: Literal["cylinder"]
    diameter: Extent = Field(description="Tank diameter (m).")
    depth: Extent = Field(description="Water depth (m).")


class BoxTank(StrictModel):
    """A rectangular tank; the origin is its center at the surface, z points down."""

    shape: Literal["box"]
    length: Extent = Field(description="Extent along x (m).")
    width: Extent = Field(description="Extent along y (m).")
    depth: Extent = Field(description="Water depth (m).")


Tank = Annotated[CylinderTank | BoxTank, Field(discriminator="shape")]


class StaticMotion(StrictModel):
    type: Literal["static"]


class CircleMotion(StrictModel):
    """The papers moved the target by hand around the tank; a circle stands in for that."""

    type: Literal["circle"]
    center: Vec2 = Field([0.0, 0.0], description="Circle center (m, tank frame).")
    radius: float = Field(ge=0.01, allow_inf_nan=False, description="Circle radius (m).")
    speed: Speed = Field(description="Speed along the circle (m/s).")
    clockwise: bool = False
    lead: bool = Field(
        False,
        description=(
            "Circle in the sense that takes the target away from the vehicle, decided from "
            "their angles about the center when the motion starts: the target leads the "
            "vehicle instead of circling into it (instead of `clockwise`)."
        ),
    )


class WaypointMotion(StrictModel):
    type: Literal["waypoints"]
    points: list[Vec3] = Field(min_length=1, description="Way-points (m, tank frame).")
    speed: Speed = Field(description="Speed between way-points (m/s).")
    loop: bool = True


class RandomWalkMotion(StrictModel):
    type: Literal["random_walk"]
    speed: Speed = Field(description="Speed (m/s).")
    turn_std: NonNegFloat = Field(0.5, description="Std of heading change per second (rad).")
    margin: NonNegFloat = Field(0.5, description="Distance kept from the tank wall (m).")


class ApproachMotion(StrictModel):
    """The target is brought toward the vehicle, as the experimenter did for the 000 paper's
    Fig. 20, and kept ``distance`` from it: a vehicle that keeps its following distance
    backs away until something (the wall, repulsion) stops it. With ``retreat`` the
    target goes to and fro along the line to the vehicle instead, between ``distance``
    and ``retreat`` from it: the experimenter showing a learner both "too close" and
    "too far" whichever way the vehicle faces."""

    type: Literal["approach"]
    distance: PosFloat = Field(0.5, description="Horizontal distance kept from the vehicle (m).")
    speed: Speed = Field(description="Speed of the approach (m/s).")
    retreat: PosFloat | None = Field(
        None,
        description="If set, the target then moves away until this far from the vehicle (m), "
        "and back, and so on.",
    )


TargetMotion = Annotated[
    StaticMotion | CircleMotion | WaypointMotion | RandomWalkMotion | ApproachMotion,
    Field(discriminator="type"),
]


class Target(StrictModel):
    position: Vec3 = Field(description="Initial target position (m, tank frame).")
    motion: TargetMotion = Field(StaticMotion(type="static"))


class VehicleStart(StrictModel):
    position: Vec3 = Field([0.0, 0.0, 0.6], description="Initial position (m, tank frame).")
    yaw_deg: FiniteFloat = Field(0.0, description="Initial heading (deg, from +x toward +y).")


class TeleopCommand(StrictModel):
    """A scripted operator command: the teleoperation behavior is active while it lasts."""

    at: NonNegFloat = Field(description="Start time (s); relative to the task start in tasks.")
    duration: PosFloat = Field(description="How long the command lasts (s).")
    action: dict[Dof, Annotated[float, Field(ge=-1, le=1, allow_inf_nan=False)]] = Field(
        description="Normalized action per DOF in [-1, 1]."
    )


class World(StrictModel):
    tank: Tank
    target: Target
    vehicle: VehicleStart = Field(VehicleStart())
    current: Current = Field([0.0, 0.0, 0.0], description="Water current (m/s, tank frame).")
    hold_depth: PosFloat | None = Field(
        None, description="Depth (m) the low-level depth controller holds; None: heave is free."
    )
    teleoperation: list[TeleopCommand] = Field(
        [],
        description="Scripted operator commands at absolute sim times (while a task's own "
        "command acts, these wait; a task that runs no teleoperation behavior never sees "
        "them).",
    )


# --------------------------------------------------------------------------- behaviors


class Activation(StrictModel):
    """When a behavior wants control: 1 while its condition holds, else 0."""

    when: Literal["always", "target_seen", "target_lost"] = "target_seen"


class ActionSpec(StrictModel):
    range: Vec2 = Field([-1.0, 1.0], description="Normalized action range [lo, hi].")
    resolution: int = Field(
        21, ge=2, le=1001, description="Number of discrete actions the max runs over."
    )


class IntervalRegion(StrictModel):
    """Reward ``reward`` while ``lo < variable < hi``."""

    variable: str
    interval: Vec2
    reward: FiniteFloat


class CircleRegion(StrictModel):
    """Reward ``reward`` while the point of ``variables`` lies within ``radius`` of ``center``."""

    variables: Annotated[list[str], Field(min_length=2)]
    center: list[FiniteFloat]
    radius: FiniteFloat
    reward: FiniteFloat


def _region_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        return "circle" if ("radius" in v or "variables" in v) else "interval"
    if isinstance(v, CircleRegion | IntervalRegion):
        return "circle" if isinstance(v, CircleRegion) else "interval"
    return None


Region = Annotated[
    Annotated[IntervalRegion, Tag("interval")] | Annotated[CircleRegion, Tag("circle")],
    Discriminator(_region_kind),
]


class RewardSpec(StrictModel):
    """Reward regions, checked in order: the first that matches gives the reward."""

    regions: list[Region] = Field(min_length=1)
    default: FiniteFloat = Field(-1.0, description="Reward when no region matches.")
    lost: FiniteFloat | None = Field(
        None,
        description=(
            "Reward of the step in which the behavior's activation condition stops holding "
            "(the target leaves the camera's view): the DOF learns the sample (s, a, lost, s), "
            "losing the target counted as staying where it was last seen (the recovery "
            "turns back toward that side). null: no sample, as in the papers."
        ),
    )

    def variables(self) -> set[str]:
        """The sensor variables its regions read."""
        return {
            v
            for r in self.regions
            for v in (r.variables if isinstance(r, CircleRegion) else [r.variable])
        }


class DatabaseSpec(StrictModel):
    size: int = Field(50, ge=1, le=100_000, description="Maximum number of learning samples.")
    density: NonNegFloat = Field(
        0.1, description="Samples closer than this in (s, a, r) space are replaced."
    )


class SonqlSpec(StrictModel):
    alpha: float = Field(gt=0, le=1, allow_inf_nan=False, description="Learning rate.")
    gamma: float = Field(ge=0, lt=1, allow_inf_nan=False, description="Discount factor.")
    epsilon: float = Field(ge=0, le=1, allow_inf_nan=False, description="Exploration rate.")
    hidden: list[Annotated[int, Field(ge=1, le=1024)]] = Field(
        [6], min_length=1, max_length=3, description="Neurons per tanh hidden layer."
    )
    database: DatabaseSpec = Field(DatabaseSpec())
    update: Literal["batch", "per_sample"] = Field(
        "batch",
        description=(
            "What a sweep of the database is: 'batch', one gradient step of alpha on the "
            "mean squared TD error (each sample moves the weights alpha / N of a per-sample "
            "step); 'per_sample', one back-propagation step of alpha per sample, in the "
            "database's order, as the papers word it."
        ),
    )
    sweeps_per_step: Annotated[int, Field(ge=1, le=1000)] | None = Field(
        None,
        description=(
            "Database sweeps per behavior step in deterministic mode. null: with 'batch' "
            "updates, 10 per 0.3 s of the vehicle's behavior period (URIS 10, ODIN 27), as "
            "the papers' learning thread has the CPU a period leaves; with 'per_sample', 1 "
            "(every sample once an iteration, as the papers word it; 10 learned faster and "
            "less surely)."
        ),
    )
    adapt_below: float | None = Field(
        0.95,
        allow_inf_nan=False,
        description=(
            "In a task's 'adapt' list, the DOF sweeps its database (deterministic mode) only "
            "while the mean of its last 20 rewards is below this: a policy that earns its "
            "rewards costs no learning. null: at every step, as when it learns."
        ),
    )


class SonqlDof(StrictModel):
    """One learned DOF: its state variables, action grid, reward and SONQL settings."""

    state: list[str] = Field(min_length=1, description="Sensor variables forming the state.")
    action: ActionSpec = Field(ActionSpec())
    reward: RewardSpec
    sonql: SonqlSpec

    def reads_target(self) -> bool:
        """Whether its state or reward reads the camera's view of the target: it has a state
        only in a frame that sees the target."""
        return bool({*self.state, *self.reward.variables()} & TARGET_VARIABLES)


class BehaviorBase(StrictModel):
    description: str = ""

    #: Whether the behavior can finish what it is given (a transit at its goal), so that a
    #: task can end on it (the ``done`` condition); its ``Behavior.done`` says when.
    finishes: ClassVar[bool] = False


class SonqlBehavior(BehaviorBase):
    """A learned behavior: one SONQL learner per DOF (the papers' target following)."""

    type: Literal["sonql"]
    activation: Activation = Field(Activation())
    dofs: dict[Dof, SonqlDof] = Field(min_length=1)


class RepulsionBehavior(BehaviorBase):
    """Wall avoidance: activation rises as a wall nears, 1 inside the safety distance."""

    type: Literal["repulsion"]
    safety_distance: PosFloat = Field(0.3, description="Fully active inside this (m).")
    influence_distance: PosFloat = Field(0.8, description="Inactive beyond this (m).")
    gain: float = Field(1.0, gt=0, le=1, allow_inf_nan=False, description="Push magnitude.")
    vertical: bool = Field(
        False,
        description="Also repel from the surface and the floor (a vehicle that controls heave "
        "and does not hold its depth).",
    )
    lookahead: float = Field(
        2.0,
        ge=0,
        le=10,
        allow_inf_nan=False,
        description="Repel from where the vehicle will be this many seconds ahead at its "
        "present velocity (s; 0: from where it is, as the shipped missions). A vehicle that "
        "cannot push sideways slides on after it turns, into a box's other wall at a corner.",
    )

    def activation_at(self, distance: float) -> float:
        """The activation at ``distance`` (m) from a boundary: 0 from ``influence_distance``
        out, 1 from ``safety_distance`` in, linear between (the behavior's, and what
        validation reads of it)."""
        if distance <= self.safety_distance:
            return 1.0
        if distance >= self.influence_distance:
            return 0.0
        return (self.influence_distance - distance) / (
            self.influence_distance - self.safety_distance
        )


class TeleoperationBehavior(BehaviorBase):
    """An operator's commands; in simulation they come from scripted commands."""

    type: Literal["teleoperation"]


class RecoveryBehavior(BehaviorBase):
    """Spins (and for a holonomic vehicle sweeps vertically) to find a lost target."""

    type: Literal["recovery"]
    complement_of: str | None = Field(
        None, description="Activation is 1 minus this behavior's activation."
    )
    activation: Activation = Field(Activation(when="target_lost"))
    yaw_rate: float = Field(0.5, ge=-1, le=1, allow_inf_nan=False)
    toward_last_seen: bool = Field(
        True, description="Spin toward the side where the target was last seen."
    )
    surge: float = Field(0.0, ge=-1, le=1, allow_inf_nan=False)
    back_off: float = Field(
        0.0,
        ge=0,
        le=1,
        allow_inf_nan=False,
        description="Reverse surge, without spinning, when the target was lost too close.",
    )
    back_off_time: PosFloat = Field(3.0, description="How long it backs off at most (s).")
    heave_amplitude: float = Field(0.0, ge=0, le=1, allow_inf_nan=False)
    heave_period: PosFloat = Field(8.0, description="Period of the vertical sweep (s).")


class TransitBehavior(BehaviorBase):
    """Go to a point (done once within ``tolerance`` of it)."""

    finishes: ClassVar[bool] = True
    type: Literal["transit"]
    goal: Vec3
    tolerance: PosFloat = 0.2
    speed: float = Field(0.6, gt=0, le=1, allow_inf_nan=False)
    activation: Activation = Field(Activation(when="always"))


class HoverBehavior(BehaviorBase):
    """Hold a position: ``position``, or where the vehicle is as each task that runs it
    starts if none is given."""

    type: Literal["hover"]
    position: Vec3 | None = None
    gain: PosFloat = 1.0
    activation: Activation = Field(Activation(when="always"))


class StrollBehavior(BehaviorBase):
    """Wander: a new random heading every ``turn_interval`` seconds."""

    type: Literal["stroll"]
    speed: float = Field(0.4, gt=0, le=1, allow_inf_nan=False)
    turn_interval: PosFloat = 5.0
    activation: Activation = Field(Activation(when="always"))


class NavigationBehavior(BehaviorBase):
    """A sequence of way-points, each reached by transit (done at the last, unless it loops)."""

    finishes: ClassVar[bool] = True
    type: Literal["navigation"]
    waypoints: list[Vec3] = Field(min_length=1)
    tolerance: PosFloat = 0.2
    speed: float = Field(0.6, gt=0, le=1, allow_inf_nan=False)
    loop: bool = False
    activation: Activation = Field(Activation(when="always"))


BUILTIN_BEHAVIORS: dict[str, type[BehaviorBase]] = {
    "sonql": SonqlBehavior,
    "repulsion": RepulsionBehavior,
    "teleoperation": TeleoperationBehavior,
    "recovery": RecoveryBehavior,
    "transit": TransitBehavior,
    "hover": HoverBehavior,
    "stroll": StrollBehavior,
    "navigation": NavigationBehavior,
}

#: A behavior spec. Validated by :func:`missionkit.mission.loader` against the model its
#: ``type`` names (built-in or registered through the ``missionkit.behaviors`` entry points);
#: the schema lists the built-in ones.
BehaviorSpec = Annotated[
    SonqlBehavior
    | RepulsionBehavior
    | TeleoperationBehavior
    | RecoveryBehavior
    | TransitBehavior
    | HoverBehavior
    | StrollBehavior
    | NavigationBehavior,
    Field(discriminator="type"),
]


# --------------------------------------------------------------------------- coordinator


class Coordinator(StrictModel):
    type: Literal["hybrid", "competitive", "cooperative"] = "hybrid"
    k: PosInt = Field(2, description="Reduction exponent of every HHCN node.")


# --------------------------------------------------------------------------- tasks

DofRef = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*\.(x|y|z|yaw)$")]

#: What a learned DOF does in a task: learn (epsilon-greedy), adapt (learn from its greedy
#: actions), act greedily from its weights, or output nothing.
DofMode = Literal["learning", "adapting", "greedy", "idle"]


class DurationCond(StrictModel):
    """Holds once the task has run this long (s)."""

    duration: PosFloat


class StepsCond(StrictModel):
    """Holds once the task has run this many behavior steps."""

    steps: PosInt


#: "Converged" (REFERENCE §3): the mean of the last 20 rewards (Fig. 17 of the 000 paper)
#: reaches 0.8; the defaults of a ``converged`` condition.
CONVERGENCE_WINDOW = 20
CONVERGENCE_THRESHOLD = 0.8


class ConvergedSpec(StrictModel):
    dof: DofRef
    threshold: float = Field(CONVERGENCE_THRESHOLD, ge=-1, le=1, allow_inf_nan=False)
    window: PosInt = CONVERGENCE_WINDOW
    unassisted: bool = Field(
        False,
        description="Hold only at a step where no behavior of higher priority acts: a DOF "
        "that reaches the threshold while, say, the wall's repulsion does part of its work "
        "has not shown that it learned it.",
    )


class ConvergedCond(StrictModel):
    """Holds once the DOF's mean reward over the last ``window`` steps reaches ``threshold``."""

    converged: DofRef | ConvergedSpec

    @property
    def spec(self) -> ConvergedSpec:
        """The full form (the string form takes the defaults)."""
        c = self.converged
        return c if isinstance(c, ConvergedSpec) else ConvergedSpec(dof=c)


class TargetSeenCond(StrictModel):
    """Holds once the camera has seen the target for this many consecutive steps."""

    target_seen: PosInt


class TargetLostCond(StrictModel):
    """Holds once the camera has missed the target for this many consecutive steps."""

    target_lost: PosInt


class CollisionCond(StrictModel):
    """Holds at a step in which the hull touches the tank (wall, floor or surface): a new
    contact or one that goes on, so a task that starts against the wall ends at once."""

    collision: Literal[True]


class DoneCond(StrictModel):
    """Holds once the named behavior has finished (a transit at its goal, a navigation at
    its last way-point)."""

    done: Name


class WallDistanceCond(StrictModel):
    """Holds while the vehicle is closer than this to the nearest wall (m)."""

    wall_distance_below: PosFloat


class AllCond(StrictModel):
    """Holds at a step where every one of these holds, each as it would alone (a task that
    must both converge and have run a while, reach its goal with the target in view)."""

    all: list[Condition] = Field(min_length=2)


_COND_KEYS: dict[str, type[StrictModel]] = {
    "duration": DurationCond,
    "steps": StepsCond,
    "converged": ConvergedCond,
    "target_seen": TargetSeenCond,
    "target_lost": TargetLostCond,
    "collision": CollisionCond,
    "wall_distance_below": WallDistanceCond,
    "done": DoneCond,
    "all": AllCond,
}


def _cond_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        keys = [k for k in v if k in _COND_KEYS]
        return keys[0] if len(keys) == 1 and len(v) == 1 else None
    for key, cls in _COND_KEYS.items():
        if isinstance(v, cls):
            return key
    return None


Condition = Annotated[
    Annotated[DurationCond, Tag("duration")]
    | Annotated[StepsCond, Tag("steps")]
    | Annotated[ConvergedCond, Tag("converged")]
    | Annotated[TargetSeenCond, Tag("target_seen")]
    | Annotated[TargetLostCond, Tag("target_lost")]
    | Annotated[CollisionCond, Tag("collision")]
    | Annotated[WallDistanceCond, Tag("wall_distance_below")]
    | Annotated[DoneCond, Tag("done")]
    | Annotated[AllCond, Tag("all")],
    Discriminator(
        _cond_kind,
        custom_error_type="condition",
        custom_error_message="a condition is a mapping with exactly one of: "
        + ", ".join(_COND_KEYS),
    ),
]

CONDITION_KEYS: tuple[str, ...] = tuple(_COND_KEYS)
AllCond.model_rebuild()


def leaf_conditions(conds: Sequence[Condition]) -> Iterator[Condition]:
    """Every condition of ``conds`` but the ``all`` ones, whose parts it yields instead."""
    for cond in conds:
        if isinstance(cond, AllCond):
            yield from leaf_conditions(cond.all)
        else:
            yield cond


class TargetMotionEvent(StrictModel):
    """At ``at`` seconds into the task, the target starts moving this way."""

    at: NonNegFloat = 0.0
    target_motion: TargetMotion


class TeleopEvent(StrictModel):
    """At ``at`` seconds into the task, the operator sends this command."""

    teleoperate: TeleopCommand


def _event_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        if "teleoperate" in v:
            return "teleoperate"
        if "target_motion" in v:
            return "target_motion"
        return None
    return "teleoperate" if isinstance(v, TeleopEvent) else "target_motion"


Event = Annotated[
    Annotated[TeleopEvent, Tag("teleoperate")] | Annotated[TargetMotionEvent, Tag("target_motion")],
    Discriminator(
        _event_kind,
        custom_error_type="event",
        custom_error_message="an event is a mapping with 'teleoperate' or 'target_motion'",
    ),
]


class RestartFrom(StrictModel):
    """``on_failure`` going back: the mission runs on again from an earlier task (or this
    one), the DOFs of those tasks that say ``relearn`` starting over, as an operator starts
    a learning session again when a later step shows that what was learned does not hold."""

    restart_from: Name = Field(description="The task to go back to: this one or an earlier one.")
    times: int = Field(
        1,
        ge=1,
        le=100,
        description="How often this task may send the mission back; a failure after that "
        "stops the mission.",
    )


def _on_failure_kind(v: Any) -> str | None:
    if isinstance(v, dict | RestartFrom):
        return "restart"
    # any other value, a misspelt word too, gets the message that names both forms
    return "mode" if v in ("stop", "continue") else None


OnFailure = Annotated[
    Annotated[Literal["stop", "continue"], Tag("mode")] | Annotated[RestartFrom, Tag("restart")],
    Discriminator(
        _on_failure_kind,
        custom_error_type="on_failure",
        custom_error_message="must be 'stop', 'continue' or {restart_from: TASK}",
    ),
]


def mean_reward_measure(ref: str, bar: float) -> str:
    """How a run and a sweep name the bar "DOF ``ref`` earns a mean reward of ``bar`` or
    more" (one spelling, so that sweeps made with and without ``expect`` compare)."""
    return f"{ref}: mean reward >= {bar:g}"


def task_measure(measure: str, task: str) -> str:
    """A bar's name where a run's summary lists it and a sweep counts it: the measure in
    the task that expects it (``"...: mean reward >= 0.7 in follow_circle"``)."""
    return f"{measure} in {task}"


class Expect(StrictModel):
    """What a task should show when it has run: the bars of the experiment it stands for
    (how well a learned policy follows, how far the vehicle keeps off the wall). A run
    records whether each was met; ``missionkit sweep`` counts them over the seeds. They
    measure the task and do not end it: a task that ran but missed one still succeeds,
    unless they are ``required`` (an acceptance test: missing one fails the task)."""

    mean_reward: dict[Name, dict[Dof, Annotated[float, Field(allow_inf_nan=False)]]] = Field(
        {},
        description="Per learned behavior and DOF ({target_following: {x: 0.7}}), the least "
        "mean reward it should earn over the task.",
    )
    min_wall_distance: NonNegFloat | None = Field(
        None, description="The vehicle should stay farther than this from the wall (m)."
    )
    required: bool = Field(
        False,
        description="A task that ends on its own but misses one of these bars fails, as a "
        "timeout does, so that its retries and on_failure apply (an acceptance test of what "
        "was learnt). Default: the bars measure the task and do not fail it.",
    )

    def mean_rewards(self) -> dict[str, float]:
        """``behavior.dof`` -> its least mean reward, in the file's order."""
        return {f"{b}.{d}": bar for b, dofs in self.mean_reward.items() for d, bar in dofs.items()}

    def bars(self) -> list[tuple[str, float, str | None]]:
        """(measure, bar, DOF) of each bar: the DOFs' least mean rewards, then the least
        wall distance (no DOF)."""
        out: list[tuple[str, float, str | None]] = [
            (mean_reward_measure(ref, bar), bar, ref) for ref, bar in self.mean_rewards().items()
        ]
        if (least := self.min_wall_distance) is not None:
            out.append((f"minimum wall distance > {least:g} m", least, None))
        return out


class Task(StrictModel):
    """One phase of the deliberative sequence."""

    name: Name
    description: str = ""
    behaviors: list[str] | None = Field(
        None, description="Active behaviors (default: every behavior in priority)."
    )
    learn: list[DofRef] = Field(
        [], description="sonql DOFs that learn in this task (epsilon-greedy actions)."
    )
    adapt: list[DofRef] = Field(
        [],
        description=(
            "sonql DOFs that keep learning online from their own greedy actions (no "
            "exploration), as the papers' learning thread does while the behavior works."
        ),
    )
    idle: list[DofRef] = Field(
        [],
        description="sonql DOFs that output 0 in this task (not yet learned): a zero "
        "action, which holds the DOF still while the behavior is active, as a behavior's "
        "response is a whole action vector and the HHCN lets none below it move that DOF.",
    )
    events: list[Event] = Field([], description="Scripted events, times relative to task start.")
    until: list[Condition] = Field([], description="The task succeeds when any of these holds.")
    timeout: PosFloat | None = Field(None, description="The task fails after this long (s).")
    abort: list[Condition] = Field(
        [CollisionCond(collision=True)],
        description="The task (and the mission) aborts when any of these holds.",
    )
    retries: int = Field(
        0,
        ge=0,
        description="When the task fails (its timeout), run it again from its start, up to "
        "this many more times, as an operator would; learned DOFs keep what they learned. "
        "An aborted task is never retried.",
    )
    relearn: bool = Field(
        False,
        description="Each time the task runs again (a retry, or a restart that goes back to "
        "it or over it) the DOFs it learns start from fresh weights and an empty database, as "
        "an operator restarts a learner stuck in a bad policy.",
    )
    on_failure: OnFailure = Field(
        "stop",
        description="When the task has failed on every attempt: 'stop' ends the mission as "
        "failed; 'continue' records the failure and goes on with the next task, and the "
        "mission's outcome does not count it (a task that may fail); {restart_from: TASK} "
        "goes back to that task (this one or an earlier one) and runs the mission on from "
        "there, up to 'times' times (the tasks it goes back over that say 'relearn' learn "
        "from fresh weights, each DOF from the first such task's start).",
    )
    expect: Expect | None = Field(
        None,
        description="What the task should show (counted by sweeps; it does not end the task, "
        "and fails it only when 'required').",
    )

    def can_fail(self) -> bool:
        """Whether the task can end in failure: by its timeout, or by missing a bar its
        ``expect`` requires (an abort, such as a collision, stops the mission instead)."""
        return self.timeout is not None or (self.expect is not None and self.expect.required)

    def dof_mode(self, ref: str) -> DofMode:
        """What the sonql DOF ``behavior.dof`` does in this task (greedy unless listed)."""
        if ref in self.learn:
            return "learning"
        if ref in self.adapt:
            return "adapting"
        return "idle" if ref in self.idle else "greedy"


# --------------------------------------------------------------------------- mission


class Mission(StrictModel):
    """A whole mission file."""

    name: Name
    description: str = ""
    vehicle: str = Field(
        min_length=1, description="Built-in profile ('uris', 'odin') or a profile file path."
    )
    seed: int = Field(0, ge=0, description="Default seed of a run (override with --seed).")
    world: World
    behaviors: dict[Name, BehaviorSpec] = Field(min_length=1)
    priority: list[str] = Field(min_length=1, description="Behavior names, highest first.")
    coordinator: Coordinator = Field(Coordinator())
    tasks: list[Task] = Field(min_length=1)

    def focus_task(self) -> str:
        """The task whose measures show the learned policies at work (a sweep's default
        focus): the last that says what it should show (``expect``), else the last."""
        return next((t.name for t in reversed(self.tasks) if t.expect), self.tasks[-1].name)

    def learning_task(self, ref: str) -> int | None:
        """The index of the first task that learns the DOF ``ref`` (``behavior.dof``), None
        when no task does."""
        return next((i for i, t in enumerate(self.tasks) if ref in t.learn), None)

    def learned_dofs(self) -> list[str]:
        """``behavior.dof`` of every DOF a sonql behavior learns, in the file's order (a
        plug-in's fields, whatever their names, declare none)."""
        return [
            f"{name}.{dof}"
            for name, spec in self.behaviors.items()
            if isinstance(spec, SonqlBehavior)
            for dof in spec.dofs
        ]
