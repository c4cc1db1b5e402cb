"""Per-link infeasibility: a link's own constraints vs a robot's whole set.

The conjecture is stated per link: for the goal of a robot and the range and
line-of-sight constraints of ONE link a feasible direction exists.  A robot
with several links can be infeasible only jointly; that is counted
(``infeasible_counts``) but is not a counterexample candidate.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analysis
from analysis import (
    Control,
    Controller,
    Scenario,
    SimulationResult,
    feasibility_report,
    feasible_direction,
    simulate,
)
from analysis._check_simulate import _infeasible_on, _joint_infeasible_on
from topo import Disk, ScenarioError, SphereWorld

EMPTY = SphereWorld(Disk([0, 0], 20))
#: an obstacle just below the link (0, 1): its LOS constraint is active
BELOW = SphereWorld(Disk([0, 0], 20), [Disk([1.5, -1.03], 1)])


def joint_case() -> Scenario:
    """Robot 0 between two range-tight links, its goal straight up.

    Its constraint vectors point to robots 1 and 2 (left and right, a little
    down): with the goal they positively span the plane (jointly
    infeasible), while the goal with either link alone is two vectors, which
    always admit a direction (Remark 5.2).
    """
    return Scenario(
        EMPTY,
        [[0, 0], [-2.95, -0.3], [2.95, -0.3]],
        [[0, 3], [-2, 3], [2, 3]],
        [(0, 1), (0, 2)],
        3.0,
        Control(dt=0.05, max_time=20),
    )


def own_case() -> Scenario:
    """One link with range and LOS active, robot 0's goal in Fig. 6's wedge.

    Range pulls robot 0 towards robot 1 (+x), the obstacle below pushes it
    up (+y), its goal lies down-left: goal + this link's own constraints
    have no feasible direction.
    """
    return Scenario(
        BELOW,
        [[0, 0], [2.95, 0]],
        [[-2, -2], [0.5, -2.5]],
        [(0, 1)],
        3.0,
        Control(dt=0.05, max_time=20),
    )


def _events(r: SimulationResult):
    return [e for e in r.events if e.kind == "infeasible_direction"]


def test_joint_case_controller_at_start():
    s = joint_case()
    c = Controller(s)
    c.step(s.starts, s.control.dt)
    assert c.dropped_goal.tolist() == [True, False, False]
    own = c.own_infeasible(c.dropped_goal)
    assert own.shape == (2, 2) and not own.any()
    # each link on its own: goal + that link's vectors admit a direction
    link, vi, _ = c._rows
    for k in (0, 1):
        vs = [c.goal_directions[0], *vi[link == k]]
        assert feasible_direction(vs) is not None
    assert feasible_direction([c.goal_directions[0], *vi]) is None  # jointly not


def test_joint_only_is_counted_but_is_no_candidate():
    s = joint_case()
    r = simulate(s)
    assert r.outcome == "success"
    assert r.infeasible_counts.tolist()[0] > 0 and r.infeasible_counts[1] > 0
    assert r.own_infeasible_counts.tolist() == [0, 0]
    ev = _events(r)
    assert ev and all(e.detail["joint"] is True for e in ev)
    assert all(e.detail["own_links"] == [] for e in ev)
    assert ev[0].robots == (0,) and ev[0].detail["links"] == [[0, 1], [0, 2]]
    cov = {(0, 1), (0, 2)}
    assert _infeasible_on(r, cov) == []
    assert _joint_infeasible_on(r, cov) == [[0, 1], [0, 2]]
    summ = r.summary()
    assert summ["own_infeasible_links"] == []
    assert summ["joint_infeasible_links"] == [[0, 1], [0, 2]]
    assert "joint only [[0, 1], [0, 2]]" in r.format()
    # through the check: covered, success, not a counterexample, reported
    rep = feasibility_report(s, simulate=True)
    sim = rep.simulation
    assert rep.verdict == "covered" and rep.counterexample is False
    assert sim["candidate"] is False and len(sim["runs"]) == 1
    assert sim["joint_infeasible_links"] == [[0, 1], [0, 2]]
    assert sim["runs"][0]["infeasible_on_covered"] == []
    assert "joint-only infeasibility on 2 covered links" in sim["note"]
    assert "joint only (not a counterexample): [[0, 1], [0, 2]]" in rep.format()
    json.dumps(rep.to_dict(), allow_nan=False)


def test_own_case_is_attributed_to_the_link():
    s = own_case()
    c = Controller(s)
    c.step(s.starts, s.control.dt)
    assert c.active[0].tolist() == [True, True]  # range and LOS
    assert c.dropped_goal.tolist() == [True, False]
    assert c.own_infeasible(c.dropped_goal).tolist() == [[True, False]]
    assert not c.own_infeasible([False, True]).any()  # robot 1 not examined
    r = simulate(s, max_time=1.0)
    assert r.own_infeasible_counts[0] > 0
    assert r.own_infeasible_counts[0] <= r.infeasible_counts[0]
    first = _events(r)[0]
    assert first.time == 0.0 and first.robots == (0,)
    assert first.detail["own_links"] == [[0, 1]] and first.detail["joint"] is False
    assert _infeasible_on(r, {(0, 1)}) == [[0, 1]]
    assert _joint_infeasible_on(r, {(0, 1)}) == []
    assert r.summary()["own_infeasible_links"] == [[0, 1]]


def _covered_pair() -> Scenario:
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    return Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)


@pytest.mark.parametrize(("own", "candidate"), [(0, False), (4, True)])
def test_check_rule_on_real_results(monkeypatch, own, candidate):
    """A covered problem whose run succeeds: a candidate only per link."""
    s = _covered_pair()

    def fake(scenario, *, mode=None, dt=None, **kw):
        r = SimulationResult.empty(2, [(0, 1)])
        r.outcome = "success"
        r.reached[:] = True
        r.options = {"dt": dt or scenario.control.dt, "goal_tolerance": 0.05}
        r.infeasible_counts[0] = 5
        r.own_infeasible_counts[0] = own
        return r

    monkeypatch.setattr(analysis.simulation, "simulate", fake)
    rep = feasibility_report(s, simulate=True)
    sim = rep.simulation
    assert rep.verdict == "covered"
    assert sim["candidate"] is candidate and rep.counterexample is candidate
    runs = sim["runs"]
    assert len(runs) == (2 if candidate else 1)
    if candidate:
        assert runs[0]["infeasible_on_covered"] == [[0, 1]]
        assert "link's own constraints" in sim["note"]
    else:
        assert runs[0]["joint_infeasible_links"] == [[0, 1]]
        assert sim["joint_infeasible_links"] == [[0, 1]]


def test_round_trips_and_files_without_the_field(tmp_path):
    r = simulate(own_case(), max_time=0.5)
    for name in ("r.json", "r.npz"):
        r.save(tmp_path / name)
        back = SimulationResult.load(tmp_path / name)
        assert back == r
        assert back.own_infeasible_counts.dtype == np.int64
        assert back.own_infeasible_counts.tolist() == r.own_infeasible_counts.tolist()
    # a run file written before the field existed loads with zeros
    d = json.loads((tmp_path / "r.json").read_text())
    del d["own_infeasible_counts"]
    (tmp_path / "old.json").write_text(json.dumps(d))
    old = SimulationResult.load(tmp_path / "old.json")
    assert old.own_infeasible_counts.tolist() == [0]
    assert old.own_infeasible_counts.dtype == np.int64
    with np.load(tmp_path / "r.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "own_infeasible_counts"}
    np.savez(tmp_path / "old.npz", **arrays)
    assert SimulationResult.load(
        tmp_path / "old.npz"
    ).own_infeasible_counts.tolist() == [0]


RING = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])


@settings(max_examples=40, deadline=None)
@given(
    st.floats(0.0, 2 * np.pi),
    st.floats(0.0, 0.05),
    st.floats(2.9, 3.0),
    st.lists(
        st.tuples(st.floats(0, 2 * np.pi), st.floats(3.0, 8.0)), min_size=3, max_size=3
    ),  # fmt: skip
    st.tuples(st.floats(-2.9, 2.9), st.floats(-2.9, 2.9)),
)
def test_own_infeasible_matches_the_per_link_reference(th, gap, length, goals, off):
    """Link (0, 1) tangent to a disk (range and LOS active), robot 2 linked
    to robot 0.  Row by row ``own_infeasible`` is ``feasible_direction(goal
    + the link's own vectors) is None``; own infeasibility implies the
    robot dropped its goal (cooperative), and robot 1, whose only link is
    (0, 1), dropped its goal exactly when that link's own set is
    infeasible."""
    m = (1 + gap) * np.array([np.cos(th), np.sin(th)])
    d = np.array([-np.sin(th), np.cos(th)])
    P = np.array([m - length / 2 * d, m + length / 2 * d, m - length / 2 * d + off])
    G = np.array([[r * np.cos(a), r * np.sin(a)] for a, r in goals])
    links = [(0, 1), (0, 2)]
    try:
        s = Scenario(RING, P, G, links, 3.0)
    except ScenarioError:
        return
    c = Controller(s)
    c.step(P, 0.05)
    own = c.own_infeasible(np.ones(3, bool))
    link, vi, vj = c._rows
    for k, (i, j) in enumerate(links):
        for e, (r, V) in enumerate(((i, vi), (j, vj))):
            vs = [c.goal_directions[r], *V[link == k]]
            want = len(vs) > 1 and feasible_direction(vs) is None
            assert own[k, e] == want
            if own[k, e]:
                assert c.dropped_goal[r] or c.at_goal[r]
    if not c.at_goal[1]:
        assert own[0, 1] == c.dropped_goal[1]
    assert not c.own_infeasible(np.zeros(3, bool)).any()


def test_study_db_of_schema_1_is_refused_with_one_line(tmp_path):
    """The links/trials columns changed (schema 2): an older DB is refused."""
    import sqlite3

    from click.testing import CliRunner

    from analysis.cli import main
    from analysis.study import (
        LINK_COLUMNS,
        SCHEMA_VERSION,
        TRIAL_COLUMNS,
        StudyConfig,
        StudyDB,
    )

    assert SCHEMA_VERSION == 2
    assert "own_infeasible_count" in LINK_COLUMNS
    assert {"own_infeasible_steps", "joint_infeasible_on_covered"} <= set(TRIAL_COLUMNS)
    db = tmp_path / "old.db"
    StudyDB(db, StudyConfig("tiny", {}, 0)).close()
    with sqlite3.connect(db) as c:
        c.execute("PRAGMA user_version = 1")
    args = ["study", "run", "--family", "tiny", "--n", "1", "--db", str(db)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and r.stderr.count("\n") == 1
    assert "schema version 1, this swarmlink writes 2" in r.stderr
