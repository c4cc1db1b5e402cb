"""Tests for topo.events: exact first-failure times of links over a step.

Oracle: an independent margin evaluated with shapely (segment-point distance
for disks, dense in-polygon sampling for polygons) on a fine time grid, plus
closed-form and mpmath reference times for degenerate cases.
"""

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import shapely
from hypothesis import event, given
from hypothesis import strategies as st

from topo import (
    Disk,
    Polygon,
    SphereWorld,
    World,
    comm_graph,
    line_of_sight,
    link_broken_during,
    links_broken_during,
)

from .test_links import exact_los, worlds

TOL = 1e-9  # depth an independent oracle must see to call a failure "deep"
GRID = np.linspace(0.0, 1.0, 801)
LAM = np.linspace(0.0, 1.0, 101)


def oracle_margin(world, p, q, rho):
    """Margin at many instants: p, q (T, 2).  < 0 fails, >= 0 holds.

    Disk and range/workspace parts are signed distances; a polygon
    contributes -(depth of the deepest sampled segment point inside it).
    """
    m = rho - np.hypot(*(q - p).T)
    c0, R = world.boundary.center, world.boundary.radius
    m = np.minimum(m, R - np.hypot(*(p - c0).T))
    m = np.minimum(m, R - np.hypot(*(q - c0).T))
    same = np.sum((q - p) ** 2, axis=1) == 0  # GEOS needs points here
    segs = np.empty(len(p), dtype=object)
    segs[~same] = shapely.linestrings(np.stack([p[~same], q[~same]], axis=1))
    segs[same] = shapely.points(p[same])
    for ob in world.obstacles:
        if isinstance(ob, Disk):
            m = np.minimum(
                m, shapely.distance(segs, shapely.Point(ob.center)) - ob.radius
            )
        else:
            pts = p[:, None] + LAM[None, :, None] * (q - p)[:, None]
            flat = pts.reshape(-1, 2)
            inside = shapely.contains_xy(ob.geometry, flat[:, 0], flat[:, 1])
            depth = np.zeros(len(flat))
            g = shapely.points(flat[inside])
            depth[inside] = shapely.distance(g, ob.geometry.exterior)
            m = np.minimum(m, -depth.reshape(len(p), -1).max(axis=1))
    return m


def exact_fails(world, p, q, rho):
    """Exact (rational) link failure at one instant: range or line of sight."""
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    return dx * dx + dy * dy > Fraction(rho) ** 2 or not exact_los(world, p, q)[0]


def positions(qi0, qi1, qj0, qj1, t):
    t = np.asarray(t, float)[:, None]
    qi0, qi1, qj0, qj1 = map(np.asarray, (qi0, qi1, qj0, qj1))
    return qi0 + t * (qi1 - qi0), qj0 + t * (qj1 - qj0)


def check_against_oracle(world, qi0, qi1, qj0, qj1, rho):
    t_star = link_broken_during(world, qi0, qi1, qj0, qj1, rho)
    p, q = positions(qi0, qi1, qj0, qj1, GRID)
    m = oracle_margin(world, p, q, rho)
    deep = np.nonzero(m < -TOL)[0]
    if deep.size:  # sampling finds a break: it must not be missed
        assert t_star is not None
        assert t_star <= GRID[deep[0]] + 1e-12
    if t_star is not None:
        assert 0.0 <= t_star < 1.0
        # no deep failure strictly before t*
        before = GRID < t_star - 1e-12
        assert np.all(m[before] >= -TOL)
        # a fine refinement after t* finds the failure (exact rational
        # oracle: a corner entry is too thin for the sampled margin)
        after = t_star + np.concatenate([[0.0], np.logspace(-11, -6, 12)])
        after = after[after <= 1.0]
        pa, qa = positions(qi0, qi1, qj0, qj1, after)
        assert any(exact_fails(world, x, y, rho) for x, y in zip(pa, qa, strict=True))
    else:
        assert np.all(m >= -TOL)
    event("holds" if t_star is None else ("t*=0" if t_star == 0 else "0<t*<1"))
    return t_star


coord = st.floats(-9.0, 9.0)
pt = st.tuples(coord, coord)
small = st.tuples(st.floats(-4.0, 4.0), st.floats(-4.0, 4.0))


