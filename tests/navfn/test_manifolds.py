"""Stable manifolds, separatrix crossings and descent paths (navfn.manifolds/flow).

Oracles: saddles found independently with scipy's root finder; descent with
scipy's solve_ivp; winding numbers by angle summation; shapely intersections.
"""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import root

from navfn import (
    FlowStatus,
    NavigationFunction,
    SeparatrixCrossing,
    crosses_separatrix,
    flow_path,
    flow_paths,
    separatrices,
    separatrices_many,
    stable_manifold,
    trace_flows,
)
from topo import Disk, PathError, SphereWorld

from ..strategies import free_points, separated_worlds_with_goal

R0 = 10.0


def oracle_saddles(nf) -> list[np.ndarray]:
    """Saddles by scipy root from rings of seeds around each obstacle."""
    found: list[np.ndarray] = []
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    for c, r in zip(nf.centers, nf.radii, strict=True):
        u = (c - nf.goal) / np.hypot(*(c - nf.goal))
        seeds = [c + u * r * f for f in (1.05, 1.2, 1.5, 2.0)]
        seeds += [c + v * r * f for f in (1.1, 1.4, 1.8) for v in ring]
        for x0 in seeds:
            if not nf.world.contains(x0):
                continue
            sol = root(nf.psi_gradient, x0, jac=nf.psi_hessian, tol=1e-14)
            x = sol.x
            if not (sol.success and nf.world.contains(x)):
                continue
            if np.hypot(*nf.psi_gradient(x)) > 1e-8:
                continue
            ev = np.linalg.eigvalsh(nf.psi_hessian(x))
            if ev[0] < 0 < ev[1] and all(np.hypot(*(x - y)) > 1e-6 for y in found):
                found.append(x)
    return found


def winding(loop: np.ndarray, center) -> float:
    """Winding number of a closed polyline around ``center`` (angle sum)."""
    v = loop - center
    ang = np.arctan2(v[:, 1], v[:, 0])
    d = np.diff(np.concatenate([ang, ang[:1]]))
    d = (d + np.pi) % (2 * np.pi) - np.pi
    return float(d.sum() / (2 * np.pi))


def descent_loop(nf, p, q):
    """Descent from p, back along the descent of q, then the segment q -> p."""
    a, b = flow_paths(nf, [p, q])
    assert np.array_equal(a[-1], nf.goal) and np.array_equal(b[-1], nf.goal)
    return np.vstack([a, b[::-1]])


def normalised(nf, sign):
    def f(t, q):
        g = nf.psi_gradient(q)
        return sign * g / np.hypot(*g)

    return f


worlds_goals = separated_worlds_with_goal()
ks = st.sampled_from([6.0, 12.0, 30.0])


def segments(n: int):
    """``n`` segments (n, 2, 2) with end points anywhere in [-9, 9]^2."""
    return st.lists(st.floats(-9, 9), min_size=4 * n, max_size=4 * n).map(
        lambda v: np.reshape(v, (n, 2, 2))
    )


@pytest.fixture(scope="module")
def axis_nf():
    w = SphereWorld(Disk([0, 0], R0), [Disk([3, 0], 1)])
    return NavigationFunction(w, [-5, 0], k=4)


# -------------------------------------------------------- stable manifolds
def test_axis_world_branches_lie_on_the_axis(axis_nf):
    (s,) = oracle_saddles(axis_nf)
    a, b = stable_manifold(axis_nf, s)
    assert np.allclose(a[-1], [10, 0], atol=1e-9)
    assert np.allclose(b[-1], [4, 0], atol=1e-9)
    assert np.abs(np.concatenate([a, b])[:, 1]).max() < 1e-9
    assert np.all(np.diff(a[:, 0]) > 0) and np.all(np.diff(b[:, 0]) < 0)


