"""Mission runner speed: real-time factor and where a behavior step's time goes (not a test).

    .venv/bin/python benchmarks/bench_runner.py [MISSION ...] [--seed N] [--repeat N]
        [--max-sim-time S] [--no-breakdown] [--against PKG_DIR] [--json]

For each mission (default: uris_follow, odin_follow, uris_wall) it runs the mission twice
without instrumentation, with ``RunOptions(out=None)`` and with a temporary run directory,
and reports sim time, wall time and the real-time factor (best of ``--repeat``), also per
CPU second of the process (steadier than wall time on a shared machine). Then one
instrumented run (``out`` a temporary directory) times every component of the loop of
``MissionRun._behavior_step`` by wrapping the methods from here (the library is not
touched), with the process CPU clock by default (``--clock wall`` for perf_counter):
microseconds per call and per behavior step, split into the steps in which a SONQL learner
swept its database ("learning" steps) and the others. The wrappers cost ~1 us a call, so
the instrumented run is slower than the clean ones.
It also times the SONQL learner itself (``act`` and one sweep, with
``benchmarks/bench_learner.py``), in the same process, so its ratios are comparable.

``--against PKG_DIR`` compares with another copy of the package (a directory holding a
``missionkit/`` folder, e.g. the code before a change): the script runs itself in
subprocesses, alternately on that copy and on this one, keeps the best of each and
prints them side by side. Each copy runs its own ``missions/`` when PKG_DIR has them (a
change may change the mission language too), else this checkout's (``--missions-dir``).
Writes ``benchmarks/out/runner.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
MISSIONS = HERE.parent / "missions"
OUT = HERE / "out" / "runner.json"
DEFAULT_MISSIONS = ("uris_follow", "odin_follow", "uris_wall")

#: (label, module, class, method): the components of one behavior step, in loop order.
#: A component's time is its own (exclusive of the components it calls: ``_observe`` is
#: without ``Positioning.measure`` and ``Camera.observe``, ``BehaviorLayer.step`` without
#: the learners', ``SONQL.learn`` without its sweeps).
COMPONENTS: tuple[tuple[str, str, str, str], ...] = (
    ("1 sensors: MissionRun._observe", "missionkit.runner", "MissionRun", "_observe"),
    ("  Positioning.measure", "missionkit.sim.sensors", "Positioning", "measure"),
    ("  Camera.observe", "missionkit.sim.sensors", "Camera", "observe"),
    ("2 behaviors: BehaviorLayer.step", "missionkit.behaviors.layer", "BehaviorLayer", "step"),
    ("  SONQL.observe", "missionkit.learning.sonql", "SONQL", "observe"),
    ("  SONQL.learn", "missionkit.learning.sonql", "SONQL", "learn"),
    ("  SONQL._sweep", "missionkit.learning.sonql", "SONQL", "_sweep"),
    ("  SONQL.act_info", "missionkit.learning.sonql", "SONQL", "act_info"),
    ("3 coordinator: coordinate", "missionkit.coordination", "TreeCoordinator", "coordinate"),
    ("  BehaviorLayer.feedback", "missionkit.behaviors.layer", "BehaviorLayer", "feedback"),
    ("4 control: LowLevelControl.step", "missionkit.sim.control", "LowLevelControl", "step"),
    ("5 vehicle: Vehicle.step", "missionkit.sim.vehicle", "Vehicle", "step"),
    ("6 world: TargetMover.step", "missionkit.sim.target", "TargetMover", "step"),
    ("7 telemetry: MissionRun._row", "missionkit.runner", "MissionRun", "_row"),
    ("  RunDirectory.row (csv)", "missionkit.telemetry", "RunDirectory", "row"),
    ("  RunDirectory.event", "missionkit.telemetry", "RunDirectory", "event"),
    ("8 tasks: ActiveTask.record", "missionkit.deliberative", "ActiveTask", "record"),
    ("  ActiveTask.check", "missionkit.deliberative", "ActiveTask", "check"),
)
REST = "(rest of the loop)"


def _import_attr(module: str, name: str) -> Any:
    mod = __import__(module, fromlist=[name])
    return getattr(mod, name)


class Probe:
    """Wraps the component methods; sorts their time into learning and other steps.

    Times are exclusive ("self" time): a wrapped call inside another wrapped call (a sweep
    inside ``BehaviorLayer.step``) counts for itself only, so the components of a step add
    up to the step, the rest being the loop's own code.
    """

    def __init__(self, clock: Callable[[], float] = time.process_time) -> None:
        self.clock = clock
        # label -> [calls, self seconds, inclusive seconds], for learning (0) / other (1) steps
        self.stats: dict[str, list[list[float]]] = defaultdict(
            lambda: [[0, 0.0, 0.0], [0, 0.0, 0.0]]
        )
        self.steps = [0, 0]
        self.step_time = [0.0, 0.0]
        self.learning_now = False
        self._pending: dict[str, list[float]] = defaultdict(lambda: [0, 0.0, 0.0])
        self._children: list[float] = []  # per open wrapped call: time of wrapped callees
        self._iter_start: float | None = None

    def wrap(self, label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        pending = self._pending
        children = self._children
        clock = self.clock

        def timed(*args: Any, **kwargs: Any) -> Any:
            children.append(0.0)
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = clock() - t0
                inner = children.pop()
                if children:
                    children[-1] += elapsed
                rec = pending[label]
                rec[0] += 1
                rec[1] += elapsed - inner
                rec[2] += elapsed

        return timed

    def learn_hook(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        def learn(*args: Any, **kwargs: Any) -> Any:
            done = fn(*args, **kwargs)
            if done:
                self.learning_now = True
            return done

        return learn

    def iteration_boundary(self) -> None:
        """Called at each _behavior_step entry: closes the previous loop iteration."""
        now = self.clock()
        if self._iter_start is not None:
            self._close(now)
        self._iter_start = now

    def finish(self) -> None:
        """Drop the last iteration: its time runs on into the end of the run (checkpoints,
        fsync of the files), which is no behavior step."""
        self._pending.clear()
        self._iter_start = None

    def _close(self, now: float) -> None:
        assert self._iter_start is not None
        k = 0 if self.learning_now else 1
        self.steps[k] += 1
        self.step_time[k] += now - self._iter_start
        for label, values in self._pending.items():
            rec = self.stats[label][k]
            for i, v in enumerate(values):
                rec[i] += v
        self._pending.clear()
        self.learning_now = False


@contextmanager
def instrumented(probe: Probe) -> Iterator[None]:
    """Patch the component methods on their classes for the duration (then restore)."""
    saved: list[tuple[Any, str, Any]] = []
    try:
        for label, module, cls_name, method in COMPONENTS:
            try:
                cls = _import_attr(module, cls_name)
            except (ImportError, AttributeError):
                continue
            fn = cls.__dict__.get(method)
            if fn is None:
                continue
            saved.append((cls, method, fn))
            wrapped = probe.wrap(label, fn)
            if method == "learn":
                wrapped = probe.learn_hook(wrapped)
            setattr(cls, method, wrapped)
        runner_cls = _import_attr("missionkit.runner", "MissionRun")
        step_fn = runner_cls.__dict__["_behavior_step"]
        saved.append((runner_cls, "_behavior_step", step_fn))

        def behavior_step(self: Any) -> Any:
            probe.iteration_boundary()
            return step_fn(self)

        runner_cls._behavior_step = behavior_step
        yield
    finally:
        probe.finish()
        for cls, method, fn in reversed(saved):
            setattr(cls, method, fn)


def run_once(
    missions_dir: Path, mission: str, seed: int, out: bool, max_sim_time: float | None
) -> dict[str, float]:
    from missionkit.mission.loader import load_mission
    from missionkit.runner import MissionRun, RunOptions

    loaded = load_mission(missions_dir / f"{mission}.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "run" if out else None
        run = MissionRun(loaded, RunOptions(seed=seed, out=target, max_sim_time=max_sim_time))
        c0, t0 = time.process_time(), time.perf_counter()
        result = run.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = float(result.summary["sim_time_s"])
    sweeps = sum(run.layer.unit(ref).learner.sweeps for ref in run.learned)
    return {
        "sim_s": sim,
        "wall_s": wall,
        "cpu_s": cpu,
        "rtf": sim / wall,
        "rtf_cpu": sim / cpu,
        "steps": float(result.summary["steps"]),
        "sweeps": float(sweeps),
    }


CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.process_time, "wall": time.perf_counter}


def breakdown(
    missions_dir: Path, mission: str, seed: int, max_sim_time: float | None, clock: str = "cpu"
) -> dict[str, Any]:
    """One instrumented run: per component, calls, self us per step, inclusive us per call."""
    probe = Probe(CLOCKS[clock])
    with instrumented(probe):
        clean = run_once(missions_dir, mission, seed, True, max_sim_time)
    steps = [max(1, n) for n in probe.steps]
    out: dict[str, Any] = {"steps": probe.steps, "wall_s": clean["wall_s"], "components": {}}
    out["step_us"] = [1e6 * t / n for t, n in zip(probe.step_time, steps, strict=True)]
    rest = list(out["step_us"])
    for label, *_ in COMPONENTS:
        if label not in probe.stats:
            continue
        per = probe.stats[label]
        out["components"][label] = {
            "calls_per_step": [per[k][0] / steps[k] for k in (0, 1)],
            "self_us_per_step": [1e6 * per[k][1] / steps[k] for k in (0, 1)],
            "us_per_call": [1e6 * per[k][2] / max(1, per[k][0]) for k in (0, 1)],
        }
        for k in (0, 1):
            rest[k] -= out["components"][label]["self_us_per_step"][k]
    out["components"][REST] = {
        "calls_per_step": [1.0, 1.0],
        "self_us_per_step": rest,
        "us_per_call": rest,
    }
    return out


def learner_costs(quick: bool) -> dict[str, float]:
    sys.path.insert(0, str(HERE))
    import bench_learner

    agent = bench_learner.make_agent()
    s = [0.1, -0.2]
    k = 0.25 if quick else 1.0
    act = bench_learner.per_call_us(lambda: agent.act(s, greedy=True), int(2000 * k), repeat=5)
    sweep = bench_learner.per_call_us(lambda: agent.learn(1), int(400 * k), repeat=5)
    return {"act_us": act[0], "sweep_us": sweep[0], "sweep_per_act": sweep[0] / act[0]}


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Everything for one package copy (the one importable here)."""
    import missionkit

    results: dict[str, Any] = {"package": str(Path(next(iter(missionkit.__path__))).resolve())}
    results["missions_dir"] = str(args.missions_dir.resolve())
    results["learner"] = learner_costs(args.quick)
    results["python"] = sys.version.split()[0]
    for mission in args.missions:
        best: dict[str, dict[str, float]] = {}
        for _ in range(args.repeat):
            for key, out in (("out=None", False), ("out=dir", True)):
                r = run_once(args.missions_dir, mission, args.seed, out, args.max_sim_time)
                if key not in best or r["cpu_s"] < best[key]["cpu_s"]:
                    best[key] = r
        entry: dict[str, Any] = {"runs": best}
        if not args.no_breakdown:
            entry["breakdown"] = breakdown(
                args.missions_dir, mission, args.seed, args.max_sim_time, args.clock
            )
        results[mission] = entry
    return results