@given(worlds(), pt, small, pt, small, st.floats(1.0, 16.0))
def test_link_broken_during_vs_dense_sampling(world, a, da, b, db, rho):
    qi0, qj0 = np.array(a), np.array(b)
    check_against_oracle(world, qi0, qi0 + da, qj0, qj0 + db, rho)


@given(worlds(polygons=False, max_obstacles=8), pt, small, small, st.floats(1, 3))
def test_short_links_near_disks(world, a, da, off, rho):
    """Short links next to obstacles: many tangencies and entries."""
    qi0 = np.array(a)
    qj0 = qi0 + np.array(off) / 4
    check_against_oracle(world, qi0, qi0 + da, qj0, qj0 + np.array(da)[::-1], rho)


@given(
    worlds(),
    st.lists(st.tuples(pt, small, pt, small), min_size=1, max_size=12),
    st.floats(1.0, 16.0),
)
def test_rows_are_independent_and_t0_agrees(world, links, rho):
    A = np.array([lk[0] for lk in links])
    dA = np.array([lk[1] for lk in links])
    B = np.array([lk[2] for lk in links])
    dB = np.array([lk[3] for lk in links])
    T = links_broken_during(world, A, A + dA, B, B + dB, rho)
    assert T.shape == (len(links),)
    # a row's answer does not depend on the other rows (reverse the batch)
    R = links_broken_during(
        world, A[::-1], (A + dA)[::-1], B[::-1], (B + dB)[::-1], rho
    )
    np.testing.assert_array_equal(R[::-1], T)
    # failure at t = 0 exactly when comm_graph/line_of_sight say so
    holds0 = line_of_sight(world, A, B) & (np.hypot(*(B - A).T) <= rho)
    assert np.all((T == 0) | holds0)
    assert np.all(T[~holds0] == 0)


def test_bad_shape_names_the_argument():
    w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    three = np.zeros((3, 2)) + [[-5, 2]]
    with pytest.raises(ValueError, match=r"^Qj1: expected .*\(3, 2\) like Qi0"):
        links_broken_during(w, three, three, three, np.zeros((2, 2)), 8.0)
    with pytest.raises(ValueError, match=r"^Qi1: expected shape"):
        links_broken_during(w, three, np.zeros(3), three, three, 8.0)
    assert links_broken_during(w, [-5, 2], three, [5, 2], [5, 2], 20.0).shape == (3,)


# ------------------------------------------------------------- degenerate
W1 = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])


def test_segment_sliding_along_tangent_holds():
    assert link_broken_during(W1, [-3, 1], [3, 1], [-2, 1], [4, 1], 20) is None
    # rotated coordinates: rounding noise must not count as a break
    th = 0.7
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    pts = [R @ np.array(v, float) for v in ([-3, 1], [3, 1], [-2, 1], [4, 1])]
    assert link_broken_during(W1, *pts, 20) is None


def test_tangency_without_crossing_double_root_holds():
    # endpoint passes the disk tangentially (double root of |p - c|^2 - r^2)
    assert link_broken_during(W1, [-1, 1], [1, 1], [-1, 3], [1, 3], 20) is None
    # zero-length segment touching the disk at t = 1/2
    assert link_broken_during(W1, [-1, 1], [1, 1], [-1, 1], [1, 1], 20) is None
    # touching exactly at t = 1 is not a failure within the step
    assert link_broken_during(W1, [2, 0], [1, 0], [5, 0], [5, 0], 20) is None


def test_robot_moving_along_segment_line():
    # p slides along the segment's own line into the disk: |p| = 1 at t = 1/6
    t = link_broken_during(W1, [2, 0], [-4, 0], [5, 0], [5, 0], 20)
    assert t == pytest.approx(1 / 6, abs=1e-14)
    # sliding away along the line: holds
    assert link_broken_during(W1, [2, 0], [4, 0], [5, 0], [8, 0], 20) is None


SQUARE = World(Disk([0, 0], 10), [Polygon([[3, 3], [5, 3], [5, 5], [3, 5]])])


