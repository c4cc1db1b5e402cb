"""Benchmark: all separatrices, batched, against per-branch ``solve_ivp``.

Run as ``python benchmarks/bench_manifolds.py``.  Goals (issue 4):

* all separatrices of one function with M = 10 obstacles under 0.5 s;
* all separatrices of 100 robots' functions in a world of 20 obstacles under
  10 s (``separatrices_many``: every branch of every function in one batched
  integrator call).

The baseline, measured in the same run, traces each branch with its own
``scipy.integrate.solve_ivp`` (RK45, the same Dormand–Prince pair, the same
tolerances, the normalised ascent field from ``NavigationFunction`` and a
terminal clearance event).  For the 100-function case the baseline is timed
on a sample of branches and scaled up (stated in the output).

The last line is ``goals: met`` or ``goals: missed: ...`` (the two time
goals above); the exit status is 1 when a goal is missed.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from navfn import (
    NavigationFunction,
    critical_points,
    flow_paths,
    separatrices,
    separatrices_many,
)
from topo import Disk, SphereWorld

TOL = 1e-8


def make_world(m: int, seed: int, r_lo: float, r_hi: float) -> SphereWorld:
    rng = np.random.default_rng(seed)
    disks: list[Disk] = []
    while len(disks) < m:
        c = rng.uniform(-8.5, 8.5, 2)
        r = rng.uniform(r_lo, r_hi)
        if np.hypot(*c) + r > 9.0:
            continue
        if any(np.hypot(*(c - d.center)) < r + d.radius + 0.8 for d in disks):
            continue
        disks.append(Disk(c, r))
    return SphereWorld(Disk([0, 0], 10), disks)


def free_points(w: SphereWorld, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        p = rng.uniform(-8, 8, 2)
        if w.clearance(p) > 0.6:
            out.append(p)
    return np.array(out)


def baseline_branch(nf, saddle) -> np.ndarray:
    """One branch pair with solve_ivp per branch (the reference approach)."""
    s = saddle.position
    ev, vec = np.linalg.eigh(nf.psi_hessian(s))
    v = vec[:, 1]
    off = 1e-2 * np.sqrt(TOL) * nf.world.clearance(s)

    def f(t, q):
        g = nf.psi_gradient(q)
        return g / np.hypot(*g)

    def hit(t, q):
        return nf.world.clearance(q) - 1e-3 * TOL * nf.R0

    hit.terminal = True
    hit.direction = -1
    ends = []
    for sgn in (1.0, -1.0):
        sol = solve_ivp(
            f,
            (0, 100 * nf.R0),
            s + sgn * off * v,
            events=hit,
            rtol=0.01 * TOL,
            atol=0.01 * TOL * nf.R0,
            max_step=0.1 * nf.R0,
        )
        ends.append(sol.y[:, -1])
    return np.array(ends)


def baseline_descent(nf, q0) -> np.ndarray:
    """One descent path with solve_ivp, stopped near the goal."""

    def f(t, q):
        g = nf.psi_gradient(q)
        return -g / np.hypot(*g)

    def near(t, q):
        return np.hypot(*(q - nf.goal)) - 1e-2 * np.sqrt(TOL) * nf.R0

    near.terminal = True
    sol = solve_ivp(
        f,
        (0, 100 * nf.R0),
        q0,
        events=near,
        rtol=0.01 * TOL,
        atol=0.01 * TOL * nf.R0,
        max_step=0.1 * nf.R0,
    )
    return sol.y.T


def timed(fn, *args, **kwargs):
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t


def main() -> int:
    # ---- one function, M = 10
    w10 = make_world(10, seed=1, r_lo=0.5, r_hi=1.0)
    nf = NavigationFunction(w10, free_points(w10, 1, seed=2)[0], k=12)
    crit, t_crit = timed(critical_points, nf)
    saddles = [c for c in crit if c.kind == "saddle"]
    seps, t_sep = timed(separatrices_many, [nf], [saddles])
    _, t_total = timed(separatrices, nf)
    base, t_base = timed(lambda: [baseline_branch(nf, s) for s in saddles])
    err = 0.0  # end points agree up to the branch order (eigenvector sign)
    for (_, a, b), ref in zip(seps[0], base, strict=True):
        ours = np.array([a[-1], b[-1]])
        d = min(np.abs(ours - ref).max(), np.abs(ours[::-1] - ref).max())
        err = max(err, d)
    print(f"M = 10: {len(saddles)} saddles, {2 * len(saddles)} branches")
    print(f"  batched separatrices (saddles given) : {t_sep:8.3f} s")
    print(f"  separatrices(nf) incl. critical_pts  : {t_total:8.3f} s  (goal < 0.5 s)")
    print(f"  critical_points alone                : {t_crit:8.3f} s")
    print(f"  baseline solve_ivp per branch        : {t_base:8.3f} s")
    print(f"  speed-up vs baseline                 : {t_base / t_sep:8.1f} x")
    print(f"  max end-point difference vs baseline : {err:8.1e}")

    # ---- 100 functions, M = 20
    w20 = make_world(20, seed=3, r_lo=0.35, r_hi=0.7)
    goals = free_points(w20, 100, seed=4)
    nfs = [NavigationFunction(w20, g, k=15) for g in goals]
    crits, t_crit = timed(lambda: [critical_points(f) for f in nfs])
    sads = [[c for c in cs if c.kind == "saddle"] for cs in crits]
    n_br = 2 * sum(map(len, sads))
    many, t_many = timed(separatrices_many, nfs, sads)
    sample = [(nfs[i], s) for i in range(0, 100, 10) for s in sads[i][:2]]
    _, t_b = timed(lambda: [baseline_branch(f, s) for f, s in sample])
    t_base = t_b / (2 * len(sample)) * n_br
    print(f"100 functions, M = 20: {n_br} branches")
    print(f"  separatrices_many (saddles given)    : {t_many:8.3f} s  (goal < 10 s)")
    print(f"  + critical_points of all functions   : {t_crit:8.3f} s")
    print(
        f"  baseline solve_ivp per branch        : {t_base:8.3f} s  "
        f"(scaled from {2 * len(sample)} branches)"
    )
    print(f"  speed-up vs baseline                 : {t_base / t_many:8.1f} x")
    assert all(len(m) == len(s) for m, s in zip(many, sads, strict=True))

    # ---- descent paths of 100 robots (one function each), one batch
    starts = free_points(w20, 100, seed=5)
    paths, t_fp = timed(flow_paths, nfs, starts)
    reach = [np.array_equal(p[-1], f.goal) for p, f in zip(paths, nfs, strict=True)]
    at_goal = sum(reach)
    # the baseline only knows how to stop at the goal: sample those starts
    sample = [i for i in range(100) if reach[i]][::10]
    _, t_b = timed(lambda: [baseline_descent(nfs[i], starts[i]) for i in sample])
    t_base = t_b / len(sample) * 100
    print(f"flow_paths, 100 robots, M = 20 ({at_goal} reach their goal)")
    print(f"  batched flow_paths                   : {t_fp:8.3f} s")
    print(
        f"  baseline solve_ivp per start         : {t_base:8.3f} s  (scaled from {len(sample)})"
    )
    print(f"  speed-up vs baseline                 : {t_base / t_fp:8.1f} x")

    missed = [
        f"{name} {t:.3f} s >= {goal:g} s"
        for name, t, goal in (
            ("separatrices(nf) M = 10", t_total, 0.5),
            ("separatrices_many 100 functions M = 20", t_many, 10.0),
        )
        if not t < goal
    ]
    print("goals: " + (f"missed: {'; '.join(missed)}" if missed else "met"))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
