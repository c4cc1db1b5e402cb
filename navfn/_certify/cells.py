"""Cell geometry and bounds of the certificate (see :mod:`navfn._certify.subdivision`).

Square cells ``X +- h`` in coordinates centred on ``c0``: box distances,
closed-form bounds of psi's derivatives over a cell, the analytic tests that
resolve a cell pointwise (:func:`cell_tests`), and the distance bound of the
exclusion test.  Per-obstacle arrays are obstacle-major, shape (M, n).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels import log_beta_derivs, psi_derivs
from .bounds import (
    SAFETY,
    angles,
    box_dist,
    box_dist2,
    third_bound,
    third_bound_obstacle,
)
from .points import grad_hess

__all__: list[str] = []

HYBRID_REACH = 8.0  # hybrid tests on cells within this many h of a boundary


@dataclass
class CellTests:
    """Per-cell bounds, with the centre derivatives of the open cells.

    ``open_`` lists the cells that are valid (psi smooth on the closed cell)
    and not resolved analytically; ``g``, ``H``, ``tabs`` (psi's gradient,
    Hessian and term scale at their centres, as :func:`grad_hess`) and ``K``
    (bound on ``||D^3 psi||`` over the cell) are given for those only.
    """

    valid: np.ndarray  # psi smooth on the closed cell (Taylor bounds finite)
    inside: np.ndarray  # resolved: no free point, or one term dominates
    open_: np.ndarray  # indices of the cells left to the Taylor tests
    g: np.ndarray
    H: np.ndarray
    tabs: np.ndarray
    K: np.ndarray


def open_cells(ps, X, h, valid, inside, gmin, d0max) -> CellTests:
    """CellTests for a world without obstacles (open cells via grad_hess)."""
    ii = np.flatnonzero(valid & ~inside)
    g, H, _, tabs = grad_hess(ps, X.take(ii, axis=0))
    R0 = ps.R0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        b0up = (R0 - d0max[ii]) * (R0 + d0max[ii])
        K = SAFETY * (4.0 * ps.k / gmin[ii] ** 3 + third_bound(d0max[ii], b0up))
    return CellTests(valid=valid, inside=inside, open_=ii, g=g, H=H, tabs=tabs, K=K)


def cell_tests(ps, X: np.ndarray, h: float) -> CellTests:
    """Bounds over the square cells ``X +- h`` (centred coordinates).

    A cell is ``inside`` (resolved analytically) when it has no free point,
    or when at every free point of the cell one of these is nonzero (so
    ``grad psi != 0`` there, except at the goal):

    * the full gradient: one term's magnitude - the goal's ``2k/|q - q_f|``,
      an obstacle's ``2|q - c_j| / beta_j`` or the workspace's
      ``2|q| / beta_0`` - exceeds an upper bound on the sum of the others;
    * the component tangential about the nearest obstacle centre ``c_j``
      (obstacle j's own term is radial; the goal term's tangential part is
      ``2k (c_j - q_f).e / gamma``);
    * the radial component towards ``c_j``, or outwards at the workspace
      boundary (boundary and goal terms bounded with their signs).

    The tests are applied in that order, each to the cells the previous
    ones left (the resolved set is their union, so the order only saves
    work).  The open cells' centre gradients and Hessians reuse the
    per-obstacle terms the last test computed at the centres.
    """
    k, R0 = ps.k, ps.R0
    gmin, gmax = box_dist(X[:, 0] - ps.gc[0], X[:, 1] - ps.gc[1], h)
    d0min, d0max = box_dist(X[:, 0], X[:, 1], h)
    valid = (gmin > 0) & (d0max < R0)
    inside = d0min >= R0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # term magnitudes: lower (lo) and upper (up) bounds over the cell
        lo_g, up_g = 2.0 * k / gmax, 2.0 * k / gmin
        b0lo = (R0 - d0min) * (R0 + d0min)
        b0up = (R0 - d0max) * (R0 + d0max)
        lo_0 = np.where(d0min < R0, 2.0 * d0min / b0lo, np.inf)
        up_0 = np.where(d0max < R0, 2.0 * d0max / b0up, np.inf)
        if len(ps.radii) == 0:
            best = np.fmax(lo_g - SAFETY * up_0, lo_0 - SAFETY * up_g)
            p0 = d0min - np.hypot(*ps.gc)
            gden0 = np.where(p0 > 0, gmax * gmax, gmin * gmin)
            best = np.fmax(best, lo_0 + 2.0 * k * p0 / gden0)
            inside |= best > 0
            return open_cells(ps, X, h, valid, inside, gmin, d0max)
        # per-obstacle arrays are (M, n): reductions over the short obstacle
        # axis are then fast row operations
        r = ps.radii[:, None]
        r2 = ps.r2[:, None]
        dx = X[None, :, 0] - ps.cc[:, 0, None]
        dy = X[None, :, 1] - ps.cc[:, 1, None]
        dmin, dmin2, dmax2 = box_dist2(dx, dy, h)
        inside |= np.any(dmax2 <= r2, axis=0)
        hit = dmin <= r
        anyhit = hit.any(axis=0)
        valid &= ~anyhit
        bjlo = dmin2 - r2  # lower bound of beta_j on the cell; junk if hit
        # half the upper bounds 2 dmin / bjlo; junk if hit
        sum_up_j = np.where(anyhit, np.inf, 2.0 * (dmin / bjlo).sum(axis=0))
        best = np.fmax(
            lo_g - SAFETY * (up_0 + sum_up_j), lo_0 - SAFETY * (up_g + sum_up_j)
        )
        inside |= best > 0
        # near term analytic, far terms linearised, on the cells still open
        s = np.flatnonzero(~inside)
        dx, dy = dx.take(s, axis=1), dy.take(s, axis=1)
        dmin, hit = dmin.take(s, axis=1), hit.take(s, axis=1)
        bjlo = bjlo.take(s, axis=1)
        ej = dmin - r
        j, cl = argmin0(ej)
        terms = centre_terms(ps, X.take(s, axis=0), dx, dy, hit)
        # the hybrid tests resolve boundary layers; farther out the Taylor
        # tests do as well (skipping a test is sound: the cell is split)
        np.minimum(cl, R0 - d0max[s], out=cl)
        near = np.flatnonzero(cl <= HYBRID_REACH * h)
        ok = np.zeros(len(s), dtype=bool)
        sel = None if 2 * len(near) > len(s) else near  # None: all (no copies)
        if sel is None or len(sel):

            def col(a):  # the selected cells of an (n,) or (M, n) array
                return a if sel is None else a.take(sel, axis=-1)

            tx, ty, _, t0x, t0y, d0q, _ = terms
            res = hybrid(
                ps,
                X.take(s if sel is None else s[sel], axis=0),
                h,
                col(j),
                col(dx),
                col(dy),
                col(dmin),
                col(bjlo),
                col(hit),
                col(gmin[s]),
                col(gmax[s]),
                col(d0min[s]),
                col(d0max[s]),
                col(lo_0[s]),
                (col(tx), col(ty), None, col(t0x), col(t0y), col(d0q), None),
            )
            ok[slice(None) if sel is None else sel] = res
        inside[s[ok]] = True
        o = np.flatnonzero(~ok & valid[s])  # open cells, as rows of s
        ii = s[o]
        K = SAFETY * (
            4.0 * k / gmin[ii] ** 3
            + third_bound(d0max[ii], b0up[ii])
            + third_bound_obstacle(dmin.take(o, axis=1), bjlo.take(o, axis=1)).sum(
                axis=0
            )
        )
    g, H, tabs = centre_derivs(ps, X.take(ii, axis=0), o, terms)
    return CellTests(valid=valid, inside=inside, open_=ii, g=g, H=H, tabs=tabs, K=K)


def argmin0(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(np.argmin(e, axis=0), e.min(axis=0))`` for finite ``e`` (M, n), faster.

    The first index of the column minimum, as argmin (ties included).
    """
    m = len(e)
    idx = np.arange(m)[:, None]
    emin = e.min(axis=0)
    return np.where(e == emin, idx, m).min(axis=0), emin


