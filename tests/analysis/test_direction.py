"""Tests of analysis.direction: Algorithm 1, goal_closest and the composition.

Oracles: ``scipy.optimize.linprog`` (max t s.t. u . v_i >= t in a box), an
exact O(P^2) reading of Algorithm 1's own test with Fraction cross products,
and for ``goal_closest`` a brute force over the candidate edge rays plus an
SLSQP projection (the CBF-style QP).

Tolerance under test: a returned u satisfies u . v_i / |v_i| >= -TOL with
TOL = 2e-12 (``ANGLE_TOL`` plus rounding).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, minimize

from analysis import (
    ANGLE_TOL,
    PARALLEL_TOL,
    compose_direction,
    compose_directions,
    feasible_direction,
    feasible_directions,
)

TOL = 2e-12


# ------------------------------------------------------------------ oracles
def lp_margin(V: np.ndarray) -> float:
    """Largest t with u . v_i / |v_i| >= t for some u != 0 (linprog, HiGHS).

    u != 0 iff d . u = 1 for one of d = +-e1, +-e2 after scaling, so four
    LPs (u in the box [-1, 1]^2 with d . u = 1) decide it: the result is > 0
    for an open half-plane, 0 on the boundary, < 0 when the vectors
    positively span the plane.
    """
    V = V[np.any(V != 0, axis=1)]
    if len(V) == 0:
        return 1.0
    W = unit(V)
    # variables (ux, uy, t): minimise -t; -(u . w) + t <= 0
    A = np.hstack([-W, np.ones((len(W), 1))])
    best = -np.inf
    for d in ([1, 0], [-1, 0], [0, 1], [0, -1]):
        res = linprog(
            [0, 0, -1],
            A_ub=A,
            b_ub=np.zeros(len(W)),
            A_eq=[[d[0], d[1], 0]],
            b_eq=[1],
            bounds=[(-1, 1), (-1, 1), (-2, 2)],
            method="highs",
        )
        assert res.status == 0
        best = max(best, -res.fun)
    return best


def exact_half_plane(V: np.ndarray) -> bool:
    """Algorithm 1's test, exactly: some v_a with v_a x v_j >= 0 for all j."""
    F = [(Fraction(x), Fraction(y)) for x, y in V if x != 0 or y != 0]
    if not F:
        return True
    for ax, ay in F:
        if all(ax * by - ay * bx >= 0 for bx, by in F):
            # exclude the "all on one line through v_a, both ways, plus
            # more" trap: cross >= 0 for all j means all j in the closed
            # left half-plane of v_a, which is a closed half-plane
            return True
    return False