def test_polygon_onsets_are_snapped_to_exact_candidates():
    # the segment lies along the edge x = 3 at t = 0 and slides into the square
    t = link_broken_during(SQUARE, [3, 0], [3.5, 0], [3, 6], [3.5, 6], 20)
    assert t == 0.0 and math.copysign(1.0, t) == 1.0
    # an endpoint crosses the vertex (3, 3) at t = 1/2
    assert link_broken_during(SQUARE, [2, 2], [4, 4], [0, 0], [0, 0], 20) == 0.5
    # a zero-length link enters through the vertex at t = 1/4
    assert link_broken_during(SQUARE, [2, 2], [6, 6], [2, 2], [6, 6], 20) == 0.25


def test_range_failure_right_at_start_is_positive_zero():
    # the link is exactly at range at t = 0 and is stretched at once
    w = World(Disk([0, 0], 10), [])
    t = link_broken_during(w, [0, 5], [0, 5], [3, 5], [4, 5], 3)
    assert t == 0.0 and math.copysign(1.0, t) == 1.0


def test_zero_length_segments_and_crossing_robots():
    # coincident robots moving through the disk: enter at x = -1, t = 1/3
    t = link_broken_during(W1, [-3, 0], [3, 0], [-3, 0], [3, 0], 20)
    assert t == pytest.approx(1 / 3, abs=1e-14)
    # robots swap places above the disk: segment degenerates at t = 1/2
    assert link_broken_during(W1, [-2, 3], [2, 3], [2, 3], [-2, 3], 20) is None
    # ...and below y = 1 the degenerate instant is fine but the start fails
    assert link_broken_during(W1, [-2, 0.5], [2, 0.5], [2, 0.5], [-2, 0.5], 20) == 0


def test_endpoint_on_boundary():
    # fixed on the boundary, other end moving outward: holds
    assert link_broken_during(W1, [1, 0], [1, 0], [4, 0], [4, 3], 20) is None
    # fixed on the boundary, other end swinging past the tangent: fails when
    # the direction from (1, 0) turns inward, i.e. when q crosses x = 1
    # (a grazing entry: the margin leaves 0 quadratically, double root)
    t = link_broken_during(W1, [1, 0], [1, 0], [4, 2], [-2, 2], 20)
    assert t == pytest.approx(0.5, abs=1e-7)


def test_range_events_exact():
    w = World(Disk([0, 0], 100))
    # exactly at rho_max, translating in parallel: holds
    assert link_broken_during(w, [0, 0], [5, 5], [3, 4], [8, 9], 5.0) is None
    # at rho_max and separating: fails at 0; approaching: holds
    assert link_broken_during(w, [0, 0], [0, 0], [3, 4], [6, 8], 5.0) == 0.0
    assert link_broken_during(w, [0, 0], [0, 0], [3, 4], [0.3, 0.4], 5.0) is None
    # generic: compare with an mpmath root of |d(t)|^2 = rho^2
    qi0, qi1, qj0, qj1 = [0.1, 0.2], [-1.3, 0.7], [1.0, -0.4], [3.9, 2.2]
    rho = 3.3
    t = link_broken_during(w, qi0, qi1, qj0, qj1, rho)
    mpmath.mp.dps = 40
    d0 = [mpmath.mpf(qj0[k]) - mpmath.mpf(qi0[k]) for k in range(2)]
    dw = [
        (mpmath.mpf(qj1[k]) - mpmath.mpf(qj0[k]))
        - (mpmath.mpf(qi1[k]) - mpmath.mpf(qi0[k]))
        for k in range(2)
    ]
    g = lambda s: sum((d0[k] + s * dw[k]) ** 2 for k in range(2)) - mpmath.mpf(rho) ** 2  # noqa: E731
    ref = mpmath.findroot(g, t)
    assert abs(float(ref) - t) < 1e-13


def test_disk_event_matches_mpmath():
    """A segment translating and rotating into a disk: compare with mpmath."""
    w = SphereWorld(Disk([0, 0], 20), [Disk([0.3, -0.2], 1.1)])
    qi0, qi1, qj0, qj1 = [-4.0, 3.0], [-3.0, 0.0], [5.0, 2.5], [4.0, 1.5]
    t = link_broken_during(w, qi0, qi1, qj0, qj1, 30)
    assert t is not None and 0 < t < 1
    mpmath.mp.dps = 40
    c = [mpmath.mpf(0.3), mpmath.mpf(-0.2)]

    def margin(s):
        p = [
            mpmath.mpf(qi0[k]) + s * (mpmath.mpf(qi1[k]) - mpmath.mpf(qi0[k]))
            for k in range(2)
        ]
        q = [
            mpmath.mpf(qj0[k]) + s * (mpmath.mpf(qj1[k]) - mpmath.mpf(qj0[k]))
            for k in range(2)
        ]
        d = [q[k] - p[k] for k in range(2)]
        w_ = [c[k] - p[k] for k in range(2)]
        return abs(d[0] * w_[1] - d[1] * w_[0]) / mpmath.sqrt(
            d[0] ** 2 + d[1] ** 2
        ) - mpmath.mpf(1.1)

    ref = mpmath.findroot(margin, t)
    assert abs(float(ref) - t) < 1e-12


