"""analysis.report: every verdict, every check failing on its own, per-link flags.

Scenarios are small (one or two obstacles, two to four robots) so that the
navigation-function work stays in the tens of milliseconds per report.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import navfn
from analysis import (
    CHECK_EFFECTS,
    CHECK_NAMES,
    LINK_CHECKS,
    REPORT_SCHEMA,
    Check,
    Control,
    FeasibilityReport,
    Scenario,
    feasibility_report,
    load_scenario,
)
from topo import Disk, Polygon, SphereWorld, World, comm_graph, same_side

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ONE = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
CENTRE = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1.5)])
RING = [[-4, -3], [4, -3], [0, 4]]  # a triangle around the origin
TRIANGLE = [(0, 1), (1, 2), (0, 2)]
# README's world whose function at k = 3 has a spurious minimum
SPURIOUS = SphereWorld(
    Disk([0, 0], 10), [Disk([6.727, -0.721], 0.729), Disk([0.421, 1.311], 2.171)]
)

TOP_KEYS = {
    "schema", "verdict", "reasons", "counterexample", "summary", "checks",
    "links", "cycles", "robots", "graphs", "obstacles", "simulation",
}  # fmt: skip
LINK_KEYS = {"i", "j", *LINK_CHECKS, "covered", "start", "goal", "crossings",
             "same_side"}  # fmt: skip
ROBOT_KEYS = {
    "i", "status", "reasons", "k", "valid", "certified", "spurious_minima",
    "degenerate", "n_saddles", "saddles", "k_bound", "k_above_bound", "flow",
}  # fmt: skip
STATE_KEYS = {"holds", "distance", "in_range", "line_of_sight", "blocking",
              "clearance", "reasons"}  # fmt: skip
FLOW_KEYS = {"status", "descends_to_goal", "end", "length", "n_points", "message"}


def statuses(rep: FeasibilityReport) -> dict[str, str]:
    return {c.name: c.status for c in rep.checks}


def failing(rep: FeasibilityReport) -> set[str]:
    return {c.name for c in rep.checks if c.status != "pass"}


def covered_pair() -> Scenario:
    """Two robots beside obstacle 0 moving a little: nothing in the way."""
    return Scenario(ONE, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)


def split_pair() -> Scenario:
    """The start segment crosses the stable manifold behind the obstacle."""
    return Scenario(CENTRE, [[-6, 1], [-6, -1]], [[6, 0.6], [6, -0.6]], [(0, 1)], 3.0)


def check_schema(d: dict) -> None:
    assert set(d) == TOP_KEYS
    assert d["schema"] == REPORT_SCHEMA == "swarmlink.check/1"
    assert d["verdict"] in ("covered", "open", "infeasible")
    assert [c["name"] for c in d["checks"]] == list(CHECK_NAMES)
    for c in d["checks"]:
        assert set(c) == {"name", "status", "detail", "effect"}
        assert c["status"] in ("pass", "fail", "warn", "skip")
        assert c["effect"] == CHECK_EFFECTS[c["name"]]
        assert isinstance(c["detail"], str) and "\n" not in c["detail"]
    for lk in d["links"]:
        assert set(lk) == LINK_KEYS
        assert set(lk["start"]) == set(lk["goal"]) == STATE_KEYS
        assert isinstance(lk["covered"], bool)
        assert set(lk["same_side"]) == {"status", "reason", "word"}
    for r in d["robots"]:
        if r["status"] == "skip":
            assert set(r) == {"i", "status", "reasons"}
        else:
            assert ROBOT_KEYS <= set(r) and set(r["flow"]) == FLOW_KEYS
    assert set(d["summary"]) == {"n_robots", "n_links", "n_obstacles", "rho_max",
                                 "sphere_world"}  # fmt: skip
    assert set(d["graphs"]) == {"start", "goal", "desired_components"}
    json.dumps(d, allow_nan=False)  # JSON-ready, finite


# ------------------------------------------------------------------ verdicts


def test_covered_every_check_passes():
    rep = feasibility_report(covered_pair())
    assert rep.verdict == "covered"
    assert failing(rep) == set()
    assert rep.links[0]["covered"] is True
    assert "conjecture predicts" in rep.reasons[0]
    assert rep.counterexample is None and rep.simulation is None
    check_schema(rep.to_dict())


def test_infeasible_range_at_start_names_the_link_and_distance():
    s = Scenario(ONE, [[-6, 0], [-6, 3.5]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
    rep = feasibility_report(s)
    assert rep.verdict == "infeasible"
    # the only link is broken, so G(q_start) is disconnected too (no effect)
    assert failing(rep) == {"links_at_start", "graph_connected"}
    c = rep.check("links_at_start")
    assert "(0, 1) range 3.5 > rho_max 3" in c.detail
    assert rep.reasons == [f"links_at_start: {c.detail}"]
    st_ = rep.links[0]["start"]
    assert st_["in_range"] is False and st_["line_of_sight"] is True
    assert st_["distance"] == 3.5 and st_["reasons"] == ["range"]
    assert rep.links[0]["covered"] is False


def test_infeasible_line_of_sight_at_goal_names_the_blocking_obstacle():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-3, -5], 0.5)])
    s = Scenario(w, [[-6, 0], [-6, 2]], [[1.5, 0], [4.5, 0.2]], [(0, 1)], 4.0)
    rep = feasibility_report(s)
    assert rep.verdict == "infeasible"
    assert "links_at_goal" in failing(rep) and "links_at_start" not in failing(rep)
    g = rep.links[0]["goal"]
    assert g["line_of_sight"] is False and g["blocking"] == [0]
    assert g["clearance"] is None and g["reasons"] == ["line of sight"]
    assert "blocked by obstacle 0" in rep.check("links_at_goal").detail
    # the link is no loop at the goal: cycles are read without it
    assert rep.cycles["omitted"] == [[0, 1]]
    assert rep.check("cycles_trivial").status == "skip"
    assert rep.links[0]["flow_same_side"] == "skip"


def test_infeasible_fig2_cycle_changes_class():
    side = [[-7, 2], [-4, 2], [-5.5, 5]]
    rep = feasibility_report(Scenario(CENTRE, RING, side, TRIANGLE, 9.0))
    assert rep.verdict == "infeasible"
    assert rep.check("links_at_start").status == "pass"
    assert rep.check("links_at_goal").status == "pass"
    assert rep.check("cycle_homotopy").status == "fail"
    assert rep.cycles["witness"] == {"component": 0, "cycles": [0], "kind": "single"}
    assert rep.reasons[0].startswith("cycle_homotopy: component 0: cycle 0")
    assert "not conjugate" in rep.reasons[0]
    assert not any(lk["covered"] for lk in rep.links)


def test_open_cycles_trivial_fails_while_homotopy_holds():
    # the triangle encloses the obstacle at start and goal: same class
    goal = (np.array(RING) + [0.5, 0.0]).tolist()
    rep = feasibility_report(Scenario(CENTRE, RING, goal, TRIANGLE, 9.0))
    assert rep.verdict == "open"
    st_ = statuses(rep)
    assert st_["cycle_homotopy"] == "pass" and st_["cycles_trivial"] == "fail"
    assert "Remark 3.1" in rep.check("cycles_trivial").detail
    assert not any(lk["covered"] for lk in rep.links)
    # topology: the stable manifolds join every obstacle to the boundary, so
    # the start loop around the obstacle crosses one of *each* function's
    # manifolds - but hypothesis 1 only tests a link against its own robots'
    # functions, which may miss it: Remark 3.1 is needed beside it.
    w = rep.work
    for r in range(3):
        hits = [
            navfn.crosses_separatrix(
                w.functions[r], RING[i], RING[j], seps=w.separatrices[r]
            )  # fmt: skip
            for i, j in TRIANGLE
        ]
        assert any(hits)


def test_open_separatrix_crossing_alone():
    rep = feasibility_report(split_pair())
    assert rep.verdict == "open"
    assert failing(rep) == {"separatrix_crossing", "flow_same_side"}
    cr = rep.links[0]["crossings"]
    assert cr and {c["segment"] for c in cr} == {"start"}
    assert {c["function"] for c in cr} <= {0, 1} and cr[0]["obstacle"] == 0
    a, b = np.array([-6, 1.0]), np.array([-6, -1.0])
    for c in cr:  # the crossing point lies on the segment, at t
        assert np.allclose(c["point"], a + c["t"] * (b - a))
    assert rep.reasons[0].startswith("separatrix_crossing (fail)")
    assert rep.links[0]["same_side"]["word"] in ("x1", "x1^-1")


def test_open_navfn_validity_alone_names_the_spurious_minimum():
    g = [3.077, -8.254]
    s = Scenario(
        SPURIOUS, [[2.5, -7.0], [4.0, -7.0]], [g, [4.5, -7.8]], [(0, 1)], 3.0,
        Control(k=3.0),
    )  # fmt: skip
    rep = feasibility_report(s)
    assert rep.verdict == "open"
    assert failing(rep) == {"navfn_validity"}
    r0 = rep.robots[0]
    expected = navfn.validity(navfn.NavigationFunction(SPURIOUS, g, 3.0))
    assert r0["valid"] is False and len(r0["spurious_minima"]) == 1
    assert np.allclose(r0["spurious_minima"][0], expected.spurious_minima[0].position)
    assert r0["k_bound"] == pytest.approx(navfn.k_bound(SPURIOUS, g))
    assert r0["flow"]["status"] == "goal"  # its start still descends to the goal
    assert "spurious minimum at" in rep.check("navfn_validity").detail
    assert rep.links[0]["navfn_validity"] == "fail" and not rep.links[0]["covered"]


def test_descent_into_a_spurious_minimum_is_reported():
    g = [3.077, -8.254]
    s = Scenario(SPURIOUS, [[5.3, 4.0]], [g], [], 3.0, Control(k=3.0))
    r = feasibility_report(s).robots[0]
    assert r["flow"]["status"] == "minimum" and not r["flow"]["descends_to_goal"]
    assert np.allclose(r["flow"]["end"], r["spurious_minima"][0], atol=1e-6)
    assert any("ends at a minimum" in x for x in r["reasons"])


def test_polygon_world_skips_navfn_checks_and_caps_at_open():
    w = World(Disk([0, 0], 10), [Polygon([[2, -1], [4, -1], [4, 1], [2, 1]])])
    s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
    rep = feasibility_report(s)
    assert rep.verdict == "open"
    st_ = statuses(rep)
    for name in ("navfn_validity", "separatrix_crossing", "flow_same_side"):
        assert st_[name] == "skip"
        assert "sphere world" in rep.check(name).detail
    assert st_["convex_obstacles"] == "pass"
    assert rep.links[0]["separatrix_crossing"] == "skip"
    assert rep.work is None and rep.robots[0]["status"] == "skip"
    check_schema(rep.to_dict())


def test_non_convex_polygon_fails_convex_obstacles():
    ell = Polygon([[2, -2], [5, -2], [5, 2], [4, 2], [4, -1], [2, -1]])
    w = World(Disk([0, 0], 10), [ell])
    s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
    rep = feasibility_report(s)
    c = rep.check("convex_obstacles")
    assert c.status == "fail" and "obstacle 0 (polygon) is not convex" in c.detail
    assert rep.obstacles[0]["reflex_vertices"] == [4]  # the inner corner [4, -1]
    assert rep.verdict == "open"


def test_graph_connected_warns_but_has_no_effect():
    s = Scenario(
        ONE, [[-6, 0], [-6, 2], [6, 6]], [[-6, -2], [-4, -2], [6, 5]], [(0, 1)], 3.0
    )
    rep = feasibility_report(s)
    assert rep.check("graph_connected").status == "warn"
    assert rep.graphs["start"]["components"] == [[0, 1], [2]]
    assert rep.graphs["desired_components"] == [[0, 1], [2]]
    assert rep.verdict == "covered"


def test_no_links_passes_vacuously():
    s = Scenario(ONE, [[-6, 0]], [[-6, -2]], [], 3.0)
    rep = feasibility_report(s)
    assert rep.verdict == "covered" and rep.links == []
    for name in ("links_at_start", "links_at_goal", "separatrix_crossing"):
        assert "conjecture says nothing" in rep.check(name).detail
    assert "says nothing about links" in rep.reasons[0]


def test_flow_same_side_has_no_effect_on_the_verdict():
    rep = feasibility_report(load_scenario(EXAMPLES / "fig7.json"))
    assert rep.verdict == "covered"
    assert rep.check("flow_same_side").status == "fail"
    bad = [lk for lk in rep.links if lk["flow_same_side"] == "fail"]
    assert bad and all(lk["covered"] for lk in bad)
    w = rep.work
    for lk in rep.links:  # agrees with topo.same_side on the descent paths
        expect = same_side(load_scenario(EXAMPLES / "fig7.json").world,
                           w.flows[lk["i"]], w.flows[lk["j"]])  # fmt: skip
        assert (lk["flow_same_side"] == "pass") == expect


def test_per_link_covered_flags():
    # links (0, 1): split around the obstacle; (2, 3): far away, clean
    s = Scenario(
        CENTRE,
        [[-6, 1], [-6, -1], [5, 7], [6, 6.5]],
        [[6, 0.6], [6, -0.6], [4, 7.5], [5, 7]],
        [(0, 1), (2, 3)],
        3.0,
    )
    rep = feasibility_report(s)
    assert [lk["covered"] for lk in rep.links] == [False, True]
    assert rep.links[0]["separatrix_crossing"] == "fail"
    assert rep.links[1]["separatrix_crossing"] == "pass"
    assert rep.verdict == "open"
    assert "(0, 1)" in rep.check("separatrix_crossing").detail


@pytest.mark.parametrize("name", ["fig7.json", "fig8.json"])
def test_bundled_examples_are_covered(name):
    rep = feasibility_report(load_scenario(EXAMPLES / name))
    assert rep.verdict == "covered" and all(lk["covered"] for lk in rep.links)
    check_schema(rep.to_dict())


def test_bundled_fig2_and_split():
    rep = feasibility_report(load_scenario(EXAMPLES / "fig2_infeasible.json"))
    assert rep.verdict == "infeasible" and rep.cycles["witness"]["cycles"] == [0]
    rep = feasibility_report(load_scenario(EXAMPLES / "split.json"))
    assert rep.verdict == "open"
    assert rep.check("separatrix_crossing").status == "fail"


def test_k_intervals_are_reported_on_request():
    s = Scenario(ONE, [[-6, 0]], [[-6, -2]], [], 3.0)
    r = feasibility_report(s, k_intervals=True).robots[0]
    k_hi = max(navfn.k_bound(ONE, [-6, -2]), 4.0)
    assert r["k_intervals"] == [
        [a, b] for a, b in navfn.valid_k_intervals(ONE, [-6, -2], 1.0, k_hi)
    ]
    assert r["k_in_valid_interval"] is True
    assert "k_intervals" not in feasibility_report(s).robots[0]
    assert "valid k intervals" in feasibility_report(s, k_intervals=True).format()


def test_format_is_plain_text_with_a_row_per_check():
    text = feasibility_report(split_pair()).format("split.json")
    assert text.startswith("split.json: 2 robots, 1 links, 1 obstacles")
    assert "verdict: OPEN" in text and "\x1b[" not in text
    for name in CHECK_NAMES:
        assert any(line.startswith(name + " ") for line in text.splitlines())
    assert "crosses branch" in text


def test_check_rejects_unknown_names_and_statuses():
    with pytest.raises(ValueError, match="unknown check"):
        Check("nonsense", "pass", "")
    with pytest.raises(ValueError, match="unknown status"):
        Check("links_at_start", "maybe", "")
    with pytest.raises(TypeError):
        feasibility_report({"not": "a scenario"})


# ---------------------------------------------------------------- properties

_coord = st.floats(-8.0, 8.0, allow_nan=False)
_point = st.tuples(_coord, _coord)
SQUARE = World(Disk([0, 0], 10), [Polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]])])


def _free(p) -> bool:
    return bool(SQUARE.clearance(p) > 0)


@settings(max_examples=40)
@given(st.lists(_point.filter(_free), min_size=2, max_size=6), st.data())
def test_links_at_start_agrees_with_comm_graph(points, data):
    # a polygon world: the navfn checks skip, so the report is cheap
    n = len(points)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    links = data.draw(st.lists(st.sampled_from(pairs), unique=True, max_size=6))
    s = Scenario(SQUARE, points, points, links, 6.0)
    rep = feasibility_report(s)
    G = comm_graph(SQUARE, np.array(points), 6.0)
    for lk in rep.links:
        assert (lk["links_at_start"] == "pass") == G.has_edge(lk["i"], lk["j"])
    holds = all(G.has_edge(i, j) for i, j in s.links)
    assert (rep.check("links_at_start").status == "pass") == holds
    assert (rep.verdict == "infeasible") == (not holds or
                                             rep.check("cycle_homotopy").status == "fail")  # fmt: skip


@settings(max_examples=5)
@given(st.permutations(range(4)))
def test_verdict_and_flags_invariant_under_relabelling_robots(perm):
    starts = [[-6, 1], [-6, -1], [5, 7], [6, 6.5]]
    goals = [[6, 0.6], [6, -0.6], [4, 7.5], [5, 7]]
    links = [(0, 1), (2, 3), (1, 2)]
    base = feasibility_report(Scenario(CENTRE, starts, goals, links, 9.0))
    inv = np.argsort(perm)  # new index of old robot r is inv[r]
    s2 = Scenario(
        CENTRE,
        [starts[p] for p in perm],
        [goals[p] for p in perm],
        [(int(inv[i]), int(inv[j])) for i, j in links],
        9.0,
    )
    rep = feasibility_report(s2)
    assert rep.verdict == base.verdict
    assert statuses(rep) == statuses(base)
    flags = {(lk["i"], lk["j"]): lk["covered"] for lk in base.links}
    for lk in rep.links:
        i, j = perm[lk["i"]], perm[lk["j"]]
        assert lk["covered"] == flags[(min(i, j), max(i, j))]


# ---------------------------------------------------------------- --simulate


class _FakeEvent:
    def __init__(self, kind, robots, link=None, detail=None):
        self.time, self.kind, self.robots = 1.0, kind, robots
        self.link, self.detail = link, detail or {}


class _FakeRun:
    def __init__(self, outcome, events=(), dt=0.01):
        self.outcome, self.events = outcome, list(events)
        self.options = {"dt": dt, "goal_tolerance": 0.05}

    def summary(self):
        return {"outcome": self.outcome}


def _fake_simulate(outcomes, calls):
    def fake(scenario, *, mode=None, dt=None, **kw):
        calls.append({"mode": mode, "dt": dt, **kw})
        out = outcomes[len(calls) - 1]
        ev = []
        if out in ("infeasible", "joint"):  # per link / joint only
            own = [[0, 1]] if out == "infeasible" else []
            detail = {"links": [[0, 1]], "own_links": own, "joint": not own}
            ev = [_FakeEvent("infeasible_direction", (0,), None, detail)]
            out = "success"
        return _FakeRun(out, ev, dt or scenario.control.dt)

    return fake


@pytest.mark.parametrize(
    ("outcomes", "n_runs", "candidate", "counterexample"),
    [
        (["success"], 1, False, False),
        (["stalled", "success"], 2, True, False),  # discretisation artefact
        (["stalled", "timeout"], 2, True, True),
        (["infeasible", "infeasible"], 2, True, True),
        (["infeasible", "success"], 2, True, False),
        (["joint"], 1, False, False),  # joint-only infeasibility: no candidate
    ],
)
def test_simulate_candidate_rerun_and_confirmation(
    monkeypatch, outcomes, n_runs, candidate, counterexample
):
    import analysis

    calls: list[dict] = []
    monkeypatch.setattr(
        analysis.simulation, "simulate", _fake_simulate(outcomes, calls)
    )
    rep = feasibility_report(covered_pair(), simulate=True)
    sim = rep.simulation
    assert rep.verdict == "covered"
    assert len(sim["runs"]) == n_runs == len(calls)
    assert all(c["mode"] == "margin" for c in calls)
    assert sim["candidate"] is candidate
    assert rep.counterexample is counterexample is sim["confirmed"]
    assert sim["artefact"] is (candidate and not counterexample)
    if n_runs == 2:
        assert calls[1]["dt"] == pytest.approx(covered_pair().control.dt / 2)
    if counterexample:
        assert "COUNTEREXAMPLE" in sim["note"] and "COUNTEREXAMPLE" in rep.format()
    if sim["artefact"]:
        assert sim["note"].startswith("discretisation artefact")
    check_schema(rep.to_dict())


def test_simulate_open_problem_is_reported_not_judged(monkeypatch):
    import analysis

    calls: list[dict] = []
    monkeypatch.setattr(
        analysis.simulation, "simulate", _fake_simulate(["stalled"], calls)
    )
    rep = feasibility_report(split_pair(), simulate=True)
    assert rep.verdict == "open" and rep.counterexample is False
    assert len(calls) == 1 and "predicts nothing" in rep.simulation["note"]


def test_simulate_refusals_are_reported_not_raised():
    w = World(Disk([0, 0], 10), [Polygon([[2, -1], [4, -1], [4, 1], [2, 1]])])
    s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
    rep = feasibility_report(s, simulate=True)
    assert rep.simulation["runs"] == [] and rep.counterexample is False
    assert "not simulated" in rep.simulation["note"]
    s = Scenario(ONE, [[-6, 0], [-6, 3.5]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
    rep = feasibility_report(s, simulate=True)  # links broken at start
    assert rep.verdict == "infeasible" and "not simulated" in rep.simulation["note"]


def test_simulate_real_run_on_a_small_covered_problem():
    w = SphereWorld(Disk([0, 0], 10), [Disk([0, 3], 1)])
    s = Scenario(w, [[-5, 0], [-3, 0]], [[3, 0], [5, 0]], [(0, 1)], 3.0,
                 Control(dt=0.05, max_time=30))  # fmt: skip
    rep = feasibility_report(s, simulate=True)
    assert rep.verdict == "covered" and rep.counterexample is False
    (run,) = rep.simulation["runs"]
    assert run["outcome"] == "success" and run["dt"] == 0.05
    assert run["infeasible_on_covered"] == []


_SPLIT_REP: list = []


def _split_work():
    if not _SPLIT_REP:
        _SPLIT_REP.append(feasibility_report(load_scenario(EXAMPLES / "fig7.json")))
    return _SPLIT_REP[0].work


@settings(max_examples=60)
@given(_point, _point, st.integers(0, 4), st.booleans())
def test_batched_crossings_equal_navfn_crosses_separatrix(a, b, r, on_vertex):
    from analysis._evidence import _Edges

    w = _split_work()
    seps = w.separatrices[r]
    a = np.array(a)
    if on_vertex:  # start the segment on a polyline vertex (half-open rule)
        a = np.asarray(seps[0][1])[len(seps[0][1]) // 2].copy()
    b = np.array(b)
    ref = navfn.crosses_separatrix(w.functions[r], a, b, seps=seps)
    got = _Edges(seps).crossings(a, b)
    assert len(got) == len(ref)
    for (sad, point, branch, t), c in zip(got, ref, strict=True):
        assert sad is c.saddle and branch == c.branch and t == c.t
        assert np.array_equal(point, c.point) and sad.obstacle == c.obstacle


def test_readme_documents_exactly_the_json_keys():
    import re

    readme = (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")
    part = readme[readme.index("**`--json`** prints one object") :]
    part = part[: part.index("**`--simulate`**")]
    keys = set()
    for row in re.findall(r"^\| (`[^|]+`) \|", part, flags=re.M):
        keys.update(re.findall(r"`([a-z_]+)`", row))
    assert keys == TOP_KEYS
    d = feasibility_report(split_pair()).to_dict()
    for k in ("links", "robots"):  # every documented per-item key is emitted
        row = next(r for r in part.splitlines() if r.startswith(f"| `{k}` |"))
        documented = set(re.findall(r"`([a-z_]+)`", row.split("|")[2]))
        emitted = set(d[k][0]) | {
            sub for v in d[k][0].values() if isinstance(v, dict) for sub in v
        }
        emitted |= {sub for v in d[k][0].values() if isinstance(v, list) and v
                    and isinstance(v[0], dict) for sub in v[0]}  # fmt: skip
        assert emitted <= documented | {"k_intervals", "k_in_valid_interval"}, (
            k,
            emitted - documented,
        )
