"""Benchmark: certified simulation throughput (margin mode), filter vs none.

Two instances, each simulated twice in the same run with the same steps:
with the cheap filter (only links near failing go to
``topo.links_broken_during``) and with every link of G* certified by
``topo.links_broken_during`` every step.  The two runs must be bit-identical
(the filter is sound), which is asserted.

(a) ``examples/fig7.json`` (5 robots, 5 links, 4 obstacles), ``--steps``
    ticks (default 3,000); goal >= 3,000 steps/s.
(b) A seeded swarm of 1,000 robots on a jittered lattice, 3,000 links, 50
    disk obstacles, ``--big-steps`` ticks (default 100); goal >= 50 steps/s.

Run ``python benchmarks/bench_simulate.py [--seed S]``.  Timings are the
best of ``--repeat`` runs, in wall-clock and in CPU time of this process
(``time.process_time``; single-threaded numpy, so the latter is what the
code costs when the machine is shared); the load average is printed.  The
exit status is 1 when a goal is missed in wall-clock time (the per-CPU-second
rates are printed beside, for a shared machine).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from analysis import Control, Scenario, load_scenario
from analysis._sim.loop import run
from topo import Disk, SphereWorld, comm_graph

ROOT = Path(__file__).resolve().parents[1]


def big_instance(seed: int = 0, n_side=(40, 25), n_links=3000, n_obs=50):
    """1,000 robots (40 x 25 lattice, spacing 1.2, jitter 0.1), 3,000 links."""
    rng = np.random.default_rng(seed)
    R = 60.0
    nx_, ny_ = n_side
    gx, gy = np.meshgrid(np.arange(nx_) * 1.2, np.arange(ny_) * 1.2, indexing="ij")
    lattice = np.stack([gx.ravel(), gy.ravel()], axis=1)
    starts = lattice + [-50.0, -14.0] + rng.uniform(-0.1, 0.1, lattice.shape)
    goals = starts + [50.0, 0.0]
    boxes = [
        (starts.min(0) - 2, starts.max(0) + 2),
        (goals.min(0) - 2, goals.max(0) + 2),
    ]
    obs: list[Disk] = []
    while len(obs) < n_obs:
        r = rng.uniform(1.0, 3.0)
        c = rng.uniform(-R, R, 2)
        if np.hypot(*c) + r >= R - 1.0:
            continue
        if any(np.all(c > lo - r) and np.all(c < hi + r) for lo, hi in boxes):
            continue
        if all(np.hypot(*(c - o.center)) > r + o.radius + 0.5 for o in obs):
            obs.append(Disk(c, r))
    world = SphereWorld(Disk([0, 0], R), obs)
    idx = np.arange(nx_ * ny_).reshape(nx_, ny_)
    pairs = [
        np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], 1),
        np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
        np.stack([idx[:-1, :-1].ravel(), idx[1:, 1:].ravel()], 1),
        np.stack([idx[1:, :-1].ravel(), idx[:-1, 1:].ravel()], 1),
    ]
    links = np.concatenate(pairs)[:n_links]
    control = Control(k=4.0, dt=0.02, max_time=1000.0)
    s = Scenario(world, starts, goals, [tuple(e) for e in links.tolist()], 2.0, control)
    G = comm_graph(world, s.starts, s.rho_max)
    assert all(G.has_edge(i, j) for i, j in s.links)
    return s


def measure(s: Scenario, steps: int, repeat: int) -> dict:
    out = {}
    results = {}
    for name, flt in (("filter", True), ("reference", False)):
        best = cpu = np.inf
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            r = run(s, use_filter=flt, max_steps=steps)
            best = min(best, time.perf_counter() - t0)
            cpu = min(cpu, time.process_time() - c0)
        n = len(r.times) - 1
        out[name] = n / best
        out[name + "_cpu"] = n / cpu
        results[name] = r
    assert results["filter"] == results["reference"], "filter changed the run"
    out["steps"] = len(results["filter"].times) - 1
    out["outcome"] = results["filter"].outcome
    out["shortened"] = results["filter"].shortened_steps
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--big-steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    s7 = load_scenario(ROOT / "examples" / "fig7.json")
    run(s7, max_steps=20)  # warm up
    a = measure(s7, args.steps, args.repeat)
    print(
        f"(a) fig7, {a['steps']} steps: {a['filter']:,.0f} steps/s with the filter, "
        f"{a['reference']:,.0f} steps/s certifying every link exactly "
        f"({a['filter'] / a['reference']:.2f}x; goal >= 3,000 steps/s); per CPU "
        f"second: {a['filter_cpu']:,.0f} and {a['reference_cpu']:,.0f}"
    )
    big = big_instance(args.seed)
    b = measure(big, args.big_steps, max(1, args.repeat - 1))
    print(
        f"(b) {big.n_robots} robots, {len(big.links)} links, "
        f"{big.world.n_obstacles} obstacles, {b['steps']} steps: "
        f"{b['filter']:,.1f} steps/s with the filter, {b['reference']:,.1f} steps/s "
        f"certifying every link exactly ({b['filter'] / b['reference']:.2f}x; "
        f"goal >= 50 steps/s); per CPU second: {b['filter_cpu']:,.1f} and "
        f"{b['reference_cpu']:,.1f}; {b['shortened']} steps shortened"
    )
    missed = [
        name
        for name, r, goal in (("(a)", a, 3000), ("(b)", b, 50))
        if r["filter"] < goal
    ]
    print("goals: " + (f"missed by {', '.join(missed)}" if missed else "met"))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
