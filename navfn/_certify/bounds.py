"""Box distances and closed-form derivative bounds over square cells.

Part of the certificate (see :mod:`navfn._certify.subdivision` and :mod:`navfn._certify.cells`):
square cells ``X +- h`` in coordinates centred on ``c0``; per-obstacle arrays
are obstacle-major, shape (M, n).
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []

SAFETY = 1.05  # multiplies every upper bound


# --------------------------------------------------------------------------
# cell geometry and bounds
def box_dist(dx: np.ndarray, dy: np.ndarray, h) -> tuple[np.ndarray, np.ndarray]:
    """Min and max distance from a point to squares offset (dx, dy), half-width h."""
    ax, ay = np.abs(dx), np.abs(dy)
    mx = ax - h
    np.maximum(mx, 0.0, out=mx)
    my = ay - h
    np.maximum(my, 0.0, out=my)
    mx *= mx
    my *= my
    mx += my
    ax += h
    ay += h
    ax *= ax
    ay *= ay
    ax += ay
    return np.sqrt(mx, out=mx), np.sqrt(ax, out=ax)


def box_dmin(dx: np.ndarray, dy: np.ndarray, h) -> np.ndarray:
    """The ``dmin`` of :func:`box_dist` alone (same operations)."""
    mx = np.abs(dx) - h
    np.maximum(mx, 0.0, out=mx)
    my = np.abs(dy) - h
    np.maximum(my, 0.0, out=my)
    mx *= mx
    my *= my
    mx += my
    return np.sqrt(mx, out=mx)


def box_dmax(dx: np.ndarray, dy: np.ndarray, h) -> np.ndarray:
    """The ``dmax`` of :func:`box_dist` alone (same operations)."""
    ax = np.abs(dx) + h
    ay = np.abs(dy) + h
    ax *= ax
    ay *= ay
    ax += ay
    return np.sqrt(ax, out=ax)


def box_dist2(dx: np.ndarray, dy: np.ndarray, h):
    """``(dmin, dmin**2, dmax**2)`` as :func:`box_dist`, in place."""
    ax, ay = np.abs(dx), np.abs(dy)
    mx = ax - h
    np.maximum(mx, 0.0, out=mx)
    mx *= mx
    my = ay - h
    np.maximum(my, 0.0, out=my)
    my *= my
    mx += my
    dmin = np.sqrt(mx)
    ax += h
    ax *= ax
    ay += h
    ay *= ay
    ax += ay
    return dmin, mx, ax


def angles(ux, uy, vx, vy, vn, un, sd, far, want_cmax=True):
    """Min ``|sin|`` and max ``cos`` of the angle between ``u`` and ``v``.

    Here ``u`` ranges over a disk of radius ``rho`` around ``(ux, uy)``.

    The caller passes ``un = |u|``, ``sd = min(rho / un, 1)`` (the sine of
    the angular spread) and ``far = un > rho``, and ignores floating-point
    errors (NaN where ``u = 0``).  ``cmax`` is None unless ``want_cmax``.
    """
    cd = np.sqrt(1.0 - sd * sd)
    den = un * vn
    sc = np.abs(ux * vy - uy * vx) / den
    cc = (ux * vx + uy * vy) / den
    smin = np.maximum(sc * cd - np.abs(cc) * sd, 0.0)
    smin = np.where(far, smin, 0.0)
    if not want_cmax:
        return np.fmax(smin, 0.0), None
    cmax = np.where(cc < cd, cc * cd + sc * sd, 1.0)
    cmax = np.where(far, cmax, 1.0)
    return np.fmax(smin, 0.0), np.fmin(cmax, 1.0)  # NaN (u = 0) -> 0, 1


def third_bound(u: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Bound on ``||D^3 log(R0^2 - |q|^2)||`` for ``|q| <= u``, ``beta_0 >= b``.

    The symmetric trilinear form's norm is ``max_v |D^3[v, v, v]|``; here
    ``D^3[v,v,v] = -t (12/b^2 + 16 t^2/b^3)`` with ``t = q.v``.
    """
    ib = 1.0 / b
    return (12.0 * u + 16.0 * u**3 * ib) * ib * ib


