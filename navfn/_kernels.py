"""The one psi kernel behind every navfn evaluation (private).

psi and its derivatives for a batch of points ``q`` (N, 2) given in
coordinates centred on the workspace centre ``c0``, plus the stable softplus.
Every kernel takes a :class:`Geometry` (the frozen record of a sphere world:
centred obstacle centres, radii and the precomputed arrays of the fast
forms), the points, the goal (centred; (2,) or one per row (N, 2)) and ``k``
(a scalar or one per row (N,)).  Rows are processed in blocks of
:data:`CHUNK` so that the (rows, M) temporaries stay in cache.

* :func:`evaluate` -- psi, its gradient and Hessian up to an order (the
  difference form), with the certificate's clearance and rounding scale;
  :func:`psi`, :func:`psi_gradient` (also the fast expanded form),
  :func:`psi_hessian`, :func:`direction` and the phi helpers are views of it.
* :func:`newton` / :func:`newton_step` -- the one Newton iteration on
  ``grad psi = 0`` (used by the certificate, the tracers and the k-scan).
* :func:`clearance`, :func:`project` -- the nearest boundary.
* :class:`Psi` / :func:`psi_of` -- one function's record (geometry, goal,
  ``k``) for the certificate.

Users: :class:`navfn.NavigationFunction`, :class:`navfn.NavigationFunctions`,
``navfn._tracer`` (flows and stable manifolds), ``navfn._certify`` and
``navfn._continuation`` (the k-scan).
"""

from __future__ import annotations

import weakref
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


_GEOMETRIES: dict[int, tuple[weakref.ref, Geometry]] = {}


def geometry(world) -> Geometry:
    """The :class:`Geometry` of a :class:`topo.SphereWorld` (cached per world).

    Worlds are immutable, so the record is built once per world object (kept
    while the world lives; worlds are unhashable, so the cache is by id with
    a weak reference).
    """
    hit = _GEOMETRIES.get(id(world))
    if hit is not None and hit[0]() is world:
        return hit[1]
    geo = _build_geometry(world)
    key = id(world)
    try:
        ref = weakref.ref(world, lambda _, key=key: _GEOMETRIES.pop(key, None))
    except TypeError:  # not weak-referenceable: no cache
        return geo
    _GEOMETRIES[key] = (ref, geo)
    return geo


def _build_geometry(world) -> Geometry:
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


@dataclass(frozen=True, eq=False)
class Psi:
    """One psi: a :class:`Geometry` with its centred goal and ``k``.

    What the critical-point certificate reads (build it with :func:`psi_of`).
    The geometry's arrays are repeated as plain fields (the certificate reads
    them in its inner loops).

    Attributes
    ----------
    geo : Geometry
    gc : ndarray, shape (2,)
        Goal minus ``geo.c0``.
    k : float
    vg : ndarray, shape (M, 2)
        Goal -> obstacle centre (centred coordinates).
    vgn : ndarray, shape (M,)
        Their lengths.
    R0, c0, cc, radii, r2
        Those of ``geo``.
    """

    geo: Geometry
    gc: np.ndarray
    k: float
    vg: np.ndarray
    vgn: np.ndarray
    R0: float
    c0: np.ndarray
    cc: np.ndarray
    radii: np.ndarray
    r2: np.ndarray


def psi_of(geo: Geometry, goal, k: float) -> Psi:
    """The :class:`Psi` of goal ``goal`` (world coordinates) and ``k``."""
    gc = np.asarray(goal, dtype=float) - geo.c0
    vg = geo.cc - gc
    vgn = np.hypot(vg[:, 0], vg[:, 1])
    for a in (gc, vg, vgn):
        a.setflags(write=False)
    return Psi(geo, gc, float(k), vg, vgn, geo.R0, geo.c0, geo.cc, geo.radii, geo.r2)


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
        out = q * (-w0)[:, None]  # grad log beta_0 = -2 q / beta_0 (NaN: masked)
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


