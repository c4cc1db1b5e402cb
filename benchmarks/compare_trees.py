"""Before/after timings of two checkouts: whole benchmark scripts and navfn operations.

Usage::

    python benchmarks/compare_trees.py BEFORE AFTER [--runs 5] [--scripts a.py,b.py]
        [--no-ops] [--json FILE]

``BEFORE`` and ``AFTER`` are two checkouts of the repository (for example a
``git clone`` checked out at the commit before a refactor, and the working
tree).  For each benchmark script present in both trees (or the ones named),
the script is run ``--runs`` times per tree, alternating the trees run after
run (so slow drifts of the machine's load hit both alike), with
``PYTHONPATH`` set to the tree, and the child's CPU time (``getrusage``) and
wall time are recorded.  Unless ``--no-ops``, this checkout's ``bench_navfn_cpu.py``
is run the same way on each tree: the median CPU time of each
navfn operation.  The medians over the runs and the ratios after / before are
printed as two tables (and written as JSON with ``--json``).

With ``--paired ROUNDS`` (instead of whole runs of the operations) one
``bench_navfn_cpu.py --serve`` process per tree prepares the instances once,
and the two are asked for each operation in turn, ``ROUNDS`` times (the order
swapped every round).  Each round gives a ratio of two calls made seconds
apart, so the machine's slow swings (CPU steal, frequency) cancel; the table
gives the medians of the calls, the median of the per-round ratios and the
ratio of the minima.

A script's exit status (goal missed) does not matter here: only its time.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_SCRIPTS = (
    "bench_navfn.py",
    "bench_manifolds.py",
    "bench_validity.py",
    "bench_links.py",
    "bench_homotopy.py",
    "bench_scenario.py",
)


def run(tree: Path, argv: list[str]) -> tuple[float, float, str]:
    """Run ``argv`` with ``PYTHONPATH=tree``; ``(cpu s, wall s, stdout)``."""
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run(
        argv, cwd=tree, env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, out.stdout


def main(argv: list[str] | None = None) -> int:
    """Entry point (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--scripts", default=",".join(DEFAULT_SCRIPTS))
    ap.add_argument("--no-ops", action="store_true")
    ap.add_argument("--paired", type=int, default=0, metavar="ROUNDS")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    trees = {"before": a.before.resolve(), "after": a.after.resolve()}
    py = sys.executable
    scripts = [
        s
        for s in a.scripts.split(",")
        if s and all((t / "benchmarks" / s).is_file() for t in trees.values())
    ]
    cpu: dict = {s: {"before": [], "after": []} for s in scripts}
    wall: dict = {s: {"before": [], "after": []} for s in scripts}
    ops: dict = {}
    opsbench = HERE / "bench_navfn_cpu.py"  # this checkout's, for both trees
    for r in range(a.runs):
        order = ("before", "after") if r % 2 == 0 else ("after", "before")
        for s in scripts:
            for name in order:
                c, w, _ = run(trees[name], [py, f"benchmarks/{s}"])
                cpu[s][name].append(c)
                wall[s][name].append(w)
                print(f"run {r + 1} {name:6s} {s}: cpu {c:.2f} s, wall {w:.2f} s")
        if not a.no_ops and not a.paired:
            for name in order:
                _, _, out = run(trees[name], [py, str(opsbench), str(trees[name])])
                line = out.strip().splitlines()[-1]
                for op, v in json.loads(line).items():
                    ops.setdefault(op, {"before": [], "after": []})[name].append(v)
                print(f"run {r + 1} {name:6s} navfn operations done")
    result = {"scripts": {}, "operations": {}, "runs": {"cpu": cpu, "wall": wall}}
    result["runs"]["operations"] = ops
    print(
        "\n| script | CPU before (s) | CPU after (s) | after / before |"
        " wall before (s) | wall after (s) |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for s in scripts:
        cb, ca = np.median(cpu[s]["before"]), np.median(cpu[s]["after"])
        wb, wa = np.median(wall[s]["before"]), np.median(wall[s]["after"])
        result["scripts"][s] = dict(
            cpu_before=cb, cpu_after=ca, ratio=ca / cb, wall_before=wb, wall_after=wa
        )
        print(f"| `{s}` | {cb:.2f} | {ca:.2f} | {ca / cb:.2f} | {wb:.1f} | {wa:.1f} |")
    if ops:
        print("\n| operation | before | after | after / before |")
        print("|---|---:|---:|---:|")
        for op, v in ops.items():
            b, f = np.median(v["before"]), np.median(v["after"])
            result["operations"][op] = dict(before=b, after=f, ratio=f / b)
            print(f"| {op} | {b:.4g} | {f:.4g} | {f / b:.2f} |")
    if a.paired and not a.no_ops:
        result["paired"] = paired(trees, opsbench, a.paired)
    if a.json:
        a.json.write_text(json.dumps(result, indent=2, default=float))
    return 0


def paired(trees: dict, opsbench: Path, rounds: int) -> dict:
    """Call-by-call alternation of the navfn operations in two warm processes."""
    procs = {}
    for name, tree in trees.items():
        env = dict(os.environ, PYTHONPATH=str(tree))
        procs[name] = subprocess.Popen(
            [sys.executable, str(opsbench), str(tree), "--serve"],
            cwd=tree,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
    names = None
    for p in procs.values():
        word, _, listed = p.stdout.readline().partition(" ")
        assert word == "ready", word
        names = json.loads(listed) if names is None else names
    times: dict = {op: {"before": [], "after": []} for op in names}
    try:
        for r in range(rounds):
            order = ("before", "after") if r % 2 == 0 else ("after", "before")
            for op in names:
                for name in order:
                    p = procs[name]
                    p.stdin.write(op + "\n")
                    p.stdin.flush()
                    times[op][name].append(float(p.stdout.readline()))
            print(f"paired round {r + 1}/{rounds} done", flush=True)
    finally:
        for p in procs.values():
            p.stdin.close()
            p.wait()
    out = {}
    print("\n| operation (paired) | before | after | median ratio | ratio of minima |")
    print("|---|---:|---:|---:|---:|")
    for op, v in times.items():
        b, f = np.array(v["before"]), np.array(v["after"])
        unit = 1e3 if op.endswith("(ms)") else 1.0
        out[op] = dict(
            before=unit * float(np.median(b)),
            after=unit * float(np.median(f)),
            median_ratio=float(np.median(f / b)),
            min_ratio=float(f.min() / b.min()),
            runs=v,
        )
        o = out[op]
        print(
            f"| {op} | {o['before']:.4g} | {o['after']:.4g} | "
            f"{o['median_ratio']:.2f} | {o['min_ratio']:.2f} |"
        )
    return out


if __name__ == "__main__":
    sys.exit(main())