@settings(max_examples=8)
@given(worlds_goals, ks)
def test_branches_start_at_saddle_end_on_boundary_psi_increasing(wg, k):
    w, goal = wg
    nf = NavigationFunction(w, goal, k)
    for s in oracle_saddles(nf):
        ev, vec = np.linalg.eigh(nf.psi_hessian(s))
        branches = stable_manifold(nf, s)
        for br in branches:
            assert np.hypot(*(br[0] - s)) < 1e-9
            assert abs(w.clearance(br[-1])) < 1e-9  # on a boundary
            assert np.all(w.clearance(br[:-1]) > 0)
            assert np.all(np.diff(nf.psi(br[:-1])) > 0)
            step = br[1] - br[0]  # leaves along the positive eigenvector
            cross = step[0] * vec[1, 1] - step[1] * vec[0, 1]
            assert abs(cross) < 1e-6 * np.hypot(*step)
        (a, b) = branches
        assert np.dot(a[1] - a[0], b[1] - b[0]) < 0


@pytest.mark.slow
@settings(max_examples=5)
@given(worlds_goals, ks)
def test_error_control_halving_offset_and_tol(wg, k):
    w, goal = wg
    nf = NavigationFunction(w, goal, k)
    tol = 1e-8
    for s in oracle_saddles(nf):
        off = 1e-2 * np.sqrt(tol) * w.clearance(s)
        a1, b1 = stable_manifold(nf, s, tol, offset=off)
        a2, b2 = stable_manifold(nf, s, tol / 2, offset=off / 2)
        assert np.hypot(*(a1[-1] - a2[-1])) < tol
        assert np.hypot(*(b1[-1] - b2[-1])) < tol
        a3, b3 = stable_manifold(nf, s, 1e-11)  # much tighter reference
        assert np.hypot(*(a1[-1] - a3[-1])) < tol
        assert np.hypot(*(b1[-1] - b3[-1])) < tol


