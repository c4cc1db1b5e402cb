"""Benchmark: crossing words and the cycle check of G* (issue 3).

Run as ``python benchmarks/bench_homotopy.py``.  Seeded instances:

1. ``crossing_word`` on a 10**6-segment polyline among 100 disk obstacles,
   against a per-segment Python loop (numpy over the 100 cuts for each
   segment) in the same run.  The loop runs on the first 10**5 segments and
   is extrapolated linearly (it is linear by construction); its words are
   checked against the vectorized ones on that prefix.  Goal: >= 50x.
2. ``check_cycles`` for 200 robots and 400 links among 50 obstacles.
   Goal: under 0.5 s.  The baseline is the same check with every
   fundamental cycle read as an explicit polyline by ``crossing_word``.
3. ``same_side_links`` for 200 robots over 500 instants against a per-link
   ``same_side`` loop (no goal; printed only).

The last line is ``goals: met`` or ``goals: missed: ...`` (goals 1 and 2);
the exit status is 1 when a goal is missed.
"""

from __future__ import annotations

import time

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from topo import (
    Disk,
    Word,
    World,
    check_cycles,
    crossing_word,
    cut_system,
    line_of_sight,
    same_side,
    same_side_links,
    simultaneous_conjugator,
)


def best_of(fn, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


# ---------------------------------------------------------------- crossings
def grid_world() -> World:
    centres = [[10.0 * i - 45, 10.0 * j - 45] for i in range(10) for j in range(10)]
    return World(Disk([0, 0], 80), [Disk(c, 2.0) for c in centres])


def corridor_path(n_segments: int, seed: int) -> np.ndarray:
    """A random walk along the corridors between the obstacles, finely sampled."""
    rng = np.random.default_rng(seed)
    sub = 20
    steps = n_segments // sub
    node = np.array([0, 0])
    nodes = [node]
    moves = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])
    for _ in range(steps):
        while True:
            nxt = node + moves[rng.integers(4)]
            if np.all(np.abs(nxt) <= 5):
                break
        node = nxt
        nodes.append(node)
    lattice = 10.0 * np.array(nodes, dtype=float)  # corridor crossings
    t = np.linspace(0, 1, sub, endpoint=False)
    a, b = lattice[:-1], lattice[1:]
    pts = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)
    pts = np.vstack([pts, lattice[-1:]])
    pts[1:-1] += rng.uniform(-1.0, 1.0, pts[1:-1].shape)  # stays 1.5 from the disks
    return pts


def loop_crossings(world: World, path: np.ndarray) -> Word:
    """Baseline: a Python loop over segments, numpy over cuts."""
    cs = cut_system(world)
    n, d = cs.normal, cs.direction
    c = cs.base_points @ n
    st = cs.base_points @ d
    letters: list[int] = []
    for k in range(len(path) - 1):
        a, b = path[k], path[k + 1]
        sa, sb = a @ n, b @ n
        hit = (sa >= c) != (sb >= c)
        if not hit.any():
            continue
        j = np.flatnonzero(hit)
        f = (c[j] - sa) / (sb - sa)
        tt = a @ d + f * (b @ d - a @ d)
        ok = tt > st[j]
        j, f = j[ok], f[ok]
        for jj in j[np.argsort(f)]:
            letters.append(int(jj + 1) if sb >= c[jj] else -int(jj + 1))
    return Word(letters)


def bench_crossing() -> float:
    """Print the crossing_word timings; return the ratio loop / vectorized."""
    world = grid_world()
    path = corridor_path(10**6, seed=1)
    n_seg = len(path) - 1
    t_vec = best_of(lambda: crossing_word(world, path, check=False))
    t_full = best_of(lambda: crossing_word(world, path))  # grid cached after 1st
    prefix = path[: 10**5 + 1]
    t0 = time.perf_counter()
    w_loop = loop_crossings(world, prefix)
    t_loop = (time.perf_counter() - t0) * (n_seg / (len(prefix) - 1))
    assert w_loop == crossing_word(world, prefix), "baseline disagrees"
    w = crossing_word(world, path, check=False)
    print(f"crossing_word: {n_seg} segments, 100 obstacles, |word| = {len(w)}")
    print(f"  vectorized kernel (check=False): {t_vec:8.3f} s")
    print(f"  with free-space check          : {t_full:8.3f} s")
    print(f"  per-segment Python loop (extrap.): {t_loop:8.3f} s")
    print(f"  ratio loop / vectorized = {t_loop / t_vec:6.1f}x   (goal >= 50x)")
    print(f"  ratio loop / with check = {t_loop / t_full:6.1f}x")
    return t_loop / t_vec


# ------------------------------------------------------------------- cycles
def random_world(m: int, seed: int) -> World:
    rng = np.random.default_rng(seed)
    obs: list[Disk] = []
    while len(obs) < m:
        c = rng.uniform(-45, 45, 2)
        r = rng.uniform(1.0, 2.5)
        if np.hypot(*c) + r >= 55:
            continue
        if all(np.hypot(*(c - o.center)) > r + o.radius + 1.0 for o in obs):
            obs.append(Disk(c, r))
    return World(Disk([0, 0], 60), obs)


