"""critical_points: the certified set against brute-force dense Newton,
Poincare-Hopf, kinds from mpmath Hessians, spurious minima, and the minima
scipy reaches when minimising psi."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import scipy.optimize
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from navfn import (
    CertificationWarning,
    CriticalPoint,
    NavigationFunction,
    critical_points,
    find_critical_points,
    newton_refine,
)
from topo import Disk, SphereWorld

from ..strategies import free_points, worlds_and_points, worlds_with_goals
from ._mp_oracle import mp_psi
from ._worlds import FAR_GOAL, FAR_WORLD, FOLD_GOAL, FOLD_WORLD


def brute_force(nf, n=150, extra=None):
    """Independent oracle: Newton from a dense grid of seeds, deduplicated."""
    R0, c0 = nf.R0, nf.c0
    t = np.linspace(-R0, R0, n) + 1e-3 * np.pi  # off any symmetry axis
    seeds = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2) + c0
    if extra is not None:
        seeds = np.vstack([seeds, extra])
    seeds = seeds[nf.world.contains(seeds)]
    x, ok = newton_refine(nf, seeds, tol=1e-13, max_iter=80)
    x = x[ok]
    keep: list[np.ndarray] = []
    for p in x[np.lexsort((x[:, 1], x[:, 0]))]:
        if not keep or np.min(np.hypot(*(np.array(keep) - p).T)) > 1e-7:
            keep.append(p)
    return np.array(keep).reshape(-1, 2)


def assert_same_set(found, ref, tol=1e-8):
    assert len(found) == len(ref), (found, ref)
    for p in ref:
        assert np.min(np.hypot(*(found - p).T)) < tol


def index_sum(points):
    s = {"minimum": 1, "saddle": -1, "maximum": 1}
    return sum(s.get(p.kind, 0) for p in points)


def mp_psi_hessian_eigs(nf, p, dps=40):
    """Eigenvalues of psi's Hessian at p, psi evaluated directly in mpmath."""
    psi = mp_psi(nf)
    with mp.workdps(dps):
        x, y = mp.mpf(float(p[0])), mp.mpf(float(p[1]))
        h = mp.matrix(
            [
                [mp.diff(psi, (x, y), (2, 0)), mp.diff(psi, (x, y), (1, 1))],
                [mp.diff(psi, (x, y), (1, 1)), mp.diff(psi, (x, y), (0, 2))],
            ]
        )
        ev = mp.eigsy(h)[0]
        return sorted(float(v) for v in ev)


def check_against_oracles(nf, n=110, extra=None):
    res = find_critical_points(nf)
    assert res.certified
    pts = res.points
    assert pts[0].is_goal and np.array_equal(pts[0].position, nf.goal)
    assert sum(p.is_goal for p in pts) == 1
    assert index_sum(pts) == 1 - len(nf.radii)
    others = np.array([p.position for p in pts[1:]]).reshape(-1, 2)
    assert_same_set(others, brute_force(nf, n, extra))
    # each point is a root: |grad psi| tiny relative to its terms
    if len(others):
        _g = nf.psi_gradient(others)
        h = nf.psi_hessian(others)
        step = np.linalg.solve(h, _g[:, :, None])[:, :, 0]
        assert np.all(np.hypot(*step.T) < 1e-10 * nf.R0)
    return pts


@pytest.mark.slow
@given(
    worlds_and_points(n=1, margin=0.03, min_obstacles=1, max_obstacles=4),
    st.sampled_from([1.0, 1.7, 3.0, 6.0, 25.0]),
)
@settings(max_examples=10)
def test_matches_dense_newton_on_random_worlds(wg, k):
    w, goals = wg
    nf = NavigationFunction(w, goals[0], k)
    pts = check_against_oracles(nf)
    # kinds agree with the eigenvalues of psi's Hessian computed in mpmath
    for p in pts[1:3]:
        ev = mp_psi_hessian_eigs(nf, p.position)
        assert np.allclose(p.eigenvalues, ev, rtol=1e-7, atol=1e-9 * max(map(abs, ev)))
        want = "minimum" if ev[0] > 0 else "maximum" if ev[1] < 0 else "saddle"
        assert p.kind == want