@settings(max_examples=3)
@given(worlds_goals)
def test_branch_points_descend_to_the_saddle(wg):
    w, goal = wg
    nf = NavigationFunction(w, goal, 8.0)
    descend = normalised(nf, -1.0)
    for s in oracle_saddles(nf):
        for br in stable_manifold(nf, s, 1e-10):
            arc = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(br, axis=0).T))])
            for i in (len(br) // 3, 2 * len(br) // 3):
                sol = solve_ivp(
                    descend, (0, arc[i]), br[i], rtol=1e-12, atol=1e-13, max_step=0.01
                )
                closest = np.hypot(*(sol.y.T - s).T).min()
                assert closest < 1e-3, (closest, arc[i])
                assert np.hypot(*(sol.y[:, -1] - s)) < 1e-2


@settings(max_examples=6)
@given(worlds_goals, ks)
def test_either_side_of_a_branch_descends_around_opposite_sides(wg, k):
    w, goal = wg
    nf = NavigationFunction(w, goal, k)
    seps = separatrices(nf)
    assert len(seps) == w.n_obstacles
    starts, owner = [], []
    for s, a, b in seps:
        for br in (a, b):
            i = len(br) // 2
            t = br[i + 1] - br[i - 1]
            n = np.array([-t[1], t[0]]) / np.hypot(*t)
            starts += [br[i] + 1e-4 * n, br[i] - 1e-4 * n, br[i] + 3e-4 * n]
            owner.append(s.obstacle)
    paths = flow_paths(nf, starts)  # one batched integration
    for j, ob in enumerate(owner):
        p, q, r = paths[3 * j : 3 * j + 3]
        assert all(np.array_equal(x[-1], goal) for x in (p, q, r))
        loop = np.vstack([p, q[::-1]])  # p's descent, q's back, segment q -> p
        assert round(abs(winding(loop, w.centers[ob]))) == 1
        same = np.vstack([p, r[::-1]])  # same side: no obstacle enclosed
        assert all(abs(winding(same, c)) < 0.5 for c in w.centers)


# ------------------------------------------------------------- separatrices
@settings(max_examples=6)
@given(worlds_goals, ks)
def test_separatrices_find_the_oracle_saddles_and_batch_matches(wg, k):
    w, goal = wg
    nf = NavigationFunction(w, goal, k)
    seps = separatrices(nf)
    got = np.array([s.position for s, _, _ in seps]).reshape(-1, 2)
    want = np.array(oracle_saddles(nf)).reshape(-1, 2)
    assert len(got) == len(want)
    for x in want:
        assert np.hypot(*(got - x).T).min() < 1e-8
    for x in got:  # each reported saddle is one, checked independently
        assert np.hypot(*nf.psi_gradient(x)) < 1e-8
        ev = np.linalg.eigvalsh(nf.psi_hessian(x))
        assert ev[0] < 0 < ev[1]
    for s, a, b in seps:
        assert s.kind == "saddle"
        a1, b1 = stable_manifold(nf, s)
        assert np.hypot(*(a1[-1] - a[-1])) < 1e-9
        assert np.hypot(*(b1[-1] - b[-1])) < 1e-9


@settings(max_examples=3)
@given(st.data(), worlds_goals)
def test_separatrices_many_matches_one_by_one(data, wg):
    w, _ = wg
    goals = data.draw(free_points(w, 3, margin=0.05))  # clearance > 0.5
    nfs = [NavigationFunction(w, g, k) for g, k in zip(goals, (5, 9, 20), strict=True)]
    many = separatrices_many(nfs)
    assert len(many) == len(nfs)
    for nf, got in zip(nfs, many, strict=True):
        one = separatrices(nf)
        assert len(one) == len(got) == w.n_obstacles
        for (s1, a1, b1), (s2, a2, b2) in zip(one, got, strict=True):
            assert np.allclose(s1.position, s2.position, atol=1e-12)
            assert np.hypot(*(a1[-1] - a2[-1])) < 1e-8
            assert np.hypot(*(b1[-1] - b2[-1])) < 1e-8
    assert separatrices_many([]) == []
    with pytest.raises(ValueError, match="saddle lists"):
        separatrices_many(nfs, saddles=[[]])


# --------------------------------------------------------------- crossings
@settings(max_examples=12)
@given(worlds_goals, segments(10))
def test_crosses_separatrix_matches_shapely(wg, segs):
    w, goal = wg
    nf = NavigationFunction(w, goal, 10.0)
    seps = separatrices(nf)
    for a, b in segs:
        got = crosses_separatrix(nf, a, b, seps=seps)
        want = []
        for i, (_, ba, bb) in enumerate(seps):
            for j, br in enumerate((ba, bb)):
                x = shapely.intersection(
                    shapely.LineString([a, b]), shapely.LineString(br)
                )
                for p in shapely.get_parts(x):
                    if not shapely.is_empty(p):
                        want.append((i, j, *shapely.get_coordinates(p)[0]))
        assert len(got) == len(want)
        assert [c.t for c in got] == sorted(c.t for c in got)
        for c in got:
            assert isinstance(c, SeparatrixCrossing)
            assert np.allclose(c.point, a + c.t * (b - a), atol=1e-9)
            i = next(i for i, sp in enumerate(seps) if sp[0] is c.saddle)
            d = [
                np.hypot(x - c.point[0], y - c.point[1])
                for (ii, jj, x, y) in want
                if (ii, jj) == (i, c.branch)
            ]
            assert min(d) < 1e-9


@settings(max_examples=6)
@given(worlds_goals, segments(30))
def test_crossings_agree_with_descent_homotopy(wg, segs):
    """Between two samples: no crossing <=> the descent loop encloses nothing."""
    w, goal = wg
    nf = NavigationFunction(w, goal, 12.0)
    seps = separatrices(nf)
    checked = 0
    for a, b in segs:
        ts = np.linspace(0, 1, 9)
        dense = a + np.linspace(0, 1, 400)[:, None] * (b - a)
        if np.any(w.clearance(dense) < 0.05):
            continue
        cr = crosses_separatrix(nf, a, b, seps=seps)
        pts = a + ts[:, None] * (b - a)
        paths = flow_paths(nf, pts)
        for i in range(len(ts) - 1):
            inside = [c for c in cr if ts[i] < c.t < ts[i + 1]]
            loop = np.vstack([paths[i], paths[i + 1][::-1]])
            wn = [round(winding(loop, c)) for c in w.centers]
            if not inside:
                assert wn == [0] * len(wn)
            elif len(inside) == 1:
                assert abs(wn[inside[0].obstacle]) == 1
            checked += 1
        if checked >= 16:
            break
    assert checked > 0


def test_degenerate_crossings(axis_nf):
    # a hand-made zigzag branch, passed through the seps argument
    br = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 1.0]])
    seps = [(np.array([0.0, 0.0]), br, br[:1].repeat(2, axis=0))]

    def pts(a, b):
        return [c.point.tolist() for c in crosses_separatrix(axis_nf, a, b, seps=seps)]

    # the branch passes through the segment's line at a vertex that is an end
    # point of the (closed) segment: one crossing each
    assert pts([1, -1], [1, 1]) == [[1.0, 1.0]]
    assert pts([2, 0], [2, -1]) == [[2.0, 0.0]]
    # touches at a vertex, from either side: no crossing
    assert pts([1.5, 0], [2.5, 0]) == []
    assert pts([0.5, 1], [1.5, 1]) == []
    # generic crossings, and one outside the segment (x = 0.25) left out
    assert pts([0.5, 0.25], [3.5, 0.25]) == [[1.75, 0.25], [2.25, 0.25]]
    assert pts([0, 0.5], [5, 0.5]) == [[0.5, 0.5], [1.5, 0.5], [2.5, 0.5]]
    # collinear with an edge (1,1)-(2,0), arriving from one side: one crossing
    got = crosses_separatrix(axis_nf, [0, 2], [1, 1], seps=seps)
    assert [c.t for c in got] == [1.0]
    assert pts([1, 1.0], [1, 1.0]) == []  # zero-length segment
    got = crosses_separatrix(axis_nf, [0.5, 2], [0.5, 0], seps=seps)
    assert len(got) == 1 and got[0].t == pytest.approx(0.75) and got[0].branch == 0
    assert got[0].obstacle == 0  # from where the branches end: near obstacle 0
    assert crosses_separatrix(axis_nf, [0, 1], [1, 0], seps=[]) == []


