"""Batched adaptive Runge–Kutta integration of many trajectories at once.

:func:`solve_batch` advances ``n`` trajectories of one (vectorized) field
together with the Dormand–Prince 5(4) pair, each with its own step size and
error control; finished trajectories are masked out.  Events are plain
callables in the style of :func:`scipy.integrate.solve_ivp` (``terminal`` and
``direction`` attributes) and are located by the Illinois method on the quartic dense
output.  The result is a :class:`BatchResult`, a dict with attribute access
like scipy's ``OdeResult``.

Private: ``navfn.flow`` and ``navfn.manifolds`` trace descent paths and
stable manifolds with it.  Its reference in the tests is
``solve_ivp(method="RK45")``, which uses the same pair.  The pair's
coefficients and dense output live in :mod:`navfn._integrate.dopri`, event
options and location in :mod:`navfn._integrate.events` and the result object
in :mod:`navfn._integrate.result`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .dopri import (
    ERR_EXP,
    MAX_FACTOR,
    MIN_FACTOR,
    RK_A,
    RK_B,
    RK_C,
    RK_E,
    RK_P,
    SAFETY,
    dense,
    initial_step,
    rms,
)
from .events import event_attrs, locate
from .result import STATUS_MESSAGES, BatchResult, split_events, split_records

__all__ = ["solve_batch"]


def sub_args(args: tuple, rows: np.ndarray) -> tuple:
    return tuple(a[rows] for a in args)


def solve_batch(
    fun: Callable[..., np.ndarray],
    t_span: tuple[float, float | np.ndarray],
    y0,
    *,
    args: Sequence[np.ndarray] = (),
    events: Callable | Sequence[Callable] | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    first_step: float | None = None,
    max_step: float = np.inf,
    max_steps: int = 100_000,
    refine: int = 1,
) -> BatchResult:
    """Integrate ``y' = fun(t, y)`` for many initial states at once.

    Parameters
    ----------
    fun : callable
        ``fun(t, y, *args) -> (m, d)`` for ``t`` (m,), ``y`` (m, d) and the
        rows of ``args`` belonging to those ``m`` trajectories.
    t_span : (t0, t1)
        ``t0`` a float; ``t1`` a float or an (n,) array of end times
        (``t1 > t0``; integration runs forward).
    y0 : array_like, shape (n, d)
        Initial states, one per trajectory.
    args : sequence of arrays
        Per-trajectory parameters, each with leading dimension ``n``; they are
        sliced to the active rows before every call of ``fun`` and events.
    events : callable or list of callables, optional
        ``event(t, y, *args) -> (m,)``.  A zero with a sign change (filtered by
        ``event.direction``) is located to machine precision; when
        ``event.terminal`` is true the trajectory stops there.
    rtol, atol : float
        Local error tolerances, per component as in scipy.
    first_step : float, optional
        Initial step; by default chosen like scipy does, per trajectory.
    max_step : float
        Upper bound of every step.
    max_steps : int
        Bound on the number of batched iterations (accepted or rejected).
    refine : int
        Record ``refine - 1`` interpolated points inside every step too.

    Returns
    -------
    BatchResult
        Fields documented in :class:`BatchResult`.

    Raises
    ------
    ValueError
        For bad shapes, a non-positive interval, ``refine < 1``, or an event
        whose ``terminal`` attribute is not a bool.

    Examples
    --------
    Rotation ``y' = (-y1, y0)`` from (1, 0) and (2, 0) over a quarter turn:

    >>> rot = lambda t, y: np.stack([-y[:, 1], y[:, 0]], axis=1)
    >>> res = solve_batch(rot, (0.0, np.pi / 2), [[1, 0], [2, 0]], rtol=1e-10)
    >>> (np.round(res.y_final, 6) + 0.0).tolist()
    [[0.0, 1.0], [0.0, 2.0]]
    >>> res.status.tolist(), res.success.tolist()
    ([0, 0], [True, True])

    A terminal event stops a trajectory where ``y1 = 0.5`` (upward):

    >>> def half(t, y): return y[:, 1] - 0.5
    >>> half.terminal = True; half.direction = 1
    >>> res = solve_batch(rot, (0.0, 10.0), [[1, 0]], events=half, rtol=1e-10)
    >>> round(float(res.t_final[0]), 8), int(res.status[0])
    (0.52359878, 1)
    """
    y0 = np.array(y0, dtype=float)
    if y0.ndim != 2:
        raise ValueError(f"y0: expected shape (n, d), got {y0.shape}")
    n, d = y0.shape
    t0 = float(t_span[0])
    t1 = np.broadcast_to(np.asarray(t_span[1], dtype=float), (n,)).copy()
    if np.any(~(t1 > t0)):
        raise ValueError("t_span: need t1 > t0 for every trajectory")
    if int(refine) != refine or refine < 1:
        raise ValueError(f"refine: must be a positive integer, got {refine!r}")
    refine = int(refine)
    args = tuple(np.asarray(a) for a in args)
    for i, a in enumerate(args):
        if a.ndim == 0 or a.shape[0] != n:
            raise ValueError(f"args[{i}]: leading dimension must be n = {n}")
    evs, terminal, direction = event_attrs(events)
    n_ev = len(evs)

    t = np.full(n, t0)
    y = y0.copy()
    status = np.full(n, 99)  # 99 = running
    n_steps = np.zeros(n, int)
    n_rej = np.zeros(n, int)
    rec_id, rec_t, rec_y = [np.arange(n)], [t.copy()], [y.copy()]
    ev_id = [[] for _ in evs]
    ev_t = [[] for _ in evs]
    ev_y = [[] for _ in evs]
    nfev = 0

    f = np.asarray(fun(t, y, *args), dtype=float)
    nfev += 1
    bad = ~np.all(np.isfinite(f), axis=1) | ~np.all(np.isfinite(y), axis=1)
    status[bad] = -1
    g = np.empty((n, n_ev))
    for e, ev in enumerate(evs):
        g[:, e] = np.asarray(ev(t, y, *args), dtype=float)
    if first_step is None:
        h = np.full(n, 1e-6)
        ok = ~bad
        if np.any(ok):
            h[ok] = initial_step(
                fun, t[ok], y[ok], f[ok], sub_args(args, ok), rtol, atol, max_step
            )
            nfev += 1
    else:
        h = np.full(n, min(float(first_step), max_step))
    rejected = np.zeros(n, bool)

    active = np.flatnonzero(status == 99)
    iters = 0
    while active.size and iters < max_steps:
        iters += 1
        ta, ya, fa = t[active], y[active], f[active]
        arg = sub_args(args, active)
        ha = np.minimum(h[active], t1[active] - ta)
        na = active.size
        K = np.empty((7, na, d))
        K2 = K.reshape(7, na * d)  # a view: stage combinations as mat-vecs
        K[0] = fa
        for s in range(1, 6):
            dy = (RK_A[s, :s] @ K2[:s]).reshape(na, d) * ha[:, None]
            K[s] = fun(ta + RK_C[s] * ha, ya + dy, *arg)
        y_new = ya + ha[:, None] * (RK_B @ K2[:6]).reshape(na, d)
        K[6] = fun(ta + ha, y_new, *arg)
        nfev += 6
        scale = atol + np.maximum(np.abs(ya), np.abs(y_new)) * rtol
        err = rms(ha[:, None] * (RK_E @ K2).reshape(na, d) / scale)
        finite = np.all(np.isfinite(y_new), axis=1) & np.all(np.isfinite(K[6]), axis=1)
        err = np.where(finite & np.isfinite(err), err, np.inf)
        acc = err <= 1.0

        # step size update
        with np.errstate(divide="ignore"):
            fac = np.where(
                err == 0,
                MAX_FACTOR,
                SAFETY * np.power(np.maximum(err, 1e-300), ERR_EXP),
            )
        fac = np.where(np.isfinite(err), fac, MIN_FACTOR)
        fac_acc = np.minimum(MAX_FACTOR, fac)
        fac_acc = np.where(rejected[active], np.minimum(1.0, fac_acc), fac_acc)
        fac_rej = np.maximum(MIN_FACTOR, np.minimum(fac, 1.0))
        h_new = np.where(acc, ha * fac_acc, ha * fac_rej)
        h[active] = np.minimum(h_new, max_step)
        rejected[active] = ~acc
        n_rej[active] += ~acc
        min_step = 10 * np.abs(np.nextafter(ta, np.inf) - ta)
        too_small = ~acc & (h[active] < min_step)
        status[active[too_small]] = -1

        if not np.any(acc):
            active = np.flatnonzero(status == 99)
            continue
        ia = np.flatnonzero(acc)
        rows = active[ia]
        t_old, y_old, h_acc = ta[ia], ya[ia], ha[ia]
        t_end, y_end = ta[ia] + ha[ia], y_new[ia]
        Q = (RK_P.T @ K2.reshape(7, na, d)[:, ia].reshape(7, -1)).reshape(4, ia.size, d)
        Q = Q.transpose(1, 2, 0)  # (m, d, 4)
        arg_acc = sub_args(args, rows)
        theta_stop = np.full(ia.size, np.inf)
        roots = []
        if n_ev:
            g_new = np.empty((ia.size, n_ev))
            for e, ev in enumerate(evs):
                g_new[:, e] = np.asarray(ev(t_end, y_end, *arg_acc), dtype=float)
            g_old = g[rows]
            up = (g_old <= 0) & (g_new >= 0)
            down = (g_old >= 0) & (g_new <= 0)
            hit = (up & (direction > 0)) | (down & (direction < 0))
            hit |= (up | down) & (direction == 0)
            hit &= g_old != g_new
            for e, ev in enumerate(evs):
                w = np.flatnonzero(hit[:, e])
                if not w.size:
                    roots.append((w, np.zeros(0)))
                    continue
                th = locate(
                    ev,
                    g_old[w, e],
                    g_new[w, e],
                    t_old[w],
                    y_old[w],
                    h_acc[w],
                    Q[w],
                    sub_args(arg_acc, w),
                )
                th = np.where(g_old[w, e] == 0, 0.0, th)
                roots.append((w, th))
                if terminal[e]:
                    theta_stop[w] = np.minimum(theta_stop[w], th)
            g[rows] = g_new

        # record interior dense points before the stop, then the endpoint
        for j in range(1, refine):
            theta = np.full(ia.size, j / refine)
            keep = theta < theta_stop
            if np.any(keep):
                k = np.flatnonzero(keep)
                rec_id.append(rows[k])
                rec_t.append(t_old[k] + theta[k] * h_acc[k])
                rec_y.append(dense(y_old[k], h_acc[k], Q[k], theta[k]))
        stop = np.isfinite(theta_stop)
        if np.any(stop):
            s = np.flatnonzero(stop)
            th = theta_stop[s]
            t_end[s] = t_old[s] + th * h_acc[s]
            y_end[s] = dense(y_old[s], h_acc[s], Q[s], th)
            status[rows[s]] = 1
        for e, (w, th) in enumerate(roots):
            keep = th <= theta_stop[w]
            if np.any(keep):
                w, th = w[keep], th[keep]
                ev_id[e].append(rows[w])
                ev_t[e].append(t_old[w] + th * h_acc[w])
                ev_y[e].append(dense(y_old[w], h_acc[w], Q[w], th))
        t[rows], y[rows] = t_end, y_end
        f[rows] = K[6, ia]
        n_steps[rows] += 1
        rec_id.append(rows)
        rec_t.append(t_end.copy())
        rec_y.append(y_end.copy())
        done = (status[rows] == 99) & (t_end >= t1[rows])
        status[rows[done]] = 0
        active = np.flatnonzero(status == 99)
    status[status == 99] = -2

    return BatchResult(
        t=split_records(rec_id, rec_t, n, ()),
        y=split_records(rec_id, rec_y, n, (d,)),
        t_events=split_events(ev_id, ev_t, n, ()),
        y_events=split_events(ev_id, ev_y, n, (d,)),
        t_final=t,
        y_final=y,
        status=status,
        message=[STATUS_MESSAGES[int(s)] for s in status],
        success=status >= 0,
        n_steps=n_steps,
        n_rejected=n_rej,
        nfev=nfev,
    )
