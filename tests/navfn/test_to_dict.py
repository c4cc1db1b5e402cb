"""to_dict() on every navfn result: JSON-ready, one critical-point serializer."""

from __future__ import annotations

import json

import numpy as np

from navfn import (
    NavigationFunction,
    critical_points,
    crosses_separatrix,
    find_critical_points,
    trace_flows,
    valid_k_intervals,
    validity,
)
from topo import Disk, SphereWorld

W = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-2, 4], 1)])
NF = NavigationFunction(W, [-5, -3], k=4)
CP_KEYS = ["eigenvalues", "is_goal", "kind", "obstacle", "position"]


def _rt(d):
    return json.loads(json.dumps(d, allow_nan=False))


def test_critical_point_and_search():
    cps = critical_points(NF)
    for c in cps:
        d = _rt(c.to_dict())
        assert sorted(d) == CP_KEYS
        assert d["position"] == c.position.tolist() and d["kind"] == c.kind
    s = find_critical_points(NF)
    d = _rt(s.to_dict())
    assert d["points"] == [c.to_dict() for c in s.points]
    assert d["index_sum"] == s.index_sum == s.index == 1 - 2
    assert d["certified"] is True and d["unresolved"] == []


def test_validity_uses_the_point_serializer():
    w = SphereWorld(Disk([0, 0], 10), [Disk([1, 0.5], 4), Disk([-6, -4], 1.2)])
    res = validity(NavigationFunction(w, [-4.8, 0.3], 1.0))
    d = _rt(res.to_dict())
    assert d["spurious_minima"] == [c.to_dict() for c in res.spurious_minima]
    assert d["spurious_minima"] and d["valid"] is False
    assert res.index_sum == res.index == d["index"]
    # the documented keys stay
    for key in ("valid", "k", "n_obstacles", "n_minima", "n_saddles", "n_maxima"):
        assert key in d


def test_kscan_and_transitions():
    w = SphereWorld(Disk([0, 0], 10), [Disk([1, 0.5], 4), Disk([-6, -4], 1.2)])
    scan = valid_k_intervals(w, [-4.8, 0.3], 1.0, 6.0, full=True)
    d = _rt(scan.to_dict())
    assert d["intervals"] == [list(iv) for iv in scan.intervals]
    assert [t["k"] for t in d["transitions"]] == [t.k for t in scan.transitions]
    assert d["transitions"] and sorted(d["transitions"][0]) == [
        "eigenvalues",
        "k",
        "position",
        "turning",
    ]
    assert [p["validity"]["valid"] for p in d["pieces"]] == [
        r.valid for _, _, r in scan.pieces
    ]


def test_crossing_and_flow():
    nf = NavigationFunction(
        SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)]), [-5, 0], 4
    )
    cr = crosses_separatrix(nf, [6, -1], [6, 1])
    assert cr
    d = _rt(cr[0].to_dict())
    assert d["saddle"] == cr[0].saddle.to_dict() and d["t"] == cr[0].t
    r = trace_flows(NF, [[0, -5]])[0]
    d = _rt(r.to_dict())
    assert d["status"] == "goal" and np.allclose(d["path"][-1], NF.goal)
