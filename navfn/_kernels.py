"""Numerical kernels of :class:`navfn.NavigationFunction` (private).

psi and its derivatives for a batch of points ``q`` (N, 2) given in
coordinates centred on the workspace centre ``c0``, plus the stable softplus.
Each kernel takes the :class:`~navfn.function.NavigationFunction` ``nf`` and
reads only its precomputed arrays (``R0``, ``k``, ``radii``, ``_cc``, ``_gc``,
``_caug``, ``_c1``, ``_fix_thr``; :func:`setup` sets the private ones).  Rows
are processed in blocks of :data:`CHUNK` so that the (rows, M) temporaries
stay in cache.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []

#: Rows per block in the vectorized kernels (keeps (rows, M) blocks in cache).
CHUNK = 2048
#: An obstacle term whose ``beta_j`` (from the fast expanded form) falls below
#: this fraction of the world's squared scale is recomputed from differences.
FIX_REL = 1e-3


def setup(nf) -> None:
    """Set the centred arrays the kernels read on ``nf`` (from ``__init__``)."""
    # Kernels work in coordinates centred on c0 (smaller magnitudes).
    nf._cc = nf.centers - nf.c0
    nf._gc = nf.goal - nf.c0
    nf._vg = nf._cc - nf._gc  # goal -> obstacle centre
    nf._vgn = np.hypot(nf._vg[:, 0], nf._vg[:, 1])
    cc2 = np.sum(nf._cc**2, axis=1)
    m = len(nf.radii)
    # beta_j = [x, y, 1, |q|^2] @ [-2cx, -2cy, |c|^2 - r^2, 1]^T
    nf._caug = np.empty((4, m))
    nf._caug[0] = -2.0 * nf._cc[:, 0]
    nf._caug[1] = -2.0 * nf._cc[:, 1]
    nf._caug[2] = cc2 - nf.radii**2
    nf._caug[3] = 1.0
    nf._c1 = np.c_[np.ones(m), nf._cc]
    nf._r2 = nf.radii**2
    nf._fix_thr = FIX_REL * (nf.R0**2 + (cc2.max() if m else 0.0))


def softplus(x: np.ndarray) -> np.ndarray:
    """``log(1 + e**x)`` without overflow; ``softplus(-inf) = 0``."""
    with np.errstate(invalid="ignore"):
        return np.maximum(x, 0.0) + np.log1p(np.exp(-np.abs(x)))


def log_beta(nf, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(log beta, status)``; status 1 free, 0 on a boundary, -1 outside."""
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (nf.R0 - d0) * (nf.R0 + d0)
    stat = np.sign(b0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = np.log(np.abs(b0))
        if len(nf.radii):
            n = len(q)
            for s in range(0, n, CHUNK):
                e = min(n, s + CHUNK)
                dx = q[s:e, 0, None] - nf._cc[None, :, 0]
                dy = q[s:e, 1, None] - nf._cc[None, :, 1]
                dj = np.sqrt(dx * dx + dy * dy)
                bj = (dj - nf.radii) * (dj + nf.radii)
                lb[s:e] += np.log(np.abs(bj)).sum(axis=1)
                stat[s:e] = np.minimum(stat[s:e], np.sign(bj).min(axis=1))
    return lb, stat


def grad_log_beta(nf, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fast ``grad log beta`` (N, 2) and a free-space mask (N,)."""
    n = len(q)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (nf.R0 - d0) * (nf.R0 + d0)
    ok = b0 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = 2.0 / b0
    out = q * (-w0)[:, None]  # grad log beta_0 = -2 q / beta_0
    if not len(nf.radii):
        return out, ok
    qa = np.empty((min(n, CHUNK), 4))
    for s in range(0, n, CHUNK):
        e = min(n, s + CHUNK)
        qs = q[s:e]
        a = qa[: e - s]
        a[:, :2] = qs
        a[:, 2] = 1.0
        a[:, 3] = qs[:, 0] * qs[:, 0] + qs[:, 1] * qs[:, 1]
        b = a @ nf._caug  # beta_j, (rows, M)
        low = np.flatnonzero(b.min(axis=1) < nf._fix_thr)
        if len(low):
            dx = qs[low, 0, None] - nf._cc[None, :, 0]
            dy = qs[low, 1, None] - nf._cc[None, :, 1]
            dj = np.sqrt(dx * dx + dy * dy)
            bl = (dj - nf.radii) * (dj + nf.radii)
            b[low] = bl
            ok[s + low] &= bl.min(axis=1) > 0
        with np.errstate(divide="ignore"):
            np.divide(2.0, b, out=b)  # w_j = 2 / beta_j
        # sum_j w_j (q - c_j) = q * sum_j w_j - w @ C, one product
        sw = b @ nf._c1  # (rows, 3): [sum w, w @ cx, w @ cy]
        out[s:e] += qs * sw[:, :1] - sw[:, 1:]
    return out, ok


def derivs(nf, q: np.ndarray, hess: bool):
    """Precise ``(log beta, grad log beta, hess log beta | None, free)``."""
    n = len(q)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (nf.R0 - d0) * (nf.R0 + d0)
    ok = b0 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = np.log(np.abs(b0))
        w0 = 2.0 / b0
        g = q * (-w0)[:, None]
        h = None
        if hess:
            h = np.zeros((n, 2, 2))
            ww = w0 * w0
            h[:, 0, 0] = -w0 - ww * q[:, 0] ** 2
            h[:, 1, 1] = -w0 - ww * q[:, 1] ** 2
            h[:, 0, 1] = -ww * q[:, 0] * q[:, 1]
        for s in range(0, n if len(nf.radii) else 0, CHUNK):
            e = min(n, s + CHUNK)
            dx = q[s:e, 0, None] - nf._cc[None, :, 0]
            dy = q[s:e, 1, None] - nf._cc[None, :, 1]
            dj = np.sqrt(dx * dx + dy * dy)
            bj = (dj - nf.radii) * (dj + nf.radii)
            ok[s:e] &= bj.min(axis=1) > 0
            lb[s:e] += np.log(np.abs(bj)).sum(axis=1)
            w = 2.0 / bj
            wx, wy = w * dx, w * dy
            g[s:e, 0] += wx.sum(axis=1)
            g[s:e, 1] += wy.sum(axis=1)
            if hess:
                ws = w.sum(axis=1)
                h[s:e, 0, 0] += ws - (wx * wx).sum(axis=1)
                h[s:e, 1, 1] += ws - (wy * wy).sum(axis=1)
                h[s:e, 0, 1] -= (wx * wy).sum(axis=1)
        if hess:
            h[:, 1, 0] = h[:, 0, 1]
    return lb, g, h, ok


def psi_parts(nf, q: np.ndarray, hess: bool):
    """psi with its gradient (and Hessian) plus the shared pieces."""
    lb, gb, hb, ok = nf._derivs(q, hess)
    d = q - nf._gc
    gam = d[:, 0] ** 2 + d[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log(gam)
        psi = nf.k * lg - lb
        gl = 2.0 * d / gam[:, None]
        gpsi = nf.k * gl - gb
        hpsi = None
        if hess:
            hpsi = -hb
            ik = 2.0 * nf.k / gam
            hpsi[:, 0, 0] += ik
            hpsi[:, 1, 1] += ik
            hpsi -= nf.k * gl[:, :, None] * gl[:, None, :]
    return dict(
        d=d,
        gam=gam,
        lg=lg,
        lb=lb,
        gb=gb,
        hb=hb,
        ok=ok,
        psi=psi,
        gpsi=gpsi,
        hpsi=hpsi,
    )


def phi_parts(nf, q: np.ndarray, hess: bool):
    """psi's parts plus ``(phi, 1 - s, phi / gamma, -log s)`` with ``s = phi**k``."""
    p = nf._psi_parts(q, hess)
    k, psi = nf.k, p["psi"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        sp_pos = softplus(psi)  # -log(1 - s)
        sp_neg = softplus(-psi)  # -log s
        one_ms = np.exp(-sp_pos)
        phi = np.exp(-sp_neg / k)
        pg = np.exp(-(p["lb"] + sp_pos) / k)  # phi / gamma
    return p, phi, one_ms, pg, sp_neg


def phi_hessian(nf, p: dict, phi, one_ms, pg, sp_neg) -> np.ndarray:
    """phi's Hessian (N, 2, 2) from :func:`phi_parts` (not masked outside free space)."""
    k = nf.k
    d, gb, hb = p["d"], p["gb"], p["hb"]
    s = np.exp(-sp_neg)
    c = one_ms / k - s
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        sg = np.exp(-sp_neg - p["lg"])  # s / gamma
    sg = np.where(p["gam"] > 0, sg, 0.0)
    eye = np.eye(2)[None]
    dd = d[:, :, None] * d[:, None, :]
    dg = d[:, :, None] * gb[:, None, :]
    gg = gb[:, :, None] * gb[:, None, :]
    # (1 - s)[2P I - 4(1+k) P (s/gamma) dd' - 2cP(dg' + gd') + (phi/k)(c gg' - H)]
    t = (
        2.0 * pg[:, None, None] * eye
        - (4.0 * (1.0 + k) * pg * sg)[:, None, None] * dd
        - (2.0 * c * pg)[:, None, None] * (dg + dg.transpose(0, 2, 1))
    )
    at_goal = p["gam"] == 0
    with np.errstate(invalid="ignore"):
        t2 = (phi / k)[:, None, None] * (c[:, None, None] * gg - hb)
    t2[at_goal] = 0.0
    return one_ms[:, None, None] * (t + t2)