# ------------------------------------------------------------------ flows
@settings(max_examples=10)
@given(st.data(), worlds_goals, ks)
def test_flow_paths_reach_the_goal_descending(data, wg, k):
    w, goal = wg
    nf = NavigationFunction(w, goal, k)
    pts = data.draw(free_points(w, 10, margin=1e-4))  # clearance > 1e-3
    paths = flow_paths(nf, pts)
    for p0, path in zip(pts, paths, strict=True):
        assert np.array_equal(path[0], p0) and np.array_equal(path[-1], goal)
        assert np.all(w.clearance(path) > 0)
        assert np.all(np.diff(nf.psi(path)) < 0)


@settings(max_examples=3)
@given(st.data(), worlds_goals)
def test_flow_path_matches_solve_ivp(data, wg):
    w, goal = wg
    nf = NavigationFunction(w, goal, 8.0)
    starts = data.draw(free_points(w, 3, margin=0.02))  # clearance > 0.2
    for p0 in starts:
        path = flow_path(nf, p0, 1e-10)
        arc = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
        s = 0.8 * arc[-1]
        ref = solve_ivp(normalised(nf, -1.0), (0, s), p0, rtol=1e-12, atol=1e-13)
        x = np.array([np.interp(s, arc, path[:, j]) for j in range(2)])
        assert np.hypot(*(x - ref.y[:, -1])) < 1e-5


@pytest.mark.parametrize("offset", [0.0, 5e-7, 0.5, 0.9, 0.999])
def test_flow_starting_inside_the_goal_radius_ends_at_the_goal(offset):
    # the goal counts as reached within 1e-2 sqrt(tol) R0 (1e-5 R0 at the
    # default tol); a start inside that radius used to run the step budget out
    # (found by the strategies of tests/strategies.py)
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], 4)
    radius = 1e-2 * np.sqrt(1e-8) * 10
    p0 = nf.goal + offset * radius * np.array([0.6, -0.8])
    (r,) = trace_flows(nf, [p0])
    assert r.status is FlowStatus.GOAL
    assert np.array_equal(r.path[0], p0) and np.array_equal(r.path[-1], nf.goal)
    assert len(r.path) == (1 if offset == 0 else 2)
    # just outside the radius the integrator runs and arrives as well
    (r,) = trace_flows(nf, [nf.goal + 1.5 * radius * np.array([0.6, -0.8])])
    assert r.status is FlowStatus.GOAL and len(r.path) > 2