def unit(V: np.ndarray) -> np.ndarray:
    V = np.asarray(V, float)
    m = np.max(np.abs(V), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        W = V / np.where(m > 0, m, 1)
        W = W / np.where(m > 0, np.hypot(W[..., 0], W[..., 1])[..., None], 1)
    return W


def goal_closest_oracle(V: np.ndarray) -> np.ndarray | None:
    """Brute force: best of the goal and the rays Rot(+-90) v_i admissible."""
    g, C = unit(V[0]), unit(V[1:])
    C = C[np.any(C != 0, axis=1)]
    if len(C) and not exact_half_plane(C):
        return None
    if not np.any(g):
        return np.zeros(2)
    if np.all(C @ g >= 0):
        return g
    cands = [np.array([-c[1], c[0]]) for c in C] + [np.array([c[1], -c[0]]) for c in C]
    cands = [e for e in cands if np.all(C @ e >= -1e-12)]
    return max(cands, key=lambda e: float(e @ g))


def qp_projection(V: np.ndarray) -> np.ndarray:
    """min |u - g|^2 s.t. u . c_i >= 0 (SLSQP), g the unit goal."""
    g, C = unit(V[0]), unit(V[1:])
    res = minimize(
        lambda u: np.sum((u - g) ** 2),
        g * 0.5,
        jac=lambda u: 2 * (u - g),
        constraints=[{"type": "ineq", "fun": lambda u: C @ u, "jac": lambda u: C}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 200},
    )
    return res.x


def check_solution(V: np.ndarray, u) -> None:
    assert u is not None
    assert np.all(np.isfinite(u))
    W = unit(V)
    W = W[np.any(W != 0, axis=1)]
    if len(W) == 0:
        assert np.all(u == 0)
        return
    assert abs(np.hypot(*u) - 1) < 1e-14
    assert np.min(W @ u) >= -TOL


# --------------------------------------------------------------- strategies
coord = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
scale = st.sampled_from([1.0, 1e-300, 5e-324, 1e300, 1e-12])
axis_vec = st.sampled_from([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (0, 0)])


@st.composite
def vector_sets(draw, max_size: int = 8):
    kind = draw(st.sampled_from(["random", "axis", "scaled", "near"]))
    n = draw(st.integers(1, max_size))
    if kind == "random":
        V = [draw(st.tuples(coord, coord)) for _ in range(n)]
    elif kind == "axis":  # exact antiparallel / half-plane boundaries
        V = [draw(axis_vec) for _ in range(n)]
    elif kind == "scaled":
        V = [
            tuple(np.multiply(draw(st.tuples(coord, coord)), draw(scale)))
            for _ in range(n)
        ]
    else:  # nearly parallel / antiparallel to one direction
        th = draw(st.floats(-np.pi, np.pi))
        V = []
        for _ in range(n):
            d = draw(st.sampled_from([0.0, 1e-15, -1e-15, 1e-10, -1e-10, 1e-3]))
            s = draw(st.sampled_from([1.0, -1.0]))
            V.append((s * np.cos(th + d), s * np.sin(th + d)))
    return np.array(V, dtype=float).reshape(-1, 2)


# -------------------------------------------------------------- paper tests
def test_examples_from_the_issue():
    # single vector and parallel vectors: the common direction, not 0
    assert feasible_direction([[0.0, 3.0]]).tolist() == [0.0, 1.0]
    u = feasible_direction([[1.0, 1.0], [2.0, 2.0], [1e-310, 1e-310]])
    assert np.allclose(u, [2**-0.5, 2**-0.5], rtol=0, atol=1e-15)
    # antiparallel: the perpendicular, on the side of a third vector
    assert feasible_direction([[1.0, 0], [-1, 0], [0, 2]]).tolist() == [0.0, 1.0]
    # four axis vectors positively span
    assert feasible_direction([[1.0, 0], [-1, 0], [0, 1], [0, -1]]) is None
    # no vectors, or only zero ones: nothing to follow
    assert feasible_direction(np.zeros((0, 2))).tolist() == [0.0, 0.0]
    assert feasible_direction([[0.0, 0.0]]).tolist() == [0.0, 0.0]


def test_magnitudes_do_not_matter():
    # dyadic components stay exact at denormal scales
    V = np.array([[1.0, 0.25], [0.375, 1.0], [-0.25, 1.0]])
    u = feasible_direction(V)
    for s in ([2.0**-1060, 1, 1], [1, 2.0**1000, 2.0**-1000], [2.0**-1070] * 3):
        assert np.allclose(feasible_direction(V * np.array(s)[:, None]), u, atol=1e-15)


def test_alpha_extremes_are_the_rotated_extremes():
    V = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    # v_a = (1, 0) (clockwise extreme), v_b = (0, 1)
    assert np.allclose(feasible_direction(V, alpha=1.0), [0.0, 1.0])
    assert np.allclose(feasible_direction(V, alpha=0.0), [1.0, 0.0])


def test_parallel_tolerance_is_what_is_stated():
    th = 0.3
    d = PARALLEL_TOL / 2  # narrower: treated as parallel, u = bisector
    V = np.array([[np.cos(th), np.sin(th)], [np.cos(th + d), np.sin(th + d)]])
    u1 = feasible_direction(V, alpha=1.0)
    assert np.allclose(u1, [np.cos(th + d / 2), np.sin(th + d / 2)], atol=1e-12)
    d = PARALLEL_TOL * 4  # wider: the literal blend (alpha = 1 -> Rot(+90) v_a)
    V = np.array([[np.cos(th), np.sin(th)], [np.cos(th + d), np.sin(th + d)]])
    u1 = feasible_direction(V, alpha=1.0)
    assert np.allclose(u1, [-np.sin(th), np.cos(th)], atol=1e-12)


def test_feasibility_tolerance_is_what_is_stated():
    # three vectors with largest gap pi - eps: infeasible for eps >> ANGLE_TOL
    for eps, ok in ((1e-6, False), (1e-9, False), (ANGLE_TOL / 10, True)):
        V = np.array([[1.0, 0], [np.cos(np.pi - eps), np.sin(np.pi - eps)], [0, -1]])
        u = feasible_direction(V)
        assert (u is not None) == ok
        if ok:
            assert np.min(unit(V) @ u) >= -TOL


def test_bad_input():
    with pytest.raises(ValueError, match="method"):
        feasible_direction([[1.0, 0]], method="nope")
    with pytest.raises(ValueError, match="alpha"):
        feasible_direction([[1.0, 0]], alpha=1.5)
    with pytest.raises(TypeError):
        feasible_direction([[1.0, 0]], alpha=[0.5])
    with pytest.raises(ValueError, match="finite"):
        feasible_direction([[np.nan, 0]])
    with pytest.raises(ValueError, match="shape"):
        feasible_direction([1.0, 0.0, 2.0])
    with pytest.raises(ValueError, match="mask"):
        feasible_directions(np.zeros((2, 3, 2)), np.ones((2, 2), bool))


def test_random_sets_agree_with_linprog():
    rng = np.random.default_rng(7)
    agree = 0
    for _ in range(300):
        P = int(rng.integers(1, 9))
        if rng.random() < 0.5:  # a cone of random width
            th0, w = rng.uniform(-np.pi, np.pi), rng.uniform(0, 2 * np.pi)
            th = th0 + rng.uniform(0, w, P)
            V = np.stack([np.cos(th), np.sin(th)], 1) * rng.uniform(1e-3, 1e3, (P, 1))
        else:
            V = rng.normal(size=(P, 2))
        t = lp_margin(V)
        u = feasible_direction(V)
        if u is None:
            assert t <= 1e-9
        else:
            assert t >= -1e-9
            check_solution(V, u)
        agree += (u is None) == (t < 0)
    assert agree >= 298  # ties only within linprog's own tolerance


def test_adversarial_sets_agree_with_linprog():
    sets = [
        [[1, 0], [-1, 0]],
        [[1, 0], [-1, 0], [0, 1]],
        [[1, 0], [-1, 0], [0, 1], [0, -1]],
        [[1, 0], [-1, 0], [1, 0], [-1, 0]],
        [[1, 0], [-0.5, 3**0.5 / 2], [-0.5, -(3**0.5) / 2]],
        [[1, 0], [1, 1e-17], [1, -1e-17]],
        [[1e-320, 0], [0, 1e300], [-1, -1e-300]],
        [[0, 0], [0, 0], [3, 4]],
        [[1, 1], [-1, -1], [1, -1], [-1, 1]],
        [[1, 1], [-1, -1], [1, -1]],
        [[2, 1], [-2, -1], [-1, 2], [1, -2], [0, 0]],
    ]
    for S in sets:
        V = np.array(S, float)
        t, u = lp_margin(V), feasible_direction(V)
        assert (u is not None) == (t >= -1e-9), S
        if exact_half_plane(V):
            assert u is not None, S
        if u is not None:  # feasible, or infeasible within ANGLE_TOL only
            check_solution(V, u)


@settings(max_examples=150)
@given(vector_sets(), st.sampled_from([0.0, 0.25, 0.5, 1.0]))
def test_property_exact_feasibility_and_half_planes(V, alpha):
    u = feasible_direction(V, alpha=alpha)
    exact = exact_half_plane(V)
    if exact:  # rounding never loses a feasible set
        check_solution(V, u)
    elif u is not None:  # infeasible within ANGLE_TOL only
        check_solution(V, u)


@settings(max_examples=40)
@given(vector_sets(6))
def test_property_linprog_agrees(V):
    u = feasible_direction(V)
    t = lp_margin(V)
    if u is None:
        assert t <= 1e-9
    else:
        assert t >= -1e-9


@settings(max_examples=60)
@given(
    st.lists(vector_sets(5), min_size=1, max_size=6),
    st.sampled_from(["paper", "goal_closest"]),
    st.randoms(use_true_random=False),
)
def test_property_batched_equals_scalar(sets, method, rnd):
    P = max(len(S) for S in sets) + 2
    V = np.zeros((len(sets), P, 2))
    mask = np.zeros((len(sets), P), bool)
    for r, S in enumerate(sets):
        slots = [0] + sorted(rnd.sample(range(1, P), len(S) - 1))
        V[r, slots] = S
        mask[r, slots] = True
        # masked-out junk must be ignored
        free = [k for k in range(P) if k not in slots]
        V[r, free] = [rnd.uniform(-5, 5), 9.0]
    out = feasible_directions(V, mask, method=method)
    for r, S in enumerate(sets):
        u = feasible_direction(S, method=method)
        if u is None:
            assert np.all(np.isnan(out[r]))
        else:
            assert np.array_equal(out[r], u)


def test_batched_no_python_loop_shapes():
    rng = np.random.default_rng(0)
    V = rng.normal(size=(1000, 8, 2))
    mask = rng.random((1000, 8)) < 0.7
    out = feasible_directions(V, mask)
    assert out.shape == (1000, 2)
    nan = np.isnan(out[:, 0])
    for r in np.flatnonzero(~nan)[:50]:
        check_solution(V[r][mask[r]], out[r])
    for r in np.flatnonzero(nan)[:50]:
        assert not exact_half_plane(V[r][mask[r]])
    for r in range(40):  # and linprog, row by row
        t = lp_margin(V[r][mask[r]])
        assert (t >= -1e-9) == (not nan[r])


# -------------------------------------------------------- goal_closest tests
def test_goal_closest_examples():
    # admissible goal: itself (unit)
    assert feasible_direction([[0, 5.0], [1, 0]], method="goal_closest").tolist() == [
        0.0,
        1.0,
    ]
    # goal outside K with a positive projection: the projected direction
    u = feasible_direction([[-1.0, 1.0], [1, 0]], method="goal_closest")
    assert u.tolist() == [0.0, 1.0]
    # every admissible direction >= 90 deg from the goal: the nearer edge
    u = feasible_direction([[-1.0, 0.1], [1, 1], [1, -1]], method="goal_closest")
    assert np.allclose(u, [2**-0.5, 2**-0.5])
    # constraints on one line, both ways: K is the normal line, both rays
    for gy in (0.5, -0.5):
        u = feasible_direction([[1.0, gy], [0, 1], [0, -1]], method="goal_closest")
        assert u.tolist() == [1.0, 0.0]
        u = feasible_direction([[-1.0, gy], [0, 1], [0, -2]], method="goal_closest")
        assert u.tolist() == [-1.0, 0.0]
    # zero goal: 0; positively spanning constraints: None
    assert feasible_direction([[0, 0.0], [1, 0]], method="goal_closest").tolist() == [
        0.0,
        0.0,
    ]
    C = [[1.0, 0], [-1, 1], [-1, -1]]
    assert feasible_direction([[1.0, 0]] + C, method="goal_closest") is None
    # no constraints: the goal
    assert feasible_direction([[3.0, 4.0]], method="goal_closest").tolist() == [
        0.6,
        0.8,
    ]
    with pytest.raises(ValueError, match="goal"):
        feasible_direction(np.zeros((0, 2)), method="goal_closest")


@settings(max_examples=150)
@given(vector_sets(7))
def test_property_goal_closest_brute_force(V):
    u = feasible_direction(V, method="goal_closest")
    ref = goal_closest_oracle(V)
    if ref is None:
        assert u is None or np.min(unit(V[1:]) @ u) >= -TOL
        return
    assert u is not None
    C = unit(V[1:])
    if len(C):
        assert np.min(C @ u) >= -TOL
    g = unit(V[0])
    # as close to the goal as the brute force (cosine of the angle)
    assert float(u @ g) >= float(ref @ g) - 1e-12


def test_goal_closest_matches_the_qp():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        P = int(rng.integers(1, 5))
        V = rng.normal(size=(P + 1, 2))
        u = feasible_direction(V, method="goal_closest")
        if u is None:
            continue
        p = qp_projection(V)
        if np.hypot(*p) < 1e-4:  # QP stops; we return the nearer edge
            assert u @ unit(V[0]) <= 1e-6
            continue
        assert np.allclose(u, p / np.hypot(*p), atol=1e-5)
        checked += 1
    assert checked > 100


# ----------------------------------------------------------- composition
def test_compose_drops_goal_then_stops():
    c = compose_direction([1.0, 0], [[0.0, 1.0]])
    assert c.dropped == () and np.allclose(c.u, [2**-0.5, 2**-0.5])
    c = compose_direction([1.0, 0], [[-1.0, 1], [-1, -1]])
    assert c.dropped == ("goal",) and np.allclose(c.u, [-1, 0])
    c = compose_direction([1.0, 0], [[-1.0, 1], [-1, -1]], obstacle_normals=[[0, 1.0]])
    assert c.dropped == ("goal",) and np.allclose(
        c.u, [-np.cos(np.pi / 8), np.sin(np.pi / 8)]
    )
    c = compose_direction([1.0, 0], [[-1.0, 1], [-1, -1]], obstacle_normals=[[1.0, 0]])
    assert c.dropped == ("goal", "constraints") and c.u.tolist() == [0.0, 0.0]
    # obstacle normals are ignored while the goal is kept
    c = compose_direction([1.0, 0], [[0.0, 1.0]], obstacle_normals=[[-1.0, 0]])
    assert c.dropped == ()
    # constraints alone positively spanning: stop
    c = compose_direction([1.0, 0], [[1.0, 0], [-1, 1], [-1, -1]])
    assert c.dropped == ("goal", "constraints") and c.u.tolist() == [0.0, 0.0]
    assert c.method == "paper"


def test_compose_goal_closest_drop():
    c = compose_direction([1.0, 0.1], [[-1.0, 1], [-1, -1]], method="goal_closest")
    # K is the cone between (-1, -1) and (-1, 1) rotated: directions within
    # 45 deg of (-1, 0); the one nearest the goal is (-1, 1)/sqrt2
    assert c.dropped == ("goal",)
    assert np.allclose(c.u, [-(2**-0.5), 2**-0.5])


@settings(max_examples=60)
@given(
    st.lists(vector_sets(4), min_size=1, max_size=5),
    st.sampled_from(["paper", "goal_closest"]),
)
def test_property_compose(sets, method):
    n = len(sets)
    P = max(len(S) for S in sets)
    goals = np.array([S[0] for S in sets])
    C = np.zeros((n, P, 2))
    mask = np.zeros((n, P), bool)
    for r, S in enumerate(sets):
        C[r, : len(S) - 1] = S[1:]
        mask[r, : len(S) - 1] = True
    N = np.tile(np.array([[[0.0, 1.0]]]), (n, 1, 1))
    U, dg, stopped = compose_directions(
        goals, C, mask, method=method, obstacle_normals=N
    )
    for r in range(n):
        c = compose_direction(
            goals[r], C[r][mask[r]], method=method, obstacle_normals=N[r]
        )
        assert np.array_equal(c.u, U[r])
        assert c.dropped == (
            ("goal", "constraints") if stopped[r] else ("goal",) if dg[r] else ()
        )
        Cr = unit(C[r][mask[r]])
        Cr = Cr[np.any(Cr != 0, axis=1)]
        if stopped[r]:
            assert U[r].tolist() == [0.0, 0.0] and dg[r]
            continue
        if len(Cr):  # the link constraints always hold
            assert np.min(Cr @ U[r]) >= -TOL
        if dg[r]:
            assert not exact_half_plane(np.vstack([goals[r : r + 1], Cr]))
            assert U[r] @ N[r, 0] >= -TOL
        elif np.any(goals[r]):
            assert U[r] @ unit(goals[r]) >= -TOL
