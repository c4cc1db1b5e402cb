"""Vectorized segment kernels: disk margins, polygon hits, polynomial roots.

Private helpers shared by :mod:`topo.links` and :mod:`topo.events`.  Every
function broadcasts over leading axes; points are arrays whose last axis has
length 2.  The public primitives (closest parameters, point distances, the
disk candidate bound, segment geometries) live in :mod:`topo.segments` and
are re-exported here under their old names (``near_pairs`` is
:func:`topo.segments.segment_disk_candidates`).
"""

from __future__ import annotations

import numpy as np
import shapely

from .segments import closest_parameter, segment_geometries, segment_point_distance
from .segments import segment_disk_candidates as near_pairs

__all__ = [
    "cross2",
    "closest_parameter",
    "segment_point_distance",
    "near_pairs",
    "segment_disk_margin",
    "segment_geometries",
    "polygon_interior_hit",
    "quadratic_roots",
    "polynomial_roots",
]


def cross2(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """2-D cross product ``u_x v_y - u_y v_x`` (broadcasting).

    Examples
    --------
    >>> float(cross2(np.array([1.0, 0.0]), np.array([0.0, 2.0])))
    2.0
    """
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segment_disk_margin(
    a: np.ndarray, b: np.ndarray, centers: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """Exact ``min_k dist(c_k, segment) - r_k`` for segments a-b, shape (N,).

    ``inf`` without disks.  Only disks that :func:`near_pairs` cannot rule
    out are evaluated, with :func:`segment_point_distance`, so the values are
    bit-identical to a dense evaluation.

    Examples
    --------
    >>> float(segment_disk_margin(np.array([[-5.0, 1]]), np.array([[5.0, 1]]),
    ...                           np.array([[0.0, 0], [0, 5]]), np.array([1.0, 1]))[0])
    0.0
    """
    a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
    out = np.full(len(a), np.inf)
    if len(radii) == 0 or len(a) == 0:
        return out
    # pairs that might beat the per-segment upper bound (the bound is >= min)
    rows, cols, _ = near_pairs(a, b, centers, radii, None)
    marg = segment_point_distance(a[rows], b[rows], centers[cols]) - radii[cols]
    np.minimum.at(out, rows, marg)
    return out


def polygon_interior_hit(geoms: np.ndarray, polygon: shapely.Polygon) -> np.ndarray:
    """Whether each closed segment geometry meets the polygon's open interior.

    Exact shapely (GEOS) predicates: ``intersects and not touches``.  A segment
    meeting the polygon only on its boundary (through a vertex, along an edge,
    or with an endpoint on an edge) does not hit.

    Examples
    --------
    >>> sq = shapely.Polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    >>> g = segment_geometries(np.array([[-1.0, 0], [-1, 0.5]]), np.array([[2.0, 0], [2, 0.5]]))
    >>> polygon_interior_hit(g, sq).tolist()
    [False, True]
    """
    hit = shapely.intersects(geoms, polygon)
    if np.any(hit):
        hit[hit] = ~shapely.touches(geoms[hit], polygon)
    return hit


def quadratic_roots(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Real roots of ``a t^2 + b t + c`` (vectorized), shape (..., 2), NaN-padded.

    Numerically stable form (no cancellation).  A vanishing ``a`` falls back
    to the linear root; an identically zero polynomial has no roots; a root
    that overflows (tiny ``a``) is dropped.  A
    slightly negative discriminant (``>= -1e-12 b^2``) is treated as a
    double root so near-tangencies are not lost.

    Examples
    --------
    >>> np.sort(quadratic_roots(np.array(1.0), np.array(-3.0), np.array(2.0))).tolist()
    [1.0, 2.0]
    >>> quadratic_roots(np.array(0.0), np.array(2.0), np.array(-1.0)).tolist()
    [0.5, nan]
    """
    a, b, c = np.broadcast_arrays(
        np.asarray(a, float), np.asarray(b, float), np.asarray(c, float)
    )
    out = np.full(a.shape + (2,), np.nan)
    disc = b * b - 4 * a * c
    scale = np.maximum(b * b, np.abs(4 * a * c))
    disc = np.where((disc < 0) & (disc >= -1e-12 * scale), 0.0, disc)
    quad = (a != 0) & (disc >= 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        sq = np.sqrt(np.where(quad, disc, 0.0))
        q = -0.5 * (b + np.where(b >= 0, sq, -sq))
        r1 = q / np.where(quad, a, 1.0)
        r2 = np.where(q != 0, c / np.where(q != 0, q, 1.0), 0.0)
        lin = (a == 0) & (b != 0)
        rl = -c / np.where(lin, b, 1.0)
    out[..., 0] = np.where(quad, r1, np.where(lin, rl, np.nan))
    out[..., 1] = np.where(quad, r2, np.nan)
    out[~np.isfinite(out)] = np.nan  # overflow for denormal ``a``: a huge root
    return out


def polynomial_roots(coeffs: np.ndarray, imag_tol: float = 1e-3) -> np.ndarray:
    """Approximately real roots of many polynomials at once.

    Parameters
    ----------
    coeffs : ndarray, shape (K, n + 1)
        Coefficients, highest degree first (``numpy.roots`` order).
    imag_tol : float
        Roots whose imaginary part is at most ``imag_tol * (1 + |root|)`` are
        kept (their real part).  A k-fold real root comes back perturbed by
        about ``eps**(1/k)`` (~1e-4 for k = 4), possibly as a complex pair;
        keeping near-real roots over-reports such clusters, which is safe for
        callers that certify candidates.

    Returns
    -------
    ndarray, shape (K, n)
        Real parts of the kept roots, NaN-padded.  Leading coefficients that are
        negligible (``<= 1e-14 * max |coeff|``) are dropped, lowering the degree
        (the lost roots are huge, far outside any unit interval); an
        identically zero polynomial has no roots.

    Examples
    --------
    >>> r = polynomial_roots(np.array([[1.0, -10, 35, -50, 24]]))  # (t-1)(t-2)(t-3)(t-4)
    >>> np.round(np.sort(r[0]), 8).tolist()
    [1.0, 2.0, 3.0, 4.0]
    """
    coeffs = np.asarray(coeffs, float)
    k, n1 = coeffs.shape
    n = n1 - 1
    out = np.full((k, n), np.nan)
    if k == 0 or n == 0:
        return out
    mag = np.max(np.abs(coeffs), axis=1, keepdims=True)
    negligible = np.abs(coeffs) <= 1e-14 * mag
    # index of first non-negligible coefficient = n - degree
    lead = np.argmax(~negligible, axis=1)
    lead = np.where(np.all(negligible, axis=1), n1, lead)
    for deg in range(1, n + 1):
        rows = np.nonzero(lead == n - deg)[0]
        if rows.size == 0:
            continue
        c = coeffs[rows, n - deg :]
        c = c / c[:, :1]
        if deg == 1:
            out[rows, 0] = -c[:, 1]
            continue
        if deg == 2:
            out[rows, :2] = quadratic_roots(np.ones(len(rows)), c[:, 1], c[:, 2])
            continue
        comp = np.zeros((len(rows), deg, deg))
        comp[:, 0, :] = -c[:, 1:]
        comp[:, np.arange(1, deg), np.arange(deg - 1)] = 1.0
        ev = np.linalg.eigvals(comp)
        keep = np.abs(ev.imag) <= imag_tol * (1 + np.abs(ev.real))
        out[rows, :deg] = np.where(keep, ev.real, np.nan)
    return out