# ---------------------------------------------------------------------------- printing


def _fmt(x: float) -> str:
    return f"{x:9.1f}"


def print_results(columns: list[tuple[str, dict[str, Any]]], missions: list[str]) -> None:
    names = [n for n, _ in columns]
    cols = "".join(f"{n[:9]:>9s}" for n in names)
    print("SONQL learner, best us per call (bench_learner.make_agent: 50 samples):")
    for key, label in (("act_us", "act(s, greedy=True)"), ("sweep_us", "learn(1): one sweep")):
        print(f"  {label:34s}" + "".join(_fmt(r["learner"][key]) for _, r in columns))
    for mission in missions:
        print(f"\n== {mission}" + (f"   [{' | '.join(names)}]" if len(names) > 1 else ""))
        for key in ("out=None", "out=dir"):
            rs = [r[mission]["runs"][key] for _, r in columns]
            print(f"  {'wall s, ' + key:34s}" + "".join(f"{x['wall_s']:9.3f}" for x in rs))
            print(f"  {'x real time, ' + key:34s}" + "".join(_fmt(x["rtf"]) for x in rs))
            print(
                f"  {'x real time per CPU s, ' + key:34s}" + "".join(_fmt(x["rtf_cpu"]) for x in rs)
            )
        for name, r in columns:
            r0 = r[mission]["runs"]["out=None"]
            print(
                f"  {name}: sim {r0['sim_s']:.1f} s, {r0['steps']:.0f} behavior steps,"
                f" {r0['sweeps']:.0f} sweeps (clean runs: best of the repeats)"
            )
        if "breakdown" not in columns[0][1][mission]:
            continue
        bds = [r[mission]["breakdown"] for _, r in columns]
        n_learn, n_other = bds[0]["steps"]
        print(
            f"  instrumented run (out=dir): self us per step in {n_learn} learning steps"
            f" | in {n_other} other steps | us per call (inclusive), other steps"
        )
        print(f"  {'component':34s}{'calls':>6s}{cols} |{'calls':>6s}{cols} |{cols}")
        for label in [c[0] for c in COMPONENTS] + [REST]:
            parts = [bd["components"].get(label) for bd in bds]
            ref = next((p for p in parts if p is not None), None)
            if ref is None:
                continue
            row = f"  {label:34s}"
            for k in (0, 1):
                row += f"{ref['calls_per_step'][k]:6.1f}"
                row += "".join(_fmt(p["self_us_per_step"][k]) if p else f"{'-':>9s}" for p in parts)
                row += " |"
            if label != REST:
                k = 1 if ref["calls_per_step"][1] > 0 else 0
                row += "".join(_fmt(p["us_per_call"][k]) if p else f"{'-':>9s}" for p in parts)
            print(row)
        row = f"  {'whole step':34s}"
        for k in (0, 1):
            row += f"{'':6s}" + "".join(_fmt(bd["step_us"][k]) for bd in bds) + " |"
        print(row)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="*", default=list(DEFAULT_MISSIONS))
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=2, help="clean runs per mode (best kept)")
    parser.add_argument("--max-sim-time", type=float, default=None, help="cap each run (s)")
    parser.add_argument("--no-breakdown", action="store_true", help="skip the instrumented run")
    parser.add_argument("--quick", action="store_true", help="fewer learner calls")
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="clock of the breakdown: process CPU time (default; other processes do not"
        " count, ~1 us more per timed call) or wall time",
    )
    parser.add_argument(
        "--missions-dir", type=Path, default=MISSIONS, help="where the mission files are"
    )
    parser.add_argument("--against", type=Path, default=None, help="baseline package directory")
    parser.add_argument("--rounds", type=int, default=2, help="alternations with --against")
    parser.add_argument("--json", action="store_true", help="print the results as JSON only")
    args = parser.parse_args()
    missions = list(args.missions)

    if args.against is None:
        results = measure(args)
        if args.json:
            print(json.dumps(results))
            return
        columns = [("this", results)]
    else:
        argv = [a for a in sys.argv[1:] if a not in ("--json",)]
        i = argv.index("--against")
        del argv[i : i + 2]
        envs = {
            "base": {**os.environ, "PYTHONPATH": str(args.against.resolve())},
            "this": {**os.environ, "PYTHONPATH": str(HERE.parent)},
        }
        # Each copy runs its own missions when it has them (the mission language may differ).
        base_missions = args.against / "missions"
        dirs = {
            "base": base_missions if base_missions.is_dir() else args.missions_dir,
            "this": args.missions_dir,
        }
        collected: dict[str, list[dict[str, Any]]] = {"base": [], "this": []}
        for _ in range(args.rounds):
            for name, env in envs.items():
                proc = subprocess.run(
                    [sys.executable, __file__, *argv, "--missions-dir", str(dirs[name]), "--json"],
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                    cwd=tempfile.gettempdir(),
                )
                collected[name].append(json.loads(proc.stdout.strip().splitlines()[-1]))
        columns = [(name, _best_of(rs)) for name, rs in collected.items()]
        results = {name: r for name, r in columns}
        if args.json:
            print(json.dumps(results))
            return
    print_results(columns, missions)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(dict(columns), indent=1) + "\n")
    print(f"\nwrote {OUT}")


def _best_of(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Per measurement, the least disturbed of several rounds (lowest time)."""
    best = dict(results[0])
    best["learner"] = {k: min(r["learner"][k] for r in results) for k in ("act_us", "sweep_us")}
    best["learner"]["sweep_per_act"] = best["learner"]["sweep_us"] / best["learner"]["act_us"]
    for key, value in results[0].items():
        if not isinstance(value, dict) or "runs" not in value:
            continue
        entry: dict[str, Any] = {"runs": {}}
        for mode in value["runs"]:
            entry["runs"][mode] = min(
                (r[key]["runs"][mode] for r in results), key=lambda x: x["cpu_s"]
            )
        if "breakdown" in value:
            entry["breakdown"] = min(
                (r[key]["breakdown"] for r in results), key=lambda b: b["wall_s"]
            )
        best[key] = entry
    return best


if __name__ == "__main__":
    main()