def third_bound_obstacle(u: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Bound on ``||D^3 log(|q - c|^2 - r^2)||`` for ``|q - c| <= u``, ``beta >= b``.

    ``D^3[v,v,v] = t (16 t^2/beta^3 - 12/beta^2)`` with ``t = (q - c).v``,
    ``|t| <= |q - c|``; its maximum modulus is at ``|t| = |q - c|`` (where
    ``16|q-c|^2/beta >= 16``) or at ``t^2 = beta/4`` (value ``4/beta^1.5``).
    With ``r = 0`` this is ``4/|q - c|^3``, exact for ``log |q - q_f|^2``.

    Over a cell, call it with ``u = dmin`` and ``b = dmin^2 - r^2`` (the
    nearest point): with ``d = |q - c|``, ``beta = d^2 - r^2``, both
    candidates decrease in ``d``.  ``4/beta^1.5`` plainly; the endpoint value
    ``g(d) = 4 d (d^2 + 3 r^2) / beta^3`` has ``(log g)' = 1/d +
    2d/(d^2 + 3r^2) - 6d/beta <= 3/d - 6/d < 0`` (``2d/(d^2+3r^2) <= 2/d``,
    ``d/beta >= 1/d``).  So the cell's maximum is at its point nearest the
    centre.
    """
    ib = 1.0 / b
    t = 16.0 * u  # in place: u (16 u u ib - 12) ib ib
    t *= u
    t *= ib
    t -= 12.0
    t *= u
    t *= ib
    t *= ib
    w = 4.0 * ib
    w *= np.sqrt(ib)
    return np.maximum(t, w)


def cell_bounds(ps, X: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(valid, K)`` only: psi smooth on the closed cells, D^3 bound."""
    R0, r = ps.R0, ps.radii
    gmin = box_dist(X[:, 0] - ps.gc[0], X[:, 1] - ps.gc[1], h)[0]
    d0max = box_dist(X[:, 0], X[:, 1], h)[1]
    valid = (gmin > 0) & (d0max < R0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        K = 4.0 * ps.k / gmin**3 + third_bound(d0max, (R0 - d0max) * (R0 + d0max))
        if len(r):
            dmin, dmax = box_dist(
                X[:, 0, None] - ps.cc[None, :, 0],
                X[:, 1, None] - ps.cc[None, :, 1],
                h,
            )
            valid &= np.all(dmin > r, axis=1)
            K += third_bound_obstacle(dmin, (dmin - r) * (dmin + r)).sum(axis=1)
    return valid, np.where(valid, SAFETY * K, np.inf)


def disc_dmin(dx: np.ndarray, dy: np.ndarray, h) -> np.ndarray:
    """Least distance from a point to the discs of radius h offset (dx, dy)."""
    d = np.sqrt(dx * dx + dy * dy)
    d -= h
    return np.maximum(d, 0.0, out=d)


def eig_frame(H: np.ndarray):
    """Eigenvectors and eigenvalues of symmetric 2x2 matrices.

    Returns ``(e, lam_e, lam_f)``: the unit eigenvector ``e`` (n, 2) of the
    eigenvalue ``lam_e`` and the one of ``f = (-e_y, e_x)``, ``lam_f``.
    """
    a, b, c = H[:, 0, 0], H[:, 0, 1], H[:, 1, 1]
    t = 0.5 * np.arctan2(2.0 * b, a - c)
    m = 0.5 * (a + c)
    r = np.hypot(0.5 * (a - c), b)
    return np.stack([np.cos(t), np.sin(t)], axis=1), m + r, m - r


def dir_bounds(ps, X: np.ndarray, h, e: np.ndarray, full: bool = True, ball=False):
    """Directional third-derivative bounds over the cells ``X +- h``.

    Returns ``(valid, K, Ke, Kf)``: ``valid`` and ``K`` as
    :func:`cell_bounds` (psi smooth on the closed cells; full
    ``||D^3 psi||`` bound), and bounds on
    ``||D^3 psi(y)[., e, .]||`` and ``||D^3 psi(y)[., f, .]||`` (operator
    norms of the symmetric matrices ``M_e = D^3 psi(y)[., e, .]``) for ``y``
    in the cell, with ``e`` the given unit vectors and ``f`` their normals.

    For a term ``log(|y - c|^2 - r^2)`` with ``u = y - c``, ``beta = |u|^2 -
    r^2`` and ``t = |e.u|``::

        M_e = -4 (e u^T + u e^T + (e.u) I) / beta^2 + 16 (u.e) u u^T / beta^3

    and ``||e u^T + u e^T|| = |u| + t`` (its eigenvalues are ``e.u +- |u|``),
    so ``||M_e|| <= 4 |u| / beta^2 + t (8 / beta^2 + 16 |u|^2 / beta^3)``.
    Both ``|u| / beta^2`` and ``|u|^2 / beta^3`` decrease in ``|u|``, so
    they are bounded at the cell's point nearest ``c`` (``dmin``), and
    ``t <= |e.(X - c)| + h (|e_x| + |e_y|)``.  The workspace term
    ``log(R0^2 - |y|^2)`` has ``M_e = -4 (e y^T + y e^T + (e.y) I) / b^2 -
    16 (y.e) y y^T / b^3`` (``b = R0^2 - |y|^2``), bounded the same way at
    the cell's farthest point ``d0max`` (all factors increase in ``|y|``).
    Each term's bound is also at most its full ``||D^3||`` bound
    (:func:`third_bound_obstacle`, :func:`third_bound`), so the smaller of
    the two is taken.  The goal's ``k log |y - q_f|^2`` gains nothing
    (``||M_e|| >= 4 k / |u|^3``, its full norm) and keeps ``4 k / gmin^3``.
    Near an obstacle (``beta << |u|^2``) the full bound is about
    ``16 |u|^3 / beta^3`` while in the directions tangential to it (``t``
    small) the directional one is about ``4 |u| / beta^2``: that is where a
    stretched saddle's small Hessian eigenvalue points.

    With ``full=False`` the full bound ``K`` is not computed (None).  With
    ``ball=True`` the regions are the discs ``|y - X| <= h`` instead of the
    squares (nearest and farthest distances ``|X - c| -+ h``, and
    ``|e.(y - X)| <= h``); ``h`` may be an array, one per point.
    """
    R0, r = ps.R0, ps.radii
    if ball:
        s = h  # |e.(y - X)|, |f.(y - X)| <= s
        dmin_ = disc_dmin
        gmin = dmin_(X[:, 0] - ps.gc[0], X[:, 1] - ps.gc[1], h)
        d0max = np.hypot(X[:, 0], X[:, 1]) + h
    else:
        s = h * (np.abs(e[:, 0]) + np.abs(e[:, 1]))
        dmin_ = box_dmin
        gmin = box_dmin(X[:, 0] - ps.gc[0], X[:, 1] - ps.gc[1], h)
        d0max = box_dmax(X[:, 0], X[:, 1], h)
    valid = (gmin > 0) & (d0max < R0)
    out = []
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        b0 = (R0 - d0max) * (R0 + d0max)
        plain0 = third_bound(d0max, b0)
        base = 4.0 * ps.k / gmin**3
        a0 = 4.0 * d0max / (b0 * b0)
        c0 = 8.0 / (b0 * b0) + 16.0 * d0max * d0max / (b0 * b0 * b0)
        if len(r):
            ux = X[None, :, 0] - ps.cc[:, 0, None]
            uy = X[None, :, 1] - ps.cc[:, 1, None]
            dmin = dmin_(ux, uy, h)
            valid &= np.all(dmin > r[:, None], axis=0)
            b = (dmin - r[:, None]) * (dmin + r[:, None])
            plain = third_bound_obstacle(dmin, b)
            bb = b * b
            aj = 4.0 * dmin / bb
            cj = 16.0 * dmin  # in place: 8 / bb + 16 dmin dmin / (bb b)
            cj *= dmin
            cj /= bb * b
            cj += 8.0 / bb
        if full:
            K = base + plain0
            if len(r):
                K = K + plain.sum(axis=0)
            out.append(np.where(valid, SAFETY * K, np.inf))
        else:
            out.append(None)
        for vx, vy in ((e[:, 0], e[:, 1]), (-e[:, 1], e[:, 0])):
            t0 = np.minimum(np.abs(vx * X[:, 0] + vy * X[:, 1]) + s, d0max)
            K = base + np.minimum(a0 + t0 * c0, plain0)
            if len(r):
                tj = vx * ux
                tj += vy * uy
                np.abs(tj, out=tj)
                tj += s
                tj *= cj
                tj += aj
                K = K + np.minimum(tj, plain, out=tj).sum(axis=0)
            out.append(np.where(valid, SAFETY * K, np.inf))
    return valid, out[0], out[1], out[2]
