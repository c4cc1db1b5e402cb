"""The certificate's one-root (Kantorovich) test and its disc bounds against
independent oracles.

* ``_dir_bounds(..., ball=True)``: the directional third-derivative bounds
  exceed the norms of ``D^3 psi(y)[., e, .]`` sampled densely over the disc
  (central differences of :meth:`NavigationFunction.psi_hessian`, checked
  against mpmath), and ``valid`` matches the disc's geometry.
* ``kantorovich.root_cells``: every resolved cell is checked with a dense
  Newton oracle written here (on ``psi_gradient`` / ``psi_hessian``, not on
  the certificate's ``_points`` kernels).
* ``find_critical_points`` end to end against a 250 x 250 dense Newton.
"""

from __future__ import annotations

import functools

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from navfn import (
    NavigationFunction,
    find_critical_points,
)
from navfn._certify import bounds, kantorovich, points, subdivision
from topo import Disk, SphereWorld

from ..strategies import free_points, worlds_and_points, worlds_with_goals
from ._mp_oracle import mp_psi
from ._worlds import FAR_GOAL, FAR_WORLD, FOLD_GOAL, FOLD_WORLD
from ._worlds import psi_record as P

SAFETY = bounds.SAFETY  # the bounds are compared after dividing it out
_unit = st.floats(0.0, 1.0)


# --------------------------------------------------------------------------
# oracles
def newton_limits(nf, seeds, iters=50):
    """Newton on grad psi = 0 from ``seeds`` (world coordinates).

    Uses the public analytic ``psi_gradient`` / ``psi_hessian`` and the
    world's own clearance (steps limited to half the distance to the
    boundary or the goal).  Returns ``(x, conv)``: the iterates, in the
    seeds' order, and whether each converged (step below ``1e-13 R0``).
    """
    x = np.array(seeds, dtype=float).reshape(-1, 2)
    conv = np.zeros(len(x), dtype=bool)
    act = np.flatnonzero(nf.world.contains(x))
    stol = 1e-13 * nf.R0
    for _ in range(iters):
        if not len(act):
            break
        y = x[act]
        g = nf.psi_gradient(y)
        H = nf.psi_hessian(y)
        a, b, c = H[:, 0, 0], H[:, 0, 1], H[:, 1, 1]
        with np.errstate(all="ignore"):
            det = a * c - b * b
            step = np.stack(
                [(c * g[:, 0] - b * g[:, 1]) / det, (a * g[:, 1] - b * g[:, 0]) / det],
                axis=1,
            )
            sn = np.hypot(step[:, 0], step[:, 1])
            lim = 0.5 * np.minimum(nf.world.clearance(y), np.hypot(*(y - nf.goal).T))
            fac = np.where(sn > lim, lim / sn, 1.0)
        # seeds pinned against a boundary are dropped (in these worlds no
        # root lies within 1e-6 R0 of one; a dropped root would show up as a
        # mismatch, never as a false pass)
        alive = np.isfinite(sn) & (lim > 0.5e-6 * nf.R0)
        x[act[alive]] -= step[alive] * fac[alive, None]
        done = alive & (sn <= stol)
        conv[act[done]] = True
        act = act[alive & ~done]
    return x, conv


def newton_oracle(nf, seeds, iters=50):
    """The converged limits of :func:`newton_limits` (not deduplicated)."""
    x, conv = newton_limits(nf, seeds, iters)
    return x[conv]


def dedupe(x, tol=1e-7):
    """Distinct points of ``x`` (greedy, after an exact-key pre-pass)."""
    if not len(x):
        return np.empty((0, 2))
    _, first = np.unique(np.round(x / (0.1 * tol)), axis=0, return_index=True)
    x = x[np.sort(first)]
    keep: list[np.ndarray] = []
    for p in x:
        if not keep or np.min(np.hypot(*(np.array(keep) - p).T)) > tol:
            keep.append(p)
    return np.array(keep)


def dense_roots(nf, n=250, extra=None):
    """All critical points but the goal: Newton from an n x n grid, deduped."""
    R0, c0 = nf.R0, nf.c0
    t = np.linspace(-R0, R0, n) + 1e-3 * np.pi  # off any symmetry axis
    seeds = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2) + c0
    if extra is not None:
        seeds = np.vstack([seeds, extra])
    return dedupe(newton_oracle(nf, seeds))


