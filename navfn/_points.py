"""Point kernels of the certificate: psi's gradient and Hessian at centred
points, 2x2 solves and eigenvalue magnitudes, and the batched Newton
iteration on ``grad psi = 0`` (see :mod:`navfn._certify`)."""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


# --------------------------------------------------------------------------
# point kernels
def grad_hess(nf, q: np.ndarray):
    """psi's gradient, Hessian, clearance and term scale at centred points.

    Returns ``(g (n,2), H (n,2,2), clearance (n,), tabs (n,))`` where ``tabs``
    is the sum of the magnitudes of the gradient terms (rounding scale).
    """
    n = len(q)
    k = nf.k
    d = q - nf._gc
    gam = d[:, 0] ** 2 + d[:, 1] ** 2
    dn = np.sqrt(gam)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (nf.R0 - d0) * (nf.R0 + d0)
    clear = nf.R0 - d0
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = 2.0 / b0
        gl = 2.0 * d / gam[:, None]
        g = k * gl + q * w0[:, None]
        tabs = 2.0 * k / dn + w0 * d0
        ik = 2.0 * k / gam
        h = np.empty((n, 2, 2))
        ww = w0 * w0
        h[:, 0, 0] = ik + w0 + ww * q[:, 0] ** 2
        h[:, 1, 1] = ik + w0 + ww * q[:, 1] ** 2
        h[:, 0, 1] = ww * q[:, 0] * q[:, 1]
        h -= k * gl[:, :, None] * gl[:, None, :]
        if len(nf.radii):
            dx = q[:, 0, None] - nf._cc[None, :, 0]
            dy = q[:, 1, None] - nf._cc[None, :, 1]
            dj = np.sqrt(dx * dx + dy * dy)
            clear = np.minimum(clear, (dj - nf.radii).min(axis=1))
            bj = (dj - nf.radii) * (dj + nf.radii)
            w = 2.0 / bj
            wx, wy = w * dx, w * dy
            g[:, 0] -= wx.sum(axis=1)
            g[:, 1] -= wy.sum(axis=1)
            tabs += (w * dj).sum(axis=1)
            ws = w.sum(axis=1)
            h[:, 0, 0] -= ws - (wx * wx).sum(axis=1)
            h[:, 1, 1] -= ws - (wy * wy).sum(axis=1)
            h[:, 0, 1] += (wx * wy).sum(axis=1)
        h[:, 1, 0] = h[:, 0, 1]
    return g, h, clear, tabs


def solve2(h: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(H^-1 g, det H)`` for stacks of symmetric 2x2 systems."""
    a, b, c = h[:, 0, 0], h[:, 0, 1], h[:, 1, 1]
    det = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (c * g[:, 0] - b * g[:, 1]) / det
        y = (a * g[:, 1] - b * g[:, 0]) / det
    return np.stack([x, y], axis=1), det


def sym_eig_abs_min(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min |lambda|, max |lambda|)`` of symmetric 2x2 matrices."""
    a, b, c = h[:, 0, 0], h[:, 0, 1], h[:, 1, 1]
    m = 0.5 * (a + c)
    r = np.hypot(0.5 * (a - c), b)
    lo, hi = m - r, m + r
    return np.minimum(np.abs(lo), np.abs(hi)), np.maximum(np.abs(lo), np.abs(hi))


def newton(nf, q: np.ndarray, tol: float, max_iter: int):
    """Batched, clearance-limited Newton on grad psi = 0 (centred coords)."""
    q = np.array(q, dtype=float, copy=True)
    n = len(q)
    conv = np.zeros(n, dtype=bool)
    alive = np.ones(n, dtype=bool)
    stol = tol * nf.R0
    for _ in range(max_iter):
        idx = np.flatnonzero(alive & ~conv)
        if not len(idx):
            break
        g, h, clear, _ = grad_hess(nf, q.take(idx, axis=0))
        step, _ = solve2(h, g)
        sn = np.hypot(step[:, 0], step[:, 1])
        bad = ~np.isfinite(sn) | ~(clear > 0)
        alive[idx[bad]] = False
        lim = 0.5 * clear
        with np.errstate(invalid="ignore", divide="ignore"):
            fac = np.where(sn > lim, lim / sn, 1.0)
        good = ~bad
        q[idx[good]] -= step.compress(good, axis=0) * fac[good, None]
        conv[idx[good & (sn <= stol)]] = True
    return q, conv & alive
