"""CPU time of the operations of the navfn benchmarks, for before/after checks.

``PYTHONPATH=TREE python benchmarks/bench_navfn_cpu.py TREE [REPEATS]`` prints
one JSON line: the median ``time.process_time()`` of each operation timed by
``bench_navfn.py``, ``bench_manifolds.py`` and ``bench_validity.py`` (same
instances, without their baselines).  CPU time, unlike wall time, is nearly
unaffected by other jobs on a shared machine, so alternating runs of two trees
(e.g. a checkout before a refactor and after it) compare them fairly.
"""

import json
import sys
import time
import warnings

import numpy as np

root = sys.argv[1] if len(sys.argv) > 1 else "."
R = int(sys.argv[2]) if len(sys.argv) > 2 else 5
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


def cpu(f, r=R):
    """Median CPU time of ``r`` calls of ``f``."""
    ts = []
    for _ in range(r):
        t = time.process_time()
        f()
        ts.append(time.process_time() - t)
    return float(np.median(ts))


def main() -> None:
    out = {}
    w = bn.random_world(1, 50)
    nf = NavigationFunction(w, bn.free_points(w, 1, 2)[0], 4.0)
    q = bn.free_points(w, 100_000, 3)
    out["psi_gradient, 1e5 points, M = 50 (ms)"] = 1e3 * cpu(lambda: nf.psi_gradient(q))
    cases = []
    for seed, k in [(4, 2.0), (5, 4.0), (6, 10.0), (7, 40.0)]:
        w = bn.random_world(seed, 10)
        cases.append(NavigationFunction(w, bn.free_points(w, 1, seed + 10)[0], k))
    out["critical_points, 4 worlds M = 10, total (ms)"] = 1e3 * cpu(
        lambda: [critical_points(f) for f in cases]
    )
    w10 = bm.make_world(10, seed=1, r_lo=0.5, r_hi=1.0)
    nf10 = NavigationFunction(w10, bm.free_points(w10, 1, seed=2)[0], k=12)
    sad = [c for c in critical_points(nf10) if c.kind == "saddle"]
    out["separatrices_many, M = 10, saddles given (ms)"] = 1e3 * cpu(
        lambda: separatrices_many([nf10], [sad])
    )
    out["separatrices(nf) incl. critical_points, M = 10 (ms)"] = 1e3 * cpu(
        lambda: separatrices(nf10)
    )
    w20 = bm.make_world(20, seed=3, r_lo=0.35, r_hi=0.7)
    nfs = [NavigationFunction(w20, g, k=15) for g in bm.free_points(w20, 100, seed=4)]
    out["critical_points of 100 functions, M = 20 (s)"] = cpu(
        lambda: [critical_points(f) for f in nfs], 3
    )
    sads = [[c for c in critical_points(f) if c.kind == "saddle"] for f in nfs]
    out["separatrices_many, 100 functions, M = 20 (s)"] = cpu(
        lambda: separatrices_many(nfs, sads), 3
    )
    starts = bm.free_points(w20, 100, seed=5)
    out["flow_paths, 100 robots, M = 20 (s)"] = cpu(lambda: flow_paths(nfs, starts), 3)
    for name, (w, g, (lo, hi)) in bv.WORLDS.items():
        out[f"valid_k_intervals, {name} (s)"] = cpu(
            lambda w=w, g=g, lo=lo, hi=hi: valid_k_intervals(w, g, lo, hi), 3
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
