"""Tests of analysis.potentials: gradients vs finite differences, and geometry.

The geometric facts tested are what holds, not Remarks 5.4/5.5 as stated:
range gradients opposite; LOS gradients parallel (same side) but not equal
in length; LOS and range directions perpendicular only while the link lies
along OL (paper mode) or while the closest point is interior (margin mode).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import (
    OcclusionLine,
    los_constraint,
    los_constraint_pairs,
    los_gradients,
    los_potential,
    obstacle_constraints,
    occlusion_line,
    range_constraint,
    range_gradients,
    range_potential,
)
from topo import Disk, Polygon, SphereWorld, World, line_of_sight
from topo._segments import segment_point_distance

coord = st.floats(-5, 5, allow_nan=False)
point = st.tuples(coord, coord).map(np.array)


def fd_grad(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite-difference gradient of scalar f at q (2,)."""
    e = np.eye(2) * h
    return np.array([(f(q + e[k]) - f(q - e[k])) / (2 * h) for k in range(2)])


def cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


# ------------------------------------------------------------------- range
def test_range_potential_values_and_shapes():
    assert range_potential([0, 0], [3, 4], 5.0) == 0.0  # d = rho: 0, continuous
    assert range_potential([0, 0], [3, 4], 4.0) == 9.0
    assert range_potential([0, 0], [0, 1], 4.0) == 0.0
    out = range_potential(np.zeros((3, 2)), [[6, 0], [0, 1], [0, 5]], 5.0)
    assert out.tolist() == [11.0, 0.0, 0.0]
    with pytest.raises(TypeError):
        range_potential([0, 0], [1, 1], [1.0])
    with pytest.raises(ValueError, match="rho_max"):
        range_potential([0, 0], [1, 1], -1.0)
    with pytest.raises(ValueError, match="finite"):
        range_potential([0, np.nan], [1, 1], 1.0)


@settings(max_examples=60)
@given(point, point, st.floats(0.5, 6))
def test_range_gradients_fd_and_opposite(qi, qj, rho):
    d = np.hypot(*(qj - qi))
    gi, gj = range_gradients(qi, qj, rho)
    assert np.array_equal(gi, -gj)  # Remark 5.5 holds exactly
    if abs(d - rho) < 1e-3:
        return  # the kink
    fi = fd_grad(lambda q: range_potential(q, qj, rho), qi)
    fj = fd_grad(lambda q: range_potential(qi, q, rho), qj)
    assert np.allclose(gi, fi, atol=1e-5)
    assert np.allclose(gj, fj, atol=1e-5)


# --------------------------------------------------------------------- LOS
def test_occlusion_line_and_potential():
    ol = occlusion_line([1.0, 1.0], [4.0, 5.0])
    assert np.allclose(ol.direction, [0.6, 0.8])
    # distance of (4, 1) to the line through (1,1) along (0.6, 0.8): 2.4
    assert np.isclose(los_potential([4.0, 1.0], [0, 0], ol, False), 2.4**2)
    assert los_potential([4.0, 1.0], [0, 0], ol, True) == 0.0
    # degenerate OL (zero-length link) is the point
    ol0 = occlusion_line([1.0, 1.0], [1.0, 1.0])
    assert ol0.direction.tolist() == [0.0, 0.0]
    assert los_potential([4.0, 5.0], [0, 0], ol0, False) == 25.0
    # batched with per-link has_los
    ols = occlusion_line([[0.0, 0], [0, 0]], [[1.0, 0], [0, 1]])
    phi = los_potential([[0.0, 2], [3, 0]], [[1.0, 2], [3, 1]], ols, [False, True])
    assert phi.tolist() == [4.0, 0.0]
    with pytest.raises(ValueError, match="has_los"):
        los_potential([[0.0, 2], [3, 0]], [[1.0, 2], [3, 1]], ols, [False] * 3)


@st.composite
def occluded_pairs(draw):
    """A link along OL, then both robots moved by random displacements."""
    p = draw(point)
    th = draw(st.floats(-np.pi, np.pi))
    L = draw(st.floats(0.5, 5))
    t = np.array([np.cos(th), np.sin(th)])
    qi = p + draw(point) * 0.3
    qj = p + L * t + draw(point) * 0.3
    return OcclusionLine(p, t), qi, qj


