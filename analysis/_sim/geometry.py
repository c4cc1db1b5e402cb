"""Vectorized clearances: robots, straight robot paths and link segments.

Disk obstacles only (the simulator refuses polygon worlds).  Distances are
closed-form, to the closest point of :func:`topo.closest_parameter`; these
functions are used for margins and for the cheap filter, never as the final
word on a link (that is :func:`topo.links_broken_during`).
"""

from __future__ import annotations

import numpy as np

from topo import SphereWorld, closest_parameter

__all__ = [
    "segment_point_distance",
    "link_clearance",
    "path_hits",
]


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from ``p`` to the closed segment a-b (broadcasting).

    The foot-point form ``|a + s (b - a) - p|`` with ``s`` from
    :func:`topo.closest_parameter`.  It is not :func:`topo.segment_point_distance`
    (the cross-product form), which differs from it in the last bits; the link
    tracker and its Python fast path (``loop._segment_point_distance_small``)
    are bit-identical to this form, so the simulator keeps it.

    Examples
    --------
    >>> a, b = np.array([-5.0, 1.0]), np.array([5.0, 1.0])
    >>> float(segment_point_distance(a, b, np.zeros(2)))
    1.0
    """
    s = closest_parameter(a, b, p)[..., None]
    x = a + s * (b - a) - p
    return np.hypot(x[..., 0], x[..., 1])


def link_clearance(world: SphereWorld, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Signed clearance of segments a-b (L, 2) from the disk obstacles, (L,).

    ``min_k dist(c_k, segment) - r_k``: positive when the segment misses every
    obstacle, negative (minus the penetration depth) when it enters one;
    ``inf`` without obstacles.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> link_clearance(w, np.array([[-3.0, 2], [-3, 0.5]]), np.array([[3.0, 2], [3, 0.5]]))
    array([ 1. , -0.5])
    """
    a = np.asarray(a, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1, 2)
    if world.n_obstacles == 0 or len(a) == 0:
        return np.full(len(a), np.inf)
    d = segment_point_distance(a[:, None], b[:, None], world.centers[None])
    return np.min(d - world.radii[None], axis=1)


def _first_entry(p0, d, c, r, inside: bool) -> np.ndarray:
    """First t in [0, 1] with |p0 + t d - c| = r, inf when it never happens.

    That is entering a disk, or leaving the workspace disk when ``inside``.
    """
    x = p0 - c
    a = np.sum(d * d, axis=-1)
    b = 2 * np.sum(x * d, axis=-1)
    cc = np.sum(x * x, axis=-1) - r * r
    disc = b * b - 4 * a * cc
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        if inside:  # larger root (cc < 0: one positive root)
            t = np.where(b < 0, (-b + sq) / (2 * a), 2 * cc / (-b - sq))
            ok = a > 0
        else:  # smaller root, only when the disk is approached
            t = np.where(b < 0, 2 * cc / (-b + sq), (-b - sq) / (2 * a))
            ok = (a > 0) & (disc >= 0) & (b < 0)
    t = np.where(ok & np.isfinite(t) & (t >= 0) & (t <= 1), t, np.inf)
    return t


def path_hits(
    world: SphereWorld, p0: np.ndarray, p1: np.ndarray, clear0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Where straight robot paths p0 -> p1 (n, 2) first leave open free space.

    A path is safe when ``clearance(p0)`` exceeds its length (cheap filter);
    otherwise the entry times into every disk and the exit time from the
    workspace are solved in closed form, and the end point is checked with
    :meth:`topo.World.contains` (exact).

    Returns
    -------
    t : ndarray (n,)
        Fraction of the path at which it first touches a boundary, NaN when it
        stays in open free space throughout.
    obstacle : ndarray of int (n,)
        The obstacle touched (``-1`` for the workspace boundary, ``-2`` when
        none).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> t, k = path_hits(w, np.array([[-3.0, 0], [-3, 2]]), np.array([[3.0, 0], [3, 2]]))
    >>> t.round(6).tolist(), k.tolist()
    ([0.333333, nan], [0, -2])
    """
    p0 = np.asarray(p0, float).reshape(-1, 2)
    p1 = np.asarray(p1, float).reshape(-1, 2)
    n = len(p0)
    t = np.full(n, np.nan)
    which = np.full(n, -2, dtype=int)
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    if clear0 is None:
        clear0 = np.asarray(world.clearance(p0), float).reshape(n)
    rows = np.flatnonzero((length > 0) & ~(clear0 > length * (1 + 1e-12)))
    if rows.size == 0:
        return t, which
    q0, dq = p0[rows], d[rows]
    best = _first_entry(q0, dq, world.boundary.center, world.boundary.radius, True)
    arg = np.full(rows.size, -1)
    if world.n_obstacles:
        te = _first_entry(
            q0[:, None], dq[:, None], world.centers[None], world.radii[None], False
        )
        k = np.argmin(te, axis=1)
        tk = te[np.arange(rows.size), k]
        closer = tk < best
        best = np.where(closer, tk, best)
        arg = np.where(closer, k, arg)
    # the closed-form roots can round to just past 1 (or miss a tangency);
    # the end point itself is decided exactly
    end_bad = ~np.asarray(world.contains(p1[rows]), bool).reshape(-1)
    miss = end_bad & ~np.isfinite(best)
    if np.any(miss):
        best = np.where(miss, 1.0, best)
        cl = (
            np.abs(world.centers[None] - p1[rows][:, None])
            if world.n_obstacles
            else None
        )
        if cl is not None:
            gap = np.hypot(cl[..., 0], cl[..., 1]) - world.radii[None]
            arg = np.where(miss & (gap.min(axis=1) <= 0), gap.argmin(axis=1), arg)
    hit = np.isfinite(best)
    t[rows[hit]] = best[hit]
    which[rows[hit]] = arg[hit]
    return t, which