def log_beta_derivs(q, w0, sums, hess: bool):
    """``grad log beta`` (N, 2) and its Hessian (N, 2, 2) | None from term sums.

    The one place where the derivatives of ``log beta`` are assembled: from
    the workspace's ``w0 = 2 / beta_0`` (N,) and the obstacle sums ``sums =
    (sw, sx, sy, sxx, syy, sxy)`` (each (N,)) of ``w_j = 2 / beta_j``,
    ``w_j (q - c_j)`` (x and y) and the products of those, or ``None``
    without obstacles.  ``grad log beta = -w0 q + sum_j w_j (q - c_j)`` and
    ``d2 log beta = -w0 I - w0^2 q q^T + sum_j (w_j I - w_j^2 (q - c_j)
    (q - c_j)^T)``.  :func:`derivs` sums the terms row-major over blocks,
    the certificate obstacle-major at its cell centres.
    """
    g = q * (-w0)[:, None]
    if sums is not None:
        sw, sx, sy, sxx, syy, sxy = sums
        g[:, 0] += sx
        g[:, 1] += sy
    if not hess:
        return g, None
    h = np.empty((len(q), 2, 2))
    ww = w0 * w0
    h[:, 0, 0] = -w0 - ww * q[:, 0] ** 2
    h[:, 1, 1] = -w0 - ww * q[:, 1] ** 2
    h[:, 0, 1] = -ww * q[:, 0] * q[:, 1]
    if sums is not None:
        h[:, 0, 0] += sw - sxx
        h[:, 1, 1] += sw - syy
        h[:, 0, 1] -= sxy
    h[:, 1, 0] = h[:, 0, 1]
    return g, h


def psi_derivs(d, gam, k, gb, hb):
    """``(grad log gamma, grad psi, Hessian of psi | None)`` from log beta's.

    ``psi = k log gamma - log beta`` with ``d = q - q_f`` (N, 2), ``gam =
    |d|^2``; ``k`` a scalar or one per row.  ``hb`` is reused in place.
    """
    gl = 2.0 * d / gam[:, None]
    gpsi = _col(k) * gl - gb
    if hb is None:
        return gl, gpsi, None
    hpsi = np.negative(hb, out=hb)
    ik = 2.0 * k / gam
    hpsi[:, 0, 0] += ik
    hpsi[:, 1, 1] += ik
    k3 = k if np.ndim(k) == 0 else np.asarray(k)[:, None, None]
    hpsi -= k3 * gl[:, :, None] * gl[:, None, :]
    return gl, gpsi, hpsi


def derivs(
    geo: Geometry, q: np.ndarray, hess: bool, *, logs: bool = True, scale: bool = False
):
    """Precise ``(log beta | None, grad log beta, hess log beta | None, free, extra)``.

    ``extra`` is None, or with ``scale`` the pair ``(clearance (N,), sum of
    |grad log beta_j| (N,))`` (the certificate's rounding scale).  Call it
    under ``np.errstate(divide="ignore", invalid="ignore")`` (as
    :func:`evaluate` does).
    """
    n = len(q)
    d0 = np.hypot(q[:, 0], q[:, 1])
    b0 = (geo.R0 - d0) * (geo.R0 + d0)
    ok = b0 > 0
    lb = np.log(np.abs(b0)) if logs else None
    w0 = 2.0 / b0
    if scale:
        clear = geo.R0 - d0
        tabs = w0 * d0
    sums = None
    if len(geo.radii):
        sums = np.empty((6 if hess else 3, n))
    for s in range(0, n if len(geo.radii) else 0, CHUNK):
        e = min(n, s + CHUNK)
        dx = q[s:e, 0, None] - geo.cc[None, :, 0]
        dy = q[s:e, 1, None] - geo.cc[None, :, 1]
        dj = np.sqrt(dx * dx + dy * dy)
        dmr = dj - geo.radii
        bj = dmr * (dj + geo.radii)  # > 0 exactly where dmr > 0
        dmin = dmr.min(axis=1)
        ok[s:e] &= dmin > 0
        if logs:
            lb[s:e] += np.log(np.abs(bj)).sum(axis=1)
        w = 2.0 / bj
        wx, wy = w * dx, w * dy
        wx.sum(axis=1, out=sums[1, s:e])
        wy.sum(axis=1, out=sums[2, s:e])
        if hess:
            w.sum(axis=1, out=sums[0, s:e])
            (wx * wx).sum(axis=1, out=sums[3, s:e])
            (wy * wy).sum(axis=1, out=sums[4, s:e])
            (wx * wy).sum(axis=1, out=sums[5, s:e])
        if scale:
            np.minimum(clear[s:e], dmin, out=clear[s:e])
            tabs[s:e] += (w * dj).sum(axis=1)
    if sums is not None and not hess:
        sums = (None, sums[1], sums[2], None, None, None)
    g, h = log_beta_derivs(q, w0, sums, hess)
    return lb, g, h, ok, ((clear, tabs) if scale else None)