def test_swept_region_is_not_the_quadrilateral():
    # the endpoints' convex hull covers (1, 0) but no moving segment does
    w_out = SphereWorld(Disk([0, 0], 10), [Disk([1, 0], 0.2)])
    assert link_broken_during(w_out, [-2, 2], [2, 2], [1, -2], [-1, -2], 20) is None
    w_in = SphereWorld(Disk([0, 0], 10), [Disk([0.3, 0], 0.1)])
    t = link_broken_during(w_in, [-2, 2], [2, 2], [1, -2], [-1, -2], 20)
    assert t is not None and 0 < t < 1
    poly_out = World(
        Disk([0, 0], 10), [Polygon([[0.9, -0.1], [1.1, -0.1], [1.0, 0.1]])]
    )
    assert link_broken_during(poly_out, [-2, 2], [2, 2], [1, -2], [-1, -2], 20) is None


def test_polygon_vertex_crossing_and_edge_events():
    tri = World(Disk([0, 0], 10), [Polygon([[-1, -1], [1, -1], [0, 1]])])
    # a horizontal segment comes down onto the apex (0, 1) at t = 1/2
    t = link_broken_during(tri, [-3, 2], [-3, 0], [3, 2], [3, 0], 20)
    assert t == pytest.approx(0.5, abs=1e-15)
    # ... moving up it lies along the bottom edge at t = 1/4, enters after
    t = link_broken_during(tri, [-3, -2], [-3, 2], [3, -2], [3, 2], 20)
    assert t == pytest.approx(0.25, abs=1e-15)
    # apex exactly on the segment at t = 0, moving away: holds
    assert link_broken_during(tri, [-3, 1], [-3, 2], [3, 1], [3, 2], 20) is None
    # an endpoint entering through an edge (robot along its own line)
    sq = World(Disk([0, 0], 10), [Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])])
    t = link_broken_during(sq, [-1, 0.5], [1, 0.5], [-2, 0.5], [-2, 0.5], 20)
    assert t == pytest.approx(0.5, abs=1e-15)


def test_workspace_exit_is_a_failure():
    w = World(Disk([0, 0], 10))
    t = link_broken_during(w, [8, 0], [12, 0], [7, 0], [7, 0], 20)
    assert t == pytest.approx(0.5, abs=1e-14)


def test_consistent_with_comm_graph_along_a_step():
    """Links of comm_graph at t=0 hold on [0, t*) by comm_graph at sampled t."""
    rng = np.random.default_rng(3)
    w = SphereWorld(Disk([0, 0], 10), [Disk([2, 2], 1.0), Disk([-3, -1], 1.5)])
    q0 = rng.uniform(-6, 6, (20, 2))
    q0 = q0[w.contains(q0)]
    q1 = q0 + rng.normal(0, 0.7, q0.shape)
    G = comm_graph(w, q0, 5.0)
    E = np.array(sorted(G.edges))
    T = links_broken_during(w, q0[E[:, 0]], q1[E[:, 0]], q0[E[:, 1]], q1[E[:, 1]], 5.0)
    assert np.all(np.isnan(T) | (T > 0))
    for s in np.linspace(0, 1, 41):
        Gs = comm_graph(w, q0 + s * (q1 - q0), 5.0)
        for (i, j), t in zip(E, T, strict=True):
            if np.isnan(t) or s < t - 1e-9:
                assert Gs.has_edge(i, j)


def test_validation():
    with pytest.raises(TypeError):
        links_broken_during(W1, [0, 0], [0, 0], [1, 1], [1, 1], [1.0, 2.0])
    with pytest.raises(ValueError):
        links_broken_during(W1, [0, 0], [0, 0], [1, 1], [1, 1], -1.0)
    with pytest.raises(ValueError):
        link_broken_during(W1, [[0, 0]], [0, 0], [1, 1], [1, 1], 1.0)
    assert links_broken_during(
        W1, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), 1.0
    ).shape == (0,)


