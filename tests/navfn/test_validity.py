"""Validity of k: navfn.validity, k_bound, valid_k_intervals, auto.

Oracles: a brute-force dense Newton seeding of psi's critical points written
here (independent of ``navfn.critical_points``), finite-difference Hessians,
and the bound's own neighbourhoods.
"""

from __future__ import annotations

import json
import warnings

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from navfn import (
    KScan,
    NavigationFunction,
    auto_function,
    auto_k,
    k_bound,
    k_transitions,
    valid_k_intervals,
    validity,
)
from navfn._kbound import epsilons
from topo import Disk, SphereWorld
from topo.errors import InvalidWorldError, ValidityError

# Goal in front of a large obstacle: spurious minimum behind it for small k.
SPURIOUS = (
    SphereWorld(Disk([0, 0], 10), [Disk([1, 0.5], 4), Disk([-6, -4], 1.2)]),
    np.array([-4.8, 0.3]),
)
# Found by a random search (world only, answer not hard-coded): valid at
# k = 1, invalid on a window near k = 3, valid again above.
NONMONO = (
    SphereWorld(
        Disk([0, 0], 10), [Disk([6.727, -0.721], 0.729), Disk([0.421, 1.311], 2.171)]
    ),
    np.array([3.077, -8.254]),
)
# Mirror-symmetric about the x axis, goal on the axis: a pitchfork (branches
# crossing on the axis, det H = 0 without a turn in k) and a fold.
MIRROR = (
    SphereWorld(
        Disk([0, 0], 10), [Disk([3.08, 1.57], 0.88), Disk([3.08, -1.57], 0.88)]
    ),
    np.array([0.3, 0.0]),
)
SIMPLE = (SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)]), np.array([-5.0, 0.0]))


# ------------------------------------------------------------------ oracle
def brute_critical(world, goal, k, n=40):
    """Critical points of psi by Newton from an n x n grid (dense seeding).

    Returns ``(positions (P, 2), eigenvalues (P, 2))`` of the non-goal points.
    """
    nf = NavigationFunction(world, goal, k)
    c0, R0 = world.boundary.center, world.boundary.radius
    xs = np.linspace(-R0, R0, n)
    q = c0 + np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
    # plus rings hugging every obstacle (critical points approach them as k grows)
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    rings = [q]
    for c, r in zip(world.centers, world.radii, strict=True):
        rad = r * (1 + np.geomspace(1e-5, 1.0, 10))
        rings.append(
            c
            + (rad[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], -1)).reshape(
                -1, 2
            )
        )
    q = np.vstack(rings)
    q = q[world.contains(q) & (np.hypot(*(q - goal).T) > 1e-9)]
    for _ in range(40):
        g = nf.psi_gradient(q)
        h = nf.psi_hessian(q)
        ok = np.all(np.isfinite(g), axis=1) & np.all(np.isfinite(h), axis=(1, 2))
        q, g, h = q[ok], g[ok], h[ok]
        with np.errstate(all="ignore"):
            det = np.linalg.det(h)
        good = np.abs(det) > 1e-300
        q, g, h = q[good], g[good], h[good]
        dq = -np.linalg.solve(h, g[:, :, None])[:, :, 0]
        cl = world.clearance(q)
        step = np.hypot(*dq.T)
        scale = np.minimum(1.0, 0.5 * cl / np.maximum(step, 1e-300))
        q = q + dq * scale[:, None]
        q = q[world.contains(q)]
    g = nf.psi_gradient(q)
    res = np.hypot(*g.T) * np.hypot(*(q - goal).T)
    q = q[res < 1e-8]
    keep: list[np.ndarray] = []
    for p in q[np.lexsort(q.T)]:
        if not keep or np.min(np.hypot(*(np.array(keep) - p).T)) > 1e-4 * R0:
            keep.append(p)
    pos = np.array(keep).reshape(-1, 2)
    ev = np.linalg.eigvalsh(nf.psi_hessian(pos)) if len(pos) else np.zeros((0, 2))
    return pos, ev


