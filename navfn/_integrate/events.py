"""Events of :func:`navfn._integrate.solve_batch`: options and root location.

Events are plain callables ``g(t, y, *args)`` with optional ``terminal`` and
``direction`` attributes, as in :func:`scipy.integrate.solve_ivp`; sign
changes inside a step are located by the Illinois method on the dense output.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .dopri import dense

__all__: list[str] = []

ROOT_ITERS = 100


def event_attrs(events) -> tuple[list[Callable], np.ndarray, np.ndarray]:
    if events is None:
        return [], np.zeros(0, bool), np.zeros(0)
    if callable(events):
        events = [events]
    events = list(events)
    terminal = []
    for ev in events:
        term = getattr(ev, "terminal", False)
        if term not in (True, False, 0, 1) or isinstance(term, float):
            raise ValueError(
                f"event terminal attribute must be a bool, got {term!r} "
                "(counted terminal events are not supported)"
            )
        terminal.append(bool(term))
    direction = np.array([float(getattr(ev, "direction", 0)) for ev in events])
    return events, np.array(terminal, bool), direction


def locate(ev, g_lo, g_hi, t_old, y_old, h, Q, args):
    """Illinois (bracketing regula falsi) for event roots inside steps.

    Vectorized over rows; ``g_lo``/``g_hi`` are the event values at the step
    ends, of opposite signs (or ``g_hi == 0``).  Returns the step fraction of
    the bracket end on the far side of the sign change.
    """
    lo = np.zeros(len(h))
    hi = np.ones(len(h))
    glo, ghi = g_lo.astype(float), g_hi.astype(float)
    sign_lo = np.sign(glo)
    side = np.zeros(len(h))  # which end moved last: -1 lo, +1 hi
    xtol = 4 * np.finfo(float).eps * (1 + np.abs(t_old)) / np.abs(h)
    for _ in range(ROOT_ITERS):
        with np.errstate(invalid="ignore", divide="ignore"):
            x = (lo * ghi - hi * glo) / (ghi - glo)
        mid = 0.5 * (lo + hi)
        bad = ~np.isfinite(x) | (x <= lo) | (x >= hi)
        x = np.where(bad, mid, x)
        gx = np.asarray(ev(t_old + x * h, dense(y_old, h, Q, x), *args), float)
        same = np.sign(gx) == sign_lo
        lo, hi = np.where(same, x, lo), np.where(same, hi, x)
        # Illinois: an end kept twice in a row has its value halved
        ghi = np.where(same & (side < 0), 0.5 * ghi, ghi)
        glo = np.where(~same & (side > 0), 0.5 * glo, glo)
        glo, ghi = np.where(same, gx, glo), np.where(same, ghi, gx)
        side = np.where(same, -1.0, 1.0)
        if np.all((hi - lo <= xtol) | (gx == 0)):
            break
    return hi
