"""feasibility_report's link evidence against a dense oracle written here.

The oracle measures each desired link directly: its length (``hypot``), its
clearance from a disk (clamped projection of the centre) and from a convex
polygon (2001 samples of the segment; the signed distance is known to
within half a sample spacing), and decides line of sight only where the
samples are conclusive.  Polygon worlds skip the navigation-function checks,
so the report is cheap.  Degenerate links are drawn as ordinary ones: along
a polygon edge, through a vertex, tangent to a disk, exactly ``rho_max``
long.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import Scenario, feasibility_report
from topo import Disk, Polygon, World

SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
TRI = np.array([[-6.0, 3.0], [-3.0, 3.0], [-4.5, 6.0]])
DISK_C, DISK_R = np.array([5.0, -5.0]), 1.0
WORLD = World(Disk([0, 0], 10), [Polygon(SQUARE), Polygon(TRI), Disk(DISK_C, DISK_R)])
RHO = 6.0

# points whose links run along the square's top edge (y = 1), touch the
# triangle's vertex (-3, 3) or are tangent to the disk (y = -4), and
# 3-4-5 pairs exactly rho_max = 6 apart ((-3, 1)-(3, 1), (3, -4)-(3, 2))
SPECIAL = [(-3.0, 1.0), (3.0, 1.0), (-3.0, 2.0), (-3.0, 4.0), (3.0, -4.0), (7.0, -4.0)]
SPECIAL += [(3.0, 2.0), (-4.5, 2.0), (0.0, -3.0)]


def seg_point_dist(a, b, P):
    d = b - a
    dd = d @ d
    s = np.zeros(len(P)) if dd == 0 else np.clip((P - a) @ d / dd, 0, 1)
    x = a + s[:, None] * d - P
    return np.hypot(x[:, 0], x[:, 1])


def polygon_signed(X, V):
    """Signed distance of points X to the convex CCW polygon V (< 0 inside)."""
    d = np.min(
        [seg_point_dist(V[k], V[(k + 1) % len(V)], X) for k in range(len(V))], axis=0
    )
    inside = np.ones(len(X), bool)
    for k in range(len(V)):
        e = V[(k + 1) % len(V)] - V[k]
        inside &= e[0] * (X[:, 1] - V[k, 1]) - e[1] * (X[:, 0] - V[k, 0]) > 0
    return np.where(inside, -d, d)


def oracle(a, b):
    """(distance, per obstacle: (lower, upper) bounds of the clearance)."""
    t = np.linspace(0, 1, 2001)[:, None]
    X = a + t * (b - a)
    h = 0.5 * np.hypot(*(b - a)) / 2000
    bounds = []
    for V in (SQUARE, TRI):
        m = float(polygon_signed(X, V).min())
        bounds.append((m - h, m))
    c = float(seg_point_dist(a, b, DISK_C[None])[0] - DISK_R)
    bounds.append((c, c))
    return float(np.hypot(*(b - a))), bounds


def free(p) -> bool:
    return bool(WORLD.clearance(np.asarray(p, float)) > 0)


coord = st.floats(-9.0, 9.0, allow_nan=False)
point = st.one_of(st.sampled_from(SPECIAL), st.tuples(coord, coord)).filter(free)


@settings(max_examples=50, deadline=None)
@given(st.lists(point, min_size=2, max_size=5, unique=True), st.data())
def test_link_evidence_matches_the_dense_oracle(starts, data):
    n = len(starts)
    goals = data.draw(st.lists(point, min_size=n, max_size=n))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    links = data.draw(
        st.lists(st.sampled_from(pairs), unique=True, min_size=1, max_size=6)
    )
    s = Scenario(WORLD, starts, goals, links, RHO)
    rep = feasibility_report(s)
    tol = 1e-12
    all_hold = {"start": True, "goal": True}
    for lk in rep.links:
        for at, pos in (("start", s.starts), ("goal", s.goals)):
            ev = lk[at]
            dist, bounds = oracle(pos[lk["i"]], pos[lk["j"]])
            assert ev["distance"] == pytest.approx(dist, abs=1e-12)
            assert ev["in_range"] == (dist <= RHO)
            blocked = [k for k, (lo, up) in enumerate(bounds) if up < -tol]
            clear = [k for k, (lo, up) in enumerate(bounds) if lo > tol]
            undecided = len(bounds) - len(blocked) - len(clear)
            for k in blocked:
                assert k in ev["blocking"]
            for k in clear:
                assert k not in ev["blocking"]
            if blocked:
                assert not ev["line_of_sight"] and not ev["holds"]
            elif not undecided:
                assert ev["line_of_sight"]
                assert ev["holds"] == (dist <= RHO)
                if ev["holds"]:  # the clearance is given for links that hold
                    lo = min(b[0] for b in bounds)
                    up = min(b[1] for b in bounds)
                    assert lo - tol <= ev["clearance"] <= up + tol
            assert ev["holds"] == (ev["in_range"] and ev["line_of_sight"])
            all_hold[at] &= ev["holds"]
            assert lk[f"links_at_{at}"] == ("pass" if ev["holds"] else "fail")
    assert (rep.check("links_at_start").status == "pass") == all_hold["start"]
    assert (rep.check("links_at_goal").status == "pass") == all_hold["goal"]
    if not (all_hold["start"] and all_hold["goal"]):
        assert rep.verdict == "infeasible"


def test_degenerate_links_hold():
    # along the square's top edge and exactly rho_max long; tangent to the
    # disk; through the triangle's vertex only: all hold
    s = Scenario(
        WORLD,
        [[-3, 1], [3, 1], [3, -4], [7, -4], [-3, 2], [-3, 4]],
        [[-3, 1], [3, 1], [3, -4], [7, -4], [-3, 2], [-3, 4]],
        [(0, 1), (2, 3), (4, 5)],
        RHO,
    )
    rep = feasibility_report(s)
    assert [lk["links_at_start"] for lk in rep.links] == ["pass"] * 3
    assert [lk["start"]["clearance"] for lk in rep.links] == [0.0, 0.0, 0.0]
    assert rep.links[0]["start"]["distance"] == RHO
    # the next float beyond rho_max: out of range
    far = np.nextafter(6.0, 7.0)
    s = Scenario(WORLD, [[0, 2], [far, 2]], [[0, 2], [6, 2]], [(0, 1)], RHO)
    rep = feasibility_report(s)
    assert rep.links[0]["start"]["in_range"] is False
    assert rep.links[0]["goal"]["in_range"] is True
    assert rep.check("links_at_start").status == "fail" and rep.verdict == "infeasible"