def mp_grad_det(world, goal, k, q, dps=40):
    """psi's gradient norm and Hessian (det, norm) at ``q`` in mpmath."""
    mp.mp.dps = dps
    x, y = mp.mpf(q[0]), mp.mpf(q[1])
    k = mp.mpf(k)
    c0 = [mp.mpf(v) for v in world.boundary.center]
    R0 = mp.mpf(world.boundary.radius)

    def psi(x, y):
        val = k * mp.log((x - goal[0]) ** 2 + (y - goal[1]) ** 2)
        val -= mp.log(R0**2 - (x - c0[0]) ** 2 - (y - c0[1]) ** 2)
        for c, r in zip(world.centers, world.radii, strict=True):
            val -= mp.log((x - c[0]) ** 2 + (y - c[1]) ** 2 - mp.mpf(r) ** 2)
        return val

    gx = mp.diff(psi, (x, y), (1, 0))
    gy = mp.diff(psi, (x, y), (0, 1))
    hxx = mp.diff(psi, (x, y), (2, 0))
    hyy = mp.diff(psi, (x, y), (0, 2))
    hxy = mp.diff(psi, (x, y), (1, 1))
    hn = mp.sqrt(hxx**2 + hyy**2 + 2 * hxy**2)
    return float(mp.sqrt(gx**2 + gy**2)), float(hxx * hyy - hxy**2), float(hn)


def brute_valid(world, goal, k) -> bool:
    _, ev = brute_critical(world, goal, k)
    m = world.n_obstacles
    n_min = int(np.sum(np.all(ev > 0, axis=1)))
    n_sad = int(np.sum(ev[:, 0] * ev[:, 1] < 0))
    return n_min == 0 and n_sad == m and len(ev) == m


def in_intervals(k, iv) -> bool:
    return any(lo <= k <= hi for lo, hi in iv)


# --------------------------------------------------------------- validity
def test_validity_reports_valid_function():
    w, g = SIMPLE
    res = validity(NavigationFunction(w, g, 4.0))
    assert res.valid and res.saddle_count_ok and res.index_ok
    assert res.n_saddles == 1 and res.n_minima == 1 and res.index == 0
    assert res.spurious_minima == [] and res.degenerate == []
    d = json.loads(json.dumps(res.to_dict()))
    assert d["valid"] is True and d["k"] == 4.0 and d["n_obstacles"] == 1
    assert d["n_saddles"] == 1 and d["index_ok"] is True


def test_validity_reports_spurious_minimum():
    w, g = SPURIOUS
    res = validity(NavigationFunction(w, g, 1.0))
    assert not res.valid
    assert len(res.spurious_minima) == 1
    assert res.n_saddles == 3 and not res.saddle_count_ok
    assert res.index_ok  # Poincare-Hopf holds, the pair is invisible to it
    pos, ev = brute_critical(w, g, 1.0)
    mins = pos[np.all(ev > 0, axis=1)]
    assert len(mins) == 1
    assert np.allclose(res.spurious_minima[0].position, mins[0], atol=1e-7)
    d = res.to_dict()
    assert len(d["spurious_minima"]) == 1
    assert d["spurious_minima"][0]["kind"] == "minimum"


def test_validity_flags_degenerate_and_bad_counts():
    w, g = SIMPLE
    nf = NavigationFunction(w, g, 4.0)
    cps = validity(nf).critical_points
    bad = [
        *cps,
        type(cps[1])(cps[1].position + 1.0, "degenerate", cps[1].eigenvalues, 0),
    ]
    res = validity(nf, critical=bad)
    assert not res.valid and len(res.degenerate) == 1
    res = validity(nf, critical=cps[:1])  # saddle missing: both checks fail
    assert not res.valid and not res.saddle_count_ok and not res.index_ok


# ---------------------------------------------------------------- k_bound
def test_k_bound_examples_and_validation():
    w, g = SIMPLE
    kb = k_bound(w, g)
    assert 1.0 < kb < 1e4
    # no obstacles: only the workspace term
    kb0 = k_bound(SphereWorld(Disk([0, 0], 10)), g)
    assert 0 < kb0 < kb
    with pytest.raises(InvalidWorldError):
        k_bound(w, [3.0, 0.0])  # goal inside the obstacle


worlds = st.lists(
    st.tuples(st.floats(-6, 6), st.floats(-6, 6), st.floats(0.3, 2.0)),
    min_size=1,
    max_size=3,
)


