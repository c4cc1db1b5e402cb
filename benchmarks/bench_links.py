"""Benchmark: comm_graph and links_broken_during against naive baselines.

Seeded instance: 1,000 robots uniform in a disk of radius 50 with 50 disjoint
disk obstacles (rejection sampled, robots in free space), rho_max = 8.

(a) ``topo.comm_graph`` vs a per-pair Python loop with shapely ``intersects``
    (LineString vs buffered disks), measured in the same run.
(b) ``topo.links_broken_during`` on 10,000 link-steps (both robots take a
    random step of length <= 0.5) vs sampling each step at 1,000 instants in
    vectorized numpy.

Run ``python benchmarks/bench_links.py [--seed S]``; prints times and ratios
(goal: >= 50x on both: (a) against the naive loop, (b) against sampling) and
a final ``goals: met`` / ``goals: missed: ...`` line; the exit status is 1
when a goal is missed.
"""

from __future__ import annotations

import argparse
import math
import time

import networkx as nx
import numpy as np
import shapely

from topo import Disk, SphereWorld, comm_graph, links_broken_during

R_WS, N_ROBOTS, N_OBS, RHO = 50.0, 1000, 50, 8.0


def make_instance(seed: int = 0):
    rng = np.random.default_rng(seed)
    obs: list[Disk] = []
    while len(obs) < N_OBS:
        r = rng.uniform(1.0, 4.0)
        c = rng.uniform(-R_WS, R_WS, 2)
        if np.hypot(*c) + r >= R_WS - 1.0:
            continue
        if all(np.hypot(*(c - o.center)) > r + o.radius + 0.5 for o in obs):
            obs.append(Disk(c, r))
    world = SphereWorld(Disk([0, 0], R_WS), obs)
    pts = np.zeros((0, 2))
    while len(pts) < N_ROBOTS:
        rad = R_WS * np.sqrt(rng.uniform(0, 1, 4 * N_ROBOTS))
        ang = rng.uniform(0, 2 * np.pi, 4 * N_ROBOTS)
        cand = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
        pts = np.concatenate([pts, cand[world.contains(cand)]])
    return world, pts[:N_ROBOTS], rng


def baseline_graph(world, pos, rho):
    """Naive reference: per-pair, per-disk Python loop with shapely.

    Builds the same graph as ``comm_graph`` (``distance`` and ``clearance``
    edge attributes); LOS via ``LineString.intersects(buffered disk)``.
    """
    disks = [
        shapely.Point(o.center).buffer(o.radius, quad_segs=16) for o in world.obstacles
    ]
    for d in disks:
        shapely.prepare(d)
    G = nx.Graph()
    G.add_nodes_from(range(len(pos)))
    P = pos.tolist()
    for i in range(len(P)):
        xi, yi = P[i]
        for j in range(i + 1, len(P)):
            xj, yj = P[j]
            dist = math.hypot(xj - xi, yj - yi)
            if dist > rho:
                continue
            line = shapely.LineString([P[i], P[j]])
            if any(line.intersects(d) for d in disks):
                continue
            clear = min(line.distance(d) for d in disks)
            G.add_edge(i, j, distance=dist, clearance=clear)
    return G


def baseline_graph_vectorized_disks(world, pos, rho):
    """Stronger reference: per-pair loop, shapely vectorized over the disks."""
    disks = np.array(
        [
            shapely.Point(o.center).buffer(o.radius, quad_segs=16)
            for o in world.obstacles
        ]
    )
    shapely.prepare(disks)
    edges = set()
    P = pos.tolist()
    for i in range(len(P)):
        xi, yi = P[i]
        for j in range(i + 1, len(P)):
            xj, yj = P[j]
            if math.hypot(xj - xi, yj - yi) > rho:
                continue
            if not shapely.intersects(shapely.LineString([P[i], P[j]]), disks).any():
                edges.add((i, j))
    return edges


