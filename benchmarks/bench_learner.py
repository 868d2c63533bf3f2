"""Per-call cost of the SONQL learner: ``python benchmarks/bench_learner.py [--quick]``.

Prints microseconds per call, best of several repeats (the least disturbed by other
processes), for the control path (``act``) and the learning path (one sweep of a full
50-sample database; both compiled with numba, ``missionkit.learning.network``), next to
two alternatives that were considered: the same network in plain numpy, and the sweep
written with torch autograd + ``torch.optim.SGD``. (The hand-written torch sweep shipped
before the numba one is measured side by side with ``bench_runner.py --against``.)
Not a test: numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch

from missionkit.learning import SONQL

torch.set_num_threads(1)


def per_call_us(fn: Callable[[], object], number: int, repeat: int = 7) -> tuple[float, float]:
    """(best, median) microseconds per call over ``repeat`` batches of ``number`` calls."""
    for _ in range(max(10, number // 10)):
        fn()  # warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number * 1e6)
    return min(times), statistics.median(times)


def make_agent(update: str = "batch") -> SONQL:
    """Default settings, a full database of 50 samples (density 0 so none replace)."""
    agent = SONQL.from_settings(density=0.0, seed=0, update=update)
    rng = np.random.default_rng(0)
    for _ in range(50):
        agent.observe(
            rng.uniform(-1, 1, 2),
            float(rng.choice(agent.actions)),
            float(rng.integers(-1, 2)),
            rng.uniform(-1, 1, 2),
        )
    assert len(agent.database) == 50
    return agent


def numpy_alternative(agent: SONQL) -> dict[str, Callable[[], object]]:
    """The same forward / sweep in numpy (what a torch-free learner would cost)."""
    sd = {k: v.numpy().copy() for k, v in agent.state_dict().items()}
    w1, b1, w2, b2 = (
        sd["hidden.0.weight"],
        sd["hidden.0.bias"],
        sd["output.weight"],
        sd["output.bias"],
    )
    grid = agent.actions
    x_act = np.empty((len(grid), 3))
    x_act[:, 2] = grid
    data = agent.database.snapshot()
    n, res = len(data), len(grid)
    x_next = np.empty((n, res, 3))
    x_next[:, :, 2] = grid
    state = np.array([0.1, -0.2])

    def act() -> int:
        x_act[:, :2] = state
        q = np.tanh(x_act @ w1.T + b1) @ w2.T + b2
        return int(np.argmax(q))

    def sweep() -> float:
        nonlocal w1, b1, w2, b2
        x_next[:, :, :2] = data[:, None, 4:]
        xn = x_next.reshape(-1, 3)
        qn = (np.tanh(xn @ w1.T + b1) @ w2.T + b2).reshape(n, res).max(1)
        target = data[:, 3] + 0.9 * qn
        x = data[:, :3]
        h = np.tanh(x @ w1.T + b1)
        err = (h @ w2.T + b2).ravel() - target
        dy = (err / n)[:, None]
        gw2, gb2 = dy.T @ h, dy.sum(0)
        dz = (dy @ w2) * (1 - h * h)
        gw1, gb1 = dz.T @ x, dz.sum(0)
        w1, b1, w2, b2 = w1 - 0.1 * gw1, b1 - 0.1 * gb1, w2 - 0.1 * gw2, b2 - 0.1 * gb2
        return float(err @ err)

    return {"act": act, "sweep": sweep}


def autograd_sweep(agent: SONQL) -> Callable[[], object]:
    """The sweep with torch.nn + autograd + torch.optim.SGD (the obvious implementation)."""
    net = torch.nn.Sequential(torch.nn.Linear(3, 6), torch.nn.Tanh(), torch.nn.Linear(6, 1))
    net = net.double()
    opt = torch.optim.SGD(net.parameters(), lr=0.1)
    data = torch.from_numpy(agent.database.snapshot())
    grid = torch.from_numpy(agent.actions.copy())
    n, res = data.shape[0], grid.shape[0]
    xn = torch.cat([data[:, 4:].repeat_interleave(res, 0), grid.repeat(n)[:, None]], 1)
    x = data[:, :3]

    def sweep() -> float:
        with torch.no_grad():
            target = data[:, 3] + 0.9 * net(xn).view(n, res).amax(1)
        loss = 0.5 * torch.nn.functional.mse_loss(net(x).view(-1), target)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        return float(loss.detach())

    return sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer calls (a rough figure)")
    args = parser.parse_args()
    k = 0.2 if args.quick else 1.0

    agent = make_agent()
    s = np.array([0.1, -0.2])
    steps = agent.settings.sweeps_per_step
    rows: list[tuple[str, tuple[float, float]]] = [
        (
            "act(s, greedy=True)  [one forward of 21 rows]",
            per_call_us(lambda: agent.act(s, greedy=True), int(4000 * k)),
        ),
        ("act(s)  [epsilon 0.3]", per_call_us(lambda: agent.act(s), int(4000 * k))),
        ("q_values(s)", per_call_us(lambda: agent.q_values(s), int(4000 * k))),
        (
            "observe(...)  [full database]",
            per_call_us(lambda: agent.observe(s, 0.0, 0.0, s), int(4000 * k)),
        ),
        ("learn(1)  [one sweep, 50 samples]", per_call_us(lambda: agent.learn(1), int(1000 * k))),
        (f"learn()  [{steps} sweeps, one step]", per_call_us(lambda: agent.learn(), int(100 * k))),
    ]
    papers = make_agent("per_sample")
    rows.append(
        (
            "learn(1)  [update: per_sample, 50 steps of one sample]",
            per_call_us(lambda: papers.learn(1), int(1000 * k)),
        )
    )
    agent = make_agent()  # observe() above replaced samples; restore a full database
    alt = numpy_alternative(agent)
    rows += [
        (
            "  numpy: greedy act forward (no lock, no checks)",
            per_call_us(alt["act"], int(4000 * k)),
        ),
        ("  numpy: one sweep (hand-written gradients)", per_call_us(alt["sweep"], int(1000 * k))),
        (
            "  torch autograd + nn + optim.SGD: one sweep",
            per_call_us(autograd_sweep(agent), int(1000 * k)),
        ),
    ]

    # The control path while the background thread sweeps as fast as it can. The control
    # thread is periodic (here every 1 ms; 300 ms on URIS), so it must win the GIL back.
    bg = make_agent()
    bg.start_background()
    try:
        time.sleep(0.05)
        before = bg.sweeps
        t0 = time.perf_counter()
        lat = []
        for _ in range(int(1000 * k)):
            t = time.perf_counter()
            bg.act(s)
            lat.append((time.perf_counter() - t) * 1e6)
            time.sleep(0.001)
        rate = (bg.sweeps - before) / (time.perf_counter() - t0)
    finally:
        bg.stop_background()
    lat.sort()

    import numba

    print(
        f"SONQL per-call cost (numba {numba.__version__}, torch {torch.__version__},"
        f" {torch.get_num_threads()} thread,"
        f" float64, hidden {list(agent.settings.hidden)}, {len(agent.actions)} actions)"
    )
    print(f"{'call':<52} {'best us':>9} {'median us':>10}")
    for name, (best, med) in rows:
        print(f"{name:<52} {best:>9.1f} {med:>10.1f}")
    print(
        f"act every 1 ms with the background thread running: median {lat[len(lat) // 2]:.1f} us,"
        f" p99 {lat[int(len(lat) * 0.99)]:.1f} us, {rate:.0f} sweeps/s in the background"
    )


if __name__ == "__main__":
    main()
