"""Tests for topo.worlds: contains/clearance vs brute force, validation errors."""

import math
from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st

from topo import (
    Disk,
    InvalidWorldError,
    Polygon,
    SphereWorld,
    SwarmlinkError,
    World,
    circle_sign,
    line_of_sight,
)

from .test_links import _orient, exact_point_in_open_polygon, worlds

coord = st.floats(-11.0, 11.0)
pts_st = st.lists(st.tuples(coord, coord), min_size=1, max_size=30)


def _seg_dist(p, a, b):
    """Point-segment distance by a plain Python loop formula."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    L2 = dx * dx + dy * dy
    s = (
        0.0
        if L2 == 0
        else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / L2))
    )
    return math.hypot(p[0] - a[0] - s * dx, p[1] - a[1] - s * dy)


def brute_clearance(world, p):
    """Signed distance to the nearest boundary, one obstacle at a time."""
    c0 = world.boundary.center
    best = world.boundary.radius - math.hypot(p[0] - c0[0], p[1] - c0[1])
    for ob in world.obstacles:
        if isinstance(ob, Disk):
            d = math.hypot(p[0] - ob.center[0], p[1] - ob.center[1]) - ob.radius
        else:
            V = ob.vertices.tolist()
            d = min(_seg_dist(p, V[k], V[(k + 1) % len(V)]) for k in range(len(V)))
            if exact_point_in_open_polygon(*p, [tuple(v) for v in V]):
                d = -d
        best = min(best, d)
    return best


@given(worlds(), pts_st)
def test_clearance_matches_brute_force(world, pts):
    P = np.array(pts)
    got = world.clearance(P)
    want = np.array([brute_clearance(world, p) for p in pts])
    np.testing.assert_allclose(got, want, atol=1e-12, rtol=0)
    assert world.clearance(P[0]) == pytest.approx(want[0], abs=1e-12)
    assert isinstance(world.clearance(P[0]), float)


def brute_obstacle_distance(ob, p):
    """Signed distance of ``p`` to one obstacle (negative inside)."""
    if isinstance(ob, Disk):
        return math.hypot(p[0] - ob.center[0], p[1] - ob.center[1]) - ob.radius
    V = ob.vertices.tolist()
    d = min(_seg_dist(p, V[k], V[(k + 1) % len(V)]) for k in range(len(V)))
    return -d if exact_point_in_open_polygon(*p, [tuple(v) for v in V]) else d


@given(worlds(), pts_st)
def test_obstacle_distances_match_brute_force_and_clearance(world, pts):
    P = np.array(pts)
    got = world.obstacle_distances(P)
    assert got.shape == (len(P), world.n_obstacles)
    want = np.array(
        [[brute_obstacle_distance(ob, p) for ob in world.obstacles] for p in pts]
    ).reshape(len(P), world.n_obstacles)
    np.testing.assert_allclose(got, want, atol=1e-12, rtol=0)
    # the sign is the exact predicate: a point is free iff all are positive
    ws = world.boundary.radius - np.hypot(*(P - world.boundary.center).T)
    free = (got > 0).all(axis=1) & (
        circle_sign(P, world.boundary.center, [world.boundary.radius])[:, 0] < 0
    )
    assert np.array_equal(world.contains(P), free)
    if world.n_obstacles:
        assert np.array_equal(
            world.clearance(P), np.minimum(world.clearance(P), got.min(axis=1))
        )
        assert np.all(world.clearance(P) <= np.maximum(ws, 0) + 1e-12)
    assert world.obstacle_distances(P[0]).tolist() == got[0].tolist()


@given(worlds(), pts_st)
def test_contains_is_strict_positive_clearance(world, pts):
    P = np.array(pts)
    inside = world.contains(P)
    assert inside.dtype == bool and inside.shape == (len(P),)
    clear = np.array([brute_clearance(world, p) for p in pts])
    far = np.abs(clear) > 1e-9
    assert np.array_equal(inside[far], clear[far] > 0)
    assert world.contains(P[0]) == bool(inside[0])


def exact_circle_sign(p, c, r) -> int:
    """Sign of |p - c|^2 - r^2 in exact rational arithmetic."""
    F = Fraction
    e = (F(p[0]) - F(c[0])) ** 2 + (F(p[1]) - F(c[1])) ** 2 - F(r) ** 2
    return (e > 0) - (e < 0)


def exact_free_sign(world, p) -> int:
    """+1 strictly free, 0 on a boundary, -1 in an obstacle or outside: exact."""
    signs = [-exact_circle_sign(p, world.boundary.center, world.boundary.radius)]
    for ob in world.obstacles:
        if isinstance(ob, Disk):
            signs.append(exact_circle_sign(p, ob.center, ob.radius))
            continue
        V = [(Fraction(x), Fraction(y)) for x, y in ob.vertices.tolist()]
        px, py = Fraction(p[0]), Fraction(p[1])
        if exact_point_in_open_polygon(px, py, V):
            signs.append(-1)
            continue
        on = any(
            _orient(*V[k], *V[(k + 1) % len(V)], px, py) == 0
            and min(V[k][0], V[(k + 1) % len(V)][0]) <= px
            and px <= max(V[k][0], V[(k + 1) % len(V)][0])
            and min(V[k][1], V[(k + 1) % len(V)][1]) <= py
            and py <= max(V[k][1], V[(k + 1) % len(V)][1])
            for k in range(len(V))
        )
        signs.append(0 if on else 1)
    return min(signs)


angles = st.lists(st.floats(0, 2 * np.pi), min_size=1, max_size=12)


@given(worlds(), angles, st.lists(st.tuples(coord, coord), max_size=6))
def test_contains_and_clearance_sign_are_exact_on_circles(world, angs, extra):
    """Points placed on every circle (rounded: on, just inside or just outside
    exactly), plus polygon vertices and random points, against Fraction."""
    u = np.c_[np.cos(angs), np.sin(angs)]
    circles = [(world.boundary.center, world.boundary.radius)] + [
        (o.center, o.radius) for o in world.obstacles if isinstance(o, Disk)
    ]
    pts = [c + r * u for c, r in circles]
    pts += [o.vertices for o in world.polygons]
    pts.append(np.array(extra, dtype=float).reshape(-1, 2))
    pts = np.vstack(pts)
    expected = np.array([exact_free_sign(world, p) for p in pts])
    inside = world.contains(pts)
    clear = world.clearance(pts)
    assert np.array_equal(inside, expected > 0)
    assert np.array_equal(clear > 0, inside)
    assert np.array_equal(np.sign(clear), expected)
    assert np.array_equal(clear == 0, expected == 0)
    # a zero-length segment at p: line of sight iff p is in no open obstacle
    # and in the closed workspace
    los = line_of_sight(world, pts, pts)
    assert np.array_equal(los, expected >= 0)
    # circle_sign itself, against the oracle, for every circle
    for c, r in circles:
        got = circle_sign(pts, c, [r])[:, 0]
        assert got.tolist() == [exact_circle_sign(p, c, r) for p in pts]


def test_reported_disk_boundary_case():
    c, r = [0.3, -0.7], 1.3
    p = [0.1387953567954944, 0.5899663030518698]
    assert exact_circle_sign(p, c, r) == 1  # strictly free, exactly
    w = World(Disk([0, 0], 10), [Disk(c, r)])
    assert w.contains(p) and w.clearance(p) > 0 and line_of_sight(w, p, p)


def test_circle_sign_extreme_magnitudes():
    # underflowing squares and overflowing ones take the exact path
    pts = np.array([[1e-200, 0.0], [3e-200, 0.0], [1e300, 1e300], [2e-200, 0.0]])
    got = circle_sign(pts, [[0.0, 0.0]], [2e-200])[:, 0]
    assert got.tolist() == [exact_circle_sign(p, [0, 0], 2e-200) for p in pts]
    assert got.tolist() == [-1, 1, 1, 0]
    big = circle_sign([[1e300, 0.0], [0.0, 1e300]], [[0.0, 0.0]], [1e300])[:, 0]
    assert big.tolist() == [0, 0]


def test_non_finite_points_are_never_free():
    # NaN / inf coordinates: outside every circle, never free, no exception
    pts = np.array([[np.nan, 0.0], [0.0, np.inf], [-np.inf, np.nan], [1.0, 1.0]])
    got = circle_sign(pts, [[0.0, 0.0], [1.0, 1.0]], [5.0, 0.5])
    assert got[:3].tolist() == [[1, 1]] * 3 and got[3].tolist() == [-1, -1]
    w = World(Disk([0, 0], 10), [Disk([3, 0], 1)])
    assert w.contains(pts).tolist() == [False, False, False, True]
    cl = w.clearance(pts)
    assert np.isnan(cl[0]) and cl[1] == -np.inf and not cl[2] > 0 and cl[3] > 0


@given(worlds(), st.integers(0, 5), st.floats(0, 2 * np.pi))
def test_points_on_boundaries_are_not_free(world, k, ang):
    """Polygon vertices (and midpoints of axis-parallel edges) are exactly on a
    boundary: never free, clearance 0.  Points on circles are on them up to
    rounding: clearance ~ 0 and contains agrees with the sign of clearance."""
    R, c0 = world.boundary.radius, world.boundary.center
    u = np.array([np.cos(ang), np.sin(ang)])
    circ = [c0 + R * u] + [
        o.center + o.radius * u for o in world.obstacles if isinstance(o, Disk)
    ]
    circ = np.array(circ)
    clear = world.clearance(circ)
    assert np.all(np.abs(clear) <= 1e-12)
    expected = np.array([exact_free_sign(world, p) for p in circ])
    assert np.array_equal(world.contains(circ), expected > 0)
    assert np.array_equal(np.sign(clear), expected)
    never = []
    for ob in world.polygons:
        never.append(ob.vertices[k % len(ob.vertices)])
        a, b = ob.vertices[0], ob.vertices[1]
        if a[0] == b[0] or a[1] == b[1]:
            never.append(0.5 * (a + b))
    if never:
        never = np.array(never)
        assert not world.contains(never).any()
        assert np.all(np.abs(world.clearance(never)) <= 1e-12)


def test_dyadic_boundary_points_exact():
    w = World(
        Disk([0, 0], 8), [Disk([2, 0], 0.5), Polygon([[-4, -4], [-2, -4], [-3, -2]])]
    )
    on = [[8, 0], [0, -8], [2.5, 0], [2, 0.5], [-3, -4], [-2, -4], [-2.5, -3]]
    assert not w.contains(on).any()
    assert np.all(w.clearance(on) == 0)
    near = np.nextafter(np.array([7.5, 0.0]) * 0 + [2.5, 0], 3)  # just outside the disk
    assert w.contains(near) and w.clearance(near) > 0


def test_mixed_world_examples():
    w = World(
        Disk([0, 0], 10),
        [Disk([3, 0], 1), Polygon([[-2, -2], [-1, -2], [-1, -1]])],
    )
    assert w.contains([[0, 0], [3, 0], [4, 0], [-1.5, -1.9], [-1, -2]]).tolist() == [
        True,
        False,
        False,
        False,
        False,
    ]
    assert w.clearance([3, 0]) == -1.0
    assert w.clearance([10, 0]) == 0.0
    assert w.clearance([12, 0]) == -2.0
    assert w.n_obstacles == 2 and not w.is_sphere_world
    assert w.disk_index.tolist() == [0] and w.polygon_index.tolist() == [1]
    with pytest.raises(InvalidWorldError):
        SphereWorld.from_world(w)


def test_empty_world_and_shapes():
    w = SphereWorld(Disk([1, 1], 2))
    assert w.centers.shape == (0, 2) and w.radii.shape == (0,)
    assert w.contains(np.zeros((0, 2))).shape == (0,)
    assert w.clearance([1, 1]) == 2.0
    with pytest.raises(ValueError):
        w.contains([1, 2, 3])
    with pytest.raises(ValueError):
        w.clearance(np.zeros((2, 3)))


# ---------------------------------------------------------------- validation
def _rejects(obstacles, field, boundary=None):
    with pytest.raises(InvalidWorldError) as ei:
        World(boundary or Disk([0, 0], 10), obstacles)
    assert ei.value.field == field
    assert str(ei.value).startswith(field + ": ")
    assert isinstance(ei.value, SwarmlinkError) and isinstance(ei.value, ValueError)
    return ei.value


def test_obstacle_outside_or_crossing_workspace():
    _rejects([Disk([20, 0], 1)], "obstacles[0]")  # outside
    _rejects([Disk([9.5, 0], 1)], "obstacles[0]")  # crossing
    _rejects([Disk([9, 0], 1)], "obstacles[0]")  # touching from inside
    _rejects([Disk([0, 0], 1), Polygon([[0, 5], [11, 0], [0, 6]])], "obstacles[1]")
    _rejects([Polygon([[0, 0], [10, 0], [0, 1]])], "obstacles[0]")  # vertex on it
    World(Disk([0, 0], 10), [Disk([8.999, 0], 1)])  # just inside is fine


def test_overlapping_or_touching_obstacles():
    e = _rejects([Disk([0, 0], 1), Disk([1.5, 0], 1)], "obstacles[1]")
    assert "obstacle 0" in e.reason
    _rejects([Disk([0, 0], 1), Disk([2, 0], 1)], "obstacles[1]")  # tangent disks
    _rejects([Disk([0, 0], 1), Disk([0, 0], 0.5)], "obstacles[1]")  # nested
    World(Disk([0, 0], 10), [Disk([0, 0], 1), Disk([2.000001, 0], 1)])
    # polygon / disk
    sq = [[1, -1], [3, -1], [3, 1], [1, 1]]
    _rejects([Disk([0, 0], 1), Polygon(sq)], "obstacles[1]")  # edge tangent
    _rejects([Disk([2, 0], 0.5), Polygon(sq)], "obstacles[1]")  # disk inside
    _rejects(
        [Polygon([[-0.1, -0.1], [0.1, -0.1], [0, 0.1]]), Disk([0, 0], 1)],
        "obstacles[1]",
    )
    World(Disk([0, 0], 10), [Disk([0, 0], 0.99), Polygon(sq)])
    # polygon / polygon touching at a vertex, overlapping, nested
    tri = [[-2, -1], [-1, 0], [-2, 1]]
    _rejects([Polygon(sq), Polygon([[1, 1], [0, 2], [0, 3]])], "obstacles[1]")
    _rejects([Polygon(sq), Polygon([[2, 0], [5, 0], [5, 2]])], "obstacles[1]")
    _rejects(
        [Polygon([[0, 0], [4, 0], [4, 4], [0, 4]]), Polygon([[1, 1], [2, 1], [2, 2]])],
        "obstacles[1]",
    )
    World(Disk([0, 0], 10), [Polygon(sq), Polygon(tri)])


def test_invalid_shapes():
    for bad in (
        lambda: Disk([0, 0], -1),
        lambda: Disk([0, 0], 0),
        lambda: Disk([0, np.nan], 1),
        lambda: Disk([0, 0], np.inf),
        lambda: Disk([0, 0, 0], 1),
        lambda: Polygon([[0, 0], [1, 0]]),
        lambda: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]),  # bow tie
        lambda: Polygon([[0, 0], [1, 1], [2, 2]]),  # zero area
        lambda: Polygon([[0, 0], [1, np.nan], [0, 1]]),
        lambda: Polygon([0, 1, 2]),
    ):
        with pytest.raises(InvalidWorldError):
            bad()
    with pytest.raises(InvalidWorldError) as ei:
        World(Disk([0, 0], 10), [Disk([0, 0], 1), "not an obstacle"])
    assert ei.value.field == "obstacles[1]"
    with pytest.raises(InvalidWorldError):
        World("not a disk", [])
    with pytest.raises(InvalidWorldError) as ei:
        SphereWorld(Disk([0, 0], 10), [Polygon([[0, 0], [1, 0], [0, 1]])])
    assert ei.value.field == "obstacles[0]"


def test_polygon_normalization_and_round_trip():
    cw = Polygon([[0, 0], [0, 1], [1, 0], [0, 0]])  # clockwise, closed
    assert cw.vertices.shape == (3, 2)
    assert shapely.Polygon(cw.vertices).exterior.is_ccw
    assert cw == Polygon(cw.vertices) and hash(cw) == hash(Polygon(cw.vertices))
    assert not cw.vertices.flags.writeable
    inside = cw.representative_point()
    assert shapely.contains_xy(cw.geometry, *inside)
    w = World(Disk([0, 0], 10), [Disk([3, 0], 1), cw])
    d = w.to_dict()
    w2 = World(
        Disk(**d["boundary"]),
        [Disk(**o) if "center" in o else Polygon(o["polygon"]) for o in d["obstacles"]],
    )
    assert w2 == w and repr(w2) == repr(w)


def test_sphere_world_accepts_an_iterator():
    """Regression: the obstacle check must not exhaust a generator."""
    w = SphereWorld(Disk([0, 0], 10), (Disk([c, 0], 1) for c in (-3, 3)))
    assert w.n_obstacles == 2 and w.centers.tolist() == [[-3, 0], [3, 0]]
    assert w.is_sphere_world and SphereWorld.from_world(w) == w