def centre_derivs(ps, q, o, terms):
    """psi's gradient, Hessian and term scale at the open cells' centres.

    The same quantities as :func:`grad_hess`, from the terms ``hybrid``
    evaluated at the centres (:func:`centre_terms`): ``T_i = -2 (q - c_i) /
    beta_i`` (``tx, ty``) and ``-2 / beta_i`` (``wq``) give the obstacle
    sums of the kernel's :func:`navfn._kernels.log_beta_derivs`, which with
    :func:`navfn._kernels.psi_derivs` assembles them as for every other
    evaluation; ``|T_i|`` is the term magnitude ``w_i |q - c_i|``.  Open
    cells meet no obstacle, so no term was zeroed.
    """
    tx, ty, wq, _, _, d0q, b0q = terms
    tx, ty, wq = tx[:, o], ty[:, o], wq[:, o]
    d0q, b0q = d0q[o], b0q[o]
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = 2.0 / b0q
        txx, tyy = tx * tx, ty * ty
        sums = (
            -wq.sum(axis=0),
            -tx.sum(axis=0),
            -ty.sum(axis=0),
            txx.sum(axis=0),
            tyy.sum(axis=0),
            (tx * ty).sum(axis=0),
        )
        gb, hb = log_beta_derivs(q, w0, sums, True)
        d = q - ps.gc
        gam = d[:, 0] ** 2 + d[:, 1] ** 2
        _, g, h = psi_derivs(d, gam, ps.k, gb, hb)
        tabs = 2.0 * ps.k / np.sqrt(gam) + w0 * d0q + np.sqrt(txx + tyy).sum(axis=0)
    return g, h, tabs