@settings(max_examples=60)
@given(occluded_pairs())
def test_los_gradients_fd_and_parallel(case):
    ol, qi, qj = case
    gi, gj = los_gradients(qi, qj, ol, False)
    fi = fd_grad(lambda q: los_potential(q, qj, ol, False), qi)
    fj = fd_grad(lambda q: los_potential(q, qi, ol, False), qj)  # phi_ji
    assert np.allclose(gi, fi, atol=1e-5)
    assert np.allclose(gj, fj, atol=1e-5)
    # both along OL's normal: parallel, |g| = 2 * distance to OL
    m = np.array([-ol.direction[1], ol.direction[0]])
    assert abs(cross(gi, m)) <= 1e-12 * (1 + np.hypot(*gi))
    assert abs(cross(gj, m)) <= 1e-12 * (1 + np.hypot(*gj))
    assert np.isclose(np.hypot(*gi) ** 2 / 4, los_potential(qi, qj, ol, False))
    # zero while LOS holds
    assert not np.any(los_gradients(qi, qj, ol, True)[0])


def test_los_gradients_same_side_not_equal():
    # OL the x-axis; the link swung into a disk above it: robot i moved up
    # by 0.6, robot j by 0.2 -> same direction, lengths 1.2 and 0.4
    ol = occlusion_line([-4.0, 0.0], [4.0, 0.0])
    w = SphereWorld(Disk([0, 0], 20), [Disk([0, 1.1], 1.0)])
    qi, qj = np.array([-4.0, 0.6]), np.array([4.0, 0.2])
    assert line_of_sight(w, [-4.0, 0.0], [4.0, 0.0])
    assert not line_of_sight(w, qi, qj)
    gi, gj = los_gradients(qi, qj, ol, False)
    assert np.allclose(gi, [0, 1.2]) and np.allclose(gj, [0, 0.4])
    assert gi @ gj > 0 and not np.allclose(gi, gj)  # Remark 5.5 is looser


def test_remark_5_4_perpendicular_only_along_ol():
    ol = occlusion_line([-4.0, 0.0], [4.0, 0.0])
    rho = 7.0
    # link translated off OL (parallel to it): perpendicular
    qi, qj = np.array([-4.0, 0.5]), np.array([4.0, 0.5])
    r = range_gradients(qi, qj, rho)[0]
    g = los_gradients(qi, qj, ol, False)[0]
    assert np.any(r) and np.any(g) and abs(r @ g) < 1e-12
    # link turned: both non-zero but not perpendicular
    qi, qj = np.array([-4.0, 0.8]), np.array([4.0, 0.2])
    r = range_gradients(qi, qj, rho)[0]
    g = los_gradients(qi, qj, ol, False)[0]
    cosang = (r @ g) / np.hypot(*r) / np.hypot(*g)
    assert np.any(r) and np.any(g) and abs(cosang) > 0.05


# ---------------------------------------------------------- margin mode
def test_range_constraint():
    act, vi, vj = range_constraint([[0.0, 0], [0, 0]], [[0.0, 2.95], [0, 1]], 3.0, 0.1)
    assert act.tolist() == [True, False]
    assert vi.tolist() == [[0.0, 2.95], [0.0, 0.0]]
    assert np.array_equal(vj[0], -vi[0])
    # first order: velocities satisfying both half-planes do not grow d
    rng = np.random.default_rng(1)
    for _ in range(100):
        ui, uj = rng.normal(size=(2, 2))
        ui = ui if ui @ vi[0] >= 0 else -ui
        uj = uj if uj @ vj[0] >= 0 else -uj
        qi, qj = np.array([0.0, 0]), np.array([0.0, 2.95])
        rate = (qj - qi) @ (uj - ui)  # d/dt of d^2 / 2
        assert rate <= 1e-12
    with pytest.raises(ValueError, match="margin"):
        range_constraint([0, 0], [1, 1], 3.0, -0.1)


def _disk_world():
    return SphereWorld(
        Disk([0, 0], 20), [Disk([0, 0], 1.0), Disk([3.0, 0.5], 0.7), Disk([-3, 2], 0.5)]
    )


@st.composite
def links_near(draw):
    """A link whose segment passes near the unit disk at the origin."""
    th = draw(st.floats(-np.pi, np.pi))
    off = draw(st.floats(1.001, 1.3))
    n = np.array([np.cos(th), np.sin(th)])
    t = np.array([-n[1], n[0]])
    a = draw(st.floats(-3, 1.5))
    b = draw(st.floats(-1.5, 3))
    qi = off * n + a * t
    qj = off * n + (a + max(b - a, 0.2) if b > a else a + 0.2) * t
    return qi, qj


