"""Scenario loading cost relative to the bare JSON parser, same run.

A seeded sphere world (radius 100, 100 disjoint disk obstacles) with 20,000
robots and 40,000 links is saved, then timed three ways:

* ``json.loads`` of the file text (the baseline: parsing only);
* ``load_scenario`` (read + nesting pre-scan + parse + full validation);
* validation of robot positions with a per-robot Python loop over
  ``World.clearance`` (what a naive loader would do), against the vectorized
  check inside ``Scenario``.

Run ``python benchmarks/bench_scenario.py``.  It states no goal: it prints the
times and ratios only, and its exit status is 0 (unless it fails).
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

import analysis._validate as v
from analysis import Scenario, load_scenario, save_scenario
from topo import Disk, SphereWorld


def best(f, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def instance(seed: int = 0) -> Scenario:
    rng = np.random.default_rng(seed)
    disks: list[Disk] = []
    while len(disks) < 100:
        c = rng.uniform(-80, 80, 2)
        r = rng.uniform(1, 4)
        if np.hypot(*c) + r < 99 and all(
            np.hypot(*(c - d.center)) > r + d.radius + 0.5 for d in disks
        ):
            disks.append(Disk(c, r))
    world = SphereWorld(Disk([0, 0], 100), disks)
    pts = rng.uniform(-95, 95, (200_000, 2))
    pts = pts[world.clearance(pts) > 0][:40_000]
    n = len(pts) // 2
    links = {tuple(sorted(p)) for p in rng.integers(0, n, (50_000, 2)) if p[0] != p[1]}
    return Scenario(world, pts[:n], pts[n:], sorted(links)[:40_000], 5.0)


def main() -> int:
    s = instance()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.json"
        save_scenario(s, path)
        text = path.read_text()
        size = len(text) / 2**20
        t_json = best(lambda: json.loads(text))
        t_scan = best(lambda: v._json_bracket_depth(text))
        t_load = best(lambda: load_scenario(path))
    world, q = s.world, np.vstack([s.starts, s.goals])
    t_loop = best(lambda: [world.clearance(p) > 0 for p in q], repeat=1)
    t_vec = best(lambda: world.clearance(q) > 0)
    print(
        f"{s.n_robots} robots, {len(s.links)} links, {world.n_obstacles} obstacles, {size:.1f} MiB"
    )
    print(f"json.loads          {t_json * 1e3:8.1f} ms  (baseline)")
    print(
        f"nesting pre-scan    {t_scan * 1e3:8.1f} ms  ratio {t_scan / t_json:5.2f} x baseline"
    )
    print(
        f"load_scenario       {t_load * 1e3:8.1f} ms  ratio {t_load / t_json:5.2f} x baseline"
    )
    print(f"position check loop {t_loop * 1e3:8.1f} ms")
    print(
        f"position check vec  {t_vec * 1e3:8.1f} ms  speed-up {t_loop / t_vec:6.1f} x"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
