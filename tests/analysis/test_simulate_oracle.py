"""The simulator's certificates and margin_band_links against a dense oracle.

The oracle is written here from scratch: every recorded step is re-sampled
at 33 instants, and at each the link's length (``hypot``), its segment's
clearance from every disk (clamped projection of the centre) and each
robot's clearance are computed directly.  Margin mode must keep every link
of G* at every sample; paper mode must report a ``link_lost`` event, no
later than the end of the step, for every link the re-sampling sees fail.
Worlds come from :func:`tests.strategies.sphere_worlds`.

Line of sight is judged with the certificate's documented tolerance
(:func:`topo.links_broken_during`: a penetration shallower than ``eps =
topo.EVENT_EPS * (1 + R + |c_0|)`` counts as tangency).  So a margin-mode
run may end a step with a link ``< eps`` inside a disk, which the exact
:func:`topo.line_of_sight` calls blocked, and record a ``min_los_margin``
of about ``-eps``; the oracle accepts that and nothing deeper.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from analysis import Control, Scenario, margin_band_links, sample_scenario, simulate
from tests.strategies import free_points, sphere_worlds
from topo import EVENT_EPS, Disk, SphereWorld


def seg_clearance(a, b, C, R):
    """Clearance of segments a-b (N, 2) from disks (C, R): (N,), inf without disks."""
    if not len(R):
        return np.full(len(a), np.inf)
    d = (b - a)[:, None]
    w = C[None] - a[:, None]
    dd = np.sum(d * d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd > 0, np.sum(w * d, axis=-1) / np.where(dd > 0, dd, 1), 0)
    x = a[:, None] + np.clip(s, 0, 1)[..., None] * d - C[None]
    return np.min(np.hypot(x[..., 0], x[..., 1]) - R[None], axis=1)


def resample(positions, k=32):
    """Positions at k + 1 instants of every step: (steps, k + 1, n, 2)."""
    t = np.linspace(0.0, 1.0, k + 1)[None, :, None, None]
    p0, p1 = positions[:-1, None], positions[1:, None]
    return p0 + t * (p1 - p0)


def dense_failures(world, positions, links, rho):
    """First step (or None) at which each link fails at some sample."""
    X = resample(positions)
    R0 = float(world.boundary.radius)
    eps = EVENT_EPS * (1 + R0 + np.hypot(*world.boundary.center)) + 1e-15 * R0
    out = []
    for i, j in links:
        a, b = X[:, :, i].reshape(-1, 2), X[:, :, j].reshape(-1, 2)
        d = np.hypot(*(b - a).T)
        cl = seg_clearance(a, b, world.centers, world.radii)
        bad = (d > rho * (1 + 1e-12)) | (cl < -eps)
        steps = np.flatnonzero(bad.reshape(X.shape[:2]).any(axis=1))
        out.append(int(steps[0]) if steps.size else None)
    return out


def robots_stay_free(world, positions) -> bool:
    X = resample(positions).reshape(-1, 2)
    R0 = float(world.boundary.radius)
    inside = np.hypot(*(X - world.boundary.center).T) <= R0 * (1 + 1e-12)
    if world.n_obstacles:
        gap = np.hypot(*(X[:, None] - world.centers[None]).transpose(2, 0, 1))
        inside &= np.all(gap >= world.radii[None] * (1 - 1e-12), axis=1)
    return bool(inside.all())


@st.composite
def scenarios(draw, mode="margin"):
    """2-3 robots in a sphere world; G* the start links that hold comfortably."""
    w = draw(sphere_worlds(1, 3))
    R0 = float(w.boundary.radius)
    n = draw(st.integers(2, 3))
    starts = draw(free_points(w, n, 0.03))
    if draw(st.booleans()):  # anywhere
        goals = draw(free_points(w, n, 0.03))
    else:  # the start formation moved, turned and stretched: links must work
        th, f = draw(st.floats(-np.pi, np.pi)), draw(st.floats(1.0, 2.0))
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        goals = draw(free_points(w, 1, 0.0)) + f * (starts - starts.mean(0)) @ rot.T
        assume(np.all(w.clearance(goals) > 0.03 * R0))
    assume(np.max(np.hypot(*(goals - starts).T)) > 0.1 * R0)
    a, b = np.triu_indices(n, 1)
    dist = np.hypot(*(starts[b] - starts[a]).T)
    clear = seg_clearance(starts[a], starts[b], w.centers, w.radii)
    ok = clear > 0.02 * R0
    assume(ok.any() and dist[ok].max() > 0.05 * R0)
    links = [(int(i), int(j)) for i, j, o in zip(a, b, ok, strict=True) if o]
    rho = float(dist[ok].max()) * draw(st.floats(1.02, 1.5))
    control = Control(
        dt=0.03 * R0,
        max_speed=1.0,
        max_time=1.5 * R0,
        goal_tolerance=0.02 * R0,
        range_margin=0.01 * rho,
        los_margin=0.01 * R0,
        mode=mode,
        method=draw(st.sampled_from(["paper", "goal_closest"])),
        coupling=draw(st.sampled_from(["cooperative", "one_sided"])),
        k=draw(st.sampled_from([4.0, 8.0])),
    )
    return Scenario(w, starts, goals, links, rho, control)


# ------------------------------------------------------------ certification
@settings(max_examples=40, deadline=None)
@given(scenarios("margin"))
def test_margin_mode_keeps_every_link_at_every_resampled_instant(s):
    r = simulate(s)
    assert r.outcome != "link_lost"
    assert dense_failures(s.world, r.positions, s.links, s.rho_max) == [None] * len(
        s.links
    )
    assert robots_stay_free(s.world, r.positions)
    speeds = np.hypot(*np.diff(r.positions, axis=0).T) / s.control.dt
    assert np.all(speeds <= s.control.max_speed * (1 + 1e-9))
    # the recorded margins are those of the recorded ticks
    P = r.positions
    for m, (i, j) in enumerate(s.links):
        d = np.hypot(*(P[:, j] - P[:, i]).T)
        cl = seg_clearance(P[:, i], P[:, j], s.world.centers, s.world.radii)
        assert r.min_range_margin[m] == pytest.approx(s.rho_max - d.max(), abs=1e-9)
        assert r.min_los_margin[m] == pytest.approx(cl.min(), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(scenarios("paper"))
def test_paper_mode_reports_every_loss_the_resampling_sees(s):
    r = simulate(s)
    first = dense_failures(s.world, r.positions, s.links, s.rho_max)
    lost = {}
    for e in r.events:
        if e.kind == "link_lost":
            lost.setdefault(tuple(e.link), e.time)
    for (i, j), step in zip(s.links, first, strict=True):
        if step is None:
            continue
        # the exact certificate saw it, no later than the end of that step
        assert (i, j) in lost, ((i, j), step)
        assert lost[(i, j)] <= r.times[step + 1] + 1e-9
        assert r.outcome == "link_lost"
    assert robots_stay_free(s.world, r.positions)


def test_paper_mode_loss_of_a_link_swinging_into_a_disk():
    # a concrete run in which the re-sampling sees the loss (so the property
    # above is not vacuous): the link is pulled across the unit disk
    w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    s = Scenario(
        w,
        [[-2.5, 0.24], [-3.28, 2.09]],
        [[1.86, -0.53], [3.23, -1.19]],
        [(0, 1)],
        3.0,
        Control(dt=0.05, max_time=8.0, k=10.0, mode="paper"),
    )
    r = simulate(s)
    (step,) = dense_failures(w, r.positions, s.links, 3.0)
    assert step is not None
    lost = [e for e in r.events if e.kind == "link_lost"]
    assert lost and lost[0].time <= r.times[step + 1] + 1e-9
    m = simulate(
        Scenario(
            w, s.starts, s.goals, s.links, 3.0, Control(dt=0.05, max_time=8.0, k=10.0)
        )
    )
    assert dense_failures(w, m.positions, s.links, 3.0) == [None]


def test_margin_mode_penetration_stays_within_the_certificate_eps():
    # found by the property above: robot 1 slides towards the disk at
    # (0.2, 0.2) while robot 0 is stopped, and step 23 ends with the link
    # 1.9e-12 inside it (exact line_of_sight: blocked); the certificate
    # accepts that as tangency (eps = 2e-12 here) and reports no event
    w = SphereWorld(
        Disk([0.0, 0.0], 1.0),
        [
            Disk([0.20135090637988198, 0.20135090637988196], 0.04),
            Disk([5.694607616035192e-17, 0.9299999999999999], 0.04),
        ],
    )
    starts = [[np.sqrt(0.625), 0.0], [4.329780281177467e-17, np.sqrt(0.5)], [0, 0]]
    c = Control(
        range_margin=0.015909902576697322,
        los_margin=0.01,
        dt=0.03,
        max_time=1.5,
        coupling="one_sided",
        goal_tolerance=0.02,
    )
    s = Scenario(
        w, starts, np.zeros((3, 2)), [(0, 1), (0, 2), (1, 2)], 1.5909902576697321, c
    )
    r = simulate(s)
    assert r.outcome != "link_lost"
    assert not any(e.kind == "link_lost" for e in r.events)
    eps = EVENT_EPS * (1 + 1.0 + 0.0)
    assert r.min_los_margin.min() >= -eps
    assert dense_failures(w, r.positions, s.links, s.rho_max) == [None] * 3


# --------------------------------------------------------- margin bands
@st.composite
def band_scenarios(draw):
    w = draw(sphere_worlds(0, 3))
    R0 = float(w.boundary.radius)
    n = draw(st.integers(2, 4))
    starts = draw(free_points(w, n, 0.01))
    goals = draw(free_points(w, n, 0.01))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    links = draw(st.lists(st.sampled_from(pairs), unique=True, min_size=1))
    rho = R0 * draw(st.floats(0.2, 1.5))
    control = Control(
        range_margin=rho * draw(st.sampled_from([0.0, 0.05, 0.3])),
        los_margin=R0 * draw(st.sampled_from([0.0, 0.02, 0.2])),
    )
    return Scenario(w, starts, goals, links, rho, control)


@settings(max_examples=60, deadline=None)
@given(band_scenarios())
def test_margin_band_links_match_the_direct_computation(s):
    c, w = s.control, s.world
    band = s.rho_max - c.range_margin
    R0 = float(w.boundary.radius)
    tol = 1e-9 * (1 + R0)
    expected = []
    for at, pos in (("start", s.starts), ("goal", s.goals)):
        for i, j in s.links:
            d = float(np.hypot(*(pos[j] - pos[i])))
            cl = float(
                seg_clearance(pos[i : i + 1], pos[j : j + 1], w.centers, w.radii)[0]
            )
            # ties within rounding are the library's to break, not the test's
            for x, bound in ((d, s.rho_max), (d, band), (cl, 0.0), (cl, c.los_margin)):
                assume(not abs(x - bound) <= tol)
            if d > s.rho_max or cl < 0:
                continue  # the link does not hold: left to the report
            if d > band:
                expected.append(([i, j], at, "range", d, band))
            if cl < c.los_margin:
                expected.append(([i, j], at, "line of sight", cl, c.los_margin))
    got = margin_band_links(s)
    assert [(e["link"], e["at"], e["reason"]) for e in got] == [
        (e[0], e[1], e[2]) for e in expected
    ]
    for g, e in zip(got, expected, strict=True):
        assert g["value"] == pytest.approx(e[3], abs=tol)
        assert g["bound"] == e[4]


def test_margin_band_boundaries_are_outside_the_band():
    w = SphereWorld(Disk([0, 0], 20), [Disk([0, 5], 1.0)])
    c = Control(range_margin=0.5, los_margin=0.5)
    # exactly on the band's edges: d = 2.5 = rho - margin, clearance
    # exactly los_margin (the segment y = 3.5 is 1.5 from the centre)
    s = Scenario(
        w, [[-1.0, 3.5], [1.5, 3.5]], [[-1.0, -3], [1.5, -3]], [(0, 1)], 3.0, c
    )
    assert margin_band_links(s) == []
    # goal exactly at rho_max and tangent to the disk (clearance 0): the link
    # holds, inside both bands
    s = Scenario(
        w, [[-1.0, 3.5], [1.5, 3.5]], [[-1.5, 4.0], [1.5, 4.0]], [(0, 1)], 3.0, c
    )
    assert margin_band_links(s) == [
        {"link": [0, 1], "at": "goal", "reason": "range", "value": 3.0, "bound": 2.5},
        {
            "link": [0, 1],
            "at": "goal",
            "reason": "line of sight",
            "value": 0.0,
            "bound": 0.5,
        },
    ]


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10**6))
def test_tiny_family_draws_hold_outside_the_bands(index):
    s = sample_scenario("tiny", 3, index)
    c, w = s.control, s.world
    for pos in (s.starts, s.goals):
        for i, j in s.links:
            d = np.hypot(*(pos[j] - pos[i]))
            cl = seg_clearance(pos[i : i + 1], pos[j : j + 1], w.centers, w.radii)[0]
            assert d <= s.rho_max - c.range_margin + 1e-12
            assert cl >= c.los_margin - 1e-12
    assert margin_band_links(s) == []
