"""The Dormand–Prince 5(4) pair used by :func:`navfn._integrate.solve_batch`.

Butcher tableau with Shampine's quartic dense output (the coefficients of
scipy's ``RK45``), the step-size control constants, the RMS error norm, the
dense-output evaluation and the vectorized initial step selection.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []

# Dormand–Prince 5(4) tableau with Shampine's dense output (as scipy's RK45).
# fmt: off
RK_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
RK_A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
RK_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
RK_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525,
               1 / 40])
RK_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608,
     -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304,
     -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])
# fmt: on
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERR_EXP = -1 / 5


def rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(x * x, axis=1))


def dense(y_old, h, Q, theta):
    """Quartic dense output at fractions ``theta`` (m,) of the steps."""
    p = np.cumprod(np.repeat(theta[:, None], 4, axis=1), axis=1)  # (m, 4)
    return y_old + h[:, None] * (Q * p[:, None, :]).sum(axis=2)


def initial_step(fun, t0, y0, f0, args, rtol, atol, max_step):
    """Vectorized version of scipy's ``select_initial_step`` (order 5)."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = rms(y0 / scale), rms(f0 / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.maximum(d1, 1e-300))
    h0 = np.minimum(h0, max_step)
    y1 = y0 + h0[:, None] * f0
    f1 = np.asarray(fun(t0 + h0, y1, *args), dtype=float)
    d2 = rms((f1 - f0) / scale) / h0
    dmax = np.maximum(d1, d2)
    with np.errstate(divide="ignore"):
        h1 = np.where(
            dmax <= 1e-15,
            np.maximum(1e-6, h0 * 1e-3),
            (0.01 / dmax) ** (1 / 5),
        )
    h = np.minimum(np.minimum(100 * h0, h1), max_step)
    return np.where(np.isfinite(h) & (h > 0), h, 1e-6)
