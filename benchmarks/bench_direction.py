"""Benchmark: batched feasible_directions against scipy linprog per robot.

Seeded instance: 10,000 robots with 8 constraint vectors each, drawn as a
mix the simulator sees: half the robots get vectors inside a random cone of
width up to 200 degrees (mostly feasible), half get isotropic normal vectors
(mostly infeasible), with random magnitudes over 12 decades.

(a) ``analysis.feasible_directions(V, mask)`` (``method="paper"`` and
    ``"goal_closest"``) on all 10,000 robots: best of ``--repeat`` runs.
(b) ``scipy.optimize.linprog`` (HiGHS) per robot, the LP ``max t`` s.t.
    ``u . v_i / |v_i| >= t``, ``|u|_inf <= 1``: a random subset of
    ``--lp-sample`` robots is timed (best of the per-call mean over 2
    passes) and scaled to 10,000 robots; the script says so in its output.
    The answers on the subset are compared (feasibility within linprog's
    1e-9, and every returned u checked against every half-plane).

Run ``python benchmarks/bench_direction.py [--seed S] [--lp-sample K]``;
prints times and the ratio (goal: >= 2,000x for ``"paper"``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import linprog

from analysis import feasible_directions

N_ROBOTS, P = 10_000, 8


def make_instance(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    V = np.empty((N_ROBOTS, P, 2))
    half = N_ROBOTS // 2
    th0 = rng.uniform(-np.pi, np.pi, (half, 1))
    w = rng.uniform(0, np.radians(200), (half, 1))
    th = th0 + rng.uniform(0, 1, (half, P)) * w
    V[:half] = np.stack([np.cos(th), np.sin(th)], axis=2)
    V[half:] = rng.normal(size=(N_ROBOTS - half, P, 2))
    V *= 10.0 ** rng.uniform(-6, 6, (N_ROBOTS, P, 1))
    return V[rng.permutation(N_ROBOTS)]


def lp_one(V: np.ndarray):
    """linprog answer for one robot: (t*, u*)."""
    W = V / np.hypot(V[:, 0], V[:, 1])[:, None]
    A = np.hstack([-W, np.ones((len(W), 1))])
    res = linprog(
        [0, 0, -1],
        A_ub=A,
        b_ub=np.zeros(len(W)),
        bounds=[(-1, 1), (-1, 1), (None, 2)],
        method="highs",
    )
    return -res.fun, res.x[:2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--lp-sample", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    V = make_instance(args.seed)
    mask = np.ones((N_ROBOTS, P), bool)
    times = {}
    out = {}
    for method in ("paper", "goal_closest"):
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            out[method] = feasible_directions(V, mask, method=method)
            best = min(best, time.perf_counter() - t0)
        times[method] = best
    rng = np.random.default_rng(args.seed + 1)
    sub = rng.choice(N_ROBOTS, args.lp_sample, replace=False)
    per = np.inf
    answers = []
    for _ in range(2):
        t0 = time.perf_counter()
        answers = [lp_one(V[r]) for r in sub]
        per = min(per, (time.perf_counter() - t0) / len(sub))
    lp_total = per * N_ROBOTS
    # agreement on the subset: the LP's t* is > 0 in an open half-plane and 0
    # (u = 0) otherwise; random sets lie on a half-plane's boundary with
    # probability 0, so feasible <=> t* > 1e-9 here
    u = out["paper"][sub]
    ours = ~np.isnan(u[:, 0])
    t = np.array([a[0] for a in answers])
    assert np.array_equal(ours, t > 1e-9), "feasibility differs from linprog"
    W = V[sub] / np.hypot(V[sub, :, 0], V[sub, :, 1])[..., None]
    worst = np.min(np.einsum("rpk,rk->rp", W[ours], u[ours]))
    assert worst >= -1e-12, worst
    print(
        f"instance: {N_ROBOTS} robots x {P} vectors, seed {args.seed}; "
        f"{int(np.sum(~np.isnan(out['paper'][:, 0])))} feasible"
    )
    for method in ("paper", "goal_closest"):
        print(
            f"feasible_directions method={method:<12} {times[method] * 1e3:8.2f} ms "
            f"(best of {args.repeat})"
        )
    print(
        f"linprog (HiGHS) per robot: {per * 1e3:.3f} ms/call, timed on "
        f"{len(sub)} random robots and scaled to {N_ROBOTS}: {lp_total:.2f} s"
    )
    print(
        f"agreement on the {len(sub)} robots: feasibility identical, "
        f"min u . v_i/|v_i| = {worst:.2e}"
    )
    for method in ("paper", "goal_closest"):
        print(f"ratio {method:<12}: {lp_total / times[method]:,.0f}x (goal >= 2,000x)")
    return 0 if lp_total / times["paper"] >= 2000 else 1


if __name__ == "__main__":
    raise SystemExit(main())