def fd_dir_third(nf, y, v, rel=1e-4):
    """``D^3 psi(y)[., v, .]`` (n, 2, 2) by central differences of the
    analytic Hessian, step ``rel`` times the local clearance."""
    cl = np.minimum(nf.world.clearance(y), np.hypot(*(y - nf.goal).T))
    d = (rel * cl)[:, None]
    M = (nf.psi_hessian(y + d * v) - nf.psi_hessian(y - d * v)) / (2 * d[:, :, None])
    return 0.5 * (M + np.swapaxes(M, 1, 2))


def mp_third(nf, p, dps=30):
    """psi's third partials ``(d30, d21, d12, d03)`` at ``p`` in mpmath."""
    psi = mp_psi(nf)
    with mp.workdps(dps):
        x, y = mp.mpf(float(p[0])), mp.mpf(float(p[1]))
        return [float(mp.diff(psi, (x, y), (3 - i, i))) for i in range(4)]


def disc_points(X, h, targets, unit, n_ring=48):
    """Dense samples of the closed disc ``|y - X| <= h``: centre, boundary
    ring, interior points (from ``unit`` (n, 2) in [0, 1], uniform by area)
    and the boundary points nearest and farthest from each target."""
    th = np.linspace(0, 2 * np.pi, n_ring, endpoint=False)
    ring = X + h * np.c_[np.cos(th), np.sin(th)]
    rr = h * np.sqrt(unit[:, 0])
    ta = 2 * np.pi * unit[:, 1]
    inner = X + rr[:, None] * np.c_[np.cos(ta), np.sin(ta)]
    u = targets - X
    near = X + h * u / np.hypot(u[:, 0], u[:, 1])[:, None]
    far = X - h * u / np.hypot(u[:, 0], u[:, 1])[:, None]
    return np.vstack([X[None], ring, inner, near, far])


def free_samples(world, n, rng):
    """``n`` points uniform in ``world``'s free space (rejection sampling)."""
    c0, R0 = world.boundary.center, world.boundary.radius
    out = np.empty((0, 2))
    while len(out) < n:
        rho = R0 * np.sqrt(rng.uniform(size=4 * n))
        th = rng.uniform(0, 2 * np.pi, 4 * n)
        p = c0 + rho[:, None] * np.c_[np.cos(th), np.sin(th)]
        out = np.vstack([out, p[world.clearance(p) > 0]])
    return out[:n]


# --------------------------------------------------------------------------
# 1. disc bounds
@settings(max_examples=30)
@given(
    st.data(),
    worlds_with_goals(n=1, max_obstacles=4, margin=0.05),
    st.floats(0.05, 0.999),
    st.floats(0, 2 * np.pi),
    st.sampled_from([1.0, 3.0, 40.0]),
)
def test_disc_bounds_exceed_sampled_third_derivatives(data, wgk, frac, th, k):
    """On a free disc, ``K_e, K_f`` (divided by the safety factor 1.05, so a
    bound without the margin must already hold) exceed
    ``||D^3 psi(y)[., e, .]||`` and ``||D^3 psi(y)[., f, .]||`` at dense
    samples of the disc, and ``K`` exceeds ``|D^3 psi(y)[v, v, v]|``."""
    w, goals, _ = wgk
    nf = NavigationFunction(w, goals[0], k)
    x = data.draw(free_points(w, 1, margin=0.02))[0]
    clear = min(float(w.clearance(x[None])[0]), float(np.hypot(*(x - nf.goal))))
    assume(clear > 1e-3 * nf.R0)
    h = frac * clear
    e = np.array([[np.cos(th), np.sin(th)]])
    X = (x - nf.c0)[None]
    valid, K, Ke, Kf = bounds.dir_bounds(P(nf), X, h, e, full=True, ball=True)
    assert valid[0] and np.isfinite(K[0]) and np.isfinite(Ke[0]) and np.isfinite(Kf[0])
    _, K2, Ke2, Kf2 = bounds.dir_bounds(P(nf), X, h, e, full=False, ball=True)
    assert K2 is None and Ke2[0] == Ke[0] and Kf2[0] == Kf[0]
    targets = np.vstack([w.centers, nf.goal[None], w.boundary.center[None] + 1e-9])
    u = data.draw(st.lists(_unit, min_size=80, max_size=80))
    y = disc_points(x, h, targets, np.reshape(u, (40, 2)))  # dense samples
    # (the ring, the points nearest / farthest from each obstacle centre,
    # the goal and c0 - the farthest from c0 maximises the workspace term)
    assert np.all(w.clearance(y) > 0)
    f = np.array([-e[0, 1], e[0, 0]])
    for v, bound in ((e[0], Ke[0]), (f, Kf[0])):
        nrm = np.abs(np.linalg.eigvalsh(fd_dir_third(nf, y, v))).max(axis=1)
        assert np.all(nrm <= bound / SAFETY * (1 + 1e-6)), (nrm.max(), bound)
    # the full bound against D^3[v, v, v] in random directions
    n_y = len(y)
    ta = 2 * np.pi * np.array(data.draw(st.lists(_unit, min_size=n_y, max_size=n_y)))
    vv = np.c_[np.cos(ta), np.sin(ta)]
    Mv = fd_dir_third(nf, y, vv)
    d3 = np.abs(np.einsum("ni,nij,nj->n", vv, Mv, vv))
    assert np.all(d3 <= K[0] / SAFETY * (1 + 1e-6))