@given(worlds_with_goals(n=1, max_obstacles=10, margin=0.01), st.floats(0.5, 1000.0))
@settings(max_examples=25)
def test_poincare_hopf_and_structure(wgk, k):
    w, goals, _ = wgk
    m = w.n_obstacles
    nf = NavigationFunction(w, goals[0], k)
    res = find_critical_points(nf)
    assert res.certified
    pts = res.points
    assert index_sum(pts) == 1 - m
    assert res.index_sum == 1 - m
    # (that every obstacle owns a saddle is no theorem below k_bound: the
    # strategies found a goal between two disks at k = 1 where it fails)
    assert sum(p.kind == "saddle" for p in pts) >= m
    for p in pts[1:]:
        assert isinstance(p, CriticalPoint)
        assert w.contains(p.position)
        cl = np.hypot(*(w.centers - p.position).T) - w.radii
        assert p.obstacle == int(np.argmin(cl))
        lo, hi = p.eigenvalues
        assert lo <= hi
        assert p.kind == ("minimum" if lo > 0 else "maximum" if hi < 0 else "saddle")
    # goal's eigenvalues: phi's Hessian at the goal, 2 / beta(q_f)**(1/k)
    ev = pts[0].eigenvalues
    assert pts[0].obstacle is None and pts[0].kind == "minimum"
    assert np.allclose(ev, np.linalg.eigvalsh(nf.hessian(nf.goal)))
    assert np.all(ev > 0)


def test_far_spurious_minimum_is_reported():
    nf = NavigationFunction(FAR_WORLD, FAR_GOAL, 1.0)
    pts = check_against_oracles(nf)
    mins = [p for p in pts if p.kind == "minimum" and not p.is_goal]
    assert len(mins) == 1
    assert FAR_WORLD.clearance(mins[0].position) > 5.0
    # scipy minimising psi (not phi) from many starts ends at the goal or at
    # a reported minimum, nowhere else (starts: a grid over the free space)
    t = np.linspace(-0.85, 0.85, 6) * FAR_WORLD.boundary.radius
    starts = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2) + FAR_WORLD.boundary.center
    starts = starts[FAR_WORLD.clearance(starts) > 0.2]
    targets = np.array([p.position for p in pts if p.kind == "minimum"])
    hits = set()

    def f(x):
        # psi in free space, +inf outside (Nelder-Mead copes); floored at
        # -25 so runs into the goal (psi -> -inf) stop within ~1e-5 of it
        v = nf.psi(x)
        return max(v, -25.0) if not np.isnan(v) else np.inf

    for s in starts:
        r = scipy.optimize.minimize(
            f,
            s,
            method="Nelder-Mead",
            options={"xatol": 1e-9, "fatol": 1e-13, "maxiter": 3000},
        )
        d = np.hypot(*(targets - r.x).T)
        i = int(np.argmin(d))
        # the goal is approached but never reached (psi -> -inf): coarser
        assert d[i] < (1e-2 if i == 0 else 1e-5), (s, r.x)
        hits.add(i)
    assert hits == {0, 1}


def _n_spurious(w, goal, k):
    res = find_critical_points(NavigationFunction(w, goal, k))
    assert res.certified
    return sum(p.kind == "minimum" and not p.is_goal for p in res.points)