def _make(obs, goal):
    try:
        w = SphereWorld(Disk([0, 0], 10), [Disk([x, y], r) for x, y, r in obs])
    except InvalidWorldError:
        return None
    if not w.contains(goal) or w.clearance(goal) < 0.2:
        return None
    for a in range(len(obs)):
        for b in range(a):
            if np.hypot(obs[a][0] - obs[b][0], obs[a][1] - obs[b][1]) < (
                obs[a][2] + obs[b][2] + 0.3
            ):
                return None
    return w


@settings(max_examples=20)
@given(worlds, st.tuples(st.floats(-8, 8), st.floats(-8, 8)))
def test_random_worlds_valid_at_k_bound(obs, goal):
    goal = np.array(goal)
    w = _make(obs, goal)
    assume(w is not None)
    kb = k_bound(w, goal)
    info = epsilons(w.centers, w.radii, w.boundary.center, 10.0, goal)
    assert info["k"] == kb
    for k in (kb, 1.5 * kb):
        res = validity(NavigationFunction(w, goal, k))
        assert res.valid, (k, res)
        # Every saddle lies in its obstacle's neighbourhood B_i(eps_i), as the
        # proof says; nothing lies in F_0 or the boundary annulus.
        for c in res.critical_points:
            if c.is_goal:
                continue
            beta = np.sum((c.position - w.centers) ** 2, axis=1) - w.radii**2
            assert np.any(beta < info["eps"]), (c, info)


# --------------------------------------------------- continuation in k
def test_nonmonotone_world_folds_located_and_degenerate():
    w, g = NONMONO
    scan = valid_k_intervals(w, g, 1.0, 10.0, full=True)
    assert isinstance(scan, KScan) and scan.complete
    assert len(scan.intervals) == 2 and scan.intervals[0][0] == 1.0
    assert scan.intervals[-1][1] == 10.0
    ends = [scan.intervals[0][1], scan.intervals[1][0]]
    assert ends[0] < ends[1]
    tk = [t.k for t in scan.transitions]
    for e in ends:
        assert min(abs(e - t) for t in tk) == 0.0
    for t in scan.transitions:
        assert t.turning  # generic world: folds only
        nf = NavigationFunction(w, g, t.k)
        grad = nf.psi_gradient(t.position)
        assert np.hypot(*grad) < 1e-8 * np.hypot(*nf.psi_gradient(t.position + 0.1))
        # finite-difference Hessian of the analytic gradient is singular there
        hstep = 1e-6
        fd = np.column_stack(
            [
                (nf.psi_gradient(t.position + e) - nf.psi_gradient(t.position - e))
                / (2 * hstep)
                for e in np.eye(2) * hstep
            ]
        )
        ev = np.linalg.eigvalsh(0.5 * (fd + fd.T))
        assert np.min(np.abs(ev)) < 1e-5 * np.max(np.abs(ev))
        # and in 40-digit arithmetic: grad psi = 0 and det H = 0 there
        gn, det, hn = mp_grad_det(w, g, t.k, t.position)
        assert gn < 1e-9 * hn and abs(det) < 1e-9 * hn**2
        # a pair is born or dies there: counts differ by 2 across the fold
        n_lo = len(brute_critical(w, g, t.k - 2e-4)[0])
        n_hi = len(brute_critical(w, g, t.k + 2e-4)[0])
        assert abs(n_lo - n_hi) == 2
    # the ends do not depend on the probe spacing (they are refined folds)
    other = valid_k_intervals(w, g, 1.0, 10.0, probe_ratio=1.7)
    assert np.allclose(np.ravel(other), np.ravel(scan.intervals), rtol=1e-9)
    # validity differs on the two sides of each interval end (oracle)
    for e in ends:
        assert brute_valid(w, g, e - 2e-4) != brute_valid(w, g, e + 2e-4)


def test_intervals_agree_with_dense_scan():
    w, g = NONMONO
    iv = valid_k_intervals(w, g, 1.0, 10.0)
    trans = [b for a in iv for b in a if 1.0 < b < 10.0]
    ks = np.concatenate([np.geomspace(1.0, 10.0, 10), np.linspace(2.6, 3.4, 5)])
    seen = set()
    for k in ks:
        if any(abs(k - t) < 2e-4 for t in trans):
            continue
        v = brute_valid(w, g, k)
        seen.add(v)
        assert v == in_intervals(k, iv), k
    assert seen == {True, False}


