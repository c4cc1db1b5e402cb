"""Study throughput: trials/s/core per family, where the time goes, scaling.

Run from the repository root::

    .venv/bin/python benchmarks/bench_study.py            # all parts
    .venv/bin/python benchmarks/bench_study.py --quick    # fewer trials

Parts
-----
1. Per family (``tiny``, ``paper-small``, ``paper-large``): the default trial
   (:func:`analysis.study.conjecture_trial`) on scenarios ``0..n-1`` of seed
   0, in this process, one at a time.  Trials/s/core is ``n`` over the summed
   trial times; the split is sampling (with the ``k`` choice), feasibility
   report, margin-mode run, ``dt/2`` rerun of candidates.
2. Bookkeeping: ``run_study`` with the null trial (rows/s through the
   coordinator: pipes, SQLite transactions), and the pool start-up.
3. Scaling: the same ``tiny`` study with 1 and 2 local workers (wall time,
   pool start-up included), and on a ``dask.distributed.LocalCluster`` with
   2 single-threaded worker processes against the 2-worker local pool.

The machine's load average is printed: on a shared machine the scaling
figures are only as good as the idle cores.

Goals (issue 11), checked on the parts that ran; the last line says which
were missed, and the exit status is then 1:

* ``tiny`` >= 5 trials/s/core and ``paper-small`` >= 1.5 trials/s/core;
* 2 local workers >= 1.8x faster than 1 on the ``tiny`` trials;
* the Dask LocalCluster within 10% of the 2-worker local pool (at most
  1.1x its wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis._study.execute import THREAD_ENV  # noqa: E402
from analysis.families import get_family  # noqa: E402
from analysis.study import (  # noqa: E402
    StudyDB,
    TrialSpec,
    conjecture_trial,
    null_trial,
    run_one,
    run_study,
)

#: (name, key path, comparison, value): the goals of issue 11.
GOALS = (
    ("tiny >= 5 trials/s/core", ("families", "tiny"), ">=", 5.0),
    ("paper-small >= 1.5 trials/s/core", ("families", "paper-small"), ">=", 1.5),
    ("2 workers >= 1.8x", ("scaling", "speedup_2_workers"), ">=", 1.8),
    ("Dask within 10% of the pool", ("scaling", "dask_vs_local_2"), "<=", 1.1),
)

PARTS = ("sample_seconds", "report_seconds", "simulate_seconds", "rerun_seconds")


def per_family(name: str, n: int) -> dict:
    spec = TrialSpec(get_family(name), 0, conjecture_trial)
    rows = []
    for i in range(n):
        row, _links = run_one(spec, i, "bench")
        rows.append(row)
    total = sum(r["trial_seconds"] for r in rows)
    cpu = sum(r["trial_cpu_seconds"] for r in rows)
    split = {p: sum(r.get(p) or 0.0 for r in rows) for p in PARTS}
    return {
        "family": name,
        "trials": n,
        "errors": sum(r["status"] != "ok" for r in rows),
        "candidates": sum(bool(r.get("candidate")) for r in rows),
        "trials_per_s_per_core": n / cpu,
        "trials_per_wall_s": n / total,
        "median_trial_seconds": statistics.median(r["trial_seconds"] for r in rows),
        "share": {p: split[p] / total for p in PARTS},
        "other_share": 1 - sum(split.values()) / total,
    }


def bookkeeping(n: int) -> dict:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        run_study(Path(d) / "a.db", "tiny", 1, 0, workers=1, trial=null_trial)
        startup = time.perf_counter() - t
        t = time.perf_counter()
        r = run_study(Path(d) / "b.db", "tiny", n, 0, workers=1, trial=null_trial)
        wall = time.perf_counter() - t
        with StudyDB(Path(d) / "b.db") as db:
            inside = sum(x["trial_seconds"] for x in db.trials())
    return {
        "null_trials": r.written,
        "pool_startup_seconds": startup,
        "rows_per_s": n / wall,
        # one worker, one trial in flight: the rest of the wall time is the
        # coordinator's per-row work (pipe round trip, SQLite transaction)
        "per_row_overhead_ms": 1000 * (wall - inside) / n,
    }


def _cpu(db: Path) -> float:
    with StudyDB(db) as store:
        return sum(r["trial_cpu_seconds"] or 0.0 for r in store.trials())


def scaling(n: int, dask: bool) -> dict:
    out: dict = {}
    with tempfile.TemporaryDirectory() as d:
        for w in (1, 2):
            t = time.perf_counter()
            run_study(Path(d) / f"w{w}.db", "tiny", n, 1, workers=w)
            out[f"local_{w}_seconds"] = time.perf_counter() - t
            out[f"local_{w}_cpu_seconds"] = _cpu(Path(d) / f"w{w}.db")
        out["speedup_2_workers"] = out["local_1_seconds"] / out["local_2_seconds"]
        # the pool alone: equal CPU-bound synthetic trials (0.25 CPU s each)
        spin = {"spin": 0.25}
        for w in (1, 2):
            t = time.perf_counter()
            run_study(Path(d) / f"s{w}.db", "tiny", 40, 1, workers=w, trial=null_trial,
                      options=spin)  # fmt: skip
            out[f"spin_{w}_seconds"] = time.perf_counter() - t
        out["spin_speedup_2_workers"] = out["spin_1_seconds"] / out["spin_2_seconds"]
        if dask:
            from distributed import LocalCluster

            os.environ.update(THREAD_ENV)
            with LocalCluster(
                n_workers=2,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            ) as cluster:
                t = time.perf_counter()
                run_study(
                    Path(d) / "dask.db",
                    "tiny",
                    n,
                    1,
                    scheduler=cluster.scheduler_address,
                )
                out["dask_2_seconds"] = time.perf_counter() - t
                out["dask_2_cpu_seconds"] = _cpu(Path(d) / "dask.db")
                t = time.perf_counter()
                run_study(Path(d) / "dspin.db", "tiny", 40, 1, trial=null_trial,
                          options=spin, scheduler=cluster.scheduler_address)  # fmt: skip
                out["dask_spin_2_seconds"] = time.perf_counter() - t
            out["dask_spin_vs_local_2"] = (
                out["dask_spin_2_seconds"] / out["spin_2_seconds"]
            )
            out["dask_vs_local_2"] = out["dask_2_seconds"] / out["local_2_seconds"]
    out["trials"] = n
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer trials")
    ap.add_argument("--no-scaling", action="store_true")
    ap.add_argument("--only-scaling", action="store_true")
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    a = ap.parse_args()
    sizes = (
        {"tiny": 6, "paper-small": 3, "paper-large": 1}
        if a.quick
        else {"tiny": 20, "paper-small": 8, "paper-large": 3}
    )
    res: dict = {
        "load_average": os.getloadavg(),
        "cores": os.cpu_count(),
        "families": [],
    }
    print(f"cores {res['cores']}, load average {res['load_average']}")
    for name, n in ({} if a.only_scaling else sizes).items():
        f = per_family(name, n)
        res["families"].append(f)
        sh = ", ".join(
            f"{p.split('_')[0]} {100 * v:.0f}%" for p, v in f["share"].items()
        )
        print(
            f"{name:12s} {n:3d} trials: {f['trials_per_s_per_core']:.3f} trials/s/core "
            f"(CPU time; {f['trials_per_wall_s']:.3f}/s wall) "
            f"(median {f['median_trial_seconds']:.2f} s; {f['candidates']} candidates); "
            f"{sh}, other {100 * f['other_share']:.0f}%",
            flush=True,
        )
    b = bookkeeping(60 if a.quick else 200)
    res["bookkeeping"] = b
    print(
        f"bookkeeping: {b['rows_per_s']:.0f} null rows/s, {b['per_row_overhead_ms']:.2f} ms/row "
        f"outside the trial, first pool start-up (fork server) {b['pool_startup_seconds']:.2f} s",
        flush=True,
    )
    if not a.no_scaling:
        try:
            import distributed  # noqa: F401

            dask = True
        except ImportError:
            dask = False
        s = scaling(8 if a.quick else 16, dask)
        res["scaling"] = s
        line = (
            f"scaling ({s['trials']} tiny trials): 1 worker {s['local_1_seconds']:.1f} s, "
            f"2 workers {s['local_2_seconds']:.1f} s, speed-up {s['speedup_2_workers']:.2f}x "
            f"(trial CPU {s['local_1_cpu_seconds']:.1f} s vs {s['local_2_cpu_seconds']:.1f} s)"
        )
        if dask:
            line += (
                f"; Dask LocalCluster 2x1 {s['dask_2_seconds']:.1f} s "
                f"({s['dask_vs_local_2']:.2f}x the local pool; trial CPU "
                f"{s['dask_2_cpu_seconds']:.1f} s)"
            )
        line += (
            f"\nsynthetic (40 trials x 0.25 CPU s): 1 worker {s['spin_1_seconds']:.1f} s, "
            f"2 workers {s['spin_2_seconds']:.1f} s, speed-up {s['spin_speedup_2_workers']:.2f}x"
        )
        if dask:
            line += (
                f"; Dask LocalCluster 2x1 {s['dask_spin_2_seconds']:.1f} s "
                f"({s['dask_spin_vs_local_2']:.2f}x the local pool)"
            )
        print(line)
    res["load_average_end"] = os.getloadavg()
    print(f"load average at the end {res['load_average_end']}")
    missed = missed_goals(res)
    res["goals_missed"] = missed
    if a.json:
        a.json.write_text(json.dumps(res, indent=2))
    print("goals: " + ("missed: " + "; ".join(missed) if missed else "met"))
    return 1 if missed else 0


def missed_goals(res: dict) -> list[str]:
    """The :data:`GOALS` missed by the measured parts (unmeasured: not checked)."""
    fams = {f["family"]: f["trials_per_s_per_core"] for f in res.get("families", [])}
    missed = []
    for name, (part, key), op, goal in GOALS:
        v = fams.get(key) if part == "families" else res.get(part, {}).get(key)
        if v is None:
            continue
        if not (v >= goal if op == ">=" else v <= goal):
            missed.append(f"{name} ({v:.2f})")
    return missed


if __name__ == "__main__":
    raise SystemExit(main())