def swarm_instance(world: World, n: int, n_links: int, seed: int):
    rng = np.random.default_rng(seed)

    def free_points(k):
        out = np.empty((0, 2))
        while len(out) < k:
            p = rng.uniform(-50, 50, (4 * k, 2))
            out = np.vstack([out, p[world.contains(p) & (world.clearance(p) > 0.3)]])
        return out[:k]

    qs = free_points(n)
    qg = free_points(n)
    pairs = set()
    for q in (qs, qg):  # near at start or at goal, links free at both
        _, idx = cKDTree(q).query(q, k=12)
        for i in range(n):
            for j in idx[i, 1:]:
                pairs.add((min(i, int(j)), max(i, int(j))))
    pairs = np.array(sorted(pairs))
    ok = line_of_sight(world, qs[pairs[:, 0]], qs[pairs[:, 1]]) & line_of_sight(
        world, qg[pairs[:, 0]], qg[pairs[:, 1]]
    )
    pairs = pairs[ok]
    order = np.argsort(np.hypot(*(qs[pairs[:, 0]] - qs[pairs[:, 1]]).T))
    links = [tuple(map(int, p)) for p in pairs[order[:n_links]]]
    assert len(links) == n_links, len(links)
    return links, qs, qg


def explicit_check(world, links, qs, qg) -> bool:
    """Baseline: read every fundamental cycle as a polyline with crossing_word."""
    g = nx.Graph(links)
    ok = True
    for comp in nx.connected_components(g):
        root = min(comp)
        tree = nx.bfs_tree(g, root)
        par = {v: u for u, v in tree.edges}
        par[root] = None

        def up(v, par=par):
            out = [v]
            while par[out[-1]] is not None:
                out.append(par[out[-1]])
            return out

        xs, ys = [], []
        for i, j in g.subgraph(comp).edges:
            if tree.has_edge(i, j) or tree.has_edge(j, i):
                continue
            r = up(i)[::-1] + up(j)
            xs.append(crossing_word(world, qs[r]))
            ys.append(crossing_word(world, qg[r]))
        ok &= simultaneous_conjugator(xs, ys) is not None
    return ok


def bench_cycles() -> float:
    """Print the check_cycles timings; return the time of check_cycles (s)."""
    world = random_world(50, seed=3)
    links, qs, qg = swarm_instance(world, 200, 400, seed=4)
    rep = check_cycles(world, links, qs, qg)
    t = best_of(lambda: check_cycles(world, links, qs, qg), repeat=5)
    t_base = best_of(lambda: explicit_check(world, links, qs, qg), repeat=1)
    assert explicit_check(world, links, qs, qg) == rep.necessary
    longest = max(len(c.word_start) + len(c.word_goal) for c in rep.cycles)
    print(
        f"check_cycles: 200 robots, 400 links, 50 obstacles, {len(rep.cycles)} cycles, "
        f"necessary={rep.necessary}, trivial={rep.all_cycles_trivial}, "
        f"longest words={longest}"
    )
    verdict = "PASS" if t < 0.5 else "FAIL"
    print(f"  check_cycles: {t:.3f} s  (goal < 0.5 s: {verdict})")
    print(f"  explicit per-cycle polylines: {t_base:.3f} s  (ratio {t_base / t:.1f}x)")
    return t


def bench_same_side() -> None:
    world = random_world(50, seed=3)
    links, qs, _ = swarm_instance(world, 200, 400, seed=4)
    n_t = 500
    th = np.linspace(0, 4 * np.pi, n_t)[:, None]
    # every robot wiggles on a circle of radius 0.12 (its clearance is > 0.3)
    phase = np.arange(200)[None, :]
    traj = qs[None] + 0.12 * np.stack([np.cos(th + phase), np.sin(th + phase)], -1)
    traj -= traj[:1] - qs[None]  # start exactly at q_start
    ok = line_of_sight(world, traj[:-1].reshape(-1, 2), traj[1:].reshape(-1, 2))
    assert np.all(ok)
    links = [(i, j) for i, j in links if line_of_sight(world, traj[-1, i], traj[-1, j])]
    t_vec = best_of(lambda: same_side_links(world, traj, links))
    t0 = time.perf_counter()
    want = [same_side(world, traj[:, i], traj[:, j]) for i, j in links]
    t_loop = time.perf_counter() - t0
    assert same_side_links(world, traj, links).tolist() == want
    print(f"same_side_links: 200 robots x {n_t} instants, {len(links)} links")
    print(f"  same_side_links: {t_vec:.3f} s;  per-link same_side: {t_loop:.3f} s")
    print(f"  ratio {t_loop / t_vec:.1f}x")


def main() -> int:
    ratio = bench_crossing()
    t_cycles = bench_cycles()
    bench_same_side()
    missed = []
    if not ratio >= 50:
        missed.append(f"crossing_word {ratio:.1f}x < 50x")
    if not t_cycles < 0.5:
        missed.append(f"check_cycles {t_cycles:.3f} s >= 0.5 s")
    print("goals: " + (f"missed: {'; '.join(missed)}" if missed else "met"))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