def test_symmetric_world_pitchfork_and_fold():
    w, g = MIRROR
    scan = valid_k_intervals(w, g, 1.0, 10.0, full=True)
    assert scan.complete and len(scan.intervals) == 2
    kinds = sorted(t.turning for t in scan.transitions)
    assert kinds == [False, True]
    for t in scan.transitions:
        assert np.min(np.abs(t.eigenvalues)) < 1e-8 * np.max(np.abs(t.eigenvalues))
    for e in (scan.intervals[0][1], scan.intervals[1][0]):
        assert brute_valid(w, g, e - 2e-4) != brute_valid(w, g, e + 2e-4)
    pitch = next(t for t in scan.transitions if not t.turning)
    assert abs(pitch.position[1]) < 1e-4  # on the symmetry axis


def test_auto_picks_lower_end_of_last_interval():
    w, g = SPURIOUS
    kb = k_bound(w, g)
    k = auto_k(w, g, k_hi=min(kb, 60.0))
    iv = valid_k_intervals(w, g, 1.0, min(kb, 60.0))
    assert k == iv[-1][0]
    nf = auto_function(w, g, k_hi=min(kb, 60.0))
    assert nf.k == k and isinstance(nf, NavigationFunction)
    with pytest.warns(DeprecationWarning, match="auto_function"):
        assert NavigationFunction.auto(w, g, k_hi=min(kb, 60.0)).k == k
    assert validity(NavigationFunction(w, g, k * (1 + 1e-4))).valid
    assert not brute_valid(w, g, k * (1 - 1e-4))


@pytest.mark.slow
@settings(max_examples=4)
@given(worlds, st.tuples(st.floats(-8, 8), st.floats(-8, 8)))
def test_random_worlds_auto_gives_valid_function(obs, goal):
    goal = np.array(goal)
    w = _make(obs, goal)
    assume(w is not None)
    k_hi = min(k_bound(w, goal), 40.0)
    try:
        k = auto_k(w, goal, k_hi=k_hi, probe_ratio=1.4)
    except ValidityError:  # only possible because k_hi may be below the bound
        assert not brute_valid(w, goal, k_hi)
        return
    assert 1.0 <= k < k_hi
    assert validity(NavigationFunction(w, goal, k * (1 + 1e-6))).valid
    for kk in np.geomspace(k * (1 + 1e-3), k_hi, 3):
        assert brute_valid(w, goal, kk), kk
    if k > 1.0:
        assert not brute_valid(w, goal, k - 2e-4)


@pytest.mark.slow
@settings(max_examples=4)
@given(worlds, st.tuples(st.floats(-8, 8), st.floats(-8, 8)))
def test_random_worlds_intervals_match_brute_force(obs, goal):
    goal = np.array(goal)
    w = _make(obs, goal)
    assume(w is not None)
    scan = valid_k_intervals(w, goal, 1.0, 20.0, probe_ratio=1.4, full=True)
    assert scan.complete
    trans = [t.k for t in scan.transitions]
    ends = [e for iv in scan.intervals for e in iv]
    assert all(min(abs(e - t) for t in trans) == 0.0 for e in ends if 1 < e < 20)
    for k in np.geomspace(1.0, 20.0, 6):
        if trans and min(abs(k - t) for t in trans) < 2e-4:
            continue
        assert brute_valid(w, goal, k) == in_intervals(k, scan.intervals), k


def test_auto_simple_world_and_errors():
    w, g = SIMPLE
    assert auto_k(w, g) == 1.0
    assert k_transitions(w, g, 1.0, 20.0) == []
    empty = SphereWorld(Disk([0, 0], 10))
    assert valid_k_intervals(empty, g, 1.0, 5.0) == [(1.0, 5.0)]
    with pytest.raises(ValueError):
        valid_k_intervals(w, g, 5.0, 2.0)
    with pytest.raises(ValueError):
        valid_k_intervals(w, g, 1.0, 2.0, probe_ratio=1.0)
    with pytest.raises(TypeError):
        valid_k_intervals(w, g, np.array([1.0, 2.0]), 3.0)
    with pytest.raises(ValidityError):
        ws, gs = SPURIOUS
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            auto_k(ws, gs, k_hi=1.2)  # invalid at the given k_hi