def psi(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """psi (N,): ``-inf`` at the goal, ``+inf`` on a boundary, NaN outside."""
    lb, stat = log_beta(geo, q)
    d = q - gc
    with np.errstate(divide="ignore", invalid="ignore"):
        out = k * np.log(d[:, 0] ** 2 + d[:, 1] ** 2) - lb
    return np.where(stat > 0, out, np.where(stat == 0, np.inf, np.nan))


def psi_gradient(geo: Geometry, q: np.ndarray, gc, k, fast: bool = True) -> np.ndarray:
    """``grad psi`` (N, 2); NaN at the goal and outside open free space.

    ``fast``: the expanded form of :func:`grad_log_beta` (matrix products;
    fastest for many rows), else the difference form of :func:`derivs`
    (fewer numpy calls: faster for small batches).  They agree to rounding.
    """
    if fast:
        gb, ok = grad_log_beta(geo, q)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            _, gb, _, ok, _ = derivs(geo, q, False, logs=False)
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


def evaluate(
    geo: Geometry,
    q: np.ndarray,
    gc,
    k,
    order: int = 2,
    *,
    value: bool = True,
    scale: bool = False,
) -> dict:
    """The psi kernel: psi and its derivatives up to ``order`` at the rows of ``q``.

    Parameters
    ----------
    geo : Geometry
    q : ndarray, shape (N, 2)
        Points relative to ``geo.c0``.
    gc : ndarray, shape (2,) or (N, 2)
        The goal relative to ``geo.c0``, or one per row.
    k : float or ndarray, shape (N,)
    order : {1, 2}
        1: gradient; 2: gradient and Hessian.
    value : bool
        Also psi itself (the logs).
    scale : bool
        Also the clearance and the sum of the gradient terms' magnitudes.

    Returns
    -------
    dict
        ``d`` (q - goal), ``gam``, ``gl`` (grad log gamma), ``ok`` (open
        free space), ``gb`` / ``gpsi`` (grad log beta / grad psi), ``hb`` /
        ``hpsi`` (Hessians, None unless ``order == 2``), ``lb`` / ``lg`` /
        ``psi`` (None unless ``value``), ``clear`` / ``tabs`` (None unless
        ``scale``).  Not masked outside free space.
    """
    hess = order >= 2
    lg = psi = clear = tabs = None
    with np.errstate(divide="ignore", invalid="ignore"):
        lb, gb, hb, ok, extra = derivs(geo, q, hess, logs=value, scale=scale)
        d = q - gc
        gam = d[:, 0] ** 2 + d[:, 1] ** 2
        if value:
            lg = np.log(gam)
            psi = k * lg - lb
        gl, gpsi, hpsi = psi_derivs(d, gam, k, gb, None if hb is None else hb.copy())
        if scale:
            clear, tb = extra
            tabs = 2.0 * k / np.sqrt(gam) + tb
    return dict(
        d=d,
        gam=gam,
        gl=gl,
        lg=lg,
        lb=lb,
        gb=gb,
        hb=hb,
        ok=ok,
        psi=psi,
        gpsi=gpsi,
        hpsi=hpsi,
        clear=clear,
        tabs=tabs,
    )


def psi_hessian(geo: Geometry, q: np.ndarray, gc, k) -> np.ndarray:
    """psi's Hessian (N, 2, 2); NaN at the goal and outside open free space."""
    p = evaluate(geo, q, gc, k, 2, value=False)
    h = p["hpsi"]
    h[~p["ok"]] = np.nan
    return h


def phi_parts(geo: Geometry, q: np.ndarray, gc, k: float, hess: bool):
    """psi's parts plus ``(phi, 1 - s, phi / gamma, -log s)`` with ``s = phi**k``."""
    p = evaluate(geo, q, gc, k, 2 if hess else 1)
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


# ------------------------------------------------------------- geometry
def clearance(geo: Geometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the nearest boundary and that boundary (-1 = workspace)."""
    d0 = geo.R0 - np.hypot(q[:, 0], q[:, 1])
    if not geo.m:
        return d0, np.full(len(q), -1)
    dj = np.hypot(q[:, 0, None] - geo.cc[:, 0], q[:, 1, None] - geo.cc[:, 1])
    dj -= geo.radii
    j = np.argmin(dj, axis=1)
    dm = dj[np.arange(len(q)), j]
    return np.minimum(d0, dm), np.where(d0 <= dm, -1, j)


def project(geo: Geometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radial projection onto the nearest boundary; also returns its index."""
    _, j = clearance(geo, q)
    cc = np.vstack([geo.cc, [[0.0, 0.0]]])  # index -1: the workspace
    rr = np.append(geo.radii, geo.R0)
    c, rad = cc[j], rr[j]
    u = q - c
    n = np.hypot(u[:, 0], u[:, 1])
    return c + u * (rad / n)[:, None], j


# --------------------------------------------------------------- Newton
def solve2(h: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(H^-1 g, det H)`` for stacks of symmetric 2x2 systems."""
    a, b, c = h[:, 0, 0], h[:, 0, 1], h[:, 1, 1]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        det = a * c - b * b
        x = (c * g[:, 0] - b * g[:, 1]) / det
        y = (a * g[:, 1] - b * g[:, 0]) / det
    return np.stack([x, y], axis=1), det


def newton_step(geo: Geometry, q: np.ndarray, gc, k):
    """The Newton step ``-H^{-1} grad psi`` with ``det H`` and ``trace H``."""
    p = evaluate(geo, q, gc, k, 2, value=False)
    h = p["hpsi"]
    with np.errstate(invalid="ignore"):
        s, det = solve2(h, p["gpsi"])
    return -s, det, h[:, 0, 0] + h[:, 1, 1]


def newton(
    geo: Geometry,
    q: np.ndarray,
    gc,
    k,
    max_iter: int,
    *,
    tol: float = 0.0,
    clamp: bool = False,
    max_step: float = np.inf,
    nan_failed: bool = False,
    start: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The one batched Newton iteration on ``grad psi = 0`` (centred coordinates).

    Parameters
    ----------
    geo, q, gc, k
        As in :func:`evaluate` (``gc`` and ``k`` may be per row).
    max_iter : int
        Newton steps at most.
    tol : float
        A row has converged once its step is at most ``tol * R0``; it then
        stops (0: every row takes all ``max_iter`` steps).
    clamp : bool
        Shorten steps to half the clearance, and drop rows that leave free
        space (iterates stay in free space).
    max_step : float
        Rows whose step is at least ``max_step * R0`` are not moved (they
        keep their point; far from a root Newton is not trusted).
    nan_failed : bool
        Set rows whose step became non-finite (or left free space) to NaN.
    start : (ndarray (N, 2), ndarray (N, 2, 2)), optional
        psi's gradient and Hessian at ``q`` when the caller has them (the
        first step then needs no evaluation; not with ``clamp``, which
        needs the clearance).

    Returns
    -------
    q : ndarray, shape (N, 2)
        Final iterates (a row stays where a non-finite step stopped it,
        unless ``nan_failed``).
    converged : ndarray of bool, shape (N,)
        Rows that converged (always False with ``tol = 0``) and never failed.
    """
    q = np.array(q, dtype=float, copy=True)
    n = len(q)
    gc = np.asarray(gc, dtype=float)
    kk = np.asarray(k, dtype=float)
    per_g, per_k = gc.ndim == 2, kk.ndim == 1
    conv = np.zeros(n, dtype=bool)
    alive = np.ones(n, dtype=bool)
    stol = tol * geo.R0
    big = max_step * geo.R0
    if start is not None and clamp:
        raise ValueError("start: not with clamp (the clearance is needed)")
    for it in range(max_iter):
        idx = np.flatnonzero(alive & ~conv)
        if not len(idx):
            break
        if it == 0 and start is not None:
            p = {"gpsi": start[0], "hpsi": start[1]}
        else:
            p = evaluate(
                geo,
                q.take(idx, axis=0),
                gc[idx] if per_g else gc,
                kk[idx] if per_k else kk,
                2,
                value=False,
                scale=clamp,
            )
        step, _ = solve2(p["hpsi"], p["gpsi"])
        sn = np.hypot(step[:, 0], step[:, 1])
        bad = ~np.isfinite(sn)
        if clamp:
            bad |= ~(p["clear"] > 0)
        alive[idx[bad]] = False
        good = ~bad & (sn < big)
        fac = 1.0
        if clamp:
            lim = 0.5 * p["clear"]
            with np.errstate(invalid="ignore", divide="ignore"):
                fac = np.where(sn > lim, lim / sn, 1.0)[good, None]
        q[idx[good]] -= step.compress(good, axis=0) * fac
        conv[idx[good & (sn <= stol)]] = True
    if nan_failed:
        q[~alive] = np.nan
    return q, conv & alive
