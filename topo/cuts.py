r"""Cut systems: one ray per obstacle, read to turn paths into free-group words.

A :class:`CutSystem` holds, for each obstacle ``j``, a base point ``p_j``
strictly inside it (a disk's centre, a polygon's representative point) and one
common unit direction ``d``.  Cut ``j`` is the ray ``p_j + t d``, ``t > 0``.

Why the words are right (also when a cut runs through other obstacles)
-----------------------------------------------------------------------
Let ``F`` be free space together with the boundary points that
:func:`topo.line_of_sight` admits (tangency to an obstacle, the closed
workspace disk); removing or adding those boundary circles does not change
the fundamental group.  Let ``P = {p_1..p_m}``.
The inclusion ``i: F -> R^2 \ P`` induces an isomorphism of fundamental
groups: ``pi_1(F)`` is free on lassos around the obstacles (each obstacle is a
topological closed disk containing exactly one ``p_j`` in its interior, and
obstacles are disjoint), and ``i`` maps them to lassos around the punctures,
a free basis of ``pi_1(R^2 \ P)``.

In ``R^2 \ P`` the rays are pairwise disjoint (parallel, on distinct lines,
because ``d`` is not parallel to any ``p_k - p_j``) and each joins a puncture
to infinity.  Their complement ``D`` is connected and its complement in the
Riemann sphere (rays, punctures and the point at infinity) is connected, so
``D`` is simply connected.  This is the classical slit system: reading, along
a loop, ``+j`` for each crossing of ray ``j`` from its right side to its left
side (looking along ``d``) and ``-j`` for the opposite crossing gives the
isomorphism ``pi_1(R^2 \ P) -> F_m`` that sends the counter-clockwise loop
around ``p_j`` to ``x_j``.  A path in ``F`` meets a ray only where the ray
is in free space, so the free-space pieces of cut ``j`` -- however many
obstacles the ray passes through -- all carry generator ``j``, and the word
of a loop in ``F`` is the word of ``i`` of that loop.  Hence: a loop is
null-homotopic in ``F`` iff its word is trivial; two loops are freely
homotopic iff their words are conjugate; and since ``D`` is simply
connected, words of loops with different base points are compared without
any correction.

Direction choice (deterministic)
--------------------------------
Straight up, ``d = (0, 1)``, when no two base points are vertically aligned
within ``margin`` radians; otherwise the direction closest to straight up that
keeps an angle of at least ``theta = min(margin, gap / 4)`` to every
direction ``p_k - p_j`` (``gap`` = largest gap between those directions
modulo pi), so that the rays are far from coinciding.  For ``d = (0, 1)`` the
side test reduces to comparing x-coordinates, which is exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .worlds import World

__all__ = ["CutSystem", "cut_system"]

_DEFAULT_MARGIN = 0.05


def _difference_angles(points: np.ndarray) -> np.ndarray:
    """Angles in [0, pi) of every difference p_k - p_j, k > j."""
    m = len(points)
    if m < 2:
        return np.empty(0)
    iu, ju = np.triu_indices(m, k=1)
    diff = points[ju] - points[iu]
    return np.mod(np.arctan2(diff[:, 1], diff[:, 0]), np.pi)


def _angle_dist(a: np.ndarray, b: float) -> np.ndarray:
    """Distance modulo pi between angles (for lines, not rays)."""
    d = np.abs(np.mod(a - b, np.pi))
    return np.minimum(d, np.pi - d)


def choose_direction(points: np.ndarray, margin: float = _DEFAULT_MARGIN) -> float:
    """Deterministic generic cut angle for base points (see module notes)."""
    ang = _difference_angles(np.asarray(points, dtype=float).reshape(-1, 2))
    up = np.pi / 2
    if len(ang) == 0:
        return up
    s = np.sort(np.unique(ang))
    gaps = np.diff(np.concatenate([s, [s[0] + np.pi]]))
    theta = min(margin, float(gaps.max()) / 4)
    if np.all(_angle_dist(ang, up) >= theta):
        return up
    cands = np.mod(np.concatenate([s - theta, s + theta]), np.pi)
    ok = np.array([np.all(_angle_dist(ang, c) >= theta * (1 - 1e-9)) for c in cands])
    cands = cands[ok]
    best = cands[np.lexsort((cands, _angle_dist(cands, up)))[0]]
    # report it in (0, pi] so that the direction points "upwards"
    return float(best) if best > 0 else float(np.pi)


@dataclass(frozen=True, eq=False)
class CutSystem:
    """A cut system of a world: parallel rays from a point inside each obstacle.

    Attributes
    ----------
    base_points : ndarray, shape (m, 2)
        ``p_j``, strictly inside obstacle ``j`` (generator ``j + 1``).
    direction : ndarray, shape (2,)
        Unit vector ``d`` common to all rays.
    normal : ndarray, shape (2,)
        Left normal ``n = (-d_y, d_x)``: the left side of a ray is
        ``n . (q - p_j) >= 0`` (half-open rule, see :mod:`topo.crossing`).
    offsets : ndarray, shape (m,)
        ``c_j = n . p_j``, the lines' positions across ``d``.
    order : ndarray of int, shape (m,)
        Obstacle indices sorted by ``offsets`` (ties impossible).
    starts : ndarray, shape (m,)
        ``d . p_j``: a ray holds the points of its line with ``d . q`` larger.

    Examples
    --------
    >>> from topo import Disk, World
    >>> w = World(Disk([0, 0], 10), [Disk([-3, 0], 1), Disk([3, 0], 1)])
    >>> cs = cut_system(w)
    >>> cs.direction.tolist(), cs.base_points.tolist()
    ([0.0, 1.0], [[-3.0, 0.0], [3.0, 0.0]])
    """

    base_points: np.ndarray
    direction: np.ndarray
    normal: np.ndarray = field(init=False)
    offsets: np.ndarray = field(init=False)
    order: np.ndarray = field(init=False)
    sorted_offsets: np.ndarray = field(init=False)
    starts: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        p = np.asarray(self.base_points, dtype=float).reshape(-1, 2)
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (2,) or not np.all(np.isfinite(d)) or not np.any(d):
            raise ValueError("direction must be a finite non-zero 2-vector")
        d = d / np.hypot(*d)
        if np.array_equal(np.abs(d), [0.0, 1.0]) or np.array_equal(
            np.abs(d), [1.0, 0.0]
        ):
            d = np.round(d)  # exact axis directions
        n = np.array([-d[1], d[0]]) + 0.0
        c = p @ n
        order = np.argsort(c, kind="stable")
        if len(c) > 1 and np.any(np.diff(c[order]) <= 0):
            raise ValueError("direction is parallel to a difference of base points")
        for name, val in (
            ("base_points", p),
            ("direction", d),
            ("normal", n),
            ("offsets", c),
            ("order", order),
            ("sorted_offsets", c[order]),
            ("starts", p @ d),
        ):
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    @property
    def n_cuts(self) -> int:
        """Number of cuts (= number of obstacles)."""
        return len(self.base_points)

    def segments(self, length: float) -> tuple[np.ndarray, np.ndarray]:
        """Ray segments ``(p_j, p_j + length d)`` (for plotting and tests)."""
        return self.base_points.copy(), self.base_points + length * self.direction


def cut_system(
    world: World, direction=None, margin: float = _DEFAULT_MARGIN
) -> CutSystem:
    """The deterministic cut system of ``world`` (cached on the world).

    Parameters
    ----------
    world : World
    direction : array_like, shape (2,), optional
        Force a ray direction (must not be parallel to any difference of base
        points, else ValueError).  Default: see :mod:`topo.cuts`.
    margin : float
        Minimal angle (radians) kept to differences of base points.

    Returns
    -------
    CutSystem

    Examples
    --------
    >>> from topo import Disk, World
    >>> w = World(Disk([0, 0], 10), [Disk([0, -3], 1), Disk([0, 3], 1)])
    >>> cs = cut_system(w)  # stacked: not straight up, but close
    >>> bool(abs(cs.direction[0]) > 0), round(float(cs.direction[1]), 3)
    (True, 0.999)
    """
    pts = np.array(
        [ob.representative_point() for ob in world.obstacles], dtype=float
    ).reshape(-1, 2)
    if direction is not None:
        return CutSystem(pts, np.asarray(direction, dtype=float))
    cache = getattr(world, "_swarmlink_cuts", None)
    if cache is not None and cache[0] == margin:
        return cache[1]
    ang = choose_direction(pts, margin)
    d = np.array([np.cos(ang), np.sin(ang)])
    if ang == np.pi / 2:
        d = np.array([0.0, 1.0])
    cs = CutSystem(pts, d)
    try:
        world._swarmlink_cuts = (margin, cs)  # type: ignore[attr-defined]
    except AttributeError:  # pragma: no cover - worlds with __slots__
        pass
    return cs
