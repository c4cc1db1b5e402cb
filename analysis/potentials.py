"""Range and line-of-sight potentials (paper Sects. IV-B, IV-C) and margin-mode constraints.

Paper mode (the potentials, faithful to the paper):

* range: ``phi_range = d^2 - rho_max^2`` when ``d = |q_i - q_j| >= rho_max``,
  else 0;
* line of sight: ``phi_los_ij = d^2(q_i, OL)`` once line of sight is lost,
  else 0, with ``OL`` the *occlusion line*, the link's line at the last
  instant line of sight held (:func:`occlusion_line`).  Robot j's own
  potential is ``phi_los_ji = d^2(q_j, OL)`` (the same OL).

Margin mode (the default of the simulator): constraint *vectors* ``v`` that a
robot's velocity must satisfy ``u . v >= 0`` once the link is within a
margin of failing, so that the margin cannot shrink to first order:

* range (:func:`range_constraint`): active when ``d >= rho_max -
  range_margin``; robot i's vector is ``q_j - q_i`` (robot j's ``q_i - q_j``);
* line of sight (:func:`los_constraint`): active when the link segment's
  clearance to an obstacle is ``<= los_margin``; the vectors are the
  gradients of that clearance, ``(1 - s) n`` for robot i and ``s n`` for
  robot j, with ``n`` the unit normal from the obstacle to the link and
  ``s`` the position of the closest point along the link (0 at ``q_i``).

What Remarks 5.4 and 5.5 say, and what holds
---------------------------------------------
* Remark 5.5, range: ``d phi/d q_i = -d phi/d q_j``.  This holds exactly:
  ``2 (q_i - q_j)`` and ``2 (q_j - q_i)``, opposite and of equal length (so
  are the margin-mode range vectors).
* Remark 5.5, line of sight, says ``d phi_ij/d q_i = d phi_ji/d q_j``
  ("symmetric").  That is looser than what holds: the two gradients are
  ``2 sigma_i m`` and ``2 sigma_j m`` (``m`` the unit normal of OL,
  ``sigma`` the signed distances to OL), so they are always *parallel*
  (both along ``m``), point the same way when both robots are on the same
  side of OL (the usual case: the link swung into the obstacle), and are
  equal only when both robots are equally far from OL.  In margin mode the
  vectors ``(1 - s) n`` and ``s n`` always point the same way (the same side
  of the obstacle) but have lengths ``1 - s`` and ``s``, equal only at
  ``s = 1/2``.
* Remark 5.4 says the range and LOS gradients of a robot are perpendicular
  whenever both are non-zero.  That holds only while the link lies along
  OL's direction (``q_j - q_i`` parallel to OL, i.e. ``sigma_i = sigma_j``:
  the link translated off OL, or on OL at the instant of occlusion, where
  the LOS gradient is zero); once the link turns, the angle differs from 90
  degrees.  In margin mode the range and LOS vectors are perpendicular
  exactly when the closest point is interior to the link (``0 < s < 1``,
  the foot of the perpendicular from a disk's centre), not when it is an
  endpoint.

Every function is batched over links: ``(2,)`` inputs give scalars / ``(2,)``
vectors, ``(L, 2)`` inputs give ``(L,)`` / ``(L, 2)``.  Segment geometry
comes from :mod:`topo.segments` (``closest_parameter``,
``segment_point_distance``, ``segment_disk_candidates``,
``segment_geometries``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely

from topo import (
    World,
    as_points,
    closest_parameter,
    segment_disk_candidates,
    segment_geometries,
    segment_point_distance,
)

__all__ = [
    "OcclusionLine",
    "occlusion_line",
    "range_potential",
    "range_gradients",
    "los_potential",
    "los_gradients",
    "range_constraint",
    "los_constraint",
    "los_constraint_pairs",
    "obstacle_constraints",
]


class OcclusionLine(NamedTuple):
    """The occlusion line ``OL``: the link's line at the last instant LOS held.

    Attributes
    ----------
    point : ndarray, shape (2,) or (L, 2)
        A point of the line (robot i's position at that instant).
    direction : ndarray, shape (2,) or (L, 2)
        Unit direction (``q_j - q_i`` normalised); ``(0, 0)`` for a
        zero-length link, whose OL degenerates to the point.

    Examples
    --------
    >>> ol = OcclusionLine(np.array([0.0, 1.0]), np.array([1.0, 0.0]))  # y = 1
    >>> los_potential([3.0, 4.0], [0.0, 0.0], ol, has_los=False)
    9.0
    """

    point: np.ndarray
    direction: np.ndarray


# ------------------------------------------------------------------ helpers
def _pair(qi, qj) -> tuple[np.ndarray, np.ndarray, bool]:
    a, sa = as_points(qi, "qi")
    b, sb = as_points(qj, "qj")
    a, b = np.broadcast_arrays(a, b)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("qi, qj: positions must be finite")
    return np.array(a), np.array(b), sa and sb


def _scalar(value, name: str, positive: bool = True) -> float:
    if np.ndim(value) != 0:
        raise TypeError(f"{name} must be a scalar, got an array")
    v = float(value)
    if not np.isfinite(v) or v < 0 or (positive and v == 0):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"{name}: must be {kind} and finite, got {v}")
    return v


def _out(x: np.ndarray, single: bool):
    if single:
        return float(x[0]) if x.ndim == 1 else x[0]
    return x


def _unit_rows(d: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length without underflow; zero rows stay zero."""
    m = np.maximum(np.abs(d[:, 0]), np.abs(d[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        w = d / np.where(m > 0, m, 1.0)[:, None]
        w /= np.where(m > 0, np.hypot(w[:, 0], w[:, 1]), 1.0)[:, None]
    return w


def _ol_arrays(ol: OcclusionLine, n: int) -> tuple[np.ndarray, np.ndarray]:
    p, _ = as_points(ol.point, "ol.point")
    t, _ = as_points(ol.direction, "ol.direction")
    p, t = np.broadcast_to(p, (n, 2)), np.broadcast_to(t, (n, 2))
    return p, t


def _has(has_los, n: int) -> np.ndarray:
    h = np.asarray(has_los, dtype=bool)
    if h.ndim > 1 or (h.ndim == 1 and len(h) != n):
        raise ValueError(f"has_los: expected a bool or shape ({n},), got {h.shape}")
    return np.broadcast_to(h, (n,))


def _offset(q: np.ndarray, p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """q minus its projection on the line (p, t): perpendicular offset (N, 2)."""
    w = q - p
    return w - np.sum(w * t, axis=1)[:, None] * t


# --------------------------------------------------------------- potentials
def occlusion_line(qi, qj) -> OcclusionLine:
    """The occlusion line through ``q_i`` and ``q_j`` (call it while LOS holds).

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)

    Returns
    -------
    OcclusionLine
        ``point = q_i``, ``direction`` the unit ``q_j - q_i`` (zeros for a
        zero-length link).

    Examples
    --------
    >>> ol = occlusion_line([0.0, 0.0], [2.0, 0.0])
    >>> ol.point.tolist(), ol.direction.tolist()
    ([0.0, 0.0], [1.0, 0.0])
    >>> occlusion_line([[0.0, 0], [1, 1]], [[0.0, 3], [1, 1]]).direction.tolist()
    [[0.0, 1.0], [0.0, 0.0]]
    """
    a, b, single = _pair(qi, qj)
    t = _unit_rows(b - a)
    return OcclusionLine(_out(a, single), _out(t, single))


def range_potential(qi, qj, rho_max: float):
    """``phi_range = d^2 - rho_max^2`` when ``d >= rho_max``, else 0.

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)
    rho_max : float
        Communication range (positive scalar).

    Returns
    -------
    float or ndarray, shape (L,)

    Examples
    --------
    >>> range_potential([0.0, 0.0], [3.0, 4.0], 4.0)
    9.0
    >>> range_potential([[0.0, 0], [0, 0]], [[3.0, 4], [1, 0]], 5.0).tolist()
    [0.0, 0.0]
    """
    rho = _scalar(rho_max, "rho_max")
    a, b, single = _pair(qi, qj)
    d = np.hypot(*(b - a).T)
    phi = np.where(d >= rho, (d - rho) * (d + rho), 0.0)
    return _out(phi, single)


def range_gradients(qi, qj, rho_max: float):
    """Gradients of :func:`range_potential` for both robots: ``(g_i, g_j)``.

    ``g_i = 2 (q_i - q_j)`` and ``g_j = -g_i`` where ``d >= rho_max`` (the
    paper's case split, so the one-sided gradient at ``d = rho_max``), zeros
    elsewhere.  Remark 5.5's anti-symmetry holds exactly.  The directions a
    robot follows are the negative gradients (towards its partner).

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)
    rho_max : float

    Returns
    -------
    g_i, g_j : ndarray, shape (2,) or (L, 2)

    Examples
    --------
    >>> gi, gj = range_gradients([0.0, 0.0], [3.0, 4.0], 4.0)
    >>> gi.tolist(), gj.tolist()
    ([-6.0, -8.0], [6.0, 8.0])
    >>> range_gradients([0.0, 0.0], [3.0, 4.0], 6.0)[0].tolist()
    [0.0, 0.0]
    """
    rho = _scalar(rho_max, "rho_max")
    a, b, single = _pair(qi, qj)
    d = np.hypot(*(b - a).T)
    gi = np.where((d >= rho)[:, None], 2.0 * (a - b), 0.0) + 0.0
    return _out(gi, single), _out(-gi + 0.0, single)


def los_potential(qi, qj, ol: OcclusionLine, has_los):
    """Robot i's LOS potential ``phi_ij = d^2(q_i, OL)`` when LOS is lost, else 0.

    Robot j's own potential is ``los_potential(qj, qi, ol, has_los)`` (the
    same OL).  ``q_j`` does not enter ``phi_ij`` once OL is frozen; it is
    taken for symmetry with the other link functions and for shapes.

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)
    ol : OcclusionLine
        From :func:`occlusion_line` at the last instant LOS held.
    has_los : bool or array_like of bool, shape (L,)
        Whether the link has line of sight now (then the potential is 0).

    Returns
    -------
    float or ndarray, shape (L,)

    Examples
    --------
    >>> ol = occlusion_line([0.0, 0.0], [4.0, 0.0])
    >>> los_potential([0.0, 1.5], [4.0, 0.5], ol, has_los=False)
    2.25
    >>> los_potential([0.0, 1.5], [4.0, 0.5], ol, has_los=True)
    0.0
    """
    a, b, single = _pair(qi, qj)
    p, t = _ol_arrays(ol, len(a))
    h = _has(has_los, len(a))
    w = _offset(a, p, t)
    phi = np.where(h, 0.0, np.sum(w * w, axis=1))
    return _out(phi, single)


def los_gradients(qi, qj, ol: OcclusionLine, has_los):
    """``(d phi_ij / d q_i, d phi_ji / d q_j)``: each robot's LOS gradient.

    ``2 (q - proj_OL(q))`` for each robot when LOS is lost, zeros while it
    holds: both along OL's normal (parallel), of lengths twice each robot's
    distance to OL, so equal only when the two distances are (Remark 5.5 is
    looser; see the module notes).

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)
    ol : OcclusionLine
    has_los : bool or array_like of bool, shape (L,)

    Returns
    -------
    g_i, g_j : ndarray, shape (2,) or (L, 2)

    Examples
    --------
    >>> ol = occlusion_line([0.0, 0.0], [4.0, 0.0])
    >>> gi, gj = los_gradients([0.0, 1.5], [4.0, 0.5], ol, has_los=False)
    >>> gi.tolist(), gj.tolist()
    ([0.0, 3.0], [0.0, 1.0])
    """
    a, b, single = _pair(qi, qj)
    p, t = _ol_arrays(ol, len(a))
    lost = ~_has(has_los, len(a))[:, None]
    gi = np.where(lost, 2.0 * _offset(a, p, t), 0.0) + 0.0
    gj = np.where(lost, 2.0 * _offset(b, p, t), 0.0) + 0.0
    return _out(gi, single), _out(gj, single)


# ------------------------------------------------------ margin constraints
def range_constraint(qi, qj, rho_max: float, margin: float):
    """Margin-mode range constraint: ``(active, v_i, v_j)``.

    Active when ``d >= rho_max - margin``; then ``v_i = q_j - q_i`` and
    ``v_j = q_i - q_j`` (velocities with ``u_i . v_i >= 0`` and ``u_j . v_j
    >= 0`` do not increase ``d`` to first order); zeros where inactive.

    Parameters
    ----------
    qi, qj : array_like, shape (2,) or (L, 2)
    rho_max : float
    margin : float
        ``control.range_margin`` (non-negative).

    Returns
    -------
    active : bool or ndarray of bool, shape (L,)
    v_i, v_j : ndarray, shape (2,) or (L, 2)

    Examples
    --------
    >>> active, vi, vj = range_constraint([0.0, 0.0], [0.0, 2.95], 3.0, 0.1)
    >>> active, vi.tolist(), vj.tolist()
    (True, [0.0, 2.95], [0.0, -2.95])
    >>> range_constraint([[0.0, 0]], [[0.0, 1]], 3.0, 0.1)[0].tolist()
    [False]
    """
    rho = _scalar(rho_max, "rho_max")
    m = _scalar(margin, "margin", positive=False)
    a, b, single = _pair(qi, qj)
    d = np.hypot(*(b - a).T)
    active = d >= rho - m
    vi = np.where(active[:, None], b - a, 0.0)
    vj = np.where(active[:, None], a - b, 0.0)
    if single:
        return bool(active[0]), vi[0], vj[0]
    return active, vi, vj


def _normal(p: np.ndarray, c: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Unit ``p - c``; where ``p == c`` the link's left normal (or +x)."""
    n = _unit_rows(p - c)
    zero = ~np.any(n != 0, axis=1)
    if np.any(zero):
        left = _unit_rows(np.stack([a[:, 1] - b[:, 1], b[:, 0] - a[:, 0]], axis=1))
        left[~np.any(left != 0, axis=1)] = (1.0, 0.0)
        n[zero] = left[zero]
    return n


def los_constraint_pairs(world: World, qi, qj, margin: float):
    """Every (link, obstacle) pair within the LOS margin, with its vectors.

    Parameters
    ----------
    world : World
    qi, qj : array_like, shape (2,) or (L, 2)
        Link endpoints.
    margin : float
        ``control.los_margin`` (non-negative).

    Returns
    -------
    link : ndarray of int, shape (K,)
        Link index of each pair.
    obstacle : ndarray of int, shape (K,)
        Index into ``world.obstacles``.
    clearance : ndarray, shape (K,)
        Distance from the link segment to the obstacle minus nothing else:
        for a disk ``dist(c, segment) - r``, negative when the segment
        enters it (so ``<= margin``); for a polygon the shapely distance
        (0 when it enters).
    v_i, v_j : ndarray, shape (K, 2)
        ``(1 - s) n`` and ``s n``: the gradients of the clearance with
        respect to each robot (``n`` the unit normal from the obstacle to
        the link at the closest point, ``s`` that point's parameter along
        ``q_i -> q_j``).  For a disk whose centre lies on the segment, ``n``
        is the link's left normal; for a polygon the segment enters, ``n``
        points from the polygon's centroid to the closest point.

    Notes
    -----
    Candidate disks come from :func:`topo.segments.segment_disk_candidates` (a sound
    bound: no pair within the margin is missed), then
    ``segment_point_distance`` and ``closest_parameter`` decide.  Sorted by
    link, then obstacle.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1), Disk([5, 0], 1)])
    >>> k, o, c, vi, vj = los_constraint_pairs(w, [-2.0, 1.05], [2.0, 1.05], 0.1)
    >>> k.tolist(), o.tolist(), np.round(c, 6).tolist()
    ([0], [0], [0.05])
    >>> vi.tolist(), vj.tolist()
    ([[0.0, 0.5]], [[0.0, 0.5]])
    """
    m = _scalar(margin, "margin", positive=False)
    a, b, _ = _pair(qi, qj)
    parts = []
    if len(world.disk_radii) and len(a):
        C, R = world.disk_centers, world.disk_radii
        rows, cols, _ = segment_disk_candidates(a, b, C, R, m)
        if rows.size:
            A, B, Cc = a[rows], b[rows], C[cols]
            clear = segment_point_distance(A, B, Cc) - R[cols]
            keep = clear <= m
            rows, cols, A, B, Cc, clear = (
                x[keep] for x in (rows, cols, A, B, Cc, clear)
            )
            s = closest_parameter(A, B, Cc)
            p = A + s[:, None] * (B - A)
            parts.append((rows, world.disk_index[cols], clear, s, _normal(p, Cc, A, B)))
    if world.polygons and len(a):
        geoms = segment_geometries(a, b)
        for pi, poly in zip(world.polygon_index, world.polygons, strict=True):
            with np.errstate(divide="ignore", invalid="ignore"):
                gap = shapely.distance(geoms, poly.geometry)
            rows = np.flatnonzero(gap <= m)
            if not rows.size:
                continue
            line = shapely.shortest_line(geoms[rows], poly.geometry)
            xy = shapely.get_coordinates(line).reshape(-1, 2, 2)
            P, Q = xy[:, 0], xy[:, 1]  # on the segment, on the polygon
            A, B = a[rows], b[rows]
            s = closest_parameter(A, B, P)
            inside = gap[rows] == 0
            cen = np.array(poly.geometry.centroid.coords[0])
            Q = np.where(inside[:, None], cen, Q)
            parts.append(
                (rows, np.full(len(rows), pi), gap[rows], s, _normal(P, Q, A, B))
            )
    if not parts:
        z = np.zeros(0, int)
        return z, z.copy(), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    link, obst, clear, s, n = (np.concatenate(x) for x in zip(*parts, strict=True))
    order = np.lexsort((obst, link))
    link, obst, clear, s, n = link[order], obst[order], clear[order], s[order], n[order]
    return link, obst, clear, (1.0 - s)[:, None] * n, s[:, None] * n


def _los_pairs_disks(a: np.ndarray, b: np.ndarray, C: np.ndarray, R: np.ndarray, m):
    """Disk part of :func:`los_constraint_pairs` on trusted arrays.

    The simulator's entry: links ``a``-``b`` (K, 2), disks ``C`` (M, 2),
    ``R`` (M,), margin ``m`` (float).

    Every (link, disk) pair is measured (no :func:`topo.segments.segment_disk_candidates`
    prefilter, which is sound, so the pairs kept are the same) with the same
    formulas (pair by pair in Python floats for up to 64 pairs, see
    :func:`_near_disks_small`); returns ``link, disk, clearance, v_i, v_j`` in (link, disk)
    order, ``disk`` indexing ``C``.
    """
    if len(a) * len(R) <= 64:
        rows, cols, kept = _near_disks_small(a, b, C, R, m)
    else:
        clear = segment_point_distance(a[:, None], b[:, None], C[None]) - R[None]
        rows, cols = np.nonzero(clear <= m)
        kept = clear[rows, cols]
    A, B, Cc = a[rows], b[rows], C[cols]
    s = closest_parameter(A, B, Cc)
    n = _normal(A + s[:, None] * (B - A), Cc, A, B)
    return rows, cols, kept, (1.0 - s)[:, None] * n, s[:, None] * n


def _near_disks_small(a, b, C, R, m):
    """The (link, disk) pairs with clearance ``<= m``, pair by pair in Python.

    :func:`topo.segments.segment_point_distance` minus the radius with the
    same float64 operations in the same order (no fused operations, a
    correctly rounded square root), so the same clearances; in (link, disk)
    order, as ``numpy.nonzero`` gives them.
    """
    rows, cols, kept = [], [], []
    disks = list(enumerate(zip(C.tolist(), R.tolist(), strict=True)))
    for i, ((ax, ay), (bx, by)) in enumerate(zip(a.tolist(), b.tolist(), strict=True)):
        dx, dy = bx - ax, by - ay
        dd = dx * dx + dy * dy
        for k, ((px, py), r) in disks:
            wx, wy = px - ax, py - ay
            dot = wx * dx + wy * dy
            if dot > 0 and dot < dd:
                d = abs(dx * wy - dy * wx) / math.sqrt(dd)
            elif dot <= 0:
                d = math.sqrt(wx * wx + wy * wy)
            else:
                ex, ey = px - bx, py - by
                d = math.sqrt(ex * ex + ey * ey)
            c = d - r
            if c <= m:
                rows.append(i)
                cols.append(k)
                kept.append(c)
    return (
        np.array(rows, np.intp),
        np.array(cols, np.intp),
        np.array(kept, float),
    )


def los_constraint(world: World, qi, qj, margin: float):
    """Margin-mode LOS constraint for the nearest obstacle: ``(active, v_i, v_j, obstacle)``.

    Active when the link segment's clearance to some obstacle is ``<=
    margin``; the vectors are those of the nearest such obstacle (see
    :func:`los_constraint_pairs` for every obstacle within the margin,
    which a link passing between two obstacles needs).

    Parameters
    ----------
    world : World
    qi, qj : array_like, shape (2,) or (L, 2)
    margin : float

    Returns
    -------
    active : bool or ndarray of bool, shape (L,)
    v_i, v_j : ndarray, shape (2,) or (L, 2)
        ``(1 - s) n`` and ``s n``; zeros where inactive.
    obstacle : int or ndarray of int, shape (L,)
        Index into ``world.obstacles``; -1 where inactive.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> act, vi, vj, ob = los_constraint(w, [-3.0, 1.02], [1.0, 1.02], 0.05)
    >>> act, vi.tolist(), vj.tolist(), ob
    (True, [0.0, 0.25], [0.0, 0.75], 0)
    >>> los_constraint(w, [[-3.0, 2]], [[1.0, 2]], 0.05)[0].tolist()
    [False]
    """
    a, b, single = _pair(qi, qj)
    link, obst, clear, vi, vj = los_constraint_pairs(world, a, b, margin)
    L = len(a)
    best = np.full(L, np.inf)
    np.minimum.at(best, link, clear)
    pick = np.flatnonzero(clear == best[link])
    # first pair (lowest obstacle index) attaining each link's minimum
    link_p, first = np.unique(link[pick], return_index=True)
    pick = pick[first]
    active = np.zeros(L, bool)
    active[link_p] = True
    VI, VJ = np.zeros((L, 2)), np.zeros((L, 2))
    VI[link_p], VJ[link_p] = vi[pick], vj[pick]
    ob = np.full(L, -1)
    ob[link_p] = obst[pick]
    if single:
        return bool(active[0]), VI[0], VJ[0], int(ob[0])
    return active, VI, VJ, ob


def obstacle_constraints(world: World, points, margin: float):
    """Obstacle-clearance half-planes of robots: outward normals within ``margin``.

    For :func:`analysis.compose_directions`' ``obstacle_normals``: a velocity
    ``u`` with ``u . n >= 0`` does not decrease the robot's clearance to that
    obstacle (or to the workspace boundary) to first order.

    Parameters
    ----------
    world : World
    points : array_like, shape (2,) or (n, 2)
        Robot positions.
    margin : float
        Clearance below which an obstacle's half-plane is included.

    Returns
    -------
    normals : ndarray, shape (n, M + 1, 2) (or (M + 1, 2))
        Column ``k < M`` is obstacle ``k``'s outward unit normal at the
        robot (from the obstacle's nearest point to the robot); column ``M``
        is the workspace boundary's inward normal.  Zeros where inactive.
    mask : ndarray of bool, shape (n, M + 1) (or (M + 1,))
        Clearance ``<= margin``.  (A robot exactly at a disk's centre, which
        is not free space, gets a zero normal: ignored by the composition.)

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> N, mask = obstacle_constraints(w, [[1.9, 0.0], [0.0, 9.95]], 0.2)
    >>> mask.tolist()
    [[True, False], [False, True]]
    >>> N[0, 0].tolist(), N[1, 1].tolist()
    ([-1.0, 0.0], [0.0, -1.0])
    """
    mg = _scalar(margin, "margin", positive=False)
    pts, single = as_points(points)
    n, M = len(pts), world.n_obstacles
    N = np.zeros((n, M + 1, 2))
    mask = np.zeros((n, M + 1), bool)
    if len(world.disk_radii):
        C, R = world.disk_centers, world.disk_radii
        d = pts[:, None, :] - C[None]
        dist = np.hypot(d[..., 0], d[..., 1]) - R[None]
        near = dist <= mg
        u = _unit_rows(d.reshape(-1, 2)).reshape(d.shape)
        N[:, world.disk_index] = np.where(near[..., None], u, 0.0)
        mask[:, world.disk_index] = near
    if world.polygons:
        g = shapely.points(pts)
        for pi, poly in zip(world.polygon_index, world.polygons, strict=True):
            dist = shapely.distance(g, poly.geometry.exterior)
            near = dist <= mg
            if np.any(near):
                line = shapely.shortest_line(g[near], poly.geometry.exterior)
                xy = shapely.get_coordinates(line).reshape(-1, 2, 2)
                N[near, pi] = _unit_rows(xy[:, 0] - xy[:, 1])
                mask[near, pi] = True
    c0, r0 = world.boundary.center, world.boundary.radius
    d0 = c0[None] - pts
    near = r0 - np.hypot(d0[:, 0], d0[:, 1]) <= mg
    N[:, M] = np.where(near[:, None], _unit_rows(d0), 0.0)
    mask[:, M] = near
    N += 0.0  # no negative zeros
    if single:
        return N[0], mask[0]
    return N, mask