def centre_terms(ps, X, dx, dy, hit):
    """The gradient terms at the cell centres (for :func:`centre_derivs`).

    ``T_i = -2 (q - c_i) / beta_i`` (``tx, ty``, (M, n)), ``-2 / beta_i``
    (``wq``; both 0 for obstacles meeting the cell) and the workspace's
    ``2 q / beta_0`` (``t0x, t0y``) with ``|q|`` and ``beta_0`` (``d0q,
    b0q``).
    """
    R0 = ps.R0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        bq = dx * dx  # in place below: fewer (M, n) temporaries
        bq += dy * dy
        bq -= ps.r2[:, None]
        wq = np.divide(-2.0, bq, out=bq)
        if hit.any():
            wq[hit] = 0.0  # obstacles hitting the cell: 0
        tx, ty = wq * dx, wq * dy
        d0q = np.sqrt(X[:, 0] ** 2 + X[:, 1] ** 2)
        b0q = (R0 - d0q) * (R0 + d0q)
        t0x, t0y = 2.0 * X[:, 0] / b0q, 2.0 * X[:, 1] / b0q
    return tx, ty, wq, t0x, t0y, d0q, b0q


def hybrid(
    ps,
    X,
    h,
    j,
    dx,
    dy,
    dmin,
    bjlo,
    hit,
    gmin,
    gmax,
    d0min,
    d0max,
    lo_0,
    terms,
):
    """Near-term analytic, far-term linearised exclusion (see cell_tests).

    With the nearest obstacle ``j`` (or the workspace boundary) as the *near*
    term, the sum ``F`` of the other boundary terms is replaced by its value
    ``v`` at the cell centre, with error at most ``L_F rho`` (``L_F`` bounds
    the far terms' Hessians).  The tangential and radial components about
    the near centre are then bounded using ``v``'s actual direction rather
    than the far terms' magnitudes.
    """
    k, R0 = ps.k, ps.R0
    r2 = ps.r2[:, None]
    n = len(X)
    # flat indices of obstacle j's row entries: gathers from the contiguous
    # (M, n) arrays as 1-D takes (cheaper than 2-D fancy indexing)
    jf = j * n + np.arange(n)
    rho = h * np.sqrt(2.0)
    ok = np.zeros(n, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # far-term values at the centre and Hessian bounds over the cell
        nhit = hit.sum(axis=0)
        anyhit = bool(nhit.any())  # else the np.where masks below are no-ops
        tx, ty, _, t0x, t0y, d0q, _ = terms
        # ||D^2 log beta_i|| = 2 (d^2 + r^2) / beta^2 (eigenvalues 2/beta and
        # -2 (d^2 + r^2)/beta^2, d = |x - c_i|), decreasing in d: its cell
        # maximum is at the nearest point, dmin^2 + r^2 = bjlo + 2 r^2
        lh = bjlo + 2.0 * r2
        lh *= 2.0
        lh /= bjlo * bjlo
        if anyhit:
            lh[hit] = 0.0
        far_hit = nhit - hit.ravel().take(jf) > 0  # a far obstacle meets the cell
        b0lo = (R0 - d0max) * (R0 + d0max)
        lh0 = np.where(
            d0max < R0, 2.0 * (R0 * R0 + d0max * d0max) / (b0lo * b0lo), np.inf
        )
        sx, sy, sl = tx.sum(axis=0), ty.sum(axis=0), lh.sum(axis=0)
        # --- near term: obstacle j
        vx = sx - tx.ravel().take(jf) + t0x
        vy = sy - ty.ravel().take(jf) + t0y
        eF = SAFETY * (sl - lh.ravel().take(jf) + lh0) * rho
        eF = np.where(far_hit | np.isnan(eF), np.inf, eF)
        ux, uy = dx.ravel().take(jf), dy.ravel().take(jf)
        un = np.sqrt(ux * ux + uy * uy)
        sd = np.minimum(rho / un, 1.0)
        far = un > rho
        dl = np.where(far, np.arcsin(sd), np.pi)  # angular spread
        hx, hy = ux / un, uy / un  # u-hat at the centre; e-hat = (-hy, hx)
        vn = np.sqrt(vx * vx + vy * vy)
        gv = ps.vg.take(j, axis=0)
        gvn = ps.vgn[j]
        smin, cmax = angles(ux, uy, gv[:, 0], gv[:, 1], gvn, un, sd, far)
        tang = (
            2.0 * k * gvn * smin / (gmax * gmax) - np.abs(-vx * hy + vy * hx) - vn * dl
        )
        # near obstacle's farthest distance over the cell and the lower
        # bound 2 dmax / (dmax^2 - r^2) of its term's magnitude
        ax, ay = np.abs(ux) + h, np.abs(uy) + h
        dmax2j = ax * ax + ay * ay
        dmaxj = np.sqrt(dmax2j)
        lo_jj = 2.0 * dmaxj / (dmax2j - ps.r2[j])
        pmax = dmaxj + gvn * cmax
        gden = np.where(pmax > 0, gmin * gmin, gmax * gmax)
        rad = lo_jj - 2.0 * k * pmax / gden - (vx * hx + vy * hy) - vn * dl
        ok |= (tang - SAFETY * eF) > 0
        ok |= (rad - SAFETY * eF) > 0
        # --- near term: the workspace boundary (outward radial, tangential)
        vx, vy = sx, sy
        eF = np.where((nhit > 0) | np.isnan(sl), np.inf, SAFETY * sl * rho)
        sd0 = np.minimum(rho / d0q, 1.0)
        far0 = d0q > rho
        dl0 = np.where(far0, np.arcsin(sd0), np.pi)
        hx, hy = X[:, 0] / d0q, X[:, 1] / d0q
        vn = np.sqrt(vx * vx + vy * vy)
        gc = ps.gc
        gn = float(np.hypot(*gc))
        if gn > 0:
            # (q - q_f).q/|q| = |q| - q_f.q/|q| >= d0min - |q_f| cmax, cmax the
            # largest cosine between q and q_f over the cell
            s0, c0 = angles(X[:, 0], X[:, 1], gc[0], gc[1], gn, d0q, sd0, far0)
            p0 = d0min - gn * c0
        else:
            p0 = d0min
        gden0 = np.where(p0 > 0, gmax * gmax, gmin * gmin)
        rad0 = lo_0 + 2.0 * k * p0 / gden0 + (vx * hx + vy * hy) - vn * dl0
        ok |= (rad0 - eF) > 0
        if gn > 0:
            tang0 = (
                2.0 * k * gn * s0 / (gmax * gmax)
                - np.abs(-vx * hy + vy * hx)
                - vn * dl0
            )
            ok |= (tang0 - eF) > 0
    return ok


def parallelogram_dist(g: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Lower bound on the distance from 0 to ``{g + s a + t b : |s|, |t| <= 1}``.

    For a unit vector ``u`` the parallelogram's points satisfy
    ``u.p >= u.g - |u.a| - |u.b|``, so this is a lower bound on the distance
    (0 if negative).  Taken with ``u`` the two edge normals (where ``u.a`` or
    ``u.b`` vanishes: the distances to the two slabs whose intersection is the
    parallelogram) and ``u = g / |g|``; the largest of the three is within a
    few percent of the exact distance except near the corners' bisectors.
    Degenerate edges or ``g = 0`` give NaN terms, which are ignored (a zero
    bound if all are NaN).
    """
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    gx, gy = g[:, 0], g[:, 1]
    cab = np.abs(ax * by - ay * bx)
    gn = np.hypot(gx, gy)
    with np.errstate(divide="ignore", invalid="ignore"):
        da = (np.abs(ax * gy - ay * gx) - cab) / np.hypot(ax, ay)
        db = (np.abs(bx * gy - by * gx) - cab) / np.hypot(bx, by)
        dg = gn - (np.abs(ax * gx + ay * gy) + np.abs(bx * gx + by * gy)) / gn
    return np.fmax(np.fmax(np.fmax(da, db), dg), 0.0)
