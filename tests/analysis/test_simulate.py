"""analysis.simulate: links kept (dense re-sampling), losses, deadlocks, IO."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import (
    Control,
    Controller,
    LinksBrokenAtStart,
    Scenario,
    SimulationResult,
    simulate,
)
from analysis._sim.certify import certify_step, shorten_step
from analysis._sim.lp import solve_lp2
from topo import (
    Disk,
    Polygon,
    ScenarioError,
    SphereWorld,
    World,
    line_of_sight,
    links_broken_during,
)

EMPTY = SphereWorld(Disk([0, 0], 20))
DISK = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])


def scenario(world, starts, goals, links, rho=3.0, **control):
    control.setdefault("dt", 0.05)
    control.setdefault("max_time", 25.0)
    return Scenario(world, starts, goals, links, rho, Control(**control))


def range_case() -> Scenario:
    # unconstrained, robot 1 runs ahead: the distance reaches 3.24 > rho
    return scenario(EMPTY, [[0, 0], [2.5, 0]], [[4.33, 2.5], [5.5, 0]], [(0, 1)])


def los_case() -> Scenario:
    # unconstrained, the two robots pass the disk on different sides
    return scenario(
        DISK,
        [[-2.5, 0.24], [-3.28, 2.09]],
        [[1.86, -0.53], [3.23, -1.19]],
        [(0, 1)],
        k=10.0,
    )


def deadlock_case() -> Scenario:
    # the link straddles the disk's separatrix: robot 0 wants to pass
    # above, robot 1 below
    return scenario(
        DISK, [[-3, 0.5], [-3, -0.5]], [[3, 0.5], [3, -0.5]], [(0, 1)], stall_window=5.0
    )


def without_links(s: Scenario) -> Scenario:
    return Scenario(s.world, s.starts, s.goals, [], s.rho_max, s.control, s.own_k)


def dense_link_check(world, positions, links, rho, samples=16):
    """Independent check: resample every step, test range and line of sight."""
    t = np.linspace(0, 1, samples + 1)[:-1]
    X = (
        positions[:-1, None]
        + t[None, :, None, None] * np.diff(positions, axis=0)[:, None]
    )
    X = np.concatenate([X.reshape(-1, *positions.shape[1:]), positions[-1:]])
    ok = []
    for i, j in links:
        d = np.hypot(*(X[:, i] - X[:, j]).T)
        los = line_of_sight(world, X[:, i], X[:, j])
        ok.append(bool(np.all(d <= rho) and np.all(los)))
    free = bool(np.all(world.contains(X.reshape(-1, 2))))
    return ok, free


def link_lengths(r: SimulationResult, i=0, j=1):
    return np.hypot(*(r.positions[:, i] - r.positions[:, j]).T)


# ---------------------------------------------------------------- scenarios
def test_range_must_become_active_and_margin_mode_keeps_it():
    s = range_case()
    free = simulate(without_links(s))
    assert link_lengths(free).max() > s.rho_max  # the constraint is needed
    r = simulate(s)
    assert r.outcome == "success" and r.reached.all()
    assert r.active_counts[0] > 0
    ok, free_space = dense_link_check(s.world, r.positions, s.links, s.rho_max)
    assert ok == [True] and free_space
    assert r.min_range_margin[0] == pytest.approx(s.rho_max - link_lengths(r).max())
    assert not any(e.kind == "link_lost" for e in r.events)


def test_los_must_become_active_and_margin_mode_keeps_it():
    s = los_case()
    free = simulate(without_links(s))
    los = line_of_sight(s.world, free.positions[:, 0], free.positions[:, 1])
    assert not np.all(los)  # unconstrained the link is occluded
    r = simulate(s)
    assert r.outcome == "success"
    assert r.active_counts[0] > 0
    ok, free_space = dense_link_check(s.world, r.positions, s.links, s.rho_max)
    assert ok == [True] and free_space
    assert r.same_side == [True]


@pytest.mark.parametrize("case", [range_case, los_case])
def test_paper_mode_loses_the_link_and_reports_depth(case):
    s = case()
    r = simulate(s, mode="paper")
    assert r.outcome == "link_lost"
    lost = [e for e in r.events if e.kind == "link_lost"]
    assert lost and lost[0].link == (0, 1)
    summ = r.link_lost_summary
    assert summ["links_lost"] == [[0, 1]]
    assert summ["deepest_violation"]["depth"] > 0
    assert summ["time_in_violation"] > 0
    # the exact loss time lies in the step where a dense check first fails
    k = int(np.searchsorted(r.times, lost[0].time, side="right")) - 1
    p0, p1 = r.positions[k], r.positions[k + 1]
    t = links_broken_during(s.world, p0[0], p1[0], p0[1], p1[1], s.rho_max)[0]
    assert r.times[k] + t * (r.times[k + 1] - r.times[k]) == pytest.approx(lost[0].time)
    assert (r.min_range_margin[0] < 0) or (r.min_los_margin[0] < 0)


def test_deadlock_is_not_success():
    r = simulate(deadlock_case())
    assert r.outcome in ("stalled", "blocked")
    assert r.events[-1].kind == r.outcome
    assert not r.reached.all()
    ok, _ = dense_link_check(DISK, r.positions, [(0, 1)], 3.0)
    assert ok == [True]  # margin mode still keeps the link


def test_one_sided_coupling_keeps_the_link():
    s = range_case()
    r = simulate(s, coupling="one_sided")
    ok, _ = dense_link_check(s.world, r.positions, s.links, s.rho_max)
    assert ok == [True]
    assert r.outcome == "success"
    assert r.options["coupling"] == "one_sided"


def test_goal_closest_keeps_the_link():
    s = los_case()
    r = simulate(s, method="goal_closest")
    ok, _ = dense_link_check(s.world, r.positions, s.links, s.rho_max)
    assert ok == [True]


# ------------------------------------------------------------- controller
def test_controller_and_simulate_agree_on_first_steps():
    s = los_case()
    r = simulate(s, max_time=1.0)
    c = Controller(s)
    P = s.starts.copy()
    for k in range(10):
        V = c.step(P, s.control.dt)
        P1 = P + s.control.dt * V
        assert c.certify(P, P1).ok
        np.testing.assert_array_equal(P1, r.positions[k + 1])
        P = P1
    c.reset()
    np.testing.assert_array_equal(
        c.step(s.starts, s.control.dt) * s.control.dt + s.starts, r.positions[1]
    )


def test_robots_at_goal_stop():
    s = scenario(EMPTY, [[0, 0]], [[1, 0]], [], dt=0.1)
    r = simulate(s)
    assert r.outcome == "success"
    assert np.hypot(*(r.positions[-1, 0] - s.goals[0])) <= s.control.goal_tolerance
    speeds = np.hypot(*np.diff(r.positions[:, 0], axis=0).T) / 0.1
    assert np.all(speeds <= s.control.max_speed * (1 + 1e-12))


# ---------------------------------------------------------- certification
def test_certify_step_matches_unfiltered_reference():
    rng = np.random.default_rng(0)
    links = np.array([[0, 1], [1, 2], [0, 2], [2, 3]])
    p0 = np.array([[-3.0, 1.5], [-3, 3.5], [2, 1.5], [3.5, 3]])
    for _ in range(20):
        p1 = p0 + rng.normal(scale=0.6, size=p0.shape)
        if not np.all(DISK.contains(p1)):
            continue
        a = certify_step(DISK, links, 3.0, p0, p1)
        b = certify_step(DISK, links, 3.0, p0, p1, use_filter=False)
        np.testing.assert_array_equal(a.link_t, b.link_t)


@settings(max_examples=40)
@given(
    st.lists(st.floats(-0.8, 0.8), min_size=8, max_size=8),
)
def test_filter_never_clears_a_failing_link(d):
    links = np.array([[0, 1], [2, 3]])
    p0 = np.array([[-2.0, 1.4], [2.0, 1.4], [-1.0, -2.0], [1.5, -2.5]])
    p1 = p0 + np.reshape(d, (4, 2))
    got = certify_step(DISK, links, 4.0, p0, p1).link_t
    ref = links_broken_during(DISK, p0[[0, 2]], p1[[0, 2]], p0[[1, 3]], p1[[1, 3]], 4.0)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))


@settings(max_examples=30)
@given(st.lists(st.floats(-1.5, 1.5), min_size=4, max_size=4))
def test_shortened_step_is_certified(d):
    links = np.array([[0, 1]])
    p0 = np.array([[-2.0, 1.3], [2.0, 1.3]])
    p1, scale, _ = shorten_step(DISK, links, 4.2, p0, p0 + np.reshape(d, (2, 2)))
    assert certify_step(DISK, links, 4.2, p0, p1, use_filter=False).ok
    assert np.all((scale >= 0) & (scale <= 1))


@settings(max_examples=40)
@given(
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.lists(
        st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-0.5, 0.5)), max_size=4
    ),
)
def test_lp2_is_feasible_and_optimal(gx, gy, cons):
    from scipy.optimize import linprog

    g = np.array([gx, gy])
    A = np.array([c[:2] for c in cons]).reshape(-1, 2)
    b = np.array([c[2] for c in cons])
    u = solve_lp2(g, 1.0, A, b)
    # reference on a box |u|_inf <= 1/sqrt(2) (inside the disk): an LP
    box = 1 / np.sqrt(2)
    ref = linprog(
        -g,
        A_ub=-A if len(A) else None,
        b_ub=-b if len(A) else None,
        bounds=[(-box, box)] * 2,
    )
    if u is None:
        assert ref.status != 0  # no point of the inner box is feasible either
        return
    assert np.hypot(*u) <= 1 + 1e-9
    if len(A):
        assert np.all(A @ u >= b - 1e-9)
    if ref.status == 0:
        assert g @ u >= -ref.fun - 1e-9  # the disk contains the box


# -------------------------------------------------------------- refusals
def test_polygon_world_is_refused():
    w = World(
        Disk([0, 0], 10), [Disk([3, 3], 1), Polygon([[-2, -2], [-1, -2], [-1, -1]])]
    )
    s = Scenario(w, [[-5, 0]], [[5, 0]], [], 3.0)
    with pytest.raises(ScenarioError) as exc:
        simulate(s)
    assert str(exc.value) == (
        "world.obstacles[1]: polygon obstacle: simulation needs a sphere world"
    )


def test_links_broken_at_start_are_refused():
    s = scenario(DISK, [[-3, 0], [3, 0]], [[-3, 2], [3, 2]], [(0, 1)], rho=8.0)
    with pytest.raises(LinksBrokenAtStart) as exc:
        simulate(s)
    assert exc.value.link == (0, 1) and "line of sight" in str(exc.value)


def test_bad_option():
    with pytest.raises(ValueError, match="mode"):
        simulate(range_case(), mode="fast")


# ------------------------------------------------------ determinism and IO
def test_deterministic_and_lossless_round_trips(tmp_path):
    s = los_case()
    a = simulate(s, mode="paper", max_time=6.0)
    b = simulate(s, mode="paper", max_time=6.0)
    assert a == b
    np.testing.assert_array_equal(a.positions, b.positions)
    for name in ("run.json", "run.npz"):
        a.save(tmp_path / name)
        c = SimulationResult.load(tmp_path / name)
        assert c == a
        np.testing.assert_array_equal(c.positions, a.positions)
        assert c.events == a.events
    d = json.loads((tmp_path / "run.json").read_text())
    assert d["schema"] == "swarmlink.run/1"
    assert SimulationResult.from_dict(d) == a
    json.dumps(a.summary(), allow_nan=False)


def test_round_trip_with_non_finite_fields(tmp_path):
    s = scenario(EMPTY, [[0, 0]], [[1, 0]], [])
    r = simulate(s)
    assert r.min_robot_distance == np.inf
    r.save(tmp_path / "r.json")
    assert SimulationResult.load(tmp_path / "r.json") == r


@settings(max_examples=6)
@given(
    st.floats(-1.0, 1.0),
    st.floats(0.2, 1.5),
    st.floats(-2.0, 2.0),
    st.floats(-2.0, 2.0),
)
def test_margin_mode_never_loses_a_link_property(dy, gap, gy0, gy1):
    """Random two-robot runs past a disk: the dense re-check never fails."""
    starts = [[-4.0, 1.6 + dy], [-4.0 - gap, 1.6 + dy + gap]]
    goals = [[4.0, gy0 + 0.1], [4.0 + gap, gy1 + 0.1]]
    try:
        s = scenario(DISK, starts, goals, [(0, 1)], dt=0.1, max_time=4.0)
    except ScenarioError:
        return
    if not line_of_sight(DISK, *s.starts):
        return
    r = simulate(s)
    ok, free_space = dense_link_check(DISK, r.positions, s.links, s.rho_max)
    assert ok == [True] and free_space
    assert r.outcome != "link_lost"