def test_either_side_of_a_validity_transition():
    """Locate (by bisection) the k where a spurious minimum disappears and
    compare both sides with brute force."""
    w, goal = FOLD_WORLD, FOLD_GOAL
    lo, hi = 2.0, 3.0
    assert _n_spurious(w, goal, lo) >= 1 and _n_spurious(w, goal, hi) == 0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if _n_spurious(w, goal, mid):
            lo = mid
        else:
            hi = mid
    n_lo = _n_spurious(w, goal, lo)
    for k in (lo, hi):
        nf = NavigationFunction(w, goal, k)
        # near the fold the pair's Newton basins are small: add seeds around
        # the critical points seen just below the fold (independent of k)
        nf_lo = NavigationFunction(w, goal, lo)
        ref = np.array([p.position for p in critical_points(nf_lo)[1:]])
        rng = np.random.default_rng(0)
        extra = (ref[:, None, :] + rng.normal(0, 0.2, (len(ref), 200, 2))).reshape(
            -1, 2
        )
        pts = check_against_oracles(nf, n=120, extra=extra)
        n_min = sum(p.kind == "minimum" and not p.is_goal for p in pts)
        assert n_min == (n_lo if k == lo else 0)
    assert n_lo >= 1
    assert hi - lo < 1e-3


def test_single_obstacle_saddle_on_the_axis():
    """One obstacle: the only critical point besides the goal is the saddle on
    the goal-centre ray behind the obstacle, solving a 1-D equation."""
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    for k in (1.0, 2.0, 4.0, 50.0, 1000.0):
        nf = NavigationFunction(w, [-5, 0], k)
        pts = critical_points(nf)
        assert [p.kind for p in pts] == ["minimum", "saddle"]
        s = pts[1]

        def f(x, k=k):  # d psi / dx on the axis
            return (
                2 * k / (x + 5)
                + 2 * x / (100 - x * x)
                - 2 * (x - 3) / ((x - 3) ** 2 - 1)
            )

        x = scipy.optimize.brentq(f, 4 + 1e-12, 9.999)
        assert s.position[0] == pytest.approx(x, abs=1e-10)
        assert abs(s.position[1]) < 1e-10
        assert s.obstacle == 0 and not s.is_goal


def test_goal_on_grid_lines_and_symmetric_worlds():
    # goal exactly at the workspace centre and on cell corners; symmetric
    # obstacles put saddles on cell edges
    w = SphereWorld(
        Disk([0, 0], 8), [Disk([4, 0], 1), Disk([-4, 0], 1), Disk([0, 4], 1)]
    )
    for goal in ([0, 0], [0, -4], [2, 2]):
        nf = NavigationFunction(w, goal, 3.0)
        check_against_oracles(nf, n=120)


def test_no_obstacles():
    w = SphereWorld(Disk([1, 2], 5))
    pts = critical_points(NavigationFunction(w, [2, 2], 2.0))
    assert len(pts) == 1 and pts[0].is_goal and pts[0].obstacle is None


def test_newton_refine():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], 4.0)
    t = np.linspace(-9.9, 9.9, 16) + 1e-3 * np.pi  # off the symmetry axis
    pts = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2)
    pts = pts[w.clearance(pts) > 0.01]
    n = len(pts)
    x, ok = newton_refine(nf, pts)
    assert x.shape == (n, 2) and ok.shape == (n,)
    assert np.all(w.contains(x))
    saddle = critical_points(nf)[1].position
    assert ok.any()
    assert np.allclose(x[ok], saddle, atol=1e-10)
    x1, ok1 = newton_refine(nf, saddle + [0.05, 0.05])
    assert x1.shape == (2,) and bool(ok1)
    # iterates never leave free space, even from next to a boundary
    near = np.array([[4 + 1e-9, 0.0], [9.999999, 0.0], [-5 + 1e-6, 0.0]])
    x2, _ = newton_refine(nf, near, max_iter=5)
    assert np.all(w.contains(x2))


