"""Benchmarks for navfn.NavigationFunction and navfn.critical_points.

Run ``python benchmarks/bench_navfn.py``.  Each timing is compared with the
named baseline measured in the same run:

1. ``psi_gradient`` on 1e5 points among 50 obstacles vs a straightforward
   numpy version building (N, M, 2) temporaries (goal: >= 6x).
2. ``critical_points`` for M = 10 vs dense-grid Newton from 200 x 200 seeds
   (goal: >= 50x and under 50 ms, finding the same set).

The last line is ``goals: met`` or ``goals: missed: ...``; the exit status is
1 when a goal is missed.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from navfn import (
    NavigationFunction,
    critical_points,
    find_critical_points,
    newton_refine,
)  # noqa: E402
from topo import Disk, SphereWorld  # noqa: E402


def random_world(seed: int, m: int, R0: float = 10.0) -> SphereWorld:
    rng = np.random.default_rng(seed)
    obs: list[Disk] = []
    rmax = 2.0 if m <= 20 else 0.8
    while len(obs) < m:
        r = rng.uniform(0.3, rmax)
        rho = (R0 - r - 0.2) * np.sqrt(rng.uniform())
        th = rng.uniform(0, 2 * np.pi)
        c = rho * np.array([np.cos(th), np.sin(th)])
        if all(np.hypot(*(c - o.center)) > r + o.radius + 0.2 for o in obs):
            obs.append(Disk(c, r))
    return SphereWorld(Disk([0, 0], R0), obs)


def free_points(w, n, seed):
    rng = np.random.default_rng(seed)
    out = np.empty((0, 2))
    while len(out) < n:
        p = rng.uniform(-w.boundary.radius, w.boundary.radius, (2 * n, 2))
        out = np.vstack([out, p[w.contains(p)]])
    return out[:n]


def best_time(f, repeat=5):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def naive_psi_gradient(nf, q):
    """Baseline: (N, M, 2) temporaries."""
    d = q - nf.goal
    gam = np.sum(d**2, axis=1)
    diff = q[:, None, :] - nf.centers[None, :, :]
    bj = np.sum(diff**2, axis=2) - nf.radii[None, :] ** 2
    gb = np.sum(2 * diff / bj[:, :, None], axis=1)
    d0 = q - nf.c0
    b0 = nf.R0**2 - np.sum(d0**2, axis=1)
    gb += -2 * d0 / b0[:, None]
    return 2 * nf.k * d / gam[:, None] - gb


def bench_gradient() -> float:
    """Print the psi_gradient timings; return the speed-up."""
    w = random_world(1, 50)
    goal = free_points(w, 1, 2)[0]
    nf = NavigationFunction(w, goal, 4.0)
    q = free_points(w, 100_000, 3)
    ref = naive_psi_gradient(nf, q)
    got = nf.psi_gradient(q)
    err = np.max(np.abs(got - ref) / (np.abs(ref).max(axis=1, keepdims=True)))
    t_base = best_time(lambda: naive_psi_gradient(nf, q))
    t_fast = best_time(lambda: nf.psi_gradient(q))
    print("psi_gradient, N=1e5, M=50")
    print(f"  baseline (N,M,2) numpy: {t_base * 1e3:8.1f} ms")
    print(f"  NavigationFunction    : {t_fast * 1e3:8.1f} ms")
    print(f"  speed-up              : {t_base / t_fast:8.1f}x   (goal >= 6x)")
    print(f"  max relative diff     : {err:.1e}")
    return t_base / t_fast


def dense_newton(nf, n=200):
    R0, c0 = nf.R0, nf.c0
    t = np.linspace(-R0, R0, n)
    seeds = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2) + c0
    seeds = seeds[nf.world.contains(seeds)]
    x, ok = newton_refine(nf, seeds, tol=1e-12, max_iter=60)
    x = x[ok]
    keep: list[np.ndarray] = []
    for p in x[np.lexsort((x[:, 1], x[:, 0]))]:
        if not keep or np.min(np.hypot(*(np.array(keep) - p).T)) > 1e-7:
            keep.append(p)
    return np.array(keep).reshape(-1, 2)


def same_set(a, b, tol=1e-8):
    if len(a) != len(b):
        return False
    return all(np.min(np.hypot(*(b - p).T)) < tol for p in a)


def bench_critical() -> tuple[float, float, bool]:
    """Print the critical_points timings; return (worst ratio, slowest s, same)."""
    print("critical_points, M=10 (certified) vs dense-grid Newton 200x200")
    ratios, times, sames = [], [], []
    for seed, k in [(4, 2.0), (5, 4.0), (6, 10.0), (7, 40.0)]:
        w = random_world(seed, 10)
        goal = free_points(w, 1, seed + 10)[0]
        nf = NavigationFunction(w, goal, k)
        res = find_critical_points(nf)
        found = np.array([p.position for p in res.points if not p.is_goal])
        t_fast = best_time(lambda nf=nf: critical_points(nf), repeat=7)
        t0 = time.perf_counter()
        brute = dense_newton(nf)
        t_base = time.perf_counter() - t0
        same = same_set(found, brute)
        kinds = [p.kind for p in res.points]
        ratios.append(t_base / t_fast)
        times.append(t_fast)
        sames.append(same)
        print(
            f"  seed={seed} k={k:5.1f}: {t_fast * 1e3:6.1f} ms vs {t_base * 1e3:7.1f} ms "
            f"-> {t_base / t_fast:6.1f}x; points={len(res.points)} "
            f"(min={kinds.count('minimum')}, saddle={kinds.count('saddle')}) "
            f"certified={res.certified} same-as-brute={same} cells={res.n_cells}"
        )
    print(
        f"  worst: {min(ratios):.1f}x (goal >= 50x), slowest {max(times) * 1e3:.1f} ms "
        "(goal < 50 ms)"
    )
    return min(ratios), max(times), all(sames)


def main() -> int:
    speedup = bench_gradient()
    worst, slowest, same = bench_critical()
    missed = []
    if not speedup >= 6:
        missed.append(f"psi_gradient {speedup:.1f}x < 6x")
    if not worst >= 50:
        missed.append(f"critical_points worst {worst:.1f}x < 50x")
    if not slowest < 0.05:
        missed.append(f"critical_points slowest {slowest * 1e3:.1f} ms >= 50 ms")
    if not same:
        missed.append("critical_points set differs from dense-grid Newton")
    print("goals: " + (f"missed: {'; '.join(missed)}" if missed else "met"))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