def test_flow_path_falls_into_a_spurious_minimum_and_manifold_separates():
    # no obstacles and tiny k: -log beta_0 has its own minimum near the centre
    w = SphereWorld(Disk([0, 0], R0), [])
    nf = NavigationFunction(w, [5, 0], k=0.01)
    m = root(nf.psi_gradient, [0.2, 0], jac=nf.psi_hessian, tol=1e-14).x
    assert np.all(np.linalg.eigvalsh(nf.psi_hessian(m)) > 0) and abs(m[0]) < 1
    far = flow_path(nf, [-5, 1])
    assert np.hypot(*(far[-1] - m)) < 1e-9
    assert np.array_equal(flow_path(nf, [5.5, 0.2])[-1], nf.goal)
    s = root(nf.psi_gradient, [4.8, 0], jac=nf.psi_hessian, tol=1e-14).x
    a, b = stable_manifold(nf, s)
    assert abs(np.hypot(*a[-1]) - R0) < 1e-9 and abs(np.hypot(*b[-1]) - R0) < 1e-9
    i = len(a) // 2
    t = a[i + 1] - a[i - 1]
    n = np.array([-t[1], t[0]]) / np.hypot(*t)
    ends = [p[-1] for p in flow_paths(nf, [a[i] + 1e-4 * n, a[i] - 1e-4 * n])]
    hits = sorted(int(np.hypot(*(e - nf.goal)) < 1e-12) for e in ends)
    assert hits == [0, 1]  # one side to the goal, the other to the minimum


def test_flow_paths_per_start_functions_match_single(axis_nf):
    w = axis_nf.world
    nfs = [NavigationFunction(w, g, k) for g, k in (([-5, 0], 4), ([0, 6], 9))]
    starts = np.array([[6.0, 0.5], [6.0, -0.5]])
    both = flow_paths(nfs, starts)
    for nf, p0, path in zip(nfs, starts, both, strict=True):
        one = flow_path(nf, p0)
        assert np.array_equal(path[-1], nf.goal)
        arc1 = np.hypot(*np.diff(one, axis=0).T).sum()
        arc2 = np.hypot(*np.diff(path, axis=0).T).sum()
        assert arc1 == pytest.approx(arc2, rel=1e-8)


def test_flow_edge_cases(axis_nf):
    assert np.array_equal(flow_path(axis_nf, [-5, 0]), [[-5.0, 0.0]])
    assert flow_paths(axis_nf, np.zeros((0, 2))) == []
    (s,) = oracle_saddles(axis_nf)
    s_exact = np.array([s[0], 0.0])
    assert len(flow_path(axis_nf, s_exact)) <= 2  # stays at a critical point
    with pytest.raises(PathError):
        flow_path(axis_nf, [3, 0])
    with pytest.raises(ValueError, match="q0"):
        flow_path(axis_nf, [[1, 2]])
    with pytest.raises(ValueError, match="not a saddle"):
        stable_manifold(axis_nf, [0.0, 5.0])
    with pytest.raises(ValueError, match="functions"):
        flow_paths([axis_nf], [[1, 1], [2, 2]])


@pytest.mark.parametrize("k", [100.0, 1000.0])
def test_large_k_saddles_hugging_obstacles(k):
    # saddles sit ~1e-3 from their obstacles; psi is ~1e3 there
    w = SphereWorld(
        Disk([0, 0], R0), [Disk([3, 0], 1), Disk([-3, 3], 1), Disk([0, -5], 1.5)]
    )
    nf = NavigationFunction(w, [-5, 0], k=k)
    seps = separatrices(nf)
    ref = separatrices(nf, tol=1e-11)
    assert len(seps) == 3
    for (s, a, b), (_, a2, b2) in zip(seps, ref, strict=True):
        assert w.clearance(s.position) < 0.05
        for br, br2 in ((a, a2), (b, b2)):
            assert np.all(np.diff(nf.psi(br[:-1])) > 0)
            assert abs(w.clearance(br[-1])) < 1e-9
            assert np.hypot(*(br[-1] - br2[-1])) < 1e-8
    for p in flow_paths(nf, [[6, 1], [0, 8], [-2, -8], [8, -1]]):
        assert np.array_equal(p[-1], nf.goal) and np.all(w.clearance(p) > 0)


def test_segment_along_a_branch_is_no_crossing_but_a_transversal_one_is():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], k=4)
    # branch 0 of the only saddle runs along the x-axis from the saddle to x = 10
    assert crosses_separatrix(nf, [6, 0], [8, 0]) == []
    hits = crosses_separatrix(nf, [7, -1], [7, 1])
    assert len(hits) == 1 and abs(hits[0].point[1]) < 1e-9 and hits[0].t == 0.5