@settings(max_examples=10)
@given(
    st.data(),
    worlds_and_points(n=1, margin=0.03, min_obstacles=1, max_obstacles=4),
    st.sampled_from([1.0, 2.0, 6.0, 40.0]),
    st.floats(0, 2 * np.pi),
)
def test_disc_bounds_against_mpmath_at_the_nearest_points(data, wg, k, th):
    """mpmath third derivatives at the disc's point nearest each obstacle
    (where the obstacle terms peak) stay under ``K_e``, ``K_f``; the finite
    differences used above agree with mpmath there."""
    w, goals = wg
    nf = NavigationFunction(w, goals[0], k)
    x = data.draw(free_points(w, 1, margin=0.05))[0]
    clear = min(float(w.clearance(x[None])[0]), float(np.hypot(*(x - nf.goal))))
    assume(clear > 1e-3 * nf.R0)
    h = 0.9 * clear
    e = np.array([[np.cos(th), np.sin(th)]])
    f = np.array([-e[0, 1], e[0, 0]])
    valid, _, Ke, Kf = bounds.dir_bounds(P(nf), (x - nf.c0)[None], h, e, ball=True)
    assert valid[0]
    u = w.centers - x
    near = x + h * u / np.hypot(u[:, 0], u[:, 1])[:, None]
    for p in near:
        d30, d21, d12, d03 = mp_third(nf, p)
        for v, bound in ((e[0], Ke[0]), (f, Kf[0])):
            M = np.array(
                [
                    [d30 * v[0] + d21 * v[1], d21 * v[0] + d12 * v[1]],
                    [d21 * v[0] + d12 * v[1], d12 * v[0] + d03 * v[1]],
                ]
            )
            nrm = np.abs(np.linalg.eigvalsh(M)).max()
            assert nrm <= bound / SAFETY * (1 + 1e-9)
            fd = fd_dir_third(nf, p[None], v[None])[0]
            assert np.allclose(fd, M, rtol=1e-5, atol=1e-6 * np.abs(M).max())


@settings(max_examples=40)
@given(
    st.data(),
    worlds_with_goals(n=1, min_obstacles=1, max_obstacles=4),
    st.sampled_from(["obstacle", "goal", "workspace"]),
    st.floats(1e-9, 2.0),
)
def test_disc_validity_matches_the_geometry(data, wgk, what, over):
    """``valid`` is False for a disc reaching (by a relative ``over`` >= 1e-9)
    into an obstacle, over the goal or out of the workspace, and True for
    the same disc shrunk to 0.99 of the free radius."""
    w, goals, _ = wgk
    nf = NavigationFunction(w, goals[0], 2.0)
    x = data.draw(free_points(w, 1, margin=1e-4))[0]
    assume(np.hypot(*(x - nf.goal)) > 1e-6 * nf.R0)
    c = x - nf.c0
    if what == "obstacle":
        j = data.draw(st.integers(0, w.n_obstacles - 1))
        reach = np.hypot(*(x - w.centers[j])) - w.radii[j]
    elif what == "goal":
        reach = np.hypot(*(x - nf.goal))
    else:
        reach = nf.R0 - np.hypot(*c)
    free = min(float(w.clearance(x[None])[0]), float(np.hypot(*(x - nf.goal))))
    e = np.array([[1.0, 0.0], [0.6, 0.8]])
    X = np.vstack([c, c])
    hs = np.array([reach * (1 + over), 0.99 * free])
    valid, K, Ke, Kf = bounds.dir_bounds(P(nf), X, hs, e, ball=True)
    assert valid.tolist() == [False, True]
    assert np.isinf(K[0]) and np.isinf(Ke[0]) and np.isinf(Kf[0])
    assert np.isfinite(Ke[1]) and np.isfinite(Kf[1])


