"""Seed (and parameter) sweeps: many runs of one mission, each a pure function of its seed.

Runs go to a process pool (each worker loads the mission itself: a path and overrides
pickle, models need not) or to Ray (``backend="ray"``: a local Ray instance, or a
cluster's workers, which get the loaded mission itself, so they need no copy of its
files). Either way a run is the same run, so the summaries are the same. :func:`report`
condenses the summaries into what a person compares across seeds (the ``missionkit sweep``
table, ``benchmarks/reproduce.py``'s markdown).
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import math
import multiprocessing
import os
import signal
import statistics
import threading
from collections.abc import Callable, Collection, Generator, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, TypeVar

from missionkit.mission.base import check_seed, plural
from missionkit.mission.models import (
    CONVERGENCE_THRESHOLD,
    CONVERGENCE_WINDOW,
    mean_reward_measure,
    task_measure,
)

if TYPE_CHECKING:
    from missionkit.mission.loader import LoadedMission
    from missionkit.runner import MissionRun

#: Where a sweep's runs go: processes of this machine, or Ray's workers.
BACKENDS = ("process", "ray")


T = TypeVar("T")


class WorkerDied(RuntimeError):
    """A worker process died mid-run (out of memory, kill -9): the sweep is cut short."""


class BackendUnavailable(RuntimeError):
    """The backend asked for cannot run the sweep: Ray not installed (it is an optional
    dependency), or no Ray cluster at the address given."""


#: The papers' bar for a learned DOF (000 §IV: X in 350 iterations, yaw in 200) and for
#: following afterwards (the mean reward the issue asks of the learned policies).
WITHIN_ITERATIONS = 350
GOOD_MEAN_REWARD = 0.7


def run_seed(
    path: str | Path,
    seed: int,
    overrides: Sequence[str] = (),
    runs_dir: str | Path | None = None,
) -> dict[str, Any]:
    """The summary of one run of the mission at ``path``; with ``runs_dir``, its run
    directory is ``runs_dir/seed-N`` (:func:`run_dir`), else it has none (FileExistsError
    if it exists: a run is never written over another)."""
    seed = check_seed(seed)
    (out,) = _free_dirs([runs_dir], [[seed]])
    return _summary(_load(path, overrides), seed, out)


def _free_dirs(
    runs_dirs: Sequence[str | Path | None], seeds: Sequence[Iterable[int]]
) -> list[Path | None]:
    """The variants' ``runs_dirs`` as paths, once none of the directories of the runs each
    is to make (of its ``seeds``) exists and no two variants share one: a run directory
    already there would make each run a crash of its own, counted as a mission that failed
    (FileExistsError, ValueError)."""
    dirs = [None if d is None else Path(d) for d in runs_dirs]
    given = [d for d in dirs if d is not None]
    if len(set(given)) < len(given):
        raise ValueError("two variants share a runs directory: their runs would be named alike")
    pairs = zip(dirs, seeds, strict=True)
    taken = [p for d, ss in pairs if d is not None for s in ss if (p := run_dir(d, s)).exists()]
    if taken:
        more = f" (and {plural(len(taken) - 1, 'other')})" if len(taken) > 1 else ""
        raise FileExistsError(
            f"{taken[0]}{more} already exists: a sweep never writes over a run (give a new "
            "runs directory)"
        )
    return dirs


def run_dir(runs_dir: Path, seed: int) -> Path:
    """Where a sweep that keeps its runs puts the run of ``seed``."""
    return runs_dir / f"seed-{seed}"


def _load(path: str | Path, overrides: Sequence[str]) -> LoadedMission:
    """The mission as ``missionkit run`` loads it (:func:`missionkit.runner.load`)."""
    from missionkit.runner import load

    if not isinstance(path, str | os.PathLike):  # a LoadedMission: the workers load the file
        raise TypeError(f"a sweep runs a mission file: give its path, got {path!r}")
    return load(path, overrides)


def checked_seeds(seeds: Iterable[int]) -> list[int]:
    """The seeds of a sweep, each once: a run is named by its seed (ValueError otherwise)."""
    if not isinstance(seeds, Iterable) or isinstance(seeds, str):
        raise TypeError(f"seeds are an iterable of integers (range(16), [3, 7]), got {seeds!r}")
    out = [check_seed(seed) for seed in seeds]
    if len(set(out)) < len(out):
        twice = next(s for i, s in enumerate(out) if s in out[:i])
        raise ValueError(f"seed {twice} given twice: each run of a sweep is named by its seed")
    return out


def _summary(
    loaded: LoadedMission,
    seed: int,
    runs_dir: Path | None,
    made: Callable[[MissionRun], None] | None = None,
) -> dict[str, Any]:
    """The run's summary; a run that crashed (a bug) is a run that did not succeed, with
    its error, so that one seed does not lose the sweep the others. ``made`` is given the
    run before it starts (a pool worker's SIGTERM handler stops it)."""
    from missionkit.runner import MissionRun, RunOptions, unmade_summary

    out = None if runs_dir is None else run_dir(runs_dir, seed)
    try:
        run = MissionRun(loaded, RunOptions(seed=seed, out=out))
    except Exception as e:  # a behavior's constructor (a plug-in's bug) on this seed
        return unmade_summary(loaded, seed, e)
    if made is not None:
        made(run)
    try:
        return run.run().summary
    except Exception as e:
        summary = run.summary("failure")
        summary["error"] = run.error or f"{type(e).__name__}: {e}"  # the run's names a behavior
        return summary


def iter_sweep(
    path: str | Path,
    seeds: Iterable[int],
    overrides: Sequence[str] = (),
    workers: int = 1,
    runs_dir: str | Path | None = None,
    backend: str = "process",
    address: str | None = None,
) -> Generator[dict[str, Any], None, None]:
    """Summaries of one run per seed, in seed order, each as soon as it and those before
    it are done; ``workers > 1`` uses processes. Closing the iterator (or Ctrl-C in the
    parent) cancels the runs not started. With ``runs_dir``, each run keeps its run
    directory there (:func:`run_dir`), as ``missionkit run --seed N --out`` would write it.
    ``backend="ray"`` runs them on Ray: the cluster at ``address`` (``"auto"``: the one
    this machine is part of), else a local instance of ``workers`` CPUs.

    The mission is loaded here first, so that an invalid one (or override) raises
    :class:`~missionkit.mission.errors.MissionInvalid` before any run starts.
    :class:`WorkerDied` when a worker dies; :class:`BackendUnavailable` when Ray is asked
    for and not installed, or no cluster answers at ``address``.
    """
    grid = iter_grid(path, seeds, [overrides], workers, [runs_dir], backend, address)
    with contextlib.closing(grid):
        for _, summary in grid:
            yield summary


def iter_grid(
    path: str | Path,
    seeds: Iterable[int],
    variants: Sequence[Sequence[str]],
    workers: int = 1,
    runs_dirs: Sequence[str | Path | None] | None = None,
    backend: str = "process",
    address: str | None = None,
    done: Sequence[Collection[int]] | None = None,
) -> Generator[tuple[int, dict[str, Any]], None, None]:
    """(variant, summary) of one run per seed of each variant (a list of overrides), as
    :func:`iter_sweep` runs one: seed by seed, the variants of a seed one after the other,
    on one pool, so that a sweep cut short has run the variants on the same seeds and they
    compare seed for seed. ``runs_dirs``: where each variant keeps its run directories;
    ``done``: each variant's seeds not to run (a sweep resumed has their summaries).
    Every variant is loaded before any run starts, and the runs are of those missions: an
    edit of the file meanwhile changes none of them."""
    if backend not in BACKENDS:
        raise ValueError(f"backend '{backend}': one of {', '.join(BACKENDS)}")
    if isinstance(variants, str) or any(isinstance(v, str) for v in variants):
        raise TypeError("each variant is a list of overrides (PATH=VALUE strings), not a string")
    seeds = checked_seeds(seeds)
    sets = [tuple(v) for v in variants]
    given = list(runs_dirs) if runs_dirs is not None else [None] * len(sets)
    if len(given) != len(sets):
        raise ValueError(f"{len(sets)} variants, but {len(given)} run directories")
    skip = [set(d) for d in done] if done is not None else [set() for _ in sets]
    if len(skip) != len(sets):
        raise ValueError(f"{len(sets)} variants, but {len(skip)} sets of seeds done")
    pending = [(v, s) for s in seeds for v in range(len(sets)) if s not in skip[v]]
    dirs = _free_dirs(given, [[s for w, s in pending if w == v] for v in range(len(sets))])
    loaded = [_load(path, v) for v in sets]
    jobs = [_Job(v, s, dirs[v]) for v, s in pending]
    if backend == "ray":
        results = _on_ray(loaded, jobs, workers, address)
    elif workers <= 1:
        results = (_summary(loaded[j.variant], j.seed, j.runs_dir) for j in jobs)
    else:
        results = _on_pool(loaded, jobs, workers)
    with contextlib.closing(results):
        order = iter(jobs)
        for summary in results:
            try:
                yield next(order).variant, summary
            except KeyboardInterrupt:  # thrown in by the caller: the runs still going end
                for late in after_interrupt(results):
                    yield next(order).variant, late
                raise


class _Job(NamedTuple):
    """One run of a sweep: a variant's index, the seed, where the run directory goes."""

    variant: int
    seed: int
    runs_dir: Path | None


#: A pool worker's copy of the sweep's loaded missions, one per variant (_start_worker).
_WORKER_MISSIONS: list[LoadedMission] = []
#: The pool's "start no run" (its parent's Ctrl-C), in a worker (_start_worker).
_WORKER_STOP: list[_EventLike] = []
#: The run a pool worker has in hand, if any (_run_job), for its SIGTERM handler.
_WORKER_RUN: list[MissionRun] = []
#: Set in a pool worker by SIGTERM: it starts no run, and leaves (_worker_terminated).
_WORKER_LEAVING = threading.Event()
#: How long a worker told to leave waits for the pool's own "stop" before it goes.
LEAVE_GRACE_S = 2.0


class _EventLike(Protocol):
    """A threading or multiprocessing Event, as a worker reads it."""

    def is_set(self) -> bool: ...


class _NotStarted(NamedTuple):
    """A job a worker was given but did not run (Ctrl-C, or its SIGTERM, came first)."""

    seed: int


def _start_worker(loaded: list[LoadedMission], stop: _EventLike) -> None:
    """A pool worker gets the missions once, as loaded before any run, not their file.
    Ctrl-C is the parent's, which sets ``stop`` (the jobs already queued to the workers
    then start no run); SIGTERM is the worker's own (_worker_terminated)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_terminated)
    _WORKER_MISSIONS[:] = loaded
    _WORKER_STOP[:] = [stop]


def _worker_terminated(signum: int, frame: object) -> None:
    """SIGTERM (a scheduler ending the job's whole process group, or the pool's
    ``terminate()`` of a broken pool): the run in hand ends at its next step as
    ``interrupted``, its files whole, and is handed back; no other starts; the worker leaves
    once the pool stops it, or :data:`LEAVE_GRACE_S` later at the latest (a broken pool waits
    for its workers to exit, and never stops them)."""
    if _WORKER_LEAVING.is_set():
        return
    _WORKER_LEAVING.set()
    for run in _WORKER_RUN:
        run.request_stop()
    leave = threading.Timer(LEAVE_GRACE_S, os._exit, (128 + signum,))
    leave.daemon = True
    leave.start()


def _run_job(job: _Job) -> dict[str, Any] | _NotStarted:
    if _WORKER_LEAVING.is_set() or any(stop.is_set() for stop in _WORKER_STOP):
        return _NotStarted(job.seed)
    try:
        return _summary(_WORKER_MISSIONS[job.variant], job.seed, job.runs_dir, _hold)
    finally:
        _WORKER_RUN.clear()


def _hold(run: MissionRun) -> None:
    """The run in hand, where SIGTERM finds it; one made as SIGTERM came is stopped too."""
    _WORKER_RUN[:] = [run]
    if _WORKER_LEAVING.is_set():
        run.request_stop()


def after_interrupt(results: Generator[T, None, None]) -> Iterator[T]:
    """What a sweep's generator (:func:`iter_grid`'s) still yields once a KeyboardInterrupt
    is thrown into it: the runs its workers had started, which end (none starts)."""
    try:
        yield results.throw(KeyboardInterrupt())
        yield from results
    except (KeyboardInterrupt, StopIteration):
        return


def _on_pool(
    loaded: list[LoadedMission], jobs: list[_Job], workers: int
) -> Generator[dict[str, Any], None, None]:
    """The runs on a process pool, in the jobs' order. A KeyboardInterrupt (a signal while
    it waits, or thrown in while the caller handles a summary) starts no more runs; those
    a worker has started end, and are yielded before it is raised again: a run the sweep
    waited for is a run it keeps (with ``--keep-runs``, its directory is whole; one a SIGTERM
    to the whole group cut short says ``interrupted``). A worker stopped by a SIGTERM of its
    own, the parent not told, is a worker lost: WorkerDied."""
    context = multiprocessing.get_context()
    stop = context.Event()
    pool = ProcessPoolExecutor(
        workers, mp_context=context, initializer=_start_worker, initargs=(loaded, stop)
    )
    futures = [pool.submit(_run_job, j) for j in jobs]
    i = 0
    try:
        while i < len(futures):
            try:
                summary = _result(futures[i])
                i += 1
                if isinstance(summary, _NotStarted):
                    raise WorkerDied(f"one was sent SIGTERM: seed {summary.seed} did not run")
                if summary["outcome"] == "interrupted":
                    raise WorkerDied(f"one was sent SIGTERM: seed {summary['seed']} cut short")
                yield summary
            except KeyboardInterrupt:
                stop.set()  # the jobs queued to the workers run nothing
                for f in futures[i:]:
                    f.cancel()  # refused by those given to a worker, which end on their own
                given = itertools.takewhile(lambda f: not f.cancelled(), futures[i:])
                for f in list(given):
                    if not isinstance(late := _result(f), _NotStarted):
                        yield late
                raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _result(future: Future[dict[str, Any] | _NotStarted]) -> dict[str, Any] | _NotStarted:
    try:
        return future.result()
    except BrokenProcessPool as e:
        raise WorkerDied("out of memory, or killed?") from e


def _on_ray(
    loaded: list[LoadedMission], jobs: list[_Job], workers: int, address: str | None
) -> Generator[dict[str, Any], None, None]:
    """The runs as Ray tasks, one CPU each; a Ray this call started is shut down after."""
    try:
        import ray
        from ray.exceptions import RayError
    except ImportError as e:
        raise BackendUnavailable("it needs Ray: pip install 'missionkit[ray]'") from e
    import logging

    started = not ray.is_initialized()
    if started:
        _check_reachable(address)
        with _signals_kept():
            try:
                ray.init(
                    address=address,
                    num_cpus=None if address is not None else workers,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level=logging.WARNING,
                )
            except ConnectionError as e:  # "auto" with no cluster on this machine
                raise BackendUnavailable(str(e)) from e
    try:
        run = ray.remote(_summary)
        missions = [ray.put(m) for m in loaded]  # once, not once a seed
        refs = [
            # Ray's workers have their own cwd: the run directories' path made absolute
            run.remote(missions[j.variant], j.seed, j.runs_dir and j.runs_dir.resolve())
            for j in jobs
        ]
        done = 0
        try:
            for ref in refs:
                try:
                    summary = ray.get(ref)
                except RayError as e:  # a run's own errors are in its summary: this is Ray's
                    raise WorkerDied(f"{type(e).__name__}: {e}") from e
                done += 1
                yield summary
        finally:
            # Closed early (Ctrl-C, a worker died): the shutdown below ends the rest (a
            # local Ray goes down, a cluster drops the tasks of a driver gone); cancelling
            # first races in Ray 2.61's task manager, which then aborts the process ("Tried
            # to complete task that was not pending"). A Ray the caller started is told.
            for ref in refs[done:] if not started else ():
                ray.cancel(ref)
    finally:
        if started:
            ray.shutdown()


def _check_reachable(address: str | None, timeout: float = 5.0) -> None:
    """BackendUnavailable unless a cluster's ``host:port`` takes a connection: Ray itself
    retries a wrong address forever (``None``, ``auto`` and ``ray://`` are left to it)."""
    if address is None or address == "auto" or "://" in address:
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise BackendUnavailable(f"'{address}' is not a cluster's HOST:PORT (or auto)")
    import socket

    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as e:
        raise BackendUnavailable(f"no Ray cluster answers at {address} ({e})") from e


@contextlib.contextmanager
def _signals_kept() -> Iterator[None]:
    """Around ``ray.init``: SIGINT ignored inside, so that the local Ray's processes inherit
    that (a terminal's Ctrl-C goes to the whole process group: it should stop the sweep,
    not Ray under it), and the caller's SIGINT and SIGTERM handlers back after (Ray sets a
    SIGTERM handler of its own that exits at once). Only the main thread can set them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        for s, handler in previous.items():
            if handler is not None:  # None: not a handler Python set, nor can set back
                signal.signal(s, handler)


def sweep(
    path: str | Path,
    seeds: Iterable[int],
    overrides: Sequence[str] = (),
    workers: int = 1,
    runs_dir: str | Path | None = None,
    backend: str = "process",
    address: str | None = None,
) -> list[dict[str, Any]]:
    """Summaries of one run per seed, in seed order (:func:`iter_sweep`, all of them)."""
    return list(iter_sweep(path, seeds, overrides, workers, runs_dir, backend, address))


def task_mean(summary: dict[str, Any], task: str, ref: str) -> float | None:
    """The mean reward of a learned DOF during one task of a run (its last attempt), if it ran."""
    for t in reversed(summary["tasks"]):
        if t["name"] == task:
            value = t.get("mean_reward", {}).get(ref)
            return None if value is None else float(value)
    return None


def unmet(summary: dict[str, Any]) -> list[tuple[str, float | None]]:
    """The bars the run's mission declares that it did not meet, (measure, value), counted
    as a sweep counts them (:func:`expected`; no 0.7 stand-in)."""
    if not summary.get("expects"):
        return []
    seed = summary["seed"]
    return [(m, b.seeds[seed][0]) for m, b in expected([summary]).items() if not b.seeds[seed][1]]


def interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (95% for the default ``z``) of a success rate seen as ``k``
    of ``n``: what "every seed" of ``n`` tried says of the next one (1024/1024 still allows
    0.4% failures), and whether two counts differ by more than seed noise."""
    if n <= 0:
        raise ValueError("an interval needs at least one run")
    p, z2 = k / n, z * z
    scale = 1 + z2 / n
    center = (p + z2 / (2 * n)) / scale
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / scale
    return max(0.0, center - half), min(1.0, center + half)


def share(k: int, n: int, label: str = "95% interval ") -> str:
    """``k/n`` with its 95% interval, as the report shows every count."""
    lo, hi = interval(k, n)
    width = 100 * (hi - lo)  # in percent; two significant digits of it shown
    digits = max(0, min(3, 1 - math.floor(math.log10(width))))
    return f"{k}/{n} ({label}{100 * lo:.{digits}f}-{100 * hi:.{digits}f}%)"


def _stats(values: Sequence[float]) -> str:
    return f"median {statistics.median(values):.0f}, max {max(values):.0f}" if values else "-"


def difference(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float]:
    """The difference of two rates, ``k2/n2 - k1/n1``, and its 95% interval (Newcombe's
    hybrid score interval, from the two Wilson intervals): whether a variant's count differs
    from the shipped one's by more than seed noise (the interval excludes 0)."""
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = interval(k1, n1)
    l2, u2 = interval(k2, n2)
    d = p2 - p1
    return d, d - math.hypot(p2 - l2, u1 - p1), d + math.hypot(u2 - p2, p1 - l1)


def _refs(runs: Sequence[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(ref for r in runs for ref in r["learning"]))


def _converged(runs: Sequence[dict[str, Any]], ref: str) -> list[int]:
    its = [r["learning"][ref]["iterations_to_converge"] for r in runs if ref in r["learning"]]
    return [i for i in its if i is not None]


def _task_means(runs: Sequence[dict[str, Any]], focus: str | None, ref: str) -> dict[int, float]:
    """Seed -> the DOF's mean reward in the ``focus`` task, for the runs that reached it."""
    if focus is None:
        return {}
    return {r["seed"]: m for r in runs if (m := task_mean(r, focus, ref)) is not None}


class Bar(NamedTuple):
    """One bar a task expects (a learned DOF's least mean reward, or with ``dof`` None the
    least wall distance), over the runs that reached the task: seed -> (value, met)."""

    task: str
    dof: str | None
    bar: float
    seeds: dict[int, tuple[float | None, bool]]

    def passes(self) -> dict[int, bool]:
        return {seed: met for seed, (_, met) in self.seeds.items()}

    def values(self) -> list[float]:
        """The values measured (a run that measured nothing has none)."""
        return [v for v, _ in self.seeds.values() if v is not None]

    def row(self) -> tuple[str, str]:
        """The report's row: the value over the runs (median, or least) and the count."""
        values = self.values()
        if self.dof is None:
            from missionkit.display import fixed

            label, stat = f"minimum wall distance in {self.task}", "> {:g} m"
            value = f"{fixed(min(values), '.3f')} m, " if values else ""
        else:
            label, stat = f"{self.dof}: mean reward in {self.task}", ">= {:g}"
            value = f"median {statistics.median(values):.2f}, " if values else ""
        return label, f"{value}{stat.format(self.bar)} in {share(*_count(self.passes()))}"


def expected(runs: Sequence[dict[str, Any]], focus: str | None = None) -> dict[str, Bar]:
    """Per measure (``"target_following.x: mean reward >= 0.7 in follow_circle"``), the bar
    of a task's ``expect`` over the runs that reached the task and judged it (not cut
    short): a mean reward of its last attempt, the least wall distance of all of them. Runs
    of a mission that declares no bar (or from before ``expect``) are held to
    :data:`GOOD_MEAN_REWARD` for every learned DOF in the ``focus`` task."""
    if not any(r.get("expects") for r in runs):
        return _held_to_good(runs, focus)
    out: dict[str, Bar] = {}
    for r in runs:
        attempts: dict[tuple[str, str], list[dict[str, Any]]] = {}
        for t in r["tasks"]:
            for e in t.get("expect", ()):
                attempts.setdefault((t["name"], e["measure"]), []).append(e)
        for (task, measure), es in attempts.items():
            last = es[-1]
            if last["met"] is None:  # cut short by a signal or a crash: not judged
                continue
            bar = out.setdefault(
                task_measure(measure, task), Bar(task, last.get("dof"), last["bar"], {})
            )
            if bar.dof is None:
                walls = [e["value"] for e in es if e["value"] is not None]
                seen = (min(walls) if walls else None, all(e["met"] for e in es))
            else:
                seen = (last["value"], bool(last["met"]))
            bar.seeds[r["seed"]] = seen
    return out


def _held_to_good(runs: Sequence[dict[str, Any]], focus: str | None) -> dict[str, Bar]:
    out: dict[str, Bar] = {}
    if focus is None:
        return out
    for ref in _refs(runs):
        means = _task_means(runs, focus, ref)
        if means:
            seeds: dict[int, tuple[float | None, bool]] = {
                seed: (m, m >= GOOD_MEAN_REWARD) for seed, m in means.items()
            }
            out[task_measure(mean_reward_measure(ref, GOOD_MEAN_REWARD), focus)] = Bar(
                focus, ref, GOOD_MEAN_REWARD, seeds
            )
    return out


def passes(runs: Sequence[dict[str, Any]], focus: str | None = None) -> dict[str, dict[int, bool]]:
    """Per measure the report counts, each run's seed and whether it passed: the mission
    succeeded, each learned DOF converged within the papers' iterations, each bar the tasks
    expect was met (:func:`expected`), the run had no collision."""
    return _passes(runs, expected(runs, focus))


def _passes(runs: Sequence[dict[str, Any]], bars: dict[str, Bar]) -> dict[str, dict[int, bool]]:
    checked_seeds(r["seed"] for r in runs)  # each count is of runs named by their seed
    out: dict[str, dict[int, bool]] = {
        "missions that succeed": {r["seed"]: r["outcome"] == "success" for r in runs}
    }
    for ref in _refs(runs):
        out[f"{ref}: within {WITHIN_ITERATIONS} iterations"] = {
            r["seed"]: (i := r["learning"].get(ref, {}).get("iterations_to_converge")) is not None
            and i <= WITHIN_ITERATIONS
            for r in runs
        }
    out |= {measure: bar.passes() for measure, bar in bars.items()}
    out["runs without a collision"] = {r["seed"]: r["safety"]["collisions"] == 0 for r in runs}
    return out


def counts(runs: Sequence[dict[str, Any]], focus: str | None = None) -> dict[str, tuple[int, int]]:
    """:func:`passes` as (k, n) per measure (what the report shows with its interval)."""
    return {m: _count(p) for m, p in passes(runs, focus).items()}


def _count(passed: dict[int, bool]) -> tuple[int, int]:
    return sum(passed.values()), len(passed)


def compare(
    a: Sequence[dict[str, Any]],
    b: Sequence[dict[str, Any]],
    focus: str | None = None,
    changed_only: bool = False,
) -> list[tuple[str, str, str, str, str]]:
    """(measure, A, B, B - A, seeds) rows of two sweeps (a variant against the shipped
    mission): each count, the difference with its 95% interval and "differs" where that
    excludes 0, and of the seeds both ran, those only B fails and those only A fails
    (a change that moves failures between seeds shows as both). ``changed_only``: only
    the measures some seed passes on one side and not the other."""
    pa, pb = passes(a, focus), passes(b, focus)
    rows = []
    for measure in dict.fromkeys([*pa, *pb]):
        if changed_only and pa.get(measure) == pb.get(measure):
            continue
        ka, kb = (_count(p[measure]) if measure in p else None for p in (pa, pb))
        a_shown, b_shown = (share(*k, label="") if k else "-" for k in (ka, kb))
        if ka is None or kb is None:
            # a bar one sweep's mission expects and the other's does not (or a DOF it lacks)
            rows.append((measure, a_shown, b_shown, f"only in {'A' if kb is None else 'B'}", "-"))
            continue
        d, lo, hi = difference(*ka, *kb)
        verdict = "differs" if lo > 0 or hi < 0 else "within noise"
        change = f"{100 * d:+.3g} pp ({100 * lo:+.3g} to {100 * hi:+.3g}): {verdict}"
        both = pa[measure].keys() & pb[measure].keys()
        broken = sorted(s for s in both if pa[measure][s] and not pb[measure][s])
        fixed = sorted(s for s in both if pb[measure][s] and not pa[measure][s])
        moved = f"of {len(both)}: only B fails {_seeds(broken)}, only A {_seeds(fixed)}"
        if broken or fixed:
            moved += f"; sign test p = {sign_test(len(broken), len(fixed)):.2g}"
        rows.append((measure, a_shown, b_shown, change, moved if both else "no seed in both"))
    return rows


def sign_test(b: int, c: int) -> float:
    """The exact two-sided sign (McNemar) test's p-value for ``b`` seeds that fail only one
    way against ``c`` only the other: how often chance alone splits ``b + c`` so unevenly."""
    n = b + c
    tail = sum(math.comb(n, i) for i in range(min(b, c) + 1)) / float(2**n)
    return min(1.0, 2 * tail)


def _seeds(seeds: list[int], most: int = 8) -> str:
    """'none', '3 (5, 9, 12)', '12 (1, 2, ..., 8, ...)'."""
    if not seeds:
        return "none"
    listed = ", ".join(map(str, seeds[:most])) + (", ..." if len(seeds) > most else "")
    return f"{len(seeds)} ({listed})"


def report(runs: Iterable[dict[str, Any]], focus: str | None = None) -> list[tuple[str, str]]:
    """(measure, value) rows over the runs of one mission: outcomes, each learned DOF's
    iterations to converge and mean reward in the ``focus`` task (where the learned policy
    is put to work), each bar the tasks expect (:func:`expected`), safety and speed.
    ``missionkit sweep``'s default focus is the mission's ``Mission.focus_task()`` (None
    here: no task's mean rewards beyond the bars; a task no run reached has none either,
    which the mission, not its runs, can tell from a misspelt name). ``runs`` may be
    :func:`iter_sweep`'s iterator."""
    runs = list(runs)
    n = len(runs)
    if not n:
        return [("runs", "0")]
    bars = expected(runs, focus)
    c = {m: _count(p) for m, p in _passes(runs, bars).items()}
    rows = [("missions that succeed", share(*c["missions that succeed"]))]
    in_runs: collections.Counter[tuple[str, str]] = collections.Counter()
    attempts: collections.Counter[tuple[str, str]] = collections.Counter()
    for r in runs:
        ended = _not_succeeded(r)
        in_runs.update(ended.keys())
        attempts.update(ended)
    if in_runs:
        failed = ", ".join(
            f"{name} ({outcome}): {plural(v, 'run')}"
            + (f" ({attempts[name, outcome]} attempts)" if attempts[name, outcome] > v else "")
            for (name, outcome), v in sorted(in_runs.items())
        )
        rows.append(("tasks that did not succeed", failed))
    restarted = sorted(r["seed"] for r in runs if r.get("restarts"))
    if restarted:  # their learning was done again: the counts below are of the new learners
        rows.append(("runs restarted (on_failure: restart_from)", _seeds(restarted)))
    for ref in _refs(runs):  # each said by its run, and in no count below: said here
        diverged = sorted(r["seed"] for r in runs if r["learning"].get(ref, {}).get("divergences"))
        if diverged:
            rows.append((f"{ref}: diverged (weights restored, learning stopped)", _seeds(diverged)))
    for ref in _refs(runs):
        conv = _converged(runs, ref)
        within = share(*c[f"{ref}: within {WITHIN_ITERATIONS} iterations"])
        rows.append(
            (
                f"{ref}: converged (mean{CONVERGENCE_WINDOW} >= {CONVERGENCE_THRESHOLD})",
                f"{len(conv)}/{n}, within {WITHIN_ITERATIONS} iterations {within}; {_stats(conv)}",
            )
        )
        mine = {b.task: b.row() for b in bars.values() if b.dof == ref}
        if focus not in mine and (means := _task_means(runs, focus, ref)):
            median = f"median {statistics.median(means.values()):.2f}"
            rows.append((f"{ref}: mean reward in {focus}", median))
        rows += mine.values()
    from missionkit.display import fixed

    if least := _least_wall(runs):
        rows.append(("minimum wall distance", least))
    kept_off = {b.task: b.row() for b in bars.values() if b.dof is None}
    if focus not in kept_off and (in_focus := _focus_values(runs, focus, "min_wall_distance_m")):
        rows.append((f"minimum wall distance in {focus}", f"{fixed(min(in_focus), '.3f')} m"))
    rows += kept_off.values()
    # the learned DOFs' rewards count the frames that see the target: how long they did not
    unseen = _focus_values(runs, focus, "target_unseen_s")
    if unseen:
        rows.append(
            (
                f"target out of view in {focus}",
                f"median {statistics.median(unseen):.1f} s, max {max(unseen):.1f} s",
            )
        )
    rows.append(("collisions", str(sum(r["safety"]["collisions"] for r in runs))))
    if rtf := _median_rtf(runs):
        rows.append((_rtf_label(runs), f"median {rtf}"))
    return rows


#: The report's row of the runs' speed, with learning on (what the papers' 500x is of).
RTF = "real-time factor (learning on)"


def _rtf_label(runs: Sequence[dict[str, Any]]) -> str:
    """The speed row's name: of a mission that learns, it says learning was on."""
    return RTF if any(r.get("learning") for r in runs) else "real-time factor"


def _least_wall(runs: Sequence[dict[str, Any]]) -> str | None:
    """The least wall distance over the runs, shown (None if none measured one)."""
    from missionkit.display import fixed

    walls = [w for r in runs if (w := r["safety"]["min_wall_distance_m"]) is not None]
    return f"{fixed(min(walls), '.3f')} m" if walls else None


def _median_rtf(runs: Sequence[dict[str, Any]]) -> str | None:
    """The runs' median real-time factor, shown (None if none has one)."""
    rtf = [r["real_time_factor"] for r in runs if r.get("real_time_factor")]
    return f"{statistics.median(rtf):.0f}x" if rtf else None


def brief(runs: Sequence[dict[str, Any]], focus: str | None = None) -> dict[str, str]:
    """:func:`report` in short cells, for variants side by side: each count as ``k/n``
    (:func:`passes`), each learned DOF's median iterations to converge and median mean
    reward under each bar, the least wall distance and the median real-time factor."""
    if not runs:
        return {"runs": "0"}
    bars = expected(runs, focus)
    cells = {m: "{}/{}".format(*_count(p)) for m, p in _passes(runs, bars).items()}
    for ref in _refs(runs):
        conv = _converged(runs, ref)
        median = f"{statistics.median(conv):.0f}" if conv else "-"
        cells[f"{ref}: median iterations to converge"] = median
    for bar in bars.values():
        if bar.dof is not None and (values := bar.values()):
            cells[f"{bar.dof}: median mean reward in {bar.task}"] = (
                f"{statistics.median(values):.2f}"
            )
    if least := _least_wall(runs):
        cells["minimum wall distance"] = least
    if rtf := _median_rtf(runs):
        cells[_rtf_label(runs)] = rtf
    return cells


def _focus_values(runs: Sequence[dict[str, Any]], focus: str | None, key: str) -> list[float]:
    """``key`` of every attempt of the focus task over the runs (those that have it)."""
    return [
        float(t[key])
        for r in runs
        for t in r["tasks"]
        if t["name"] == focus and t.get(key) is not None
    ]


def _not_succeeded(run: dict[str, Any]) -> collections.Counter[tuple[str, str]]:
    """(task, outcome) -> how many of the run's attempts and passes of the task ended so."""
    return collections.Counter(
        (t["name"], t["outcome"]) for t in run["tasks"] if t["outcome"] != "success"
    )


def failed(runs: Sequence[dict[str, Any]]) -> list[str]:
    """One line per run that did not succeed, naming the tasks that did not and why (the
    last attempt's reason): what to look at first."""
    lines = []
    for r in runs:
        if r["outcome"] != "success":
            why = {(t["name"], t["outcome"]): t.get("reason") for t in r["tasks"]}  # the last
            bad = [
                f"{t} {o}" + (f" x{v}" if v > 1 else "") + (f": {why[t, o]}" if why[t, o] else "")
                for (t, o), v in _not_succeeded(r).items()
            ]
            said = "error" not in r or any(r["error"] in (w or "") for w in why.values())
            parts = [", ".join(bad)] if bad else []
            parts += [] if said else [r["error"]]
            lines.append(f"seed {r['seed']}: {r['outcome']} ({'; '.join(parts)})")
    return lines


def poor(
    runs: Sequence[dict[str, Any]], focus: str | None = None
) -> dict[str, list[tuple[int, float | None]]]:
    """Per bar the tasks expect (:func:`expected`), the runs (seed, value) that did not meet
    it, worst first (no value at all first)."""
    out: dict[str, list[tuple[int, float | None]]] = {}
    for measure, bar in expected(runs, focus).items():
        low = [(int(seed), value) for seed, (value, met) in bar.seeds.items() if not met]
        if low:
            out[measure] = sorted(low, key=lambda p: -math.inf if p[1] is None else p[1])
    return out
