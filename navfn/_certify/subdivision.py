"""The subdivision certificate behind :func:`navfn.critical_points`.

Point kernels (psi's gradient and Hessian, batched Newton) are in
:mod:`navfn._certify.points`; box and disc derivative bounds in :mod:`navfn._certify.bounds`;
the analytic cell tests in :mod:`navfn._certify.cells`; the one-root test in
:mod:`navfn._certify.kantorovich`.

Everything here works in coordinates centred on the workspace centre ``c0``
(``ps`` is the :class:`navfn._kernels.Psi` record: ``ps.cc`` the centred
obstacle centres, ``ps.gc`` the centred goal).

The certificate covers the workspace with a tree of square cells (each
split 3 x 3) and resolves every cell by one of:

* **analytic tests** (pointwise, valid on cells that cross a boundary too) -
  no free point in the cell; or the goal's ``2k / |q - q_f|`` (or the
  workspace term) exceeds upper bounds on all other gradient terms; or, with
  the nearest obstacle (or the workspace boundary) as the *near* term and the
  sum of the other boundary terms linearised at the cell centre (error
  ``L_F rho``), the gradient's component tangential to, or radial about, the
  near centre cannot vanish (the near term is purely radial there);
* **exclusion** - the second-order Taylor model: the affine image
  ``g + H (x - q)`` of the cell stays farther from 0 than ``K rho**2 / 2``,
  with ``K`` a bound on psi's third derivative over the cell; or its
  preconditioned form: for a unit eigenvector ``e`` of ``H`` (eigenvalue
  ``lam``), ``e.grad psi(x) = e.g + lam e.(x - q) + e.R(x)`` with
  ``R(x) = int_0^1 (1 - t) D^3 psi(q + t v)[v, v, .] dt``, ``v = x - q``, so
  ``|e.R(x)| <= K_e rho**2 / 2`` where ``K_e`` bounds the directional
  ``||D^3 psi[., e, .]||`` over the cell (:func:`dir_bounds`); the cell is
  excluded when ``|e.g| - |lam| h (|e_x| + |e_y|) > K_e rho**2 / 2`` for
  either eigenvector;
* **one root** (:mod:`navfn._certify.kantorovich`) - two Newton steps from the
  cell centre give a point ``x*``; with ``A = H(x*)^-1``, ``eta >=
  |A grad psi(x*)|`` and ``L`` the preconditioned Lipschitz bound
  ``(K_e^2 / lam_e^2 + K_f^2 / lam_f^2)^(1/2)`` of ``A D grad psi`` over
  the disc ``B(x*, s)`` that just contains the cell (``e, f`` the
  eigenvectors of ``H(x*)``), a Kantorovich argument shows that
  ``B(x*, s)`` holds exactly one root when ``L eta <= 1/4`` and
  ``s + 2 eta < 2 (1 - 2 L eta) / L``.  The cell then holds that root or
  nothing.  At a stretched saddle near an obstacle the small eigenvalue's
  direction is tangential to the obstacle, where ``K_e`` is far below the
  full ``K``, so roots certify on coarse cells.

Bounds are evaluated in floating point with a relative safety margin (no
directed rounding), so the certificate is rigorous up to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bounds import dir_bounds, eig_frame
from .cells import cell_tests, parallelogram_dist
from .kantorovich import root_cells
from .points import grad_hess, newton, sym_eig_abs_min

__all__: list[str] = []

SLACK = 1e-11  # relative rounding allowance on computed gradients
SPLIT = 3  # children per side when a cell is split
HOPE = 2.0  # one-root test only where (cell's L bound) * rho < HOPE
MIN_ROOT_BATCH = 64  # smaller batches of root tests wait (see certify)
DEFER_MIN_H = 1e-4  # ... while the cells are larger than this times R0


# --------------------------------------------------------------------------
@dataclass
class Certificate:
    """Outcome of :func:`certify` (centred coordinates)."""

    roots: np.ndarray  # (n, 2) distinct certified roots of grad psi (no goal)
    certified: bool  # every cell resolved
    unresolved: np.ndarray  # (u, 3) cells [x, y, half-width] left open
    n_cells: int
    n_excluded: int
    n_analytic: int
    n_root_cells: int


def certify(
    ps,
    *,
    max_depth: int = 30,
    max_cells: int = 600_000,
    min_size: float = 1e-10,
    init: int = 32,
) -> Certificate:
    """Run the subdivision certificate (see the module docstring).

    Cells that would be split below half-width ``min_size * R0`` (only near
    a degenerate critical point, or in gaps narrower than about that), or
    beyond ``max_depth`` levels / ``max_cells`` cells, are left unresolved.
    """
    R0 = ps.R0
    h = R0 / init
    t = (np.arange(init) + 0.5) * (2 * h) - R0
    X = np.stack(np.meshgrid(t, t, indexing="ij"), -1).reshape(-1, 2)
    roots: list[tuple[np.ndarray, np.ndarray, float]] = []
    covers: list[np.ndarray] = []  # uniqueness radii s of the roots' discs
    n_cells = n_exc = n_an = n_root = 0
    unresolved = np.empty((0, 3))
    # children on a SPLIT x SPLIT grid
    o = 2.0 * np.arange(SPLIT) - (SPLIT - 1)
    offs = np.stack(np.meshgrid(o, o, indexing="ij"), -1).reshape(-1, 2)
    for _depth in range(max_depth):
        if not len(X):
            break
        n_cells += len(X)
        geo = cell_tests(ps, X, h)
        an = geo.inside
        n_an += int(an.sum())
        split = ~an & ~geo.valid
        idx = geo.open_
        if len(idx):
            q = X.take(idx, axis=0)
            g, H, tabs, K = geo.g, geo.H, geo.tabs, geo.K
            rho = h * np.sqrt(2.0)
            dist = parallelogram_dist(g, H[:, :, 0] * h, H[:, :, 1] * h)
            hn = np.abs(H).sum(axis=(1, 2))
            slack = SLACK * (tabs + hn * rho)
            exc = dist > 0.5 * K * rho * rho + slack
            # preconditioned exclusion, in each eigen-direction of H, on the
            # cells left open
            o = np.flatnonzero(~exc)
            qo, go, Ho, Ko = (a.take(o, axis=0) for a in (q, g, H, K))
            e, lam_e, lam_f = eig_frame(Ho)
            if _depth == 0:  # coarse cells: the directional bounds resolve ~nothing
                Ke = Kf = np.full(len(o), np.inf)
            else:
                _, _, Ke, Kf = dir_bounds(ps, qo, h, e, full=False)
            sp = h * (np.abs(e[:, 0]) + np.abs(e[:, 1]))
            ge = np.abs(e[:, 0] * go[:, 0] + e[:, 1] * go[:, 1])
            gf = np.abs(e[:, 0] * go[:, 1] - e[:, 1] * go[:, 0])
            r2 = 0.5 * rho * rho
            so = slack[o]
            with np.errstate(invalid="ignore"):
                exo = ge - np.abs(lam_e) * sp > Ke * r2 + so
                exo |= gf - np.abs(lam_f) * sp > Kf * r2 + so
            n_exc += len(q) - len(o) + int(exo.sum())
            # skip the root tests that cannot pass (a heuristic filter, and
            # skipping is sound): passing needs L s < 2 with s >= rho, and the
            # disc's L is about the cell's own bound th
            lam_min, _ = sym_eig_abs_min(Ho)
            with np.errstate(divide="ignore", invalid="ignore"):
                th = np.fmin(Ko / lam_min, np.hypot(Ke / lam_e, Kf / lam_f))
                hope = th * rho < HOPE
            cand = np.flatnonzero(~exo & hope)
            keep = np.zeros(len(q), dtype=bool)
            keep[o[~exo & ~hope]] = True
            # a root test costs about as much as splitting a few dozen cells:
            # defer small batches while the next level exists anyway
            # (deferring is sound: the cells are split and tested again)
            later = split.any() or keep.any()
            if len(cand) < MIN_ROOT_BATCH and later and h > DEFER_MIN_H * R0:
                keep[o[cand]] = True
                cand = cand[:0]
            if len(cand):
                qc, gc, Hc = (a.take(cand, axis=0) for a in (qo, go, Ho))
                ok, xr, Ar, er, sr = root_cells(ps, qc, gc, Hc, h, SLACK)
                roots.extend(zip(xr, Ar, er, strict=True))
                covers.append(sr)
                n_root += int(ok.sum())
                keep[o[cand[~ok]]] = True
            split[idx[keep]] = True
        S = X.compress(split, axis=0)
        if h / SPLIT < min_size * R0 or n_cells + len(offs) * len(S) > max_cells:
            unresolved = np.c_[S, np.full(len(S), h)]
            X = np.empty((0, 2))
            break
        h /= SPLIT
        X = (S[:, None, :] + h * offs[None]).reshape(-1, 2)
    else:
        unresolved = np.c_[X, np.full(len(X), h)]
    R = refine_roots(ps, roots).reshape(-1, 2)
    if roots:
        X0 = np.array([x for x, _, _ in roots])
        R = R[distinct(R, X0, np.concatenate(covers))]
    return Certificate(
        roots=R,
        certified=len(unresolved) == 0,
        unresolved=unresolved,
        n_cells=n_cells,
        n_excluded=n_exc,
        n_analytic=n_an,
        n_root_cells=n_root,
    )


def distinct(R: np.ndarray, X0: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Indices of one report per distinct root (proven, not by a tolerance).

    Report ``i`` certified that its disc ``B(X0_i, s_i)`` holds exactly one
    root, ``R_i`` (refined, within ``eps_i << s_i`` of ``X0_i``).  So report
    ``j`` has the same root iff ``R_j`` lies in that disc: then it is that
    root; otherwise it differs from ``R_i``, which is in the disc.  (The
    refined points are within rounding of the true roots, which lie either
    within ``eps_i`` of ``X0_i`` or beyond ``s_i``, so the test is robust.)
    """
    d = np.hypot(R[None, :, 0] - X0[:, None, 0], R[None, :, 1] - X0[:, None, 1])
    same = d <= s[:, None]
    same |= same.T
    rows = same.tolist()
    keep: list[int] = []
    for j in range(len(R)):  # greedy over a few dozen reports
        row = rows[j]
        if not any(row[i] for i in keep):
            keep.append(j)
    return np.array(keep, dtype=int)


def refine_roots(ps, roots) -> np.ndarray:
    """Polish the certified roots to ~1e-13 (batched Newton on all of them).

    Each Newton limit is accepted when it lies in its root's existence ball
    ``B(x*, eps)`` (which holds exactly the certified root); otherwise the
    chord iteration ``x - A grad psi(x)``, a contraction of that ball, is
    used instead.
    """
    if not roots:
        return np.empty((0, 2))
    X0 = np.array([x for x, _, _ in roots])
    A = np.array([a for _, a, _ in roots])
    rad = np.array([r for _, _, r in roots])
    xs, conv = newton(ps, X0, 1e-13, 30)
    tol = 1e-12 * ps.R0
    off = np.hypot(*(xs - X0).T)
    bad = np.flatnonzero(~conv | (off > rad + tol))
    if len(bad):
        x = X0[bad].copy()
        for _ in range(200):
            g, _, _, _ = grad_hess(ps, x)
            st = np.einsum("nij,nj->ni", A[bad], g)
            x -= st
            if np.all(np.hypot(st[:, 0], st[:, 1]) <= tol):
                break
        xs[bad] = x
    return xs
