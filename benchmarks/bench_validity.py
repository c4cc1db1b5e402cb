"""valid_k_intervals (continuation in k) against a fixed-step scan of k.

Baseline: ``validity`` (certified ``critical_points``) on a uniform k grid of
step 0.05, then bisection of every change of validity down to 1e-4 - what
one would write without continuation.  It costs more and misses any invalid
window narrower than its step.  Run as ``python benchmarks/bench_validity.py``.
It states no goal: it prints the times and ratios only, and its exit status
is 0 (unless it fails).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from navfn import NavigationFunction, valid_k_intervals, validity
from topo import Disk, SphereWorld

WORLDS = {
    "window 0.32 wide": (
        SphereWorld(
            Disk([0, 0], 10),
            [Disk([6.727, -0.721], 0.729), Disk([0.421, 1.311], 2.171)],
        ),
        [3.077, -8.254],
        (1.0, 10.0),
    ),
    "window 0.05 wide": (
        SphereWorld(
            Disk([0, 0], 10),
            [
                Disk([0.861, -0.797], 0.499),
                Disk([-3.345, -2.707], 1.233),
                Disk([2.896, -4.658], 1.497),
                Disk([1.496, 6.249], 0.61),
            ],
        ),
        [-7.572, -5.549],
        (1.0, 10.0),
    ),
}


def fixed_scan(world, goal, k_lo, k_hi, step=0.05, tol=1e-4):
    def ok(k):
        return validity(NavigationFunction(world, goal, k)).valid

    ks = np.arange(k_lo, k_hi + step / 2, step)
    vals = [ok(k) for k in ks]
    ends = []
    for a, b, va, vb in zip(ks[:-1], ks[1:], vals[:-1], vals[1:], strict=True):
        if va == vb:
            continue
        while b - a > tol:
            m = 0.5 * (a + b)
            if ok(m) == va:
                a = m
            else:
                b = m
        ends.append(0.5 * (a + b))
    return ends


def main() -> int:
    warnings.simplefilter("ignore")
    for name, (w, g, (lo, hi)) in WORLDS.items():
        t0 = time.perf_counter()
        iv = valid_k_intervals(w, g, lo, hi)
        t_cont = time.perf_counter() - t0
        inner = [e for a in iv for e in a if lo < e < hi]
        print(f"{name}: continuation {t_cont:.2f} s, intervals {iv}")
        for step in (0.05, 0.1):
            t0 = time.perf_counter()
            ends = fixed_scan(w, g, lo, hi, step=step)
            t_scan = time.perf_counter() - t0
            print(
                f"  fixed step {step}: {t_scan:.2f} s = {t_scan / t_cont:.1f}x "
                f"continuation; found {len(ends)} of {len(inner)} transitions"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
