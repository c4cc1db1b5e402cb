"""NavigationFunctions: row i equals NavigationFunction i, to the last bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navfn import NavigationFunction, NavigationFunctions
from topo import Disk, InvalidWorldError, SphereWorld

from ..strategies import free_points, worlds_with_goals

METHODS = ["psi", "psi_gradient", "direction", "psi_hessian", "log_value", "value"]


def _rows(F, q, method):
    return np.array([getattr(F[i], method)(q[i]) for i in range(len(F))])


def _same(a, b):
    # equal to rounding (bit-identical in practice), NaN where NaN
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=0, equal_nan=True)


@settings(max_examples=40)
@given(st.data(), worlds_with_goals(n=5, max_obstacles=6), st.floats(0, 1))
def test_rows_match_single_functions(data, wgk, mix):
    w, goals, ks = wgk
    F = NavigationFunctions(w, goals, ks)
    q = data.draw(free_points(w, 5))
    q[0] = goals[0]  # at its own goal
    q[1] = goals[2]  # at another row's goal
    for m in METHODS:
        _same(getattr(F, m)(q), _rows(F, q, m))


@settings(max_examples=30)
@given(st.data(), worlds_with_goals(n=4, min_obstacles=1, max_obstacles=4))
def test_rows_match_near_and_on_boundaries(data, wgk):
    w, goals, ks = wgk
    F = NavigationFunctions(w, goals, ks)
    q = data.draw(free_points(w, 4))
    c, r = w.centers[0], w.radii[0]
    u = (q[0] - c) / np.hypot(*(q[0] - c))
    eps = data.draw(st.sampled_from([0.0, 1e-12, 1e-9, 1e-6]))
    q[0] = c + (r + eps * r) * u  # at / next to obstacle 0
    c0, R0 = np.asarray(w.boundary.center), w.boundary.radius
    q[1] = c0 + (R0 * (1 - eps)) * np.array([1.0, 0.0])  # at / inside the rim
    q[2] = c0 + 2 * R0  # outside: NaN
    for m in METHODS:
        _same(getattr(F, m)(q), _rows(F, q, m))
    assert np.isnan(F.psi(q)[2]) and np.all(np.isnan(F.direction(q)[2]))


def test_large_k_and_goal_row():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-3, 4], 1.5)])
    F = NavigationFunctions(w, [[-5, 0], [0, -6], [5, 5]], [1000.0, 1.0, 57.3])
    q = np.array([[-5.0, 0.0], [4.5, 0.0], [9.999999999, 0.0]])
    d = F.direction(q)
    assert d[0].tolist() == [0.0, 0.0]
    assert np.allclose(np.hypot(*d[1:].T), 1.0)
    assert F.psi(q)[0] == -np.inf
    for m in METHODS:
        _same(getattr(F, m)(q), _rows(F, q, m))


def test_container_protocol():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    F = NavigationFunctions(w, [[-5, 0], [0, 5], [0, -5]], 4)
    assert len(F) == 3 and F.ks.tolist() == [4.0] * 3
    assert isinstance(F[0], NavigationFunction) and F[0] is F[0]
    assert F[-1].goal.tolist() == [0.0, -5.0]
    assert len(F[1:]) == 2 and F[1:].goals.tolist() == [[0.0, 5.0], [0.0, -5.0]]
    assert [f.goal.tolist() for f in F] == F.goals.tolist()
    assert F.world is w
    with pytest.raises(IndexError):
        F[3]
    G = NavigationFunctions.from_functions(list(F))
    assert G.goals.tolist() == F.goals.tolist() and G[1] is F[1]
    assert not F.goals.flags.writeable and not F.ks.flags.writeable


def test_bad_input():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    with pytest.raises(InvalidWorldError, match=r"goals\[1\]"):
        NavigationFunctions(w, [[-5, 0], [3, 0]], 2)
    with pytest.raises(ValueError, match="ks"):
        NavigationFunctions(w, [[-5, 0], [0, 5]], [1, 2, 3])
    with pytest.raises(ValueError, match="positive"):
        NavigationFunctions(w, [[-5, 0]], [0.0])
    with pytest.raises(ValueError, match="goals"):
        NavigationFunctions(w, [1, 2, 3], 2)
    F = NavigationFunctions(w, [[-5, 0], [0, 5]], 2)
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        F.direction([[0, 0]])
    with pytest.raises(ValueError, match="one world"):
        NavigationFunctions.from_functions(
            [F[0], NavigationFunction(SphereWorld(Disk([0, 0], 9)), [0, 0], 1)]
        )


def test_empty_batch():
    w = SphereWorld(Disk([0, 0], 10))
    F = NavigationFunctions(w, np.zeros((0, 2)), 2.0)
    assert len(F) == 0 and F.direction(np.zeros((0, 2))).shape == (0, 2)