@settings(max_examples=60)
@given(links_near())
def test_los_constraint_fd_and_geometry(link):
    w = _disk_world()
    qi, qj = link
    act, vi, vj, ob = los_constraint(w, qi, qj, 0.5)
    c, r = w.disk_centers[0], w.disk_radii[0]

    def clear(a, b):
        return segment_point_distance(a, b, c) - r

    if ob != 0:
        return  # another disk was nearer
    assert act
    assert np.allclose(vi, fd_grad(lambda q: clear(q, qj), qi), atol=1e-5)
    assert np.allclose(vj, fd_grad(lambda q: clear(qi, q), qj), atol=1e-5)
    # parallel, same direction, lengths (1 - s) and s summing to 1
    assert abs(cross(vi, vj)) < 1e-12 and vi @ vj >= 0
    assert np.isclose(np.hypot(*vi) + np.hypot(*vj), 1.0)
    # perpendicular to the range vector iff the closest point is interior
    rv = range_constraint(qi, qj, 1e-3, 0.0)[1]
    assert np.array_equal(rv, qj - qi)
    s = np.hypot(*vj)
    if 1e-9 < s < 1 - 1e-9:
        assert abs(rv @ vi) < 1e-9 * np.hypot(*rv)


def test_los_constraint_endpoint_not_perpendicular():
    w = _disk_world()
    qi, qj = np.array([1.2, 0.0]), np.array([2.0, -1.5])  # closest point: qi
    act, vi, vj, ob = los_constraint(w, qi, qj, 0.5)
    assert act and ob == 0 and np.allclose(vi, [1, 0]) and not np.any(vj)
    assert abs((qj - qi) @ vi) > 0.1


def test_los_constraint_pairs_miss_nothing():
    rng = np.random.default_rng(5)
    w = _disk_world()
    a = rng.uniform(-5, 5, (400, 2))
    b = a + rng.normal(size=(400, 2)) * 2
    k, o, c, vi, vj = los_constraint_pairs(w, a, b, 0.3)
    dense = segment_point_distance(a[:, None], b[:, None], w.disk_centers[None])
    dense -= w.disk_radii[None]
    rows, cols = np.nonzero(dense <= 0.3)
    assert sorted(zip(rows.tolist(), cols.tolist(), strict=True)) == list(
        zip(k.tolist(), o.tolist(), strict=True)
    )
    assert np.allclose(c, dense[k, o])
    # nearest obstacle per link
    act, _, _, ob = los_constraint(w, a, b, 0.3)
    near = dense.min(axis=1) <= 0.3
    assert np.array_equal(act, near)
    assert np.array_equal(ob[near], dense[near].argmin(axis=1))
    assert np.all(ob[~near] == -1)


def test_los_constraint_polygon_fd():
    sq = Polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    w = World(Disk([0, 0], 20), [sq])
    qi, qj = np.array([-3.0, 1.2]), np.array([0.5, 1.1])
    act, vi, vj, ob = los_constraint(w, qi, qj, 0.5)

    def clear(a, b):
        return shapely.distance(shapely.LineString([a, b]), sq.geometry)

    assert act and ob == 0
    assert np.allclose(vi, fd_grad(lambda q: clear(q, qj), qi), atol=1e-5)
    assert np.allclose(vj, fd_grad(lambda q: clear(qi, q), qj), atol=1e-5)


def test_los_constraint_through_centre_and_empty():
    w = _disk_world()
    act, vi, vj, ob = los_constraint(w, [-2.0, 0.0], [0.5, 0.0], 0.1)
    assert act and ob == 0 and np.allclose(vi + vj, [0, 1])  # left normal
    act, vi, vj, ob = los_constraint(
        SphereWorld(Disk([0, 0], 5)), [[0.0, 0]], [[1.0, 0]], 0.1
    )
    assert act.tolist() == [False] and ob.tolist() == [-1]


def test_obstacle_constraints():
    w = _disk_world()
    N, mask = obstacle_constraints(w, [[0.0, 1.05], [0, 19.99], [10, 10]], 0.1)
    assert mask.tolist() == [
        [True, False, False, False],
        [False, False, False, True],
        [False, False, False, False],
    ]
    assert np.allclose(N[0, 0], [0, 1]) and np.allclose(N[1, 3], [0, -1])
    assert not np.any(N[~mask])
    sq = Polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    N, mask = obstacle_constraints(World(Disk([0, 0], 20), [sq]), [1.05, 0.0], 0.1)
    assert mask.tolist() == [True, False] and np.allclose(N[0], [1, 0])
