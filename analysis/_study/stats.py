"""Exact binomial confidence bounds (Clopper–Pearson) for failure rates."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["clopper_pearson", "zero_failure_upper", "rate_summary"]


def clopper_pearson(k: int, n: int, confidence: float = 0.99) -> tuple[float, float]:
    """Exact two-sided interval on a binomial proportion from ``k`` of ``n``.

    Lower bound ``Beta(a/2; k, n-k+1)`` (0 when ``k = 0``), upper bound
    ``Beta(1-a/2; k+1, n-k)`` (1 when ``k = n``), with ``a = 1 - confidence``.

    Parameters
    ----------
    k, n : int
        Failures and trials, ``0 <= k <= n``, ``n >= 1``.
    confidence : float

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> lo, hi = clopper_pearson(0, 100)
    >>> lo, round(hi, 4)
    (0.0, 0.0516)
    >>> [round(x, 4) for x in clopper_pearson(5, 20)]
    [0.0583, 0.5598]
    """
    if not (0 <= k <= n) or n < 1:
        raise ValueError(f"need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    from scipy.stats import beta  # slow to import: only when needed

    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def zero_failure_upper(n: int, confidence: float = 0.99) -> float:
    """One-sided upper bound with no failure in ``n`` trials: ``1 - a^(1/n)``.

    About ``ln(1/a)/n`` (``ln(100)/n`` at 99%).

    Examples
    --------
    >>> round(zero_failure_upper(1000), 6)
    0.004595
    """
    if n < 1:
        raise ValueError(f"need n >= 1, got {n}")
    return 1.0 - (1.0 - confidence) ** (1.0 / n)


def rate_summary(k: int, n: int, confidence: float = 0.99) -> dict[str, Any]:
    """``{"n", "failures", "rate", "ci", "upper_one_sided"}`` (None when n = 0).

    ``upper_one_sided`` is given when ``k == 0``.

    Examples
    --------
    >>> r = rate_summary(0, 10)
    >>> r["rate"], round(r["upper_one_sided"], 4)
    (0.0, 0.369)
    """
    if n == 0:
        return {
            "n": 0,
            "failures": 0,
            "rate": None,
            "ci": None,
            "upper_one_sided": None,
        }
    lo, hi = clopper_pearson(k, n, confidence)
    return {
        "n": n,
        "failures": k,
        "rate": k / n,
        "ci": [lo, hi],
        "upper_one_sided": zero_failure_upper(n, confidence) if k == 0 else None,
        "confidence": confidence,
        "ln100_over_n": math.log(1 / (1 - confidence)) / n,
    }