@settings(max_examples=40)
@given(
    st.data(),
    worlds_with_goals(n=1, min_obstacles=1, max_obstacles=4),
    st.floats(0, 2 * np.pi),
)
def test_tangent_discs_are_invalid_or_carry_huge_bounds(data, wgk, th):
    """A disc tangent to an obstacle (radius = distance minus r, rounded):
    psi is not smooth on it.  ``valid`` may come out True when rounding puts
    the tangent point an ulp outside, but then the bounds are so large
    (> 1e20) that no Taylor or root test can pass.  Likewise for discs
    tangent to the workspace boundary or through the goal."""
    w, goals, _ = wgk
    nf = NavigationFunction(w, goals[0], 2.0)
    x = data.draw(free_points(w, 1, margin=1e-4))[0]
    c = x - nf.c0
    j = data.draw(st.integers(0, w.n_obstacles - 1))
    hs = np.array(
        [
            np.hypot(*(x - w.centers[j])) - w.radii[j],
            np.hypot(*(x - nf.goal)),
            nf.R0 - np.hypot(*c),
        ]
    )
    e = np.repeat([[np.cos(th), np.sin(th)]], 3, axis=0)
    valid, K, Ke, Kf = bounds.dir_bounds(
        P(nf), np.repeat(c[None], 3, 0), hs, e, True, True
    )
    for i in range(3):
        assert not valid[i] or min(K[i], Ke[i], Kf[i]) > 1e20