def test_degenerate_fold_warns_and_falls_back():
    """At a fold (det H = 0 to rounding) no certificate is possible: the
    search gives up quickly, warns, and Newton from the open cells still
    finds the nearly merged pair's neighbourhood."""
    w, goal = FOLD_WORLD, FOLD_GOAL
    lo, hi = 2.0, 3.0
    while hi - lo > 1e-12:  # bisect the fold to rounding level
        mid = 0.5 * (lo + hi)
        res = find_critical_points(NavigationFunction(w, goal, mid))
        if not res.certified:
            lo = mid
            break
        if any(p.kind == "minimum" and not p.is_goal for p in res.points):
            lo = mid
        else:
            hi = mid
    nf = NavigationFunction(w, goal, lo)
    res = find_critical_points(nf)
    assert not res.certified and len(res.unresolved) > 0
    assert np.all(res.unresolved[:, 2] > 0)
    with pytest.warns(CertificationWarning):
        pts = critical_points(nf)
    assert pts[0].is_goal
    spurious = [p for p in pts if p.kind in ("minimum", "degenerate") and not p.is_goal]
    assert spurious  # the pair has not vanished at k = lo
    # every unresolved cell lies near the reported fold point
    fold = spurious[0].position
    d = np.hypot(*(res.unresolved[:, :2] - fold).T)
    assert np.all(d < 0.05)
    # just away from the fold the certificate works again
    assert find_critical_points(NavigationFunction(w, goal, lo - 1e-6)).certified


# --------------------------------------------------------------------------
# certificate kernels (navfn._certify) against independent oracles
from navfn._certify import bounds, cells, points, subdivision  # noqa: E402

from ._worlds import psi_record as P  # noqa: E402

_cell = st.tuples(st.floats(0, 2 * np.pi), st.floats(1e-3, 1.0), st.floats(1e-3, 2.0))


def _mp_dir_derivs(c, r, q, v):
    """Second and third directional derivatives of log(|x - c|^2 - r^2)."""
    with mp.workdps(30):

        def f(t):
            x = [mp.mpf(q[0]) + t * v[0], mp.mpf(q[1]) + t * v[1]]
            return mp.log((x[0] - c[0]) ** 2 + (x[1] - c[1]) ** 2 - mp.mpf(r) ** 2)

        return float(mp.diff(f, 0, 2)), float(mp.diff(f, 0, 3))


@settings(max_examples=40)
@given(_cell, st.integers(0, 2**31 - 1))
def test_obstacle_derivative_bounds_hold_at_every_point_of_a_cell(cell, seed):
    """The D^2 and D^3 bounds of an obstacle term, taken at the cell's point
    nearest the centre, exceed mpmath's directional derivatives anywhere in
    the cell (in any direction)."""
    th, h, gap = cell
    c, r = np.array([0.0, 0.0]), 1.0
    X = (r + gap + np.sqrt(2.0) * h) * np.array([[np.cos(th), np.sin(th)]])
    dmin, _ = bounds.box_dist(X[:, 0] - c[0], X[:, 1] - c[1], h)
    assert dmin[0] >= r + gap * (1 - 1e-9)
    b = (dmin - r) * (dmin + r)
    K3 = bounds.third_bound_obstacle(dmin, b)[0]
    L2 = 2.0 * (dmin[0] ** 2 + r * r) / b[0] ** 2
    rng = np.random.default_rng(seed)
    pts = X[0] + rng.uniform(-h, h, (6, 2))
    pts[0] = X[0] + h * np.sign(c - X[0])  # the corner towards the obstacle
    for q in pts:
        th = rng.uniform(0, 2 * np.pi)
        v = np.array([np.cos(th), np.sin(th)])
        d2, d3 = _mp_dir_derivs(c, r, q, v)
        assert abs(d2) <= L2 * (1 + 1e-9)
        assert abs(d3) <= K3 * (1 + 1e-9)
    # the bounds are the exact maxima over the cell at its nearest point:
    # the radial direction there attains the D^2 one
    near = X[0] + np.clip(c - X[0], -h, h)
    u = (near - c) / np.hypot(*(near - c))
    d2, _ = _mp_dir_derivs(c, r, near, u)
    assert abs(d2) == pytest.approx(L2, rel=1e-6)