def test_touching_at_start_then_entering_fails_at_zero():
    # tangent at t = 0, the line tilts into the disk right away
    t = link_broken_during(W1, [-3, 1], [-1, 1], [3, 1], [3, -1], 20)
    assert t == 0.0
    # tangent at t = 0 and moving away: holds
    assert link_broken_during(W1, [-3, 1], [-3, 2], [3, 1], [3, 2], 20) is None


@pytest.mark.parametrize("depth", [1e-3, 1e-6, 1e-9])
def test_shallow_penetration_found(depth):
    # a horizontal segment descends to y = 1 - depth at t = 1
    t = link_broken_during(W1, [-3, 2], [-3, 1 - depth], [3, 2], [3, 1 - depth], 20)
    assert t == pytest.approx(1 / (1 + depth), abs=1e-12)


def test_penetration_below_eps_counts_as_tangency():
    depth = 1e-14  # < EVENT_EPS * (1 + R) = 1.1e-11
    assert (
        link_broken_during(W1, [-3, 2], [-3, 1 - depth], [3, 2], [3, 1 - depth], 20)
        is None
    )


@given(worlds(), pt, small, pt, small, st.floats(1.0, 16.0))
def test_restriction_to_sub_steps(world, a, da, b, db, rho):
    """Cutting the step at s: holds on [0, s] for s < t*, and for s > t* the
    rescaled failure time is t* / s."""
    qi0, qj0 = np.array(a), np.array(b)
    qi1, qj1 = qi0 + np.array(da), qj0 + np.array(db)
    t = link_broken_during(world, qi0, qi1, qj0, qj1, rho)
    if t is None:
        for s in (0.3, 0.7):
            pi, pj = positions(qi0, qi1, qj0, qj1, [s])
            assert link_broken_during(world, qi0, pi[0], qj0, pj[0], rho) is None
        event("holds")
        return
    if t > 1e-3:
        s = t * (1 - 1e-3)
        pi, pj = positions(qi0, qi1, qj0, qj1, [s])
        assert link_broken_during(world, qi0, pi[0], qj0, pj[0], rho) is None
        event("sub-step before t*")
    s = t + 0.5 * (1 - t)
    pi, pj = positions(qi0, qi1, qj0, qj1, [s])
    t2 = link_broken_during(world, qi0, pi[0], qj0, pj[0], rho)
    assert t2 is not None and t2 * s == pytest.approx(t, abs=1e-6)


@given(
    st.floats(0, 2 * np.pi),
    st.floats(0.3, 3.0),
    st.floats(-4, 4),
    st.floats(0.5, 4),
    st.floats(-3, 3),
    st.floats(1e-4, 1.0),
)
def test_random_tangent_configurations(theta, r, s0, length, slide, depth):
    """Sliding along a tangent line holds (rounding < EVENT_EPS); coming in
    perpendicularly, the failure time is where the line reaches the disk."""
    c = np.array([0.5, -0.25])
    w = SphereWorld(Disk([0, 0], 20), [Disk(c, r)])
    n = np.array([np.cos(theta), np.sin(theta)])  # outward normal
    tg = np.array([-n[1], n[0]])
    touch = c + r * n
    a, b = touch + s0 * tg, touch + (s0 + length) * tg
    # slide along the tangent line: holds -- unless rounding already puts the
    # start a hair inside, which t = 0 judges exactly (like line_of_sight)
    t = link_broken_during(w, a, a + slide * tg, b, b + slide * tg, 50)
    assert t == (None if line_of_sight(w, a, b) else 0.0)
    event("tangent start exact" if t is None else "tangent start rounds inside")
    # start 1 away along the normal, end `depth` inside: crosses at 1/(1+depth)
    # if the segment covers the touching point, else possibly later or never
    h = 1.0 + depth
    t = link_broken_during(w, a + n, a + n - h * n, b + n, b + n - h * n, 50)
    if s0 < -1e-6 and s0 + length > 1e-6:
        assert t == pytest.approx(1 / h, abs=1e-9)
    elif t is not None:
        assert t >= 1 / h - 1e-9
