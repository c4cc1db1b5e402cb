"""analysis.direction against independent oracles.

* Dense angular sampling (2^14 unit directions, refined with
  ``scipy.optimize.minimize_scalar``): Algorithm 1 at ``alpha = 0.5``
  returns the bisector of the cone, which maximises the worst normalised
  margin ``min_i u . v_i / |v_i|``; ``goal_closest`` returns the admissible
  unit direction closest to the goal.
* ``scipy.optimize.linprog`` decides the half-plane systems behind
  :func:`compose_directions`' decisions (drop the goal; stop).

Degenerate inputs are drawn as ordinary inputs: zero vectors, collinear and
exactly antiparallel vectors (a cone of exactly 180 degrees), a single
vector, tiny and huge magnitudes.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from analysis import compose_direction, compose_directions, feasible_direction

from .test_direction import lp_margin  # the linprog oracle

TOL = 2e-12  # the documented slack: u . v / |v| >= -2e-12
TIE = 1e-9  # linprog's answers this close to 0 are ties (not asserted)
ANG = 2 * np.pi * np.arange(2**14) / 2**14
DIRS = np.stack([np.cos(ANG), np.sin(ANG)], axis=1)


def unit(V):
    V = np.asarray(V, float).reshape(-1, 2)
    m = np.max(np.abs(V), axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        W = V / np.where(m > 0, m, 1)
        W = W / np.where(m > 0, np.hypot(W[:, 0], W[:, 1])[:, None], 1)
    return W[np.any(V != 0, axis=1)]


def worst(W, phi):
    return np.min(W @ np.array([np.cos(phi), np.sin(phi)]))


def best_worst_margin(W) -> float:
    """max over unit u of min_i u . w_i: dense angles, then a bounded refine."""
    m = np.min(DIRS @ W.T, axis=1)
    k = int(np.argmax(m))
    step = ANG[1]
    res = minimize_scalar(
        lambda p: -worst(W, p),
        bounds=(ANG[k] - step, ANG[k] + step),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return max(float(m[k]), -float(res.fun))


# --------------------------------------------------------------- strategies
coord = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
mag = st.sampled_from([1.0, 1e-300, 5e-324, 1e300, 3.0])


@st.composite
def vectors(draw, min_size=1, max_size=7):
    """Vector sets: random, exact half-planes (180 degrees), collinear, zeros."""
    kind = draw(st.sampled_from(["random", "half", "collinear", "narrow"]))
    n = draw(st.integers(min_size, max_size))
    th = draw(st.floats(-np.pi, np.pi))
    v = np.array([np.cos(th), np.sin(th)])
    out = []
    for _ in range(n):
        pick = draw(st.integers(0, 9))
        if pick == 0:
            out.append(np.zeros(2))  # zero vectors are ignored
        elif kind == "random":
            out.append(np.array([draw(coord), draw(coord)]))
        elif kind == "half":  # v, -v exactly, and vectors on v's left
            if pick <= 3:
                out.append(v * draw(st.sampled_from([1.0, -1.0])))
            else:
                a = th + draw(st.floats(0.0, np.pi))
                out.append(np.array([np.cos(a), np.sin(a)]))
        elif kind == "collinear":  # multiples of v, both ways
            out.append(v * draw(st.sampled_from([1.0, -1.0, 2.0, -0.5])))
        else:  # a cone narrower than a degree
            a = th + draw(st.floats(0.0, 0.01))
            out.append(np.array([np.cos(a), np.sin(a)]))
    scale = np.array([draw(mag) for _ in out]).reshape(-1, 1)
    return np.array(out).reshape(-1, 2) * scale


# ------------------------------------------------------------ Algorithm 1
@settings(max_examples=120, deadline=None)
@given(vectors())
def test_paper_bisector_maximises_the_worst_margin(V):
    u = feasible_direction(V, alpha=0.5)
    W = unit(V)
    t = lp_margin(V)
    if u is None:
        assert t <= TIE
        return
    assert t >= -TIE
    if not len(W):
        assert u.tolist() == [0.0, 0.0]
        return
    assert abs(np.hypot(*u) - 1) <= 1e-15
    got = float(np.min(W @ u))
    ref = best_worst_margin(W)
    # no unit direction has a better worst margin (up to rounding and the
    # refine's own tolerance); the sampled one is never better by more
    assert got >= ref - 1e-12, (got, ref)
    assert got >= -TOL


@settings(max_examples=25, deadline=None)
@given(st.lists(vectors(), min_size=10, max_size=14))
def test_batched_rows_agree_with_linprog(sets):
    # more than 64 vectors in all: the numpy kernel, not the Python one
    from analysis import feasible_directions

    P = 7
    V = np.zeros((len(sets), P, 2))
    mask = np.zeros((len(sets), P), bool)
    for r, S in enumerate(sets):
        V[r, : len(S)] = S
        mask[r, : len(S)] = True
    out = feasible_directions(V, mask)
    for r, S in enumerate(sets):
        single = feasible_direction(S)
        assert np.array_equal(
            out[r], np.full(2, np.nan) if single is None else single, equal_nan=True
        )
        t = lp_margin(S)
        if np.isnan(out[r, 0]):
            assert t <= TIE
            continue
        W = unit(S)
        assert t >= -TIE
        if len(W):
            assert np.min(W @ out[r]) >= -TOL
        if len(W) and np.all(W[:, 0] * W[0, 1] - W[:, 1] * W[0, 0] == 0):
            assert not np.isnan(out[r, 0])  # exactly collinear: always feasible


def test_cone_of_exactly_180_degrees():
    for th in (0.0, 0.3, 2.0, -1.1):
        v = np.array([np.cos(th), np.sin(th)])
        left = np.array([-v[1], v[0]])
        # v and -v alone: the closed half-plane on the right (Rot(-90) v_b)
        u = feasible_direction([v, -v])
        assert u is not None and abs(u @ v) <= 1e-15
        # with a vector between them: the perpendicular on its side
        mid = (v + left) / np.hypot(*(v + left))
        u = feasible_direction([v, -v, mid])
        assert np.allclose(u, left, atol=1e-15)
        assert min(unit([v, -v, mid]) @ u) >= -TOL
        # just under 180 degrees: feasible; just over: infeasible
        for eps, ok in ((1e-6, True), (-1e-6, False)):
            w = np.array([np.cos(th + np.pi - eps), np.sin(th + np.pi - eps)])
            u = feasible_direction([v, w, mid])
            assert (u is not None) == ok == (lp_margin(np.array([v, w, mid])) > 0)
        assert feasible_direction([v, -v, left, -left]) is None


# ----------------------------------------------------------- goal_closest
def admissible_best(g, K):
    """max g . u over unit u with K u >= 0: dense angles plus the edge rays."""
    cand = [DIRS]
    if len(K):
        cand.append(np.stack([-K[:, 1], K[:, 0]], axis=1))
        cand.append(np.stack([K[:, 1], -K[:, 0]], axis=1))
    U = np.vstack(cand)
    ok = np.all(U @ K.T >= -1e-13, axis=1) if len(K) else np.ones(len(U), bool)
    if not ok.any():
        return None
    return float(np.max(U[ok] @ g))


@settings(max_examples=100, deadline=None)
@given(
    vectors(1, 1),
    vectors(0, 5),
    vectors(0, 3),
    st.sampled_from(["paper", "goal_closest"]),
)
def test_compose_decisions_agree_with_linprog(goal, C, N, method):
    g = goal[0]
    P, Q = len(C), len(N)
    U, dg, stopped = compose_directions(
        g[None],
        C.reshape(1, P, 2),
        obstacle_normals=N.reshape(1, Q, 2),
        method=method,
    )
    u, dg, stopped = U[0], bool(dg[0]), bool(stopped[0])
    c = compose_direction(g, C, obstacle_normals=N, method=method)
    assert np.array_equal(c.u, u)
    assert c.dropped == (
        ("goal", "constraints") if stopped else ("goal",) if dg else ()
    )
    t_goal = lp_margin(np.vstack([g[None], C]))  # goal with the link constraints
    t_stop = lp_margin(np.vstack([C, N]))  # link constraints with obstacles
    if t_goal > TIE:
        assert not dg
    if t_goal < -TIE:
        assert dg
    if stopped:
        assert dg and u.tolist() == [0.0, 0.0] and t_stop <= TIE
        return
    if dg and t_stop < -TIE:
        raise AssertionError("constraints and obstacles positively span: must stop")
    Wc, Wn, wg = unit(C), unit(N), unit(g)
    if len(Wc):
        assert np.min(Wc @ u) >= -TOL  # link constraints always hold
    if dg and len(Wn):
        assert np.min(Wn @ u) >= -TOL  # obstacle half-planes once dropped
    if not dg and len(wg):
        assert u @ wg[0] >= -TOL  # the goal is not opposed while kept
    if method != "goal_closest" or not len(wg):
        return
    K = np.vstack([Wc, Wn]) if dg else Wc
    ref = admissible_best(wg[0], K)
    if ref is not None:  # goal_closest: no admissible direction is closer
        assert u @ wg[0] >= ref - 1e-12, (u, ref)


def test_goal_closest_with_constraints_on_one_line():
    # K is the normal line of the constraints: both of its rays are admissible
    for gy in (0.3, -0.3, 0.0):
        g = np.array([-1.0, gy])
        u = feasible_direction([g, [0.0, 1.0], [0.0, -3.0]], method="goal_closest")
        assert u.tolist() == [-1.0, 0.0]
    # a goal exactly along a constraint's boundary is admissible as it is
    u = feasible_direction([[1.0, 0.0], [0.0, 1.0]], method="goal_closest")
    assert u.tolist() == [1.0, 0.0]
    # zero goal: nothing to follow; zero constraints are ignored
    u = feasible_direction([[0.0, 0.0], [1.0, 0.0]], method="goal_closest")
    assert u.tolist() == [0.0, 0.0]
    u = feasible_direction([[0.0, 2.0], [0.0, 0.0]], method="goal_closest")
    assert u.tolist() == [0.0, 1.0]


def test_goal_closest_sees_subnormal_constraints():
    # regression: g . c was taken on the raw constraint, and for a subnormal
    # c its products underflow to 0 (5e-324 * 0.416 == 0), so the goal passed
    # as admissible while violating u . c / |c| >= 0 by 0.42
    g = np.array([-0.41614684, 0.90929743])
    for c in ([5e-324, 0.0], [1e-323, 0.0], [0.0, -5e-324], [3e-310, -4e-310]):
        c = np.array(c)
        u = feasible_direction([g, c], method="goal_closest")
        w = unit(c)[0]
        ref = admissible_best(unit(g)[0], unit(c))
        assert u @ w >= -TOL and u @ unit(g)[0] >= ref - 1e-12, (c, u)
        comp = compose_direction(g, [c], method="goal_closest")
        assert np.array_equal(comp.u, u) and comp.dropped == ()
    # the exact zero of a perpendicular subnormal constraint stays admissible
    u = feasible_direction([[1.0, 0.0], [0.0, 5e-324]], method="goal_closest")
    assert u.tolist() == [1.0, 0.0]