@settings(max_examples=60)
@given(
    st.lists(st.floats(-5, 5), min_size=6, max_size=6),
)
def test_parallelogram_distance_is_a_tight_lower_bound(v):
    """Lower bound of the distance from 0 to g + [-1,1] a + [-1,1] b, vs a
    dense-sampling oracle (the exact distance is at most the sampled one)."""
    g, a, b = np.array(v[:2]), np.array(v[2:4]), np.array(v[4:])
    lb = cells.parallelogram_dist(g[None], a[None], b[None])[0]
    s = np.linspace(-1, 1, 401)
    S, T = np.meshgrid(s, s)
    P = g + S[..., None] * a + T[..., None] * b
    sampled = np.hypot(P[..., 0], P[..., 1]).min()
    # sampling overestimates the exact distance by at most the grid step
    step = (np.hypot(*a) + np.hypot(*b)) * (s[1] - s[0])
    assert 0.0 <= lb <= sampled + 1e-12
    if sampled - step > 1e-9:  # 0 clearly outside: the bound is not vacuous
        assert lb >= 0.7 * (sampled - step) - 1e-12


@settings(max_examples=25)
@given(
    worlds_and_points(n=1, min_obstacles=1, max_obstacles=8),
    st.sampled_from([2.0, 3.0, 10.0]) | st.floats(0.5, 100.0),
)
def test_open_cell_derivatives_match_grad_hess(wg, k):
    """The certificate's fused centre gradient/Hessian equal grad_hess."""
    w, goals = wg
    nf = NavigationFunction(w, goals[0], k)
    t = np.linspace(-nf.R0, nf.R0, 40)
    X = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2)
    geo = cells.cell_tests(P(nf), X, nf.R0 / 80)
    # (small obstacles can leave no open cell on this grid: nothing to check)
    assume(len(geo.open_) > 0)
    g, H, _, tabs = points.grad_hess(P(nf), X[geo.open_])
    scale = tabs[:, None]
    assert np.all(np.abs(geo.g - g) <= 1e-12 * scale)
    assert np.allclose(geo.H, H, rtol=1e-11, atol=1e-11 * np.abs(H).max())
    assert np.allclose(geo.tabs, tabs, rtol=1e-12)


def test_root_refinement_falls_back_to_the_chord_iteration():
    """A root whose Newton limit is not trusted (zero ball radius) is found
    by the chord iteration of its certificate instead."""
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], 4.0)
    saddle = critical_points(nf)[1].position - nf.c0
    x0 = saddle + [2e-4, -1e-4]
    _, H, _, _ = points.grad_hess(P(nf), x0[None])
    A = np.linalg.inv(H[0])
    got = subdivision.refine_roots(P(nf), [(x0, A, 0.0)])
    assert np.hypot(*(got[0] - saddle)) < 1e-10


ONE_OBSTACLE_GOALS = [
    [-5, 0],
    [5, 0],
    [0, 5],
    [-3, -3],
    [4, 1],
    [0, 0],
    [3.2, 0.1],
    [2, 1.5],
    [9.5, 0],
    [-9.99, 0.0],
]


@pytest.mark.parametrize("k", [1, 2, 3, 4, 6, 10, 40, 100])
def test_one_obstacle_world_certifies_without_warning(k):
    """Regression (reported CertificationWarning at k = 4): the simple world
    SphereWorld(Disk([0,0],10), [Disk([2,0],1)]) certifies for every goal
    tried, with one saddle, and agrees with dense Newton."""
    import warnings

    w = SphereWorld(Disk([0, 0], 10), [Disk([2, 0], 1)])
    for goal in ONE_OBSTACLE_GOALS:
        nf = NavigationFunction(w, goal, k)
        with warnings.catch_warnings():
            warnings.simplefilter("error", CertificationWarning)
            pts = critical_points(nf)
        assert [p.kind for p in pts] == ["minimum", "saddle"], (goal, k)
    res = find_critical_points(NavigationFunction(w, [4, 1], k))
    assert res.certified and len(res.unresolved) == 0
    found = np.array([p.position for p in res.points if not p.is_goal])
    assert_same_set(found, brute_force(res_nf := NavigationFunction(w, [4, 1], k)))
    assert res_nf.k == k


