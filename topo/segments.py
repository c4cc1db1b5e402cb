"""Segment primitives: closest points, point distances, disk candidates.

The vectorized segment geometry that :mod:`topo.links`, :mod:`topo.events`
and :mod:`analysis.potentials` share.  Every function broadcasts over
leading axes; points are arrays whose last axis has length 2.

Examples
--------
>>> import numpy as np
>>> from topo import closest_parameter, segment_point_distance
>>> a, b = np.array([0.0, 0.0]), np.array([2.0, 0.0])
>>> float(closest_parameter(a, b, np.array([0.5, 1.0])))
0.25
>>> float(segment_point_distance(a, b, np.array([0.5, 1.0])))
1.0
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = [
    "closest_parameter",
    "segment_point_distance",
    "segment_disk_candidates",
    "segment_geometries",
]


def closest_parameter(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Parameter ``s`` in [0, 1] of the point of segment a-b closest to ``p``.

    Parameters
    ----------
    a, b : ndarray, shape (..., 2)
        The segments' endpoints.
    p : ndarray, shape (..., 2)
        The points (broadcast against ``a`` and ``b``).

    Returns
    -------
    ndarray, shape (...)
        ``s`` such that ``a + s (b - a)`` is the closest point; a zero-length
        segment gives ``s = 0``.

    See Also
    --------
    segment_point_distance : the distance to that point.

    Examples
    --------
    >>> float(closest_parameter(np.zeros(2), np.array([2.0, 0]), np.array([1.5, 3])))
    0.75
    >>> float(closest_parameter(np.zeros(2), np.zeros(2), np.array([1.0, 1.0])))
    0.0
    """
    d = b - a
    dd = np.sum(d * d, axis=-1)
    w = np.sum((p - a) * d, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(dd > 0, w / np.where(dd > 0, dd, 1.0), 0.0)
    return np.clip(s, 0.0, 1.0)


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Euclidean distance from ``p`` to the closed segment a-b (broadcasting).

    Parameters
    ----------
    a, b : array_like, shape (..., 2)
        The segments' endpoints.
    p : array_like, shape (..., 2)
        The points (broadcast against ``a`` and ``b``).

    Returns
    -------
    ndarray, shape (...)
        The distances.

    Notes
    -----
    Closed form: when the foot of the perpendicular falls strictly inside the
    segment the distance is ``|cross(b - a, p - a)| / |b - a|`` (accurate for
    tangent configurations); otherwise the distance to the nearer endpoint.
    Zero-length segments are points.

    Examples
    --------
    >>> a, b = np.array([-5.0, 1.0]), np.array([5.0, 1.0])
    >>> float(segment_point_distance(a, b, np.zeros(2)))
    1.0
    >>> float(segment_point_distance(a, b, np.array([7.0, 1.0])))
    2.0
    """
    a, b, p = (np.asarray(x, dtype=float) for x in (a, b, p))
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    wx, wy = p[..., 0] - ax, p[..., 1] - ay
    dot = wx * dx + wy * dy
    inner = (dot > 0) & (dot < dd)
    with np.errstate(divide="ignore", invalid="ignore"):
        dl = np.abs(dx * wy - dy * wx) / np.sqrt(dd)
    ex = np.where(dot <= 0, wx, p[..., 0] - bx)
    ey = np.where(dot <= 0, wy, p[..., 1] - by)
    return np.where(inner, dl, np.sqrt(ex * ex + ey * ey))


def segment_disk_candidates(
    a: np.ndarray,
    b: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    slack=None,
    chunk: int = 1 << 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(segment, disk) pairs whose margin might be ``<= slack``; cheap bound.

    The margin of a pair is ``dist(c, segment) - r``.  No pair whose margin
    is ``<= slack`` is left out; some pairs with a larger margin may be kept
    (measure them with :func:`segment_point_distance`).

    Parameters
    ----------
    a, b : array_like, shape (N, 2)
        The segments' endpoints.
    centers : ndarray, shape (M, 2)
        The disks' centres.
    radii : ndarray, shape (M,)
        The disks' radii.
    slack : float or array_like of shape (N,), optional
        The margin of interest, scalar or per segment.  None means the
        per-segment upper bound itself, which keeps every disk that can
        attain the minimum margin.
    chunk : int, optional
        About how many pairs are bounded at once (memory only; the result
        does not depend on it).

    Returns
    -------
    rows : ndarray of int, shape (K,)
        The segment of each candidate pair, sorted.
    cols : ndarray of int, shape (K,)
        The disk of each candidate pair.
    upper : ndarray, shape (N,)
        Per segment, the upper bound ``min_k |c_k - m| - r_k`` of its margin
        (``inf`` without disks).

    Notes
    -----
    With midpoint ``m`` and half-length ``h`` every disk satisfies
    ``dist(c, seg) - r >= |c - m| - h - r`` (lower bound) and
    ``dist(c, seg) - r <= |c - m| - r`` (upper bound); the pairs kept are
    those with ``|c - m| - h - r <= slack`` (plus a 1e-12 relative
    tolerance for the rounding of the bound).

    Examples
    --------
    >>> r, c, ub = segment_disk_candidates(
    ...     np.array([[0.0, 0]]), np.array([[2.0, 0]]),
    ...     np.array([[1.0, 2], [9, 9]]), np.array([0.5, 1]), 1.0)
    >>> r.tolist(), c.tolist(), ub.tolist()
    ([0], [0], [1.5])
    """
    a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
    n, m = len(a), len(radii)
    mid = 0.5 * (a + b)
    half = 0.5 * np.hypot(*(b - a).T)
    if slack is not None:
        slack = np.broadcast_to(np.asarray(slack, float), (n,))
    ub = np.full(n, np.inf)
    rows, cols = [np.zeros(0, int)], [np.zeros(0, int)]
    step = max(1, chunk // max(m, 1))
    rmax = float(np.max(np.abs(radii))) + float(np.max(np.abs(centers))) if m else 0.0
    for s in range(0, n if m else 0, step):
        sl = slice(s, s + step)
        dx = centers[None, :, 0] - mid[sl, 0, None]
        dy = centers[None, :, 1] - mid[sl, 1, None]
        dc = np.sqrt(dx * dx + dy * dy)
        dc -= radii[None, :]
        ub[sl] = dc.min(axis=1)
        lim = ub[sl] if slack is None else slack[sl]
        # 1e-12 relative slack absorbs rounding of the bound itself
        scale = np.abs(mid[sl]).max(axis=1) + half[sl] + rmax
        tol = 1e-12 * (1 + scale + np.abs(np.where(np.isfinite(lim), lim, 0.0)))
        r_, c_ = np.nonzero(dc <= (lim + tol + half[sl])[:, None])
        rows.append(r_ + s)
        cols.append(c_)
    return np.concatenate(rows), np.concatenate(cols), ub


def segment_geometries(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shapely geometries of segments a-b: points where a == b.

    Parameters
    ----------
    a, b : array_like, shape (N, 2)
        The segments' endpoints.

    Returns
    -------
    ndarray of object, shape (N,)
        A ``LineString`` per segment; a ``Point`` at ``a`` where the segment
        has zero length or its squared length underflows to 0 (length below
        ~1e-154, which GEOS would divide by).

    Examples
    --------
    >>> g = segment_geometries(np.array([[0.0, 0], [1, 1]]), np.array([[1.0, 0], [1, 1]]))
    >>> [x.geom_type for x in g]
    ['LineString', 'Point']
    """
    a = np.asarray(a, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1, 2)
    out = np.empty(len(a), dtype=object)
    d = b - a
    # a length whose square underflows is a point for GEOS (whose distance
    # divides by the squared length): use the first endpoint
    same = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] == 0
    if np.any(~same):
        out[~same] = shapely.linestrings(np.stack([a[~same], b[~same]], axis=1))
    if np.any(same):
        out[same] = shapely.points(a[same])
    return out