def baseline_sampling(world, Qi0, Qi1, Qj0, Qj1, rho, n_t=1000, chunk=40):
    """Sample every step at n_t instants (vectorized numpy, chunks of links)."""
    t = np.linspace(0, 1, n_t)
    cx, cy, r2 = world.centers[:, 0], world.centers[:, 1], world.radii**2
    out = np.full(len(Qi0), np.nan)
    for s in range(0, len(Qi0), chunk):
        sl = slice(s, s + chunk)
        px = Qi0[sl, 0, None] + t * (Qi1 - Qi0)[sl, 0, None]  # (k, n_t)
        py = Qi0[sl, 1, None] + t * (Qi1 - Qi0)[sl, 1, None]
        dx = Qj0[sl, 0, None] + t * (Qj1 - Qj0)[sl, 0, None] - px
        dy = Qj0[sl, 1, None] + t * (Qj1 - Qj0)[sl, 1, None] - py
        dd = dx * dx + dy * dy
        wx = cx - px[..., None]  # (k, n_t, m)
        wy = cy - py[..., None]
        lam = np.clip((wx * dx[..., None] + wy * dy[..., None]) / dd[..., None], 0, 1)
        ex, ey = wx - lam * dx[..., None], wy - lam * dy[..., None]
        bad = np.any(ex * ex + ey * ey < r2, axis=-1) | (dd > rho * rho)
        first = np.argmax(bad, axis=1)
        out[sl] = np.where(bad.any(axis=1), t[first], np.nan)
    return out


def timeit(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        best = min(best, time.perf_counter() - t0)
    return best, res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=10_000)
    args = ap.parse_args()
    world, pos, rng = make_instance(args.seed)

    # (a) communication graph
    t_fast, G = timeit(lambda: comm_graph(world, pos, RHO), repeat=5)
    t_base, H = timeit(lambda: baseline_graph(world, pos, RHO), repeat=1)
    t_vec, base_edges = timeit(
        lambda: baseline_graph_vectorized_disks(world, pos, RHO), repeat=1
    )
    fast_edges = set(G.edges)
    print(f"(a) comm_graph: {G.number_of_edges()} edges, {t_fast * 1e3:.1f} ms")
    print(
        f"    naive per-pair x per-disk shapely loop (same graph + attributes): "
        f"{H.number_of_edges()} edges, {t_base * 1e3:.1f} ms"
    )
    print(
        f"    per-pair loop, shapely vectorized over disks (edges only): "
        f"{len(base_edges)} edges, {t_vec * 1e3:.1f} ms"
    )
    print(
        "    edges differing from shapely (polygonal buffers are inscribed): "
        f"{len(fast_edges ^ set(H.edges))}"
    )
    ratio_graph = t_base / t_fast
    print(f"    ratio vs naive loop: {ratio_graph:.1f}x (goal >= 50x)")
    print(f"    ratio vs disk-vectorized loop: {t_vec / t_fast:.1f}x")

    # (b) swept link checks
    E = np.array(sorted(G.edges))
    pick = E[rng.integers(0, len(E), args.steps)]
    Qi0, Qj0 = pos[pick[:, 0]], pos[pick[:, 1]]

    def step(n):
        ang = rng.uniform(0, 2 * np.pi, n)
        ln = rng.uniform(0, 0.5, n)
        return np.stack([ln * np.cos(ang), ln * np.sin(ang)], axis=1)

    Qi1, Qj1 = Qi0 + step(args.steps), Qj0 + step(args.steps)
    t_fast, T = timeit(lambda: links_broken_during(world, Qi0, Qi1, Qj0, Qj1, RHO), 5)
    t_base, S = timeit(lambda: baseline_sampling(world, Qi0, Qi1, Qj0, Qj1, RHO), 1)
    broken = np.isfinite(T)
    sampled = np.isfinite(S)
    print(
        f"(b) links_broken_during: {args.steps} link-steps, {broken.sum()} break, {t_fast * 1e3:.1f} ms"
    )
    print(
        f"    sampling at 1000 instants: {sampled.sum()} break, {t_base * 1e3:.1f} ms"
    )
    missed = np.sum(sampled & ~broken)
    both = broken & sampled
    err = np.max(S[both] - T[both]) if both.any() else 0.0
    print(
        f"    breaks found by sampling but not exactly: {missed}; max lag of sampling: {err:.2e}"
    )
    ratio_swept = t_base / t_fast
    print(f"    ratio: {ratio_swept:.1f}x (goal >= 50x)")

    missed_goals = [
        f"{name} {ratio:.1f}x < 50x"
        for name, ratio in (
            ("(a) comm_graph vs naive loop", ratio_graph),
            ("(b) links_broken_during vs sampling", ratio_swept),
        )
        if not ratio >= 50
    ]
    print("goals: " + (f"missed: {'; '.join(missed_goals)}" if missed_goals else "met"))
    return 1 if missed_goals else 0


if __name__ == "__main__":
    raise SystemExit(main())
