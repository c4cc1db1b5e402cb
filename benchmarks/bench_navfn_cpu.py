"""CPU time of the operations of the navfn benchmarks, for before/after checks.

``PYTHONPATH=TREE python benchmarks/bench_navfn_cpu.py TREE [REPEATS]`` prints
one JSON line: the median ``time.process_time()`` of each operation timed by
``bench_navfn.py``, ``bench_manifolds.py`` and ``bench_validity.py`` (same
instances, without their baselines).  CPU time, unlike wall time, is nearly
unaffected by other jobs on a shared machine, so alternating runs of two trees
(e.g. a checkout before a refactor and after it) compare them fairly.

``... bench_navfn_cpu.py TREE --serve`` prepares the instances once and then
answers one operation name per stdin line with its median CPU time
(seconds, over the same number of calls as above) on stdout (its first line is ``ready`` and the JSON list of the names): ``compare_trees.py --paired`` drives one such process per tree and
times the two trees call by call, so slow drifts of the machine cancel.
"""

import json
import sys
import time
import warnings

import numpy as np

root = sys.argv[1] if len(sys.argv) > 1 else "."
sys.path.insert(0, root + "/benchmarks")
warnings.simplefilter("ignore")
import bench_manifolds as bm  # noqa: E402
import bench_navfn as bn  # noqa: E402
import bench_validity as bv  # noqa: E402

from navfn import (  # noqa: E402
    NavigationFunction,
    critical_points,
    flow_paths,
    separatrices,
    separatrices_many,
    valid_k_intervals,
)


def cpu(f, r):
    """Median CPU time of ``r`` calls of ``f``."""
    ts = []
    for _ in range(r):
        t = time.process_time()
        f()
        ts.append(time.process_time() - t)
    return float(np.median(ts))


def operations() -> dict:
    """``name -> (callable, unit factor, calls per median)`` on the fixed instances."""
    ops = {}
    w = bn.random_world(1, 50)
    nf = NavigationFunction(w, bn.free_points(w, 1, 2)[0], 4.0)
    q = bn.free_points(w, 100_000, 3)
    ops["psi_gradient, 1e5 points, M = 50 (ms)"] = (lambda: nf.psi_gradient(q), 1e3, 5)
    cases = []
    for seed, k in [(4, 2.0), (5, 4.0), (6, 10.0), (7, 40.0)]:
        w = bn.random_world(seed, 10)
        cases.append(NavigationFunction(w, bn.free_points(w, 1, seed + 10)[0], k))
    ops["critical_points, 4 worlds M = 10, total (ms)"] = (
        lambda: [critical_points(f) for f in cases],
        1e3,
        5,
    )
    w10 = bm.make_world(10, seed=1, r_lo=0.5, r_hi=1.0)
    nf10 = NavigationFunction(w10, bm.free_points(w10, 1, seed=2)[0], k=12)
    sad = [c for c in critical_points(nf10) if c.kind == "saddle"]
    ops["separatrices_many, M = 10, saddles given (ms)"] = (
        lambda: separatrices_many([nf10], [sad]),
        1e3,
        5,
    )
    ops["separatrices(nf) incl. critical_points, M = 10 (ms)"] = (
        lambda: separatrices(nf10),
        1e3,
        5,
    )
    w20 = bm.make_world(20, seed=3, r_lo=0.35, r_hi=0.7)
    nfs = [NavigationFunction(w20, g, k=15) for g in bm.free_points(w20, 100, seed=4)]
    ops["critical_points of 100 functions, M = 20 (s)"] = (
        lambda: [critical_points(f) for f in nfs],
        1.0,
        3,
    )
    sads = [[c for c in critical_points(f) if c.kind == "saddle"] for f in nfs]
    ops["separatrices_many, 100 functions, M = 20 (s)"] = (
        lambda: separatrices_many(nfs, sads),
        1.0,
        3,
    )
    starts = bm.free_points(w20, 100, seed=5)
    ops["flow_paths, 100 robots, M = 20 (s)"] = (
        lambda: flow_paths(nfs, starts),
        1.0,
        3,
    )
    for name, (w, g, (lo, hi)) in bv.WORLDS.items():
        ops[f"valid_k_intervals, {name} (s)"] = (
            lambda w=w, g=g, lo=lo, hi=hi: valid_k_intervals(w, g, lo, hi),
            1.0,
            3,
        )
    return ops


def serve(ops: dict) -> None:
    """Answer operation names on stdin with their median CPU time (s)."""
    print("ready " + json.dumps(list(ops)), flush=True)
    for line in sys.stdin:
        f, _, r = ops[line.strip()]
        print(cpu(f, r), flush=True)


def main() -> None:
    ops = operations()
    if "--serve" in sys.argv[2:]:
        serve(ops)
        return
    R = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    out = {name: scale * cpu(f, min(R, r)) for name, (f, scale, r) in ops.items()}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
