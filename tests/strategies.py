"""Composite hypothesis strategies shared by the tests: worlds, points, paths.

Each strategy draws its numbers from hypothesis (no seeded numpy inside), so
failures shrink towards small worlds: few obstacles, round coordinates,
the unit-ish workspace.

* :func:`sphere_worlds` -- a workspace disk with disjoint disk obstacles.
* :func:`free_points` -- points of a world's free space, with a clearance.
* :func:`worlds_and_points` -- a world with ``n`` free points.
* :func:`paths` -- polylines of free points (their segments may cross
  obstacles; tests that need free segments filter them).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from topo import Disk, SphereWorld

__all__ = [
    "sphere_worlds",
    "free_points",
    "worlds_and_points",
    "worlds_with_goals",
    "paths",
    "separated_worlds_with_goal",
]

_unit = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def sphere_worlds(
    draw,
    min_obstacles: int = 0,
    max_obstacles: int = 5,
    *,
    gap: float = 0.03,
    r_range: tuple[float, float] = (0.04, 0.2),
    shift: bool = True,
) -> SphereWorld:
    """A workspace ``Disk(c0, R0)`` with disjoint disks.

    Radii are ``r_range`` fractions of ``R0``; disks keep ``gap * R0`` from
    each other and from the workspace boundary.  Candidates that collide are
    dropped, so the world may have fewer than ``max_obstacles`` disks, but
    never fewer than ``min_obstacles`` (hypothesis discards those draws).
    """
    R0 = draw(st.sampled_from([1.0, 10.0]) | st.floats(0.5, 50.0))
    c0 = (
        np.array([draw(st.floats(-10, 10)), draw(st.floats(-10, 10))])
        if shift
        else np.zeros(2)
    )
    m = draw(st.integers(min_obstacles, max_obstacles))
    obs: list[Disk] = []
    for _ in range(m):
        r = R0 * (r_range[0] + (r_range[1] - r_range[0]) * draw(_unit))
        rho = (R0 - r - gap * R0) * np.sqrt(draw(_unit))
        th = 2 * np.pi * draw(_unit)
        c = c0 + rho * np.array([np.cos(th), np.sin(th)])
        if all(np.hypot(*(c - o.center)) > r + o.radius + gap * R0 for o in obs):
            obs.append(Disk(c, r))
    assume(len(obs) >= min_obstacles)
    return SphereWorld(Disk(c0, R0), obs)


@st.composite
def free_points(draw, world: SphereWorld, n: int = 1, margin: float = 0.0):
    """``n`` points (n, 2) of ``world`` with clearance > ``margin * R0``."""
    c0 = np.asarray(world.boundary.center, dtype=float)
    R0 = float(world.boundary.radius)
    out = []
    for _ in range(n):
        for _ in range(50):
            rho = R0 * np.sqrt(draw(_unit))
            th = 2 * np.pi * draw(_unit)
            p = c0 + rho * np.array([np.cos(th), np.sin(th)])
            if world.clearance(p) > margin * R0:
                out.append(p)
                break
        else:
            assume(False)
    return np.array(out).reshape(n, 2)


@st.composite
def worlds_and_points(draw, n: int = 1, margin: float = 0.0, **world_kw):
    """``(world, points (n, 2))`` with the points in free space."""
    w = draw(sphere_worlds(**world_kw))
    return w, draw(free_points(w, n, margin))


@st.composite
def worlds_with_goals(draw, n: int = 1, margin: float = 0.02, **world_kw):
    """``(world, goals (n, 2), ks (n,))``: ``k`` from small to 1000."""
    w = draw(sphere_worlds(**world_kw))
    goals = draw(free_points(w, n, margin))
    ks = np.array(
        [
            draw(st.sampled_from([1.0, 2.0, 10.0, 1000.0]) | st.floats(0.3, 1000.0))
            for _ in range(n)
        ]
    )
    return w, goals, ks


@st.composite
def paths(draw, world: SphereWorld, min_points: int = 2, max_points: int = 6):
    """A polyline (N, 2) of free points of ``world``."""
    n = draw(st.integers(min_points, max_points))
    return draw(free_points(world, n))


@st.composite
def separated_worlds_with_goal(
    draw, max_obstacles: int = 3, R0: float = 10.0, sep: float = 1.2
) -> tuple[SphereWorld, np.ndarray]:
    """``(world, goal)`` with 1..``max_obstacles`` well separated disks.

    Disks of radius 0.6-1.5 in ``Disk([0, 0], R0)``, ``sep`` apart from
    each other, the rim and the goal (which lies within 7 of the centre).
    """
    rho = 7.0 * np.sqrt(draw(_unit))
    th = 2 * np.pi * draw(_unit)
    goal = rho * np.array([np.cos(th), np.sin(th)])
    m = draw(st.integers(1, max_obstacles))
    disks: list[Disk] = []
    for _ in range(30 * m):
        if len(disks) == m:
            break
        c = np.array([15.0 * draw(_unit) - 7.5, 15.0 * draw(_unit) - 7.5])
        r = 0.6 + 0.9 * draw(_unit)
        if np.hypot(*c) + r > R0 - sep or np.hypot(*(c - goal)) < r + sep:
            continue
        if any(np.hypot(*(c - d.center)) < r + d.radius + sep for d in disks):
            continue
        disks.append(Disk(c, r))
    assume(disks)
    return SphereWorld(Disk([0, 0], R0), disks), goal