@settings(max_examples=40)
@given(
    st.data(),
    worlds_with_goals(n=1, max_obstacles=4, margin=0.05),
    st.floats(0.05, 0.95),
    st.floats(0, 2 * np.pi),
    st.sampled_from([1.0, 3.0, 40.0]),
)
def test_directional_third_derivative_bounds_hold_in_the_cell(data, wgk, frac, th, k):
    """_dir_bounds' ``K_e, K_f`` (safety margin removed) exceed the norm of
    the directional third derivative ``D^3 psi(y)[., e, .]`` - a central
    difference of the analytic Hessian along ``e`` - at sampled points of a
    cell (corners included); ``K`` is the full bound of ``_bounds``."""
    w, goals, _ = wgk
    goal = goals[0]
    nf = NavigationFunction(w, goal, k)
    x = data.draw(free_points(w, 1, margin=0.02))[0]
    u = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=24, max_size=24)))
    X = (x - w.boundary.center)[None]
    clear = min(float(w.clearance(x[None])[0]), float(np.hypot(*(x - goal))))
    assume(clear > 1e-3 * w.boundary.radius)
    h = frac * clear / np.sqrt(2.0)  # the cell is free and misses the goal
    e = np.array([[np.cos(th), np.sin(th)]])
    valid, K, Ke, Kf = bounds.dir_bounds(P(nf), X, h, e)
    v2, K2 = bounds.cell_bounds(P(nf), X, h)
    assert valid[0] and v2[0] and K[0] == pytest.approx(K2[0], rel=1e-12)
    assert Ke[0] <= K[0] * (1 + 1e-12) and Kf[0] <= K[0] * (1 + 1e-12)
    f = np.array([-e[0, 1], e[0, 0]])
    pts = X + h * u.reshape(12, 2)
    pts[:4] = X + h * np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]])
    d = 1e-5 * h
    for v, bound in ((e[0], Ke[0]), (f, Kf[0])):
        _, Hp, _, _ = points.grad_hess(P(nf), pts + d * v)
        _, Hm, _, _ = points.grad_hess(P(nf), pts - d * v)
        Me = (Hp - Hm) / (2 * d)
        nrm = np.linalg.norm(Me, 2, axis=(1, 2))
        assert np.all(nrm <= bound / bounds.SAFETY * (1 + 1e-4))


@pytest.mark.parametrize("gap", [3e-4, 1e-5, 1e-6])
@pytest.mark.parametrize("k", [2.0, 10.0])
def test_narrow_gap_saddle_is_certified(gap, k):
    """An obstacle ``gap`` from the workspace boundary: the preconditioned
    one-root test certifies the stretched saddle in the gap (the plain-norm
    test alone gave up below gap ~ 1e-3 here).  The saddle lies on the
    symmetry axis; the oracle is scipy's brentq on d psi / dx along it."""
    w = SphereWorld(Disk([0, 0], 10), [Disk([9 - gap, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], k)
    res = find_critical_points(nf)
    assert res.certified and len(res.unresolved) == 0
    assert [p.kind for p in res.points] == ["minimum", "saddle"]

    def dpsi(x):
        return nf.psi_gradient(np.array([[x, 0.0]]))[0, 0]

    lo, hi = 10 - gap * (1 - 1e-6), 10 - gap * 1e-6
    x = scipy.optimize.brentq(dpsi, lo, hi, xtol=1e-15, rtol=1e-15)
    assert res.points[1].position == pytest.approx([x, 0.0], abs=1e-11)


def test_certified_list_failing_poincare_hopf_is_not_reported_as_proven(monkeypatch):
    """The index count guards the certificate: drop a saddle, lose the proof."""
    import navfn.critical as crit

    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-2, 4], 1)])
    nf = NavigationFunction(w, [-5, -3], k=4)
    assert crit.find_critical_points(nf).certified
    real = crit._classify

    def drop_a_saddle(nf_, roots):
        pts = real(nf_, roots)
        i = next(i for i, p in enumerate(pts) if p.kind == "saddle")
        return pts[:i] + pts[i + 1 :]

    monkeypatch.setattr(crit, "_classify", drop_a_saddle)
    with pytest.warns(crit.CertificationWarning, match="Poincare-Hopf"):
        res = crit.find_critical_points(nf)
    assert not res.certified and res.index_sum == 0
