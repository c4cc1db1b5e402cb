"""NavigationFunction: values and analytic derivatives against mpmath and
finite differences; finiteness near boundaries and for large k."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from navfn import NavigationFunction
from navfn._kernels import evaluate, geometry
from topo import Disk, InvalidWorldError, SphereWorld

from ..strategies import free_points, worlds_and_points, worlds_with_goals

KS = [1, 3, 10, 100, 1000]


def _mp_funcs(nf):
    """psi and phi of ``nf`` evaluated directly in mpmath (current precision)."""
    k = mp.mpf(nf.k)
    cx, cy = (mp.mpf(float(v)) for v in nf.c0)
    R0 = mp.mpf(nf.R0)
    gx, gy = (mp.mpf(float(v)) for v in nf.goal)
    obs = [
        (mp.mpf(float(c[0])), mp.mpf(float(c[1])), mp.mpf(float(r)))
        for c, r in zip(nf.centers, nf.radii, strict=True)
    ]

    def beta(x, y):
        b = R0**2 - (x - cx) ** 2 - (y - cy) ** 2
        for ox, oy, r in obs:
            b *= (x - ox) ** 2 + (y - oy) ** 2 - r**2
        return b

    def gamma(x, y):
        return (x - gx) ** 2 + (y - gy) ** 2

    def psi(x, y):
        return k * mp.log(gamma(x, y)) - mp.log(beta(x, y))

    def phi(x, y):
        g = gamma(x, y)
        return g / (g**k + beta(x, y)) ** (1 / k)

    return psi, phi


def _mp_derivs(f, p):
    x, y = mp.mpf(float(p[0])), mp.mpf(float(p[1]))
    grad = [mp.diff(f, (x, y), (1, 0)), mp.diff(f, (x, y), (0, 1))]
    hxx = mp.diff(f, (x, y), (2, 0))
    hxy = mp.diff(f, (x, y), (1, 1))
    hyy = mp.diff(f, (x, y), (0, 2))
    return (
        np.array([float(v) for v in grad]),
        np.array([[float(hxx), float(hxy)], [float(hxy), float(hyy)]]),
    )


def _close(a, b, rtol, atol=0.0):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.max(np.abs(b)) if b.size else 0.0
    return np.all(np.abs(a - b) <= rtol * scale + atol)


# A fixed world of four disks (once drawn at random) for the mpmath checks.
WORLD = SphereWorld(
    Disk([1.2509546660466695, 3.9721380096957546], 10.0),
    [
        Disk([0.06534034655392706, 7.608153122742143], 1.6410971043923097),
        Disk([1.4990984924573214, 3.4552000308671555], 1.7976855126340192),
        Disk([-2.9556672744221553, 5.484337236729765], 0.8454809793612373),
        Disk([7.5667947485403095, 3.7935254930688873], 1.2072772143327253),
    ],
)
GOAL = np.array([3.3961784658218255, 6.845295702165523])
PTS = np.array(
    [
        [-1.6452125998767153, 0.061477473749962375],
        [-1.7167855321687027, -4.472976828868388],
        [-0.7725904413576647, 11.328867500762879],
        [4.318859350915864, 4.000862017033977],
    ]
)


@pytest.mark.parametrize("k", KS)
def test_psi_derivatives_match_mpmath(k):
    nf = NavigationFunction(WORLD, GOAL, k)
    with mp.workdps(40):
        psi_mp, _ = _mp_funcs(nf)
        for p in PTS:
            g_ref, h_ref = _mp_derivs(psi_mp, p)
            v_ref = float(psi_mp(mp.mpf(float(p[0])), mp.mpf(float(p[1]))))
            assert nf.psi(p) == pytest.approx(v_ref, rel=1e-12, abs=1e-12)
            assert _close(nf.psi_gradient(p), g_ref, 1e-10)
            assert _close(nf.psi_hessian(p), h_ref, 1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("k", KS)
def test_phi_derivatives_match_mpmath(k):
    nf = NavigationFunction(WORLD, GOAL, k)
    for p in PTS[:3]:
        psi = float(nf.psi(p))
        # phi = 1 - O(e^-psi): resolve it with enough digits
        dps = 40 + int(max(psi, 0.0) / 2.3)
        with mp.workdps(dps):
            _, phi_mp = _mp_funcs(nf)
            g_ref, h_ref = _mp_derivs(phi_mp, p)
            x, y = mp.mpf(float(p[0])), mp.mpf(float(p[1]))
            v = phi_mp(x, y)
            v_ref, lv_ref = float(v), float(mp.log(v))
        assert nf.value(p) == pytest.approx(v_ref, rel=1e-13)
        assert nf.log_value(p) == pytest.approx(lv_ref, rel=1e-10, abs=1e-300)
        tiny = 1e-290  # derivatives below this may underflow legitimately
        assert _close(nf.gradient(p), g_ref, 1e-9, atol=tiny)
        assert _close(nf.hessian(p), h_ref, 1e-9, atol=tiny)


def _fd_grad(f, p, h):
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    return np.stack(
        [(f(p + ex) - f(p - ex)) / (2 * h), (f(p + ey) - f(p - ey)) / (2 * h)], axis=-1
    )


@given(
    st.data(),
    worlds_and_points(n=1, margin=0.03, max_obstacles=6),
    st.sampled_from([0.5, 1.0, 2.5, 3.0, 10.0, 100.0, 1000.0]),
)
def test_derivatives_match_finite_differences(data, wg, k):
    w, goals = wg
    goal = goals[0]
    R0 = w.boundary.radius
    nf = NavigationFunction(w, goal, k)
    p = data.draw(free_points(w, 30, margin=0.005))
    p = p[np.hypot(*(p - goal).T) > 0.005 * R0]
    assume(len(p) > 0)
    h = 1e-7 * R0  # (steps and margins relative to R0: 1e-6 at R0 = 10)
    fd = _fd_grad(nf.psi, p, h)
    assert np.allclose(nf.psi_gradient(p), fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
    fdh = _fd_grad(nf.psi_gradient, p, h)
    ph = nf.psi_hessian(p)
    assert np.allclose(ph, fdh, rtol=1e-5, atol=1e-5 * np.abs(fdh).max())
    gp = nf.gradient(p)
    fdp = _fd_grad(nf.value, p, h)
    # phi is 1.0 to the last bit where psi >> 1: FD rounding error ~ eps / h
    assert np.allclose(gp, fdp, rtol=1e-4, atol=1e-8)
    hp = nf.hessian(p)
    fdhp = _fd_grad(nf.gradient, p, h)
    assert np.allclose(hp, fdhp, rtol=1e-4, atol=1e-6 * np.abs(fdhp).max() + 1e-9)
    # phi's Hessian is symmetric, psi's too
    assert np.allclose(
        hp, hp.transpose(0, 2, 1), atol=1e-12 * max(np.abs(hp).max(), 1e-300)
    )


@settings(max_examples=40)
@given(
    worlds_with_goals(n=1, min_obstacles=1, max_obstacles=6, margin=0.03),
    st.sampled_from(KS),
    st.lists(st.floats(0, 2 * np.pi), min_size=35, max_size=35),
)
def test_finite_next_to_boundaries(wgk, k, angles):
    """No NaN/inf at points 1e-12 (relative) from every boundary, any k."""
    w, goals, _ = wgk
    m = w.n_obstacles
    nf = NavigationFunction(w, goals[0], k)
    th = np.array(angles).reshape(7, 5)[: m + 1]
    pts = []
    for j in range(m):
        rad = w.radii[j] * (1 + 1e-12)
        pts.append(w.centers[j] + rad * np.c_[np.cos(th[j]), np.sin(th[j])])
    rad0 = w.boundary.radius * (1 - 1e-12)
    pts.append(w.boundary.center + rad0 * np.c_[np.cos(th[m]), np.sin(th[m])])
    pts = np.vstack(pts)
    pts = pts[w.contains(pts)]
    assert len(pts) >= 1
    for f in (
        nf.psi,
        nf.log_value,
        nf.value,
        nf.psi_gradient,
        nf.psi_hessian,
        nf.gradient,
        nf.hessian,
        nf.direction,
    ):
        out = f(pts)
        assert np.all(np.isfinite(out)), f.__name__
    # large but finite, and right: the exact psi of the (float) points up to
    # the conditioning |q| eps / clearance of log beta_j there
    with mp.workdps(50):
        psi_mp, _ = _mp_funcs(nf)
        ref = np.array(
            [float(psi_mp(mp.mpf(float(x)), mp.mpf(float(y)))) for x, y in pts]
        )
    scale = np.abs(pts).max() + np.abs(w.boundary.center).max() + w.boundary.radius
    cond = 8 * np.finfo(float).eps * scale / w.clearance(pts)
    assert np.all(np.abs(nf.psi(pts) - ref) <= cond)
    u = nf.direction(pts)
    assert np.allclose(np.hypot(*u.T), 1.0)
    # the flow points away from the boundary it is next to
    g = nf.psi_gradient(pts)
    assert np.all(np.isfinite(g)) and np.all(np.hypot(*g.T) > 1e6)


@given(st.data(), worlds_with_goals(n=1, max_obstacles=5, margin=0.03))
def test_direction_is_unit_descent(data, wgk):
    w, goals, ks = wgk
    nf = NavigationFunction(w, goals[0], ks[0])
    p = data.draw(free_points(w, 20, margin=1e-4))
    p = p[np.hypot(*(p - nf.goal).T) > 1e-6 * w.boundary.radius]
    u = nf.direction(p)
    g = nf.psi_gradient(p)
    assert np.all(np.isfinite(u))
    assert np.allclose(np.hypot(*u.T), 1.0)
    ref = -g / np.hypot(*g.T)[:, None]
    assert np.allclose(u, ref, atol=1e-9)
    gp = nf.gradient(p)
    big = np.hypot(*gp.T) > 1e-200
    ref2 = -gp[big] / np.hypot(*gp[big].T)[:, None]
    assert np.allclose(u[big], ref2, atol=1e-9)


@settings(max_examples=30)
@given(st.data(), worlds_with_goals(n=1, min_obstacles=1, max_obstacles=8))
def test_fast_gradient_matches_precise_kernel(data, wgk):
    w, goals, _ = wgk
    nf = NavigationFunction(w, goals[0], 3.0)
    p = data.draw(free_points(w, 80))  # plus points near a boundary:
    c = w.centers[0]
    u = (p[:20] - c) / np.hypot(*(p[:20] - c).T)[:, None]
    p[:20] = c + w.radii[0] * (1 + 10.0 ** -np.arange(3, 13, 0.5))[:, None] * u
    R0 = w.boundary.radius
    p = p[(w.clearance(p) > 1e-14 * R0) & (np.hypot(*(p - nf.goal).T) > 1e-6 * R0)]
    q = p - nf.c0
    ref = evaluate(geometry(w), q, nf.goal - nf.c0, 3.0, 1, value=False)
    assert np.all(ref["ok"])
    ref = ref["gpsi"]  # the precise (difference) form of the same kernel
    got = nf.psi_gradient(p)
    err = np.abs(got - ref).max(axis=1) / np.abs(ref).max(axis=1)
    assert err.max() < 1e-9


def test_special_values():
    w = SphereWorld(Disk([1, -1], 5), [Disk([2, 0], 1), Disk([-1, -2], 0.5)])
    for k in (0.5, 1, 7.5, 1000):
        nf = NavigationFunction(w, [0, 1], k)
        assert nf.value([0, 1]) == 0.0
        assert nf.log_value([0, 1]) == -np.inf
        assert nf.psi([0, 1]) == -np.inf
        assert np.all(nf.gradient([0, 1]) == 0)
        assert np.all(nf.direction([0, 1]) == 0)
        # Hessian at the goal: 2 I / beta(q_f)**(1/k), and continuous there
        beta = (25 - 1 - 4) * (4 + 1 - 1) * (1 + 9 - 0.25)
        assert np.allclose(
            nf.hessian([0, 1]), 2 * np.eye(2) / beta ** (1 / k), rtol=1e-12
        )
        near = nf.hessian([1e-7, 1])
        assert np.allclose(near, 2 * np.eye(2) / beta ** (1 / k), rtol=1e-5, atol=1e-6)
        assert np.all(np.isnan(nf.psi_gradient([0, 1])))
        # on the boundaries: phi = 1, psi = +inf; outside: NaN
        on = np.array([[3, 0], [1, 4], [-1, -1.5]])
        assert np.all(nf.value(on) == 1.0)
        assert np.all(nf.psi(on) == np.inf)
        out = np.array([[2, 0.2], [7, 0]])
        assert np.all(np.isnan(nf.psi(out))) and np.all(np.isnan(nf.value(out)))
        assert np.all(np.isnan(nf.psi_gradient(out)))
        assert np.all(np.isnan(nf.gradient(out))) and np.all(np.isnan(nf.hessian(out)))
        assert np.all(np.isnan(nf.direction(out)))
    # value is increasing in psi and lies in (0, 1) in free space
    nf = NavigationFunction(w, [0, 1], 2.0)
    t = np.linspace(-5, 5, 28) + 1e-3 * np.pi
    p = np.stack(np.meshgrid(t + 1, t - 1), -1).reshape(-1, 2)  # about c0
    p = p[w.clearance(p) > 1e-6]
    assert len(p) > 400
    v, s = nf.value(p), nf.psi(p)
    assert np.all((v > 0) & (v < 1))
    o = np.argsort(s)
    assert np.all(np.diff(v[o]) >= 0)


def test_shapes_and_attributes():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    nf = NavigationFunction(w, (-5, 0), 2)
    assert nf.goal.shape == (2,) and nf.k == 2.0 and nf.R0 == 10.0
    assert nf.centers.shape == (1, 2) and nf.radii.shape == (1,)
    assert np.array_equal(nf.c0, [0, 0])
    assert isinstance(nf.psi([1, 1]), float) and isinstance(nf.value([1, 1]), float)
    assert nf.psi_gradient([1, 1]).shape == (2,)
    assert nf.psi_hessian([1, 1]).shape == (2, 2)
    assert nf.hessian(np.zeros((5, 2))).shape == (5, 2, 2)
    assert nf.direction(np.zeros((0, 2))).shape == (0, 2)
    assert nf.value(np.zeros((0, 2))).shape == (0,)


def test_errors():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    with pytest.raises(InvalidWorldError):
        NavigationFunction(w, [3, 0.5], 2)  # inside the obstacle
    with pytest.raises(InvalidWorldError):
        NavigationFunction(w, [4, 0], 2)  # on its boundary
    with pytest.raises(InvalidWorldError):
        NavigationFunction(w, [11, 0], 2)
    for bad in (0, -1, np.inf, np.nan):
        with pytest.raises(ValueError):
            NavigationFunction(w, [0, 0], bad)
    with pytest.raises(TypeError):
        NavigationFunction(w, [0, 0], [1, 2])
    with pytest.raises(ValueError):
        NavigationFunction(w, [0, 0], 2).psi([1, 2, 3])
