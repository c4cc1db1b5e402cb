"""Exact point-versus-circle predicates for floating-point input.

A float filter with a rigorous rounding-error bound decides almost every
case; the rest are decided exactly with :class:`fractions.Fraction`.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

__all__ = ["circle_sign"]

_EPS = float(np.finfo(float).eps)  # 2**-52 = 2u, u the unit roundoff
_TINY = 4 * 2.0**-1074  # covers the absolute error of underflowing products
_MIN_POS = 2.0**-1074  # smallest positive float


def circle_sign(points, centers, radii) -> np.ndarray:
    """Exact sign of ``|p - c|^2 - r^2`` for every point and circle, (N, M) int8.

    +1 outside the circle, 0 exactly on it, -1 inside; exact for the given
    floating-point coordinates.  The float value ``s = (dx*dx + dy*dy) - r*r``
    (``dx = fl(px - cx)`` ...) has the right sign whenever
    ``|s| > 8 eps (dx*dx + dy*dy + r*r) + 4 * 2**-1074``: with the unit
    roundoff ``u = eps / 2``, the computed sum of squares is ``A (1 + t)``
    with ``|t| <= (1 + u)**4 - 1 < 4.01 u`` (a rounded difference, a rounded
    square, a rounded sum) and ``r*r`` is ``B (1 + t')``, ``|t'| <= u``; the
    final subtraction adds ``u |s|``, so the total error is below
    ``(5u + O(u^2)) A + 2u B < 16 u (A + B)`` in terms of the computed
    ``A, B``, plus at most ``2 * 2**-1075`` if a square underflows.  NaN/inf
    (overflow) also fail that test.  The few remaining pairs are evaluated
    exactly with :class:`fractions.Fraction`.  A pair with a non-finite
    coordinate (NaN or inf) counts as outside, +1: such a point is never in
    free space (its :meth:`~topo.World.clearance` is NaN, or -inf when a
    coordinate is infinite).

    Examples
    --------
    >>> circle_sign([[1.0, 0.0], [0.5, 0.5], [0.1, 0.3]], [[0.0, 0.0]], [1.0]).ravel().tolist()
    [0, -1, -1]
    >>> p = [0.1387953567954944, 0.5899663030518698]  # 1.3 - hypot(p - c) rounds to 0
    >>> int(circle_sign(p, [[0.3, -0.7]], [1.3])[0, 0])
    1
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    dx = pts[:, None, 0] - c[None, :, 0]
    dy = pts[:, None, 1] - c[None, :, 1]
    return _sign_from_diffs(pts, c, r, dx, dy)


def _sign_from_diffs(pts, c, r, dx, dy) -> np.ndarray:
    """:func:`circle_sign` given the differences ``dx, dy`` (N, M) it uses."""
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        a = dx * dx + dy * dy
        b = (r * r)[None, :]
        s = a - b
        sure = np.abs(s) > 8 * _EPS * (a + b) + _TINY
    out = np.where(sure, np.sign(s), 0).astype(np.int8)
    fin = np.isfinite(pts).all(axis=1)[:, None] & np.isfinite(c).all(axis=1)[None]
    fin &= np.isfinite(r)[None, :]
    out[~sure & ~fin] = 1  # a non-finite coordinate: outside
    for i, k in zip(*np.nonzero(~sure & fin), strict=True):
        ex = Fraction(pts[i, 0]) - Fraction(c[k, 0])
        ey = Fraction(pts[i, 1]) - Fraction(c[k, 1])
        e = ex * ex + ey * ey - Fraction(r[k]) ** 2
        out[i, k] = (e > 0) - (e < 0)
    return out


def _signed(value: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """``|value|`` with the exact ``sign``; exactly 0.0 iff ``sign == 0``.

    A nonzero sign with a magnitude that rounded to 0 gives the smallest
    positive float (within the magnitude's rounding error).
    """
    return sign * np.maximum(np.abs(value), _MIN_POS) + 0.0
