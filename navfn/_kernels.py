"""The psi kernel of :class:`navfn.NavigationFunction` and friends (private).

psi and its derivatives for a batch of points ``q`` (N, 2) given in
coordinates centred on the workspace centre ``c0``, plus the stable softplus.
Every kernel takes a :class:`Geometry` (the frozen record of a sphere world:
centred obstacle centres, radii and the precomputed arrays of the fast
forms), the points, the goal (centred; (2,) or one per row (N, 2)) and ``k``
(a scalar or one per row (N,)).  Rows are processed in blocks of
:data:`CHUNK` so that the (rows, M) temporaries stay in cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__: list[str] = []

#: Rows per block in the vectorized kernels (keeps (rows, M) blocks in cache).
CHUNK = 2048
#: An obstacle term whose ``beta_j`` (from the fast expanded form) falls below
#: this fraction of the world's squared scale is recomputed from differences.
FIX_REL = 1e-3


@dataclass(frozen=True, eq=False)
class Geometry:
    """The frozen record of a sphere world that every psi kernel reads.

    Coordinates are centred on the workspace centre ``c0`` (smaller
    magnitudes).  Build it with :func:`geometry`.

    Attributes
    ----------
    c0 : ndarray, shape (2,)
        Workspace centre (world coordinates).
    R0 : float
        Workspace radius.
    cc : ndarray, shape (M, 2)
        Obstacle centres minus ``c0``.
    radii, r2 : ndarray, shape (M,)
        Obstacle radii and their squares.
    caug : ndarray, shape (4, M)
        ``beta_j = [x, y, 1, |q|**2] @ caug`` (the fast expanded form).
    c1 : ndarray, shape (M, 3)
        ``[1, cx, cy]`` per obstacle (``w @ c1`` gives the weighted sums).
    fix_thr : float
        Below this ``beta_j`` the fast form is recomputed from differences.
    """

    c0: np.ndarray
    R0: float
    cc: np.ndarray
    radii: np.ndarray
    r2: np.ndarray
    caug: np.ndarray
    c1: np.ndarray
    fix_thr: float

    @property
    def m(self) -> int:
        """Number of obstacles."""
        return len(self.radii)


def geometry(world) -> Geometry:
    """The :class:`Geometry` of a :class:`topo.SphereWorld`."""
    c0 = np.array(world.boundary.center, dtype=float)
    R0 = float(world.boundary.radius)
    centers = np.array(world.centers, dtype=float).reshape(-1, 2)
    radii = np.array(world.radii, dtype=float)
    cc = centers - c0
    cc2 = np.sum(cc**2, axis=1)
    m = len(radii)
    # beta_j = [x, y, 1, |q|^2] @ [-2cx, -2cy, |c|^2 - r^2, 1]^T
    caug = np.empty((4, m))
    caug[0] = -2.0 * cc[:, 0]
    caug[1] = -2.0 * cc[:, 1]
    caug[2] = cc2 - radii**2
    caug[3] = 1.0
    arrays = [c0, cc, radii, radii**2, caug, np.c_[np.ones(m), cc]]
    for a in arrays:
        a.setflags(write=False)
    c0, cc, radii, r2, caug, c1 = arrays
    fix_thr = FIX_REL * (R0**2 + (cc2.max() if m else 0.0))
    return Geometry(c0, R0, cc, radii, r2, caug, c1, float(fix_thr))


def setup(nf) -> None:
    """Set the centred arrays other modules still read on ``nf`` (from ``__init__``)."""
    geo = nf._geo
    nf._cc = geo.cc
    nf._gc = nf.goal - geo.c0
    nf._vg = geo.cc - nf._gc  # goal -> obstacle centre
    nf._vgn = np.hypot(nf._vg[:, 0], nf._vg[:, 1])
    nf._caug = geo.caug
    nf._c1 = geo.c1
    nf._r2 = geo.r2
    nf._fix_thr = geo.fix_thr


def _col(k):
    """``k`` as a scalar or a column (N, 1) for products with (N, 2) arrays."""
    return k if np.ndim(k) == 0 else np.asarray(k)[:, None]


def softplus(x: np.ndarray) -> np.ndarray:
    """``log(1 + e**x)`` without overflow; ``softplus(-inf) = 0``."""
    with np.errstate(invalid="ignore"):
        return np.maximum(x, 0.0) + np.log1p(np.exp(-np.abs(x)))


def log_beta(geo: Geometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(log beta, status)``; status 1 free, 0 on a boundary, -1 outside."""
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (geo.R0 - d0) * (geo.R0 + d0)
    stat = np.sign(b0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = np.log(np.abs(b0))
        if len(geo.radii):
            n = len(q)
            for s in range(0, n, CHUNK):
                e = min(n, s + CHUNK)
                dx = q[s:e, 0, None] - geo.cc[None, :, 0]
                dy = q[s:e, 1, None] - geo.cc[None, :, 1]
                dj = np.sqrt(dx * dx + dy * dy)
                bj = (dj - geo.radii) * (dj + geo.radii)
                lb[s:e] += np.log(np.abs(bj)).sum(axis=1)
                stat[s:e] = np.minimum(stat[s:e], np.sign(bj).min(axis=1))
    return lb, stat


def grad_log_beta(geo: Geometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fast ``grad log beta`` (N, 2) and a free-space mask (N,)."""
    n = len(q)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (geo.R0 - d0) * (geo.R0 + d0)
    ok = b0 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = 2.0 / b0
    out = q * (-w0)[:, None]  # grad log beta_0 = -2 q / beta_0
    if not len(geo.radii):
        return out, ok
    qa = np.empty((min(n, CHUNK), 4))
    for s in range(0, n, CHUNK):
        e = min(n, s + CHUNK)
        qs = q[s:e]
        a = qa[: e - s]
        a[:, :2] = qs
        a[:, 2] = 1.0
        a[:, 3] = qs[:, 0] * qs[:, 0] + qs[:, 1] * qs[:, 1]
        b = a @ geo.caug  # beta_j, (rows, M)
        low = np.flatnonzero(b.min(axis=1) < geo.fix_thr)
        if len(low):
            dx = qs[low, 0, None] - geo.cc[None, :, 0]
            dy = qs[low, 1, None] - geo.cc[None, :, 1]
            dj = np.sqrt(dx * dx + dy * dy)
            bl = (dj - geo.radii) * (dj + geo.radii)
            b[low] = bl
            ok[s + low] &= bl.min(axis=1) > 0
        with np.errstate(divide="ignore"):
            np.divide(2.0, b, out=b)  # w_j = 2 / beta_j
        # sum_j w_j (q - c_j) = q * sum_j w_j - w @ C, one product
        with np.errstate(invalid="ignore"):
            sw = b @ geo.c1  # (rows, 3): [sum w, w @ cx, w @ cy]
            out[s:e] += qs * sw[:, :1] - sw[:, 1:]
    return out, ok


def derivs(geo: Geometry, q: np.ndarray, hess: bool):
    """Precise ``(log beta, grad log beta, hess log beta | None, free)``."""
    n = len(q)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (geo.R0 - d0) * (geo.R0 + d0)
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
        for s in range(0, n if len(geo.radii) else 0, CHUNK):
            e = min(n, s + CHUNK)
            dx = q[s:e, 0, None] - geo.cc[None, :, 0]
            dy = q[s:e, 1, None] - geo.cc[None, :, 1]
            dj = np.sqrt(dx * dx + dy * dy)
            bj = (dj - geo.radii) * (dj + geo.radii)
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


def psi(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """psi (N,): ``-inf`` at the goal, ``+inf`` on a boundary, NaN outside."""
    lb, stat = log_beta(geo, q)
    d = q - gc
    with np.errstate(divide="ignore", invalid="ignore"):
        out = k * np.log(d[:, 0] ** 2 + d[:, 1] ** 2) - lb
    return np.where(stat > 0, out, np.where(stat == 0, np.inf, np.nan))


def psi_gradient(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """Fast ``grad psi`` (N, 2); NaN at the goal and outside open free space."""
    gb, ok = grad_log_beta(geo, q)
    d = q - gc
    gam = d[:, 0] ** 2 + d[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        g = (2.0 * k / gam)[:, None] * d - gb
    g[~ok] = np.nan
    return g


def direction(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """Unit ``-grad psi`` (N, 2); 0 at the goal and at critical points."""
    gb, ok = grad_log_beta(geo, q)
    d = q - gc
    gam = d[:, 0] ** 2 + d[:, 1] ** 2
    v = 2.0 * _col(k) * d - gam[:, None] * gb
    nrm = np.hypot(v[:, 0], v[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(nrm[:, None] > 0, -v / nrm[:, None], 0.0)
    u[~ok] = np.nan
    return u


def psi_parts(geo: Geometry, q: np.ndarray, gc, k, hess: bool):
    """psi with its gradient (and Hessian) plus the shared pieces."""
    lb, gb, hb, ok = derivs(geo, q, hess)
    d = q - gc
    kc = _col(k)
    gam = d[:, 0] ** 2 + d[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log(gam)
        psi = k * lg - lb
        gl = 2.0 * d / gam[:, None]
        gpsi = kc * gl - gb
        hpsi = None
        if hess:
            hpsi = -hb
            ik = 2.0 * k / gam
            hpsi[:, 0, 0] += ik
            hpsi[:, 1, 1] += ik
            k3 = k if np.ndim(k) == 0 else np.asarray(k)[:, None, None]
            hpsi -= k3 * gl[:, :, None] * gl[:, None, :]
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


def psi_hessian(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """psi's Hessian (N, 2, 2); NaN at the goal and outside open free space."""
    p = psi_parts(geo, q, gc, k, hess=True)
    h = p["hpsi"]
    h[~p["ok"]] = np.nan
    return h


def phi_parts(geo: Geometry, q: np.ndarray, gc, k: float, hess: bool):
    """psi's parts plus ``(phi, 1 - s, phi / gamma, -log s)`` with ``s = phi**k``."""
    p = psi_parts(geo, q, gc, k, hess)
    psi = p["psi"]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        sp_pos = softplus(psi)  # -log(1 - s)
        sp_neg = softplus(-psi)  # -log s
        one_ms = np.exp(-sp_pos)
        phi = np.exp(-sp_neg / k)
        pg = np.exp(-(p["lb"] + sp_pos) / k)  # phi / gamma
    return p, phi, one_ms, pg, sp_neg


def phi_hessian(k: float, p: dict, phi, one_ms, pg, sp_neg) -> np.ndarray:
    """phi's Hessian (N, 2, 2) from :func:`phi_parts` (not masked outside free space)."""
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
