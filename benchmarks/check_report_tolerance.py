"""Does a coarser tracing tolerance change the feasibility report?

Run as ``python benchmarks/check_report_tolerance.py [--tol 1e-6] [--n 200]``.

Issue 10 allows a coarser tracing tolerance for the separatrices and the
descent flows only where a script shows, on at least 200 seeded random
scenarios, that it changes no check's status and no per-link flag.  This is
that script: it draws ``n`` scenarios from the seeded families of
:mod:`analysis.families` (a quarter each of ``tiny``, ``paper-small``,
``paper-large`` and ``gauntlet``, seed 10, indices 0..n/4-1), computes the
report at the reference tolerance 1e-8 and at ``--tol``, and compares the
verdict, every check's status and every link's per-check statuses and
``covered`` flag.  It prints every difference and the time of both, and exits
1 if there is any difference.
"""

from __future__ import annotations

import argparse
import sys
import time

from analysis import CHECK_NAMES, LINK_CHECKS, feasibility_report
from analysis.families import FAMILIES, sample_scenario

REFERENCE = 1e-8
SEED = 10


def signature(rep) -> dict:
    return {
        "verdict": rep.verdict,
        "checks": {c.name: c.status for c in rep.checks},
        "links": [
            {**{n: lk[n] for n in LINK_CHECKS}, "covered": lk["covered"]}
            for lk in rep.links
        ],
    }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--n", type=int, default=200)
    args = ap.parse_args()
    per = max(1, args.n // len(FAMILIES))
    t_ref = t_new = 0.0
    n = diffs = 0
    verdicts: dict[str, int] = {}
    statuses = {name: {} for name in CHECK_NAMES}
    for fam in FAMILIES:
        for i in range(per):
            s = sample_scenario(fam, SEED, i)
            t = time.perf_counter()
            ref = feasibility_report(s, tol=REFERENCE)
            t_ref += time.perf_counter() - t
            t = time.perf_counter()
            new = feasibility_report(s, tol=args.tol)
            t_new += time.perf_counter() - t
            n += 1
            verdicts[ref.verdict] = verdicts.get(ref.verdict, 0) + 1
            for c in ref.checks:
                statuses[c.name][c.status] = statuses[c.name].get(c.status, 0) + 1
            a, b = signature(ref), signature(new)
            if a != b:
                diffs += 1
                print(f"DIFFERENT: {fam} index {i}:\n  {a}\n  {b}")
    print(f"{n} scenarios ({per} per family of {', '.join(FAMILIES)}), seed {SEED}")
    print(f"verdicts at 1e-8: {verdicts}")
    for name, st in statuses.items():
        print(f"  {name}: {st}")
    print(
        f"tol {REFERENCE:g}: {t_ref:.1f} s; tol {args.tol:g}: {t_new:.1f} s; "
        f"{diffs} scenario(s) with a different status or flag"
    )
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
