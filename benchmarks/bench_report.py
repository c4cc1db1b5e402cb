"""Benchmark: the full feasibility report (``swarmlink check`` without --simulate).

Run as ``python benchmarks/bench_report.py``.  Goals (issue 10):

* ``examples/fig8.json`` (12 robots, 15 links, 6 obstacles) under 1 s;
* 100 robots, 200 links, 20 disk obstacles under 8 s.

The navigation-function work is done once per robot and batched across
robots (critical points per robot, ``separatrices_many`` for all saddles of
all robots, one ``flow_paths`` call for all starts); the script also times
those stages alone and an unbatched baseline of the same work (one
``separatrices`` and one ``flow_path`` call per robot), in the same run.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

import navfn
from analysis import Control, Scenario, feasibility_report, load_scenario
from analysis._evidence import TRACE_TOL
from topo import Disk, SphereWorld

ROOT = Path(__file__).resolve().parents[1]


def big_scenario(seed: int = 10) -> Scenario:
    """100 robots on a 10 x 10 grid crossing a field of 20 disks; 200 links."""
    rng = np.random.default_rng(seed)
    side = 1.0
    grid = side * np.array([[c - 4.5, r - 4.5] for r in range(10) for c in range(10)])
    starts, goals = grid + [-20.0, 0.0], grid @ [[0, 1], [-1, 0]] + [20.0, 0.0]
    disks: list[Disk] = []
    while len(disks) < 20:
        c = rng.uniform([-12, -24], [12, 24])
        r = rng.uniform(0.8, 2.0)
        if np.hypot(*c) + r > 28.0:
            continue
        if any(np.hypot(*(c - d.center)) < r + d.radius + 1.0 for d in disks):
            continue
        disks.append(Disk(c, r))
    world = SphereWorld(Disk([0.0, 0.0], 30.0), disks)
    idx = {(r, c): 10 * r + c for r in range(10) for c in range(10)}
    links = [(idx[r, c], idx[r, c + 1]) for r in range(10) for c in range(9)]
    links += [(idx[r, c], idx[r + 1, c]) for r in range(9) for c in range(10)]
    links += [(idx[r, r], idx[r + 1, r + 1]) for r in range(9)]
    links += [(idx[r, 9 - r], idx[r + 1, 8 - r]) for r in range(9)]
    links += [(idx[0, 2], idx[1, 3]), (idx[8, 2], idx[9, 3])]
    assert len(links) == 200
    return Scenario(world, starts, goals, links, 1.5, Control(k=25.0))


def best_of(fn, repeat: int) -> tuple[float, float]:
    """Best wall-clock and best CPU time (process_time) of ``repeat`` calls.

    On a shared machine the CPU time is the better measure of the code: the
    work is single-threaded, so it equals the wall time of an idle machine.
    """
    walls, cpus = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return min(walls), min(cpus)


def stages(s: Scenario) -> None:
    nfs = [
        navfn.NavigationFunction(s.world, g, k)
        for g, k in zip(s.goals, s.robot_k, strict=True)
    ]
    t = time.perf_counter()
    cps = [navfn.critical_points(f) for f in nfs]
    t_cp = time.perf_counter() - t
    sad = [[c for c in cc if c.kind == "saddle"] for cc in cps]
    t = time.perf_counter()
    navfn.separatrices_many(nfs, saddles=sad, tol=TRACE_TOL)
    t_sep = time.perf_counter() - t
    t = time.perf_counter()
    navfn.flow_paths(nfs, s.starts, tol=TRACE_TOL)
    t_flow = time.perf_counter() - t
    print(
        f"  stages (wall): critical_points {t_cp:.2f} s, separatrices_many {t_sep:.2f} s, "
        f"flow_paths {t_flow:.2f} s"
    )
    sample = list(range(0, len(nfs), max(1, len(nfs) // 10)))
    t = time.perf_counter()
    for i in sample:
        navfn.separatrices_many([nfs[i]], saddles=[sad[i]], tol=TRACE_TOL)
        navfn.flow_path(nfs[i], s.starts[i], tol=TRACE_TOL)
    t_base = (time.perf_counter() - t) * len(nfs) / len(sample)
    print(
        f"  unbatched baseline (one call per robot; {len(sample)} robots timed, "
        f"scaled): {t_base:.2f} s vs batched {t_sep + t_flow:.2f} s "
        f"({t_base / (t_sep + t_flow):.1f}x)"
    )


def main() -> int:
    s8 = load_scenario(ROOT / "examples" / "fig8.json")
    rep = feasibility_report(s8)
    w8, c8 = best_of(lambda: feasibility_report(s8), 3)
    print(
        f"fig8.json ({rep.verdict}): full report {w8:.2f} s wall, {c8:.2f} s CPU (goal < 1 s)"
    )
    big = big_scenario()
    rep = feasibility_report(big)
    wb, cb = best_of(lambda: feasibility_report(big), 2)
    n_cov = sum(lk["covered"] for lk in rep.links)
    print(
        f"100 robots, 200 links, 20 obstacles ({rep.verdict}, {n_cov} links "
        f"covered): full report {wb:.2f} s wall, {cb:.2f} s CPU (goal < 8 s)"
    )
    print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    stages(big)
    ok = min(w8, c8) < 1.0 and min(wb, cb) < 8.0
    print("goals met" if ok else "GOAL MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
