"""Behaviour check for refactors of ``navfn``: record, then compare.

Run ``python benchmarks/check_navfn_behaviour.py record before.json`` on the
code before a change and ``python benchmarks/check_navfn_behaviour.py
compare before.json`` after it (``.json.gz`` files are read and written
compressed).  ``benchmarks/data/navfn_behaviour_reference.json.gz`` is the
record of the code before the issue-8 refactor (commit 027d0b3).  On a fixed set of seeded random sphere worlds
(default 200; ``--worlds N``) it records, per world:

* the critical points of ``find_critical_points`` (positions, kinds,
  eigenvalues) and the search's ``certified`` flag;
* the end points of both branches of every saddle's stable manifold
  (``separatrices``, ``tol = 1e-8``) and of three descent paths
  (``flow_paths``);
* the ends of ``valid_k_intervals(world, goal, 1, 6)`` (every world).

``compare`` checks the tolerances of issue 8: positions within ``1e-9 R0``;
the same kinds and certified flags except at points whose smallest
``|eigenvalue|`` is below ``NEAR_DEGENERATE * max |eigenvalue|`` (those may
flip); k-interval ends within ``1e-9`` relative (their documented accuracy is
about ``1e-10``); manifold and flow end points within ``1e-8 R0`` (the
tracer's tolerance).  It prints every violation and exits 1 if there is one.
"""

from __future__ import annotations

import argparse
import gzip
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from navfn import (  # noqa: E402
    NavigationFunction,
    find_critical_points,
    flow_paths,
    separatrices_many,
    valid_k_intervals,
)
from topo import Disk, SphereWorld  # noqa: E402

#: Points whose eigenvalue ratio is below this may change kind.
NEAR_DEGENERATE = 1e-6
POS_RTOL = 1e-9
K_RTOL = 1e-9
END_RTOL = 1e-8
TOL = 1e-8


def world_case(seed: int):
    """A seeded random world, goal, ``k`` and three descent starts."""
    rng = np.random.default_rng(1000 + seed)
    R0 = float(rng.uniform(5, 20))
    c0 = rng.uniform(-10, 10, 2)
    m = int(rng.integers(1, 7))
    obs: list[Disk] = []
    tries = 0
    while len(obs) < m and tries < 5000:
        tries += 1
        r = R0 * rng.uniform(0.04, 0.2)
        rho = (R0 - r - 0.03 * R0) * np.sqrt(rng.uniform())
        th = rng.uniform(0, 2 * np.pi)
        c = c0 + rho * np.array([np.cos(th), np.sin(th)])
        if all(np.hypot(*(c - o.center)) > r + o.radius + 0.03 * R0 for o in obs):
            obs.append(Disk(c, r))
    w = SphereWorld(Disk(c0, R0), obs)
    pts = []
    while len(pts) < 4:
        p = c0 + rng.uniform(-R0, R0, 2)
        if w.clearance(p) > 0.02 * R0:
            pts.append(p)
    k = float(rng.choice([1.0, 2.0, 3.5, 6.0, 12.0, 40.0]))
    return w, pts[0], k, np.array(pts[1:])


def record_one(seed: int) -> dict:
    w, goal, k, starts = world_case(seed)
    nf = NavigationFunction(w, goal, k)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = find_critical_points(nf)
        saddles = [p for p in res.points if p.kind == "saddle"]
        seps = separatrices_many([nf], [saddles], tol=TOL)[0]
        flows = flow_paths(nf, starts, tol=TOL)
        iv = valid_k_intervals(w, goal, 1.0, 6.0)
    return {
        "seed": seed,
        "R0": w.boundary.radius,
        "k": k,
        "certified": bool(res.certified),
        "points": [
            {
                "position": p.position.tolist(),
                "kind": p.kind,
                "eigenvalues": np.asarray(p.eigenvalues).tolist(),
                "is_goal": p.is_goal,
            }
            for p in res.points
        ],
        "manifold_ends": [[a[-1].tolist(), b[-1].tolist()] for _, a, b in seps],
        "flow_ends": [p[-1].tolist() for p in flows],
        "k_intervals": [list(map(float, x)) for x in iv],
    }


