"""analysis.potentials against independent oracles.

* mpmath (60 digits) for the paper-mode potentials and their gradients:
  the range potential ``d^2 - rho^2``, the squared distance to the
  occlusion line ``cross(t, q - p)^2 / |t|^2`` and ``mpmath.diff``;
* dense sampling of the link segment (2001 points, the clearance known to
  within half a sample spacing) for the margin-mode pairs, their
  clearances, closest points and normals, disks and convex polygons;
* central finite differences of a clearance written here from scratch for
  :func:`obstacle_constraints`' normals.

Degenerate inputs are drawn as ordinary inputs: zero-length links,
collinear points, a robot exactly on the occlusion line, a link exactly at
``rho_max``, tangent segments and segments through a disk's centre.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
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
    range_gradients,
    range_potential,
)
from tests.strategies import sphere_worlds, worlds_and_points
from topo import Disk, Polygon, SphereWorld, World

EPS = 2.0**-52


@pytest.fixture(autouse=True, scope="module")
def _sixty_digits():
    with mpmath.workdps(60):
        yield


coord = st.floats(-5, 5, allow_nan=False, allow_infinity=False)
# 3-4-5 triangles give links of exactly rho_max
exact = st.sampled_from([(0.0, 0.0), (3.0, 4.0), (-3.0, 4.0), (0.0, 5.0), (1.0, 1.0)])
points = st.one_of(st.tuples(coord, coord), exact).map(np.array)


def mp_vec(x):
    return [mpmath.mpf(float(v)) for v in x]


# ----------------------------------------------------------------- oracles
def mp_range_phi(qi, qj, rho):
    """d^2 - rho^2 (positive part), exactly from the float inputs."""
    a, b = mp_vec(qi), mp_vec(qj)
    d2 = (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2
    r2 = mpmath.mpf(rho) ** 2
    return d2 - r2 if d2 >= r2 else mpmath.mpf(0)


def mp_line_dist2(q, p, t):
    """Squared distance of q to the line through p along t (the point if t = 0)."""
    q, p, t = mp_vec(q), mp_vec(p), mp_vec(t)
    wx, wy = q[0] - p[0], q[1] - p[1]
    tt = t[0] ** 2 + t[1] ** 2
    if tt == 0:
        return wx**2 + wy**2
    return (t[0] * wy - t[1] * wx) ** 2 / tt


def mp_grad(f, q):
    """Gradient of f(x, y) (mpmath) at q by mpmath.diff."""
    x, y = mp_vec(q)
    return np.array(
        [
            float(mpmath.diff(lambda s: f(s, y), x)),
            float(mpmath.diff(lambda s: f(x, s), y)),
        ]
    )


def seg_point_dist(a, b, p):
    """Distance from points p (..., 2) to the segment a-b: clamp-projection."""
    d = b - a
    dd = d @ d
    s = np.zeros(p.shape[:-1]) if dd == 0 else np.clip((p - a) @ d / dd, 0, 1)
    x = a + s[..., None] * d - p
    return np.sqrt(np.sum(x * x, axis=-1))


def dense(a, b, n=2001):
    """n points of the segment a-b and the half-spacing h (|b - a| / 2 (n - 1))."""
    t = np.linspace(0.0, 1.0, n)
    return a + t[:, None] * (b - a), 0.5 * np.hypot(*(b - a)) / (n - 1)


def polygon_signed(P, verts):
    """Signed distance of points P (N, 2) to a convex polygon (< 0 inside)."""
    d = np.min(
        [
            seg_point_dist(verts[k], verts[(k + 1) % len(verts)], P)
            for k in range(len(verts))
        ],
        axis=0,
    )
    return np.where(convex_inside(P, verts), -d, d)


def convex_inside(P, verts):
    """Strictly inside a counter-clockwise convex polygon."""
    inside = np.ones(len(P), bool)
    for k in range(len(verts)):
        u, v = verts[k], verts[(k + 1) % len(verts)]
        e = v - u
        inside &= e[0] * (P[:, 1] - u[1]) - e[1] * (P[:, 0] - u[0]) > 0
    return inside


def polygon_dist(P, verts):
    """Distance of points P (N, 2) to a convex polygon (0 inside)."""
    d = np.min(
        [
            seg_point_dist(verts[k], verts[(k + 1) % len(verts)], P)
            for k in range(len(verts))
        ],
        axis=0,
    )
    return np.where(convex_inside(P, verts), 0.0, d)


# ------------------------------------------------------------ occlusion line
scales = st.sampled_from([1.0, 1e-3, 1e-150, 1e-300, 1e-310, 5e-324, 1e150, 1e300])


@settings(max_examples=80, deadline=None)
@given(points, points, scales, st.booleans())
def test_occlusion_line_is_the_unit_link_direction(qi, qj, s, collinear):
    qi, qj = qi * s, qj * s
    if collinear:  # qj on the ray from qi through the origin direction (or qi)
        qj = qi * 2.0
    ol = occlusion_line(qi, qj)
    assert np.array_equal(ol.point, qi)
    d = qj - qi  # what the line is defined by (float)
    if not np.any(d):
        assert ol.direction.tolist() == [0.0, 0.0]
        return
    dx, dy = mp_vec(d)
    n = mpmath.sqrt(dx**2 + dy**2)
    ref = np.array([float(dx / n), float(dy / n)])
    assert np.max(np.abs(ol.direction - ref)) <= 4 * EPS
    # batched equals single, row by row
    both = occlusion_line(np.stack([qi, qj]), np.stack([qj, qi]))
    assert np.array_equal(both.direction[0], ol.direction)
    assert np.max(np.abs(both.direction[1] + ref)) <= 4 * EPS


# -------------------------------------------------------------------- range
rhos = st.one_of(st.floats(0.25, 8.0), st.sampled_from([5.0, np.sqrt(2.0), 1.0]))


@settings(max_examples=80, deadline=None)
@given(points, points, rhos)
def test_range_potential_and_gradient_match_mpmath(qi, qj, rho):
    ref = mp_range_phi(qi, qj, rho)
    phi = range_potential(qi, qj, rho)
    d = float(np.hypot(*(qj - qi)))
    # d is rounded once: |phi - ref| <= ~2 d ulp(d) + ulp(phi)
    tol = 8 * EPS * (d * d + rho * rho)
    assert abs(phi - float(ref)) <= tol
    gi, gj = range_gradients(qi, qj, rho)
    assert np.array_equal(gi, -gj)
    if d < rho:
        assert phi == 0.0 and not np.any(gi)
        return
    # outside the kink the one formula d^2 - rho^2 is smooth: mpmath.diff
    r2 = mpmath.mpf(rho) ** 2
    bx, by = mp_vec(qj)
    ai, aj = mp_vec(qi)
    g_ref = mp_grad(lambda x, y: (bx - x) ** 2 + (by - y) ** 2 - r2, qi)
    assert np.allclose(gi, g_ref, rtol=0, atol=8 * EPS * (1 + d))
    gj_ref = mp_grad(lambda x, y: (x - ai) ** 2 + (y - aj) ** 2 - r2, qj)
    assert np.allclose(gj, gj_ref, rtol=0, atol=8 * EPS * (1 + d))


def test_range_at_exactly_rho_max_is_the_outer_one_sided_gradient():
    qi, qj = np.array([0.0, 0.0]), np.array([3.0, 4.0])
    assert range_potential(qi, qj, 5.0) == 0.0
    gi, gj = range_gradients(qi, qj, 5.0)
    assert gi.tolist() == [-6.0, -8.0] and gj.tolist() == [6.0, 8.0]
    # the outer one-sided derivative (mpmath, moving qi away from qj)
    e = mp_vec([-0.6, -0.8])
    slope = mpmath.diff(
        lambda h: (3 - h * e[0]) ** 2 + (4 - h * e[1]) ** 2 - 25, 0, direction=1
    )
    assert float(slope) == pytest.approx(gi @ [-0.6, -0.8], abs=1e-12)
    # zero-length link: zero potential and gradients
    assert range_potential(qi, qi, 5.0) == 0.0
    assert not np.any(range_gradients(qi, qi, 5.0)[0])


# ------------------------------------------------------------------------ LOS
@st.composite
def occlusion_cases(draw):
    """(ol, qi, qj): an OL (possibly degenerate) and robots, some exactly on it."""
    p = draw(points)
    kind = draw(st.sampled_from(["unit", "axis", "zero"]))
    if kind == "unit":
        th = draw(st.floats(-np.pi, np.pi))
        t = np.array([np.cos(th), np.sin(th)])
    elif kind == "axis":  # exactly representable lines
        t = np.array(draw(st.sampled_from([(1.0, 0.0), (0.0, -1.0), (0.6, 0.8)])))
    else:
        t = np.zeros(2)
    rob = []
    for _ in range(2):
        where = draw(st.sampled_from(["free", "on", "at_point"]))
        if where == "free":
            rob.append(draw(points))
        elif where == "on":  # on the line, up to the rounding of p + l t
            rob.append(p + draw(st.sampled_from([0.0, 1.0, -2.0, 0.5])) * t)
        else:
            rob.append(p.copy())
    return OcclusionLine(p, t), rob[0], rob[1]


@settings(max_examples=80, deadline=None)
@given(occlusion_cases())
def test_los_potential_and_gradients_match_mpmath(case):
    ol, qi, qj = case
    for q, other in ((qi, qj), (qj, qi)):
        ref = float(mp_line_dist2(q, ol.point, ol.direction))
        w2 = float(np.sum((q - ol.point) ** 2))
        phi = los_potential(q, other, ol, has_los=False)
        assert abs(phi - ref) <= 16 * EPS * (1 + w2)
        assert los_potential(q, other, ol, has_los=True) == 0.0
    p, t = mp_vec(ol.point), mp_vec(ol.direction)
    tt = t[0] ** 2 + t[1] ** 2

    def f(x, y):
        wx, wy = x - p[0], y - p[1]
        return wx**2 + wy**2 if tt == 0 else (t[0] * wy - t[1] * wx) ** 2 / tt

    gi, gj = los_gradients(qi, qj, ol, has_los=False)
    for g, q in ((gi, qi), (gj, qj)):
        w = np.hypot(*(q - ol.point))
        assert np.allclose(g, mp_grad(f, q), rtol=0, atol=32 * EPS * (1 + w))
    if np.array_equal(qi, ol.point):  # exactly on OL: no push at all
        assert not np.any(gi)
    held = los_gradients(qi, qj, ol, has_los=True)
    assert not np.any(held[0]) and not np.any(held[1])


def test_robot_exactly_on_the_occlusion_line():
    ol = occlusion_line([0.0, 1.0], [4.0, 1.0])  # y = 1, exactly
    for q in ([0.0, 1.0], [-3.5, 1.0], [1e6, 1.0]):
        assert los_potential(q, [4.0, 1.0], ol, False) == 0.0
        assert los_gradients(q, q, ol, False)[0].tolist() == [0.0, 0.0]
    # collinear link frozen on a diagonal: the potential is exactly 0 at
    # dyadic points of the line
    ol = occlusion_line([0.0, 0.0], [1.0, 1.0])
    assert los_potential([0.25, 0.25], [3.0, 3.0], ol, False) <= 1e-32


# ------------------------------------------------------------ margin pairs
@st.composite
def worlds_and_segments(draw):
    """A sphere world with 1-4 disks and 1-4 segments, some degenerate."""
    w = draw(sphere_worlds(1, 4, shift=draw(st.booleans())))
    c0, R0 = w.boundary.center, w.boundary.radius
    segs = []
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["random", "zero", "centre", "tangent", "along"]))
        k = draw(st.integers(0, w.n_obstacles - 1))
        c, r = w.disk_centers[k], w.disk_radii[k]
        th = draw(st.floats(-np.pi, np.pi))
        n = np.array([np.cos(th), np.sin(th)])
        t = np.array([-n[1], n[0]])
        lo, hi = draw(st.floats(-1.5, 1.5)), draw(st.floats(-1.5, 1.5))
        if kind == "random":
            a = c0 + R0 * np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
            b = c0 + R0 * np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        elif kind == "zero":
            a = c + r * draw(st.floats(0.5, 2.0)) * n
            b = a.copy()
        elif kind == "centre":  # through the disk's centre
            a, b = c + lo * r * t, c + (lo + 2.5) * r * t
        elif kind == "tangent":
            a, b = c + r * n + lo * r * t, c + r * n + hi * r * t
        else:  # collinear with the centre, ending off the disk
            a, b = c + r * (1 + abs(lo)) * n, c + r * (2 + abs(hi) + abs(lo)) * n
        segs.append((a, b))
    a = np.array([s[0] for s in segs])
    b = np.array([s[1] for s in segs])
    margin = draw(st.sampled_from([0.0, 0.02, 0.1, 0.5])) * float(R0)
    return w, a, b, margin


def check_pairs_against_dense(w, a, b, margin, clear_fn, foot_fn, floor=-np.inf):
    """The pairs, clearances and vectors of los_constraint_pairs vs dense sampling.

    ``clear_fn(X, k)`` is obstacle k's signed clearance at points X
    (negative inside); ``foot_fn(P, k)`` the clearance of one point P as the
    library defines it; ``floor`` the least clearance it reports (0 for a
    polygon the segment enters, -inf for a disk's ``dist - r``).
    """
    link, obst, clear, vi, vj = los_constraint_pairs(w, a, b, margin)
    assert np.all(np.diff(link) >= 0)
    got = {
        (int(l_), int(o)): m for m, (l_, o) in enumerate(zip(link, obst, strict=True))
    }
    assert len(got) == len(link)
    for li in range(len(a)):
        X, h = dense(a[li], b[li])
        for k in range(w.n_obstacles):
            dmin = float(np.min(clear_fn(X, k)))
            tol = 1e-12 * (1 + float(w.boundary.radius))
            if dmin <= margin - tol:  # true <= sampled <= margin: a pair
                assert (li, k) in got, (li, k, dmin, margin)
            if dmin - h > margin + tol:  # true >= sampled - h > margin: none
                assert (li, k) not in got, (li, k, dmin, h, margin)
            if (li, k) not in got:
                continue
            m = got[(li, k)]
            assert max(dmin - h, floor) - tol <= clear[m] <= max(dmin, floor) + tol
            n = vi[m] + vj[m]
            assert abs(np.hypot(*n) - 1) <= 1e-12
            s = float(np.hypot(*vj[m]))
            assert -1e-15 <= s <= 1 + 1e-15
            assert np.allclose(vj[m], s * n, atol=1e-15)  # parallel, same way
            P = a[li] + s * (b[li] - a[li])  # the closest point
            foot = foot_fn(P, k)
            assert abs(foot - clear[m]) <= 1e-9 * (1 + float(w.boundary.radius))
            if clear[m] > 1e-9:
                # stepping back along n by the clearance reaches the obstacle
                back = foot_fn(P - clear[m] * n, k)
                assert abs(back) <= 1e-7 * (1 + float(w.boundary.radius))
    # the nearest obstacle per link
    act, VI, VJ, ob = los_constraint(w, a, b, margin)
    for li in range(len(a)):
        ks = [k for (l_, k) in got if l_ == li]
        assert bool(act[li]) == bool(ks)
        if ks:
            best = min(clear[got[(li, k)]] for k in ks)
            assert clear[got[(li, int(ob[li]))]] == best
            assert np.array_equal(VI[li], vi[got[(li, int(ob[li]))]])
            assert np.array_equal(VJ[li], vj[got[(li, int(ob[li]))]])
        else:
            assert ob[li] == -1 and not np.any(VI[li]) and not np.any(VJ[li])


@settings(max_examples=60, deadline=None)
@given(worlds_and_segments())
def test_los_pairs_of_disks_match_dense_sampling(case):
    w, a, b, margin = case
    C, R = w.disk_centers, w.disk_radii

    def clear_fn(X, k):
        return np.hypot(*(X - C[k]).T) - R[k]

    def foot_fn(P, k):
        return float(np.hypot(*(P - C[k])) - R[k])

    check_pairs_against_dense(w, a, b, margin, clear_fn, foot_fn)


def regular_polygon(c, r, m, phase):
    th = phase + 2 * np.pi * np.arange(m) / m
    return np.asarray(c) + r * np.stack([np.cos(th), np.sin(th)], axis=1)


@st.composite
def polygon_worlds_and_segments(draw):
    polys = []
    centres = [(-4.0, 0.0), (3.0, 2.0), (0.0, -5.0)]
    for c in centres[: draw(st.integers(1, 3))]:
        m = draw(st.integers(3, 7))
        polys.append(
            regular_polygon(c, draw(st.floats(0.5, 2.0)), m, draw(st.floats(0, 2)))
        )
    w = World(Disk([0, 0], 12), [Polygon(v) for v in polys])
    segs = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["random", "edge", "vertex"]))
        v = polys[draw(st.integers(0, len(polys) - 1))]
        k = draw(st.integers(0, len(v) - 1))
        u, z = v[k], v[(k + 1) % len(v)]
        if kind == "random":
            a = np.array([draw(st.floats(-9, 9)), draw(st.floats(-9, 9))])
            b = np.array([draw(st.floats(-9, 9)), draw(st.floats(-9, 9))])
        elif kind == "edge":  # along an edge (touching it), extended
            a, b = u + 1.5 * (u - z), z + 0.5 * (z - u)
        else:  # through a vertex, outward
            e = u - np.mean(v, axis=0)
            a = u + draw(st.floats(0, 2)) * e
            b = a + draw(st.floats(0.5, 3)) * np.array([-e[1], e[0]])
        segs.append((a, b))
    margin = draw(st.sampled_from([0.0, 0.1, 1.0]))
    return (
        w,
        polys,
        np.array([s[0] for s in segs]),
        np.array([s[1] for s in segs]),
        margin,
    )


@settings(max_examples=40, deadline=None)
@given(polygon_worlds_and_segments())
def test_los_pairs_of_convex_polygons_match_dense_sampling(case):
    w, polys, a, b, margin = case

    def clear_fn(X, k):
        return polygon_signed(X, polys[k])

    def foot_fn(P, k):
        return float(polygon_dist(P[None], polys[k])[0])

    check_pairs_against_dense(w, a, b, margin, clear_fn, foot_fn, floor=0.0)


def test_segments_touching_a_polygon_are_pairs_at_margin_zero():
    sq = Polygon([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    w = World(Disk([0, 0], 10), [sq])
    # along the top edge, through a vertex only, and entering
    a = np.array([[-3.0, 1.0], [0.0, 2.0], [-3.0, 0.5]])
    b = np.array([[3.0, 1.0], [2.0, 0.0], [3.0, 0.5]])
    k, o, c, vi, vj = los_constraint_pairs(w, a, b, 0.0)
    assert k.tolist() == [0, 1, 2] and o.tolist() == [0, 0, 0]
    assert c.tolist() == [0.0, 0.0, 0.0]
    assert np.allclose((vi + vj)[1], [2**-0.5, 2**-0.5])  # from the vertex
    # entering: from the centroid to the segment's point where shapely
    # puts the shortest line (on the square's boundary)
    P = a[2] + np.hypot(*vj[2]) * (b[2] - a[2])
    assert np.allclose(np.max(np.abs(P)), 1.0) and abs(P[1] - 0.5) < 1e-12
    assert np.allclose(vi[2] + vj[2], P / np.hypot(*P))
    y = np.nextafter(1.0, 2.0)  # just clear of the edge: no pair at 0
    assert los_constraint_pairs(w, [-3.0, y], [3.0, y], 0.0)[0].size == 0


def test_tangent_segment_is_a_pair_at_margin_zero():
    w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1.0)])
    # y = 1 is tangent to the unit disk at (0, 1): clearance exactly 0
    k, o, c, vi, vj = los_constraint_pairs(w, [-2.0, 1.0], [2.0, 1.0], 0.0)
    assert k.tolist() == [0] and o.tolist() == [0] and c.tolist() == [0.0]
    assert vi.tolist() == [[0.0, 0.5]] and vj.tolist() == [[0.0, 0.5]]
    # the next float above the tangent: no pair at margin 0
    y = np.nextafter(1.0, 2.0)
    assert los_constraint_pairs(w, [-2.0, y], [2.0, y], 0.0)[0].size == 0
    # tangent at an endpoint: s = 0, all of the push on robot i
    k, o, c, vi, vj = los_constraint_pairs(w, [0.0, 1.0], [3.0, 1.0], 0.0)
    assert c.tolist() == [0.0] and vi.tolist() == [[0.0, 1.0]] and not np.any(vj)


# ------------------------------------------------------ robot half-planes
@settings(max_examples=60, deadline=None)
@given(
    worlds_and_points(n=3, min_obstacles=1, max_obstacles=4),
    st.sampled_from([0.0, 0.05, 0.2, 1.0]),
    st.booleans(),
)
def test_obstacle_constraints_are_the_clearance_gradients(wp, frac, on_centre):
    w, P = wp
    C, R = w.disk_centers, w.disk_radii
    c0, R0 = w.boundary.center, float(w.boundary.radius)
    if on_centre:  # not free space, but a documented input: a zero normal
        P = np.vstack([P, C[:1]])
    margin = frac * R0
    N, mask = obstacle_constraints(w, P, margin)
    M = w.n_obstacles
    assert N.shape == (len(P), M + 1, 2) and mask.shape == (len(P), M + 1)

    def clearances(q):
        return np.append(np.hypot(*(q - C).T) - R, R0 - np.hypot(*(q - c0)))

    centres = np.vstack([C, c0[None]])
    for r, q in enumerate(P):
        cl = clearances(q)
        for k in range(M + 1):
            if abs(cl[k] - margin) <= 1e-9 * R0:
                continue  # within rounding of the threshold
            assert mask[r, k] == (cl[k] <= margin), (r, k, cl[k], margin)
            if not mask[r, k]:
                assert not np.any(N[r, k])
                continue
            sing = float(np.hypot(*(q - centres[k])))  # the kink of |q - c|
            if sing == 0:
                assert not np.any(N[r, k])  # at the centre: ignored
                continue
            h = 1e-4 * sing  # central differences, error ~ (h / sing)^2
            fd = np.array(
                [
                    (clearances(q + e)[k] - clearances(q - e)[k]) / (2 * h)
                    for e in np.eye(2) * h
                ]
            )
            assert np.allclose(N[r, k], fd, atol=1e-6)
            assert abs(np.hypot(*N[r, k]) - 1) <= 1e-12


@settings(max_examples=40, deadline=None)
@given(
    polygon_worlds_and_segments(),
    st.lists(st.tuples(st.floats(-11, 11), st.floats(-11, 11)), min_size=1, max_size=4),
    st.sampled_from([0.0, 0.3, 2.0]),
)
def test_obstacle_constraints_of_polygons_are_the_clearance_gradients(
    case, pts, margin
):
    w, polys = case[0], case[1]
    P = np.array(pts, float)
    P = P[np.hypot(*P.T) < 12]
    P = P[np.all([polygon_signed(P, v) > 1e-6 for v in polys], axis=0)]
    if not len(P):
        return
    N, mask = obstacle_constraints(w, P, margin)
    M = len(polys)

    def clearances(q):
        d = [float(polygon_dist(q[None], v)[0]) for v in polys]
        return np.array(d + [12.0 - np.hypot(*q)])

    h = 1e-6
    for r, q in enumerate(P):
        cl = clearances(q)
        for k in range(M + 1):
            if abs(cl[k] - margin) <= 1e-9:
                continue
            assert mask[r, k] == (cl[k] <= margin)
            if not mask[r, k]:
                assert not np.any(N[r, k])
                continue
            fd = [
                (clearances(q + e)[k] - clearances(q - e)[k]) / (2 * h)
                for e in np.eye(2) * h
            ]
            assert np.allclose(N[r, k], fd, atol=1e-5)


def test_obstacle_constraints_at_exactly_the_margin():
    sq = Polygon([[2.0, -1.0], [4.0, -1.0], [4.0, 1.0], [2.0, 1.0]])
    w = World(Disk([0, 0], 10), [Disk([0, 0], 1.0), sq])
    # 0.5 from the disk, 0.5 from the square, 0.5 from the rim: all included
    N, mask = obstacle_constraints(w, [[1.5, 0.0], [0.0, 9.5]], 0.5)
    assert mask.tolist() == [[True, True, False], [False, False, True]]
    assert N[0, 0].tolist() == [1.0, 0.0] and N[0, 1].tolist() == [-1.0, 0.0]
    assert N[1, 2].tolist() == [0.0, -1.0]
    # margin 0: a robot on the disk's boundary is included, one off it is not
    N, mask = obstacle_constraints(w, [[0.0, 1.0], [0.0, np.nextafter(1.0, 2)]], 0.0)
    assert mask[:, 0].tolist() == [True, False] and N[0, 0].tolist() == [0.0, 1.0]