@settings(max_examples=20)
@given(
    st.data(),
    worlds_with_goals(n=1, max_obstacles=6, margin=0.01),
    st.booleans(),
)
def test_disc_bounds_batched_equal_looped(data, wgk, full):
    """Scalar ``h``, array ``h`` and one call per disc give the same bounds."""
    w, goals, _ = wgk
    nf = NavigationFunction(w, goals[0], 3.0)
    n = 24
    unit = st.floats(0, 1)
    u = np.array(data.draw(st.lists(unit, min_size=3 * n, max_size=3 * n)))
    free = data.draw(free_points(w, n // 2, margin=0.01)) - nf.c0
    X = np.vstack(  # half anywhere (many invalid), half in free space
        [nf.R0 * (2 * u[:n].reshape(-1, 2) - 1), free]
    )
    th = 2 * np.pi * u[n : 2 * n]
    e = np.c_[np.cos(th), np.sin(th)]
    hs = nf.R0 * 10.0 ** (-5 + 2.5 * u[2 * n :])  # below the free points' margin
    far = np.hypot(*(free - (nf.goal - nf.c0)).T) > hs[n // 2 :]

    def same(a, b):
        if a is None or b is None:
            return a is None and b is None and not full
        fin = np.isfinite(a)
        return np.array_equal(fin, np.isfinite(b)) and np.allclose(
            a[fin], b[fin], rtol=1e-14, atol=0
        )

    arr = bounds.dir_bounds(P(nf), X, hs, e, full=full, ball=True)
    assert arr[0][n // 2 :][far].all()  # the free discs (h < 0.01 R0) are valid
    for i in range(n):
        one = bounds.dir_bounds(P(nf), X[i : i + 1], hs[i], e[i : i + 1], full, True)
        assert one[0][0] == arr[0][i]
        for a, b in zip(one[1:], arr[1:], strict=True):
            assert same(a, None if b is None else b[i : i + 1])
    scal = bounds.dir_bounds(P(nf), X, hs[0], e, full=full, ball=True)
    rep = bounds.dir_bounds(P(nf), X, np.full(n, hs[0]), e, full=full, ball=True)
    assert np.array_equal(scal[0], rep[0])
    for a, b in zip(scal[1:], rep[1:], strict=True):
        assert same(a, b)


# --------------------------------------------------------------------------
# 2. root_cells soundness
def run_root_cells(nf, q, h):
    """``root_cells`` on cells ``q +- h`` (centred) as certify calls it."""
    g, H, _, _ = points.grad_hess(P(nf), q)
    return kantorovich.root_cells(P(nf), q, g, H, h, subdivision.SLACK)


def check_resolved_cells(nf, q, h, roots, rng, n_seed=11):
    """Check every cell ``root_cells`` resolves against the oracle roots
    (world coordinates; extended here by Newton from each Newton point).

    Returns the resolved cells' mask and the oracle root each one holds.
    """
    w, c0 = nf.world, nf.c0
    ok, x, A, eps, s_out = run_root_cells(nf, q, h)
    assert x.shape == (ok.sum(), 2) and A.shape == (ok.sum(), 2, 2)
    assert eps.shape == (ok.sum(),) and np.all(eps >= 0)
    if not ok.any():
        return ok, np.empty(0, dtype=int), roots
    qo = q[ok]
    xw = x + c0
    # the oracle: grid roots plus Newton limits from every x* (a certified
    # root must exist; if the grid missed it, Newton from x* finds it)
    roots = dedupe(np.vstack([roots, newton_oracle(nf, xw)]))
    s = np.hypot(np.abs(x[:, 0] - qo[:, 0]) + h, np.abs(x[:, 1] - qo[:, 1]) + h)
    # the reported uniqueness radius: the disc reaches the cell's far corner
    np.testing.assert_allclose(s_out, s, rtol=1e-15)
    # the disc B(x*, s) is free and misses the goal (psi smooth on it)
    assert np.all(w.clearance(xw) > s)
    assert np.all(np.hypot(*(xw - nf.goal).T) > s)
    d = np.hypot(xw[:, None, 0] - roots[None, :, 0], xw[:, None, 1] - roots[None, :, 1])
    j = np.argmin(d, axis=1)
    tol = 1e-12 * nf.R0
    # (a) a true root within eps of x*
    dj = d[np.arange(len(j)), j]
    assert np.all(dj <= eps * (1 + 1e-9) + tol), (dj, eps)
    # ... and no other oracle root in B(x*, s)
    inside = d <= s[:, None] * (1 + 1e-12)
    inside[np.arange(len(j)), j] = False
    assert not inside.any()
    # (c) the cell holds no oracle root but that one
    dx = np.abs(roots[None, :, 0] - c0[0] - qo[:, None, 0])
    dy = np.abs(roots[None, :, 1] - c0[1] - qo[:, None, 1])
    in_cell = (dx <= h * (1 + 1e-12)) & (dy <= h * (1 + 1e-12))
    in_cell[np.arange(len(j)), j] = False
    assert not in_cell.any()
    # (b) dense Newton from a grid of seeds in each disc B(x*, s): every
    # limit inside the disc is the certified root
    t = np.linspace(-1, 1, n_seed)
    G = np.stack(np.meshgrid(t, t), -1).reshape(-1, 2)
    G = G[np.hypot(G[:, 0], G[:, 1]) <= 1]
    seeds = (xw[:, None, :] + s[:, None, None] * G[None]).reshape(-1, 2)
    owner = np.repeat(np.arange(len(xw)), len(G))
    lim, conv = newton_limits(nf, seeds, 60)
    r = np.hypot(*(lim - xw[owner]).T)
    hit = conv & (r <= s[owner])
    assert np.all(np.hypot(*(lim[hit] - roots[j[owner[hit]]]).T) <= 1e-8 * nf.R0)
    # the chord iteration from x* with A stays in B(x*, eps) (to rounding)
    # and reaches the root
    y = x.copy()
    for _ in range(60):
        gy, _, _, _ = points.grad_hess(P(nf), y)
        y = y - np.einsum("nij,nj->ni", A, gy)
        assert np.all(np.hypot(*(y - x).T) <= eps * (1 + 1e-6) + tol)
    assert np.all(np.hypot(*(y + c0 - roots[j]).T) <= tol + 1e-9 * eps)
    return ok, j, roots


H_FRACS = (1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 0.1)  # cell half-widths / R0


@pytest.mark.slow
@settings(max_examples=10)
@given(
    worlds_and_points(n=1, margin=0.03, min_obstacles=1, max_obstacles=4),
    st.sampled_from([1.0, 2.0, 4.0, 20.0]),
    st.floats(-5, -0.5),
    st.integers(0, 2**31 - 1),
)
def test_root_cells_are_sound_on_random_worlds(wg, k, log_hf, seed):
    """Cells around the true critical points (containing them or offset up
    to 3 h), cells between pairs of them and random cells elsewhere: each
    resolved cell passes :func:`check_resolved_cells` ((a) x* within eps of
    a true root, (b) dense Newton in B(x*, s) finds only it, (c) the cell
    holds no other root).  Cells holding two roots are never resolved, and
    the tightest cells around every root are (so the test is not vacuous)."""
    w, goals = wg
    nf = NavigationFunction(w, goals[0], k)
    roots = dense_roots(nf, n=120)
    assert len(roots) >= w.n_obstacles  # at least one saddle per obstacle
    rc = roots - nf.c0
    rng = np.random.default_rng(seed)  # dense cells: offsets, cells elsewhere
    iu, ju = np.triu_indices(len(rc), 1)
    for hf in (*H_FRACS, 10.0**log_hf):
        h = hf * nf.R0
        n = len(rc)
        q = np.vstack(
            [
                rc + rng.uniform(-h, h, rc.shape),  # holds the root
                rc + rng.uniform(-3 * h, 3 * h, rc.shape),
                rc,  # the root at the centre, on an edge, at a corner
                rc + [h, 0.0],
                rc - [h, h],
                free_samples(w, 40, rng) - nf.c0,
            ]
        )
        ok, _, roots = check_resolved_cells(nf, q, h, roots, rng)
        if hf == H_FRACS[0]:
            assert ok[:n].all()
        # cells holding two roots (centred between a close pair)
        mid = 0.5 * (rc[iu] + rc[ju])
        span = 0.5 * np.abs(rc[iu] - rc[ju]).max(axis=1)
        two = mid[(span <= h) & (span > 0)]
        if len(two):
            ok2 = run_root_cells(nf, two, h)[0]
            assert not ok2.any()


def test_root_cells_certify_a_well_conditioned_saddle():
    """One obstacle: the saddle on the goal-centre axis (brentq on d psi /
    dx, independent of the certificate) is resolved by every cell around it
    up to h = 1e-2 R0, with x* within eps of it."""
    import scipy.optimize

    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], 4.0)

    def dpsi(x):
        return nf.psi_gradient(np.array([[x, 0.0]]))[0, 0]

    xs = scipy.optimize.brentq(dpsi, 4 + 1e-9, 9.999, xtol=1e-15, rtol=1e-15)
    root = np.array([[xs, 0.0]])
    rng = np.random.default_rng(0)
    for hf in (1e-6, 1e-4, 1e-3, 1e-2):
        h = hf * nf.R0
        q = root + rng.uniform(-h, h, (20, 2))
        ok, x, _, eps, _ = run_root_cells(nf, q, h)
        assert ok.all()
        assert np.all(np.hypot(*(x - root).T) <= eps + 1e-12 * nf.R0)
        ok, _, _ = check_resolved_cells(nf, q, h, root, rng)
        assert ok.all()


@functools.cache
def fold_k() -> tuple[float, float]:
    """``(lo, hi)`` 1e-9 apart around the k in [2, 2.5] where the spurious
    minimum of FOLD_WORLD merges with a saddle (bisection on the number of
    spurious minima ``find_critical_points`` reports)."""
    lo, hi = 2.0, 2.5
    while hi - lo > 1e-9:
        mid = 0.5 * (lo + hi)
        res = find_critical_points(NavigationFunction(FOLD_WORLD, FOLD_GOAL, mid))
        if any(p.kind == "minimum" and not p.is_goal for p in res.points):
            lo = mid
        else:
            hi = mid
    return lo, hi


def _two_newton_steps(nf, q):
    """Two plain Newton steps (world coordinates) on the public kernels."""
    for _ in range(2):
        q = (
            q
            - np.linalg.solve(nf.psi_hessian(q), nf.psi_gradient(q)[:, :, None])[
                :, :, 0
            ]
        )
    return q


def spurious_pair(nf, extra=None):
    """The oracle's roots, its only spurious minimum and the saddle nearest
    to it."""
    roots = dense_roots(nf, n=120, extra=extra)
    H = nf.psi_hessian(roots)
    det = np.linalg.det(H)
    mins = roots[(det > 0) & (np.trace(H, axis1=1, axis2=2) > 0)]
    assert len(mins) == 1  # the spurious minimum
    sad = roots[det < 0]
    return roots, mins[0], sad[np.argmin(np.hypot(*(sad - mins[0]).T))]


@functools.cache
def fold_region_seeds() -> np.ndarray:
    """A fine grid of seeds over the pair's region 0.1 below the fold."""
    nf = NavigationFunction(FOLD_WORLD, FOLD_GOAL, fold_k()[0] - 0.1)
    _, pm, ps = spurious_pair(nf)
    lo, hi = np.minimum(pm, ps) - 0.3, np.maximum(pm, ps) + 0.3
    tx, ty = np.linspace(lo[0], hi[0], 80), np.linspace(lo[1], hi[1], 80)
    return np.stack(np.meshgrid(tx, ty), -1).reshape(-1, 2)


@pytest.mark.parametrize("dk", [1e-2, 1e-4, 1e-6])
def test_root_cells_reject_a_cell_with_a_saddle_and_a_spurious_minimum(dk):
    """A spurious minimum and its saddle, ``dk`` below the fold where they
    merge (0.42, 0.042, 0.0042 apart): every cell holding both is rejected -
    though many of their discs B(x*, s) are free, so the rejection is the
    root test's - while tight cells around either one are resolved."""
    nf = NavigationFunction(FOLD_WORLD, FOLD_GOAL, fold_k()[0] - dk)
    w = nf.world
    roots, pm, ps = spurious_pair(nf, extra=fold_region_seeds())
    assert np.hypot(*(ps - pm)) < 0.5
    span = 0.5 * np.abs(ps - pm).max()
    rng = np.random.default_rng(1)
    mid = 0.5 * (pm + ps) - nf.c0
    n_free = 0
    for fac in (1.0 + 1e-9, 1.1, 1.5, 3.0):
        h = span * fac
        # centres for which the cell still holds both points
        room = h - np.abs(ps - pm) / 2
        q = mid + rng.uniform(-1, 1, (30, 2)) * room
        ok = run_root_cells(nf, q, h)[0]
        assert not ok.any()
        xs = _two_newton_steps(nf, q + nf.c0)
        s = np.hypot(*(np.abs(xs - nf.c0 - q) + h).T)
        fin = np.all(np.isfinite(xs), axis=1)  # NaN: a step left free space
        n_free += int(np.sum(w.clearance(xs[fin]) > s[fin]))
    assert n_free >= 30
    for p in (pm, ps):
        h = 1e-3 * span
        q = p - nf.c0 + rng.uniform(-h, h, (10, 2))
        ok = check_resolved_cells(nf, q, h, roots, rng)[0]
        assert ok.all()


# --------------------------------------------------------------------------
# 3. end to end
def assert_matches_dense_newton(nf, n=250, extra=None):
    """find_critical_points certifies, and its points but the goal equal the
    dense-Newton oracle's (1e-8), each one a root to rounding."""
    res = find_critical_points(nf)
    assert res.certified and len(res.unresolved) == 0
    assert res.points[0].is_goal
    found = np.array([p.position for p in res.points[1:]]).reshape(-1, 2)
    ref = dense_roots(nf, n=n, extra=extra)
    assert len(found) == len(ref), (found, ref)
    d = np.hypot(
        found[:, None, 0] - ref[None, :, 0], found[:, None, 1] - ref[None, :, 1]
    )
    assert np.all(d.min(axis=0) < 1e-8) and np.all(d.min(axis=1) < 1e-8)
    return res


@pytest.mark.slow
@settings(max_examples=10)
@given(
    worlds_and_points(
        n=1, margin=0.03, min_obstacles=1, max_obstacles=8, r_range=(0.04, 0.18)
    ),
    st.sampled_from([1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 8.0, 20.0, 100.0]),
)
def test_find_critical_points_matches_dense_newton(wg, k):
    w, goals = wg
    res = assert_matches_dense_newton(NavigationFunction(w, goals[0], k))
    assert res.n_root_cells >= w.n_obstacles  # a saddle per obstacle, certified


def test_far_spurious_minimum_matches_dense_newton():
    """A spurious minimum with clearance > 5 (found by searching seeds, as
    in test_critical): certified and equal to the oracle."""
    w, goal = FAR_WORLD, FAR_GOAL
    res = assert_matches_dense_newton(NavigationFunction(w, goal, 1.0))
    mins = [p for p in res.points[1:] if p.kind == "minimum"]
    assert len(mins) == 1 and w.clearance(mins[0].position) > 5.0


@pytest.mark.parametrize("side", [-1, 1])
def test_either_side_of_the_fold_matches_dense_newton(side):
    """1e-4 below the fold the spurious pair (0.04 apart) is certified; 1e-4
    above it is gone; both agree with the oracle (fine seeds over the
    pair's region)."""
    lo, hi = fold_k()
    k = lo - 1e-4 if side < 0 else hi + 1e-4
    nf = NavigationFunction(FOLD_WORLD, FOLD_GOAL, k)
    res = assert_matches_dense_newton(nf, n=200, extra=fold_region_seeds())
    n_min = sum(p.kind == "minimum" for p in res.points[1:])
    assert n_min == (1 if side < 0 else 0)


@pytest.mark.parametrize("gap", [1e-3, 1e-5])
@pytest.mark.parametrize("k", [2.0, 10.0])
def test_root_cells_sound_at_a_stretched_saddle_in_a_narrow_gap(gap, k):
    """An obstacle ``gap`` from the workspace boundary: its only saddle sits
    in the gap (brentq on d psi / dx along the symmetry axis).  Cells of
    half-width 1e-4 gap .. 3 gap around and beside it pass
    :func:`check_resolved_cells`; the ones holding it with h <= 1e-2 gap are
    resolved (the directional bounds make the stretched saddle certifiable:
    its Hessian's eigenvalues are ~8e10 and ~-2e5 at gap 1e-5)."""
    import scipy.optimize

    w = SphereWorld(Disk([0, 0], 10), [Disk([9 - gap, 0], 1)])
    nf = NavigationFunction(w, [-5, 0], k)

    def dpsi(x):
        return nf.psi_gradient(np.array([[x, 0.0]]))[0, 0]

    lo, hi = 10 - gap * (1 - 1e-6), 10 - gap * 1e-6
    xs = scipy.optimize.brentq(dpsi, lo, hi, xtol=1e-15, rtol=1e-15)
    root = np.array([[xs, 0.0]])
    rng = np.random.default_rng(int(k))
    for hf in (1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0, 3.0):
        h = hf * gap
        near = root + rng.uniform(-h, h, (10, 2))  # hold the root
        near = near[w.contains(near)]
        q = np.vstack(
            [
                near,
                root + rng.uniform(-3 * h, 3 * h, (10, 2)),
                root + [0.0, h],  # the root on an edge
            ]
        )
        q = q[w.contains(q)]
        ok, _, _ = check_resolved_cells(nf, q, h, root, rng)
        if hf <= 1e-2:
            assert len(near) == 10 and ok[:10].all()


@pytest.mark.parametrize("scale", [1e-7, 1e5])
def test_close_pair_is_counted_at_every_scale(scale):
    """psi's critical points scale with the world.  Just below the fold the
    spurious minimum and its saddle are 0.04 R0 apart; in a copy scaled by
    1e-7 they are 4e-9 apart (below any fixed absolute tolerance), and the
    certificate must still count both: reports are merged only when one lies
    in the other's certified uniqueness disc."""
    k = fold_k()[0] - 1e-4
    ref = find_critical_points(NavigationFunction(FOLD_WORLD, FOLD_GOAL, k))
    w = SphereWorld(
        Disk(FOLD_WORLD.boundary.center * scale, FOLD_WORLD.boundary.radius * scale),
        [Disk(o.center * scale, o.radius * scale) for o in FOLD_WORLD.obstacles],
    )
    res = find_critical_points(NavigationFunction(w, FOLD_GOAL * scale, k))
    assert ref.certified and res.certified
    assert [p.kind for p in res.points] == [p.kind for p in ref.points]
    assert sum(p.kind == "minimum" for p in res.points) == 2
    assert res.index_sum == 1 - len(FOLD_WORLD.obstacles)
    got = np.array([p.position for p in res.points]) / scale
    want = np.array([p.position for p in ref.points])
    np.testing.assert_allclose(got, want, atol=1e-7 * FOLD_WORLD.boundary.radius)