def record(n: int) -> list[dict]:
    out = []
    t0 = time.perf_counter()
    for s in range(n):
        out.append(record_one(s))
        if (s + 1) % 20 == 0:
            print(f"  {s + 1}/{n} worlds, {time.perf_counter() - t0:.0f} s", flush=True)
    return out


def _near_degenerate(p: dict) -> bool:
    ev = np.abs(np.asarray(p["eigenvalues"]))
    return bool(ev.min() <= NEAR_DEGENERATE * ev.max())


def compare(before: list[dict], after: list[dict]) -> list[str]:
    bad: list[str] = []
    worst = {"position": 0.0, "k": 0.0, "manifold": 0.0, "flow": 0.0}
    for b, a in zip(before, after, strict=True):
        s, R0 = b["seed"], b["R0"]
        soft = any(_near_degenerate(p) for p in b["points"] + a["points"])
        if b["certified"] != a["certified"] and not soft:
            bad.append(f"seed {s}: certified {b['certified']} -> {a['certified']}")
        pb, pa = b["points"], a["points"]
        if len(pb) != len(pa):
            if not soft:
                bad.append(f"seed {s}: {len(pb)} critical points -> {len(pa)}")
            continue
        for x, y in zip(pb, pa, strict=True):
            d = float(np.hypot(*np.subtract(x["position"], y["position"]))) / R0
            worst["position"] = max(worst["position"], d)
            if d > POS_RTOL:
                bad.append(f"seed {s}: point {x['position']} moved by {d:.2e} R0")
            if x["kind"] != y["kind"] and not (
                _near_degenerate(x) or _near_degenerate(y)
            ):
                bad.append(f"seed {s}: kind {x['kind']} -> {y['kind']}")
        for key, name in (("manifold_ends", "manifold"), ("flow_ends", "flow")):
            eb = np.asarray(b[key], dtype=float).reshape(-1, 2)
            ea = np.asarray(a[key], dtype=float).reshape(-1, 2)
            if eb.shape != ea.shape:
                bad.append(f"seed {s}: {name} ends {eb.shape} -> {ea.shape}")
                continue
            if len(eb):
                d = float(np.max(np.hypot(*(eb - ea).T))) / R0
                worst[name] = max(worst[name], d)
                if d > END_RTOL:
                    bad.append(f"seed {s}: {name} end moved by {d:.2e} R0")
        kb = np.asarray(b["k_intervals"], dtype=float).ravel()
        ka = np.asarray(a["k_intervals"], dtype=float).ravel()
        if kb.shape != ka.shape:
            bad.append(
                f"seed {s}: k intervals {b['k_intervals']} -> {a['k_intervals']}"
            )
        elif len(kb):
            d = float(np.max(np.abs(kb - ka) / kb))
            worst["k"] = max(worst["k"], d)
            if d > K_RTOL:
                bad.append(f"seed {s}: k interval end moved by {d:.2e} (relative)")
    print(
        "largest differences: "
        + ", ".join(f"{k} {v:.2e}" for k, v in worst.items())
        + " (positions/ends relative to R0, k relative)"
    )
    return bad


def _read(path: Path) -> list[dict]:
    raw = path.read_bytes()
    if path.suffix == ".gz":
        raw = gzip.decompress(raw)
    return json.loads(raw)


def _write(path: Path, data: list[dict]) -> None:
    raw = json.dumps(data).encode()
    path.write_bytes(gzip.compress(raw) if path.suffix == ".gz" else raw)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=["record", "compare"])
    ap.add_argument("file", type=Path, help="JSON file written by record")
    ap.add_argument("--worlds", type=int, default=200)
    ap.add_argument("--out", type=Path, help="compare: also save the new record")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.mode == "record":
        data = record(args.worlds)
        _write(args.file, data)
        print(f"recorded {len(data)} worlds in {time.perf_counter() - t0:.0f} s")
        return 0
    before = _read(args.file)[: args.worlds]
    after = record(len(before))
    if args.out:
        _write(args.out, after)
    bad = compare(before, after)
    for line in bad:
        print(line)
    n_pts = sum(len(b["points"]) for b in before)
    print(
        f"{len(before)} worlds, {n_pts} critical points: "
        f"{'OK' if not bad else f'{len(bad)} violation(s)'} "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
