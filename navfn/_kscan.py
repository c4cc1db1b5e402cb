"""Continuation scan of a ``k`` range for :func:`navfn.valid_k_intervals` (private).

:class:`KTransition` and :class:`KScan` are public through :mod:`navfn.validity`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ._continuation import Split, polish_at_k, refine, slice_points, trace
from .critical import (
    DEGENERATE_RTOL,
    CertificationWarning,
    CriticalPoint,
    critical_points,
)
from .function import NavigationFunction

__all__: list[str] = []


@dataclass(frozen=True)
class KTransition:
    """A degenerate critical point ``(position, k)``: ``det H = 0`` there.

    ``turning`` is true for a fold (the branch turns back in ``k``: a pair of
    critical points is born or dies), false for a crossing of branches (a
    symmetric pitchfork).  ``eigenvalues`` are psi's Hessian's.
    """

    k: float
    position: np.ndarray
    eigenvalues: np.ndarray
    turning: bool


def _kind(ev: np.ndarray) -> str:
    if np.min(np.abs(ev)) <= DEGENERATE_RTOL * np.max(np.abs(ev)):
        return "degenerate"
    return ["maximum", "saddle", "minimum"][int(np.sum(ev > 0))]


class Scanner:
    """State of one scan: probes' critical points, traced branches, transitions.

    ``seed(ks)`` runs ``critical_points`` at each ``k`` of ``ks`` and traces a
    new branch from every point that lies on no traced branch; ``run`` seeds
    the ends, the probe grid and then the midpoints between transitions until
    no new point appears.
    """

    def __init__(self, world, goal, k_lo, k_hi, probe_ratio):
        self.world, self.goal = world, goal
        self.split = Split(world, goal)
        self.k_lo, self.k_hi = k_lo, k_hi
        self.u_lo, self.u_hi = np.log(k_lo), np.log(k_hi)
        self.cache: dict[float, list] = {}
        self.uncertified: list[float] = []
        self.branches: list = []
        self.transitions: list = []
        n = max(1, int(np.ceil((self.u_hi - self.u_lo) / np.log(probe_ratio))))
        self.grid = list(np.exp(np.linspace(self.u_lo, self.u_hi, n + 1)))
        self.grid[0], self.grid[-1] = k_lo, k_hi

    def crit(self, k: float) -> list:
        if k not in self.cache:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", CertificationWarning)
                nf = NavigationFunction(self.world, self.goal, k)
                self.cache[k] = list(critical_points(nf))
            if any(issubclass(w.category, CertificationWarning) for w in caught):
                self.uncertified.append(k)
        return self.cache[k]

    def on_branches(self, k: float) -> np.ndarray:
        q = polish_at_k(self.split, slice_points(self.branches, k), k)
        return q[np.all(np.isfinite(q), axis=1)]

    def unmatched(self, k: float, pts: np.ndarray) -> np.ndarray:
        on = self.on_branches(k)
        if not len(pts) or not len(on):
            return pts
        dist = np.linalg.norm(pts[:, None, :] - on[None, :, :], axis=2).min(axis=1)
        return pts[dist > 1e-6 * self.split.L]

    def seed(self, ks: list[float]) -> bool:
        seeds_q, seeds_k = [], []
        for k in ks:
            pts = np.array(
                [c.position for c in self.crit(k) if not c.is_goal], dtype=float
            ).reshape(-1, 2)
            new = self.unmatched(k, pts)
            seeds_q.extend(new)
            seeds_k.extend([k] * len(new))
            if len(new):  # later probes may lie on the branches just found
                br, bk = trace(
                    self.split, new, np.full(len(new), k), self.u_lo, self.u_hi
                )
                self.branches += br
                self._add_brackets(bk)
        return bool(seeds_q)

    def _add_brackets(self, brackets) -> None:
        for xa, xb in brackets:
            q, k, H = refine(self.split, xa, xb)
            if not (self.k_lo < k < self.k_hi):
                continue
            dup = any(
                abs(t.k - k) <= 1e-8 * k
                and np.linalg.norm(t.position - q) <= 1e-3 * self.split.L
                for t in self.transitions
            )
            if not dup:
                turning = self._turns(xa, xb)
                ev = np.linalg.eigvalsh(H)
                self.transitions.append(KTransition(float(k), q, ev, turning))

    def _turns(self, xa, xb) -> bool:
        ka, kb = np.exp(xa[2]), np.exp(xb[2])
        qa = self.split.c0 + self.split.L * xa[:2]
        qb = self.split.c0 + self.split.L * xb[:2]
        _, Ha, Fa, _ = self.split.eval(np.array([qa, qb]), np.array([ka, kb]))
        ta = self.split.tangent(Ha, Fa)
        if np.dot(ta[0], ta[1]) < 0:
            ta[1] *= -1
        return bool(np.sign(ta[0, 2]) != np.sign(ta[1, 2]))

    def breakpoints(self) -> list[float]:
        ks = sorted({t.k for t in self.transitions})
        return [self.k_lo, *ks, self.k_hi]

    def run(self, max_rounds: int = 6) -> None:
        self.seed([self.k_lo, self.k_hi])
        self.seed(self.grid)
        for _ in range(max_rounds):
            bp = self.breakpoints()
            mids = [
                float(np.sqrt(a * b)) for a, b in zip(bp[:-1], bp[1:], strict=False)
            ]
            if not self.seed(mids):
                break

    def critical_at(self, k: float) -> list:
        """Critical points at ``k``: the global search's plus any it missed."""
        cps = list(self.crit(k))
        pts = np.array([c.position for c in cps], dtype=float).reshape(-1, 2)
        on = self.on_branches(k)
        if len(on):
            if len(pts):
                dist = np.linalg.norm(on[:, None] - pts[None], axis=2).min(axis=1)
                on = on[dist > 1e-6 * self.split.L]
            if len(on):
                _, H, _, _ = self.split.eval(on, np.full(len(on), k))
                for q, h in zip(on, H, strict=True):
                    ev = np.linalg.eigvalsh(h)
                    cps.append(CriticalPoint(q, _kind(ev), ev, None))
        return cps


@dataclass
class KScan:
    """Full result of :func:`valid_k_intervals` with ``full=True``.

    ``intervals`` (list of ``(lo, hi)``), ``transitions`` (list of
    :class:`KTransition` in ``(k_lo, k_hi)``), ``pieces`` (list of
    ``(lo, hi, ValidityResult)`` between consecutive transitions, judged at
    the geometric midpoint), ``probes`` (every ``k`` where critical points were
    searched afresh), ``uncertified`` (probes where ``critical_points``'
    subdivision certificate left cells open), ``n_branches`` and
    ``complete`` (no branch failed).
    """

    intervals: list
    transitions: list
    pieces: list
    probes: list
    uncertified: list
    n_branches: int
    complete: bool


def _check_range(k_lo, k_hi, probe_ratio) -> tuple[float, float, float]:
    for name, v in (("k_lo", k_lo), ("k_hi", k_hi), ("probe_ratio", probe_ratio)):
        if np.ndim(v) != 0:
            raise TypeError(f"{name} must be a scalar")
    k_lo, k_hi, pr = float(k_lo), float(k_hi), float(probe_ratio)
    if not (np.isfinite(k_lo) and np.isfinite(k_hi) and 0 < k_lo < k_hi):
        raise ValueError(f"need 0 < k_lo < k_hi < inf, got {k_lo}, {k_hi}")
    if not (np.isfinite(pr) and pr > 1):
        raise ValueError(f"probe_ratio must be > 1, got {pr}")
    return k_lo, k_hi, pr


def _scan(world, goal, k_lo, k_hi, probe_ratio, judge) -> KScan:
    """Scan ``[k_lo, k_hi]``; ``judge(nf, critical=...)`` is :func:`navfn.validity`."""
    k_lo, k_hi, pr = _check_range(k_lo, k_hi, probe_ratio)
    sc = Scanner(world, goal, k_lo, k_hi, pr)
    sc.run()
    bp = sc.breakpoints()
    pieces = []
    for a, b in zip(bp[:-1], bp[1:], strict=False):
        km = float(np.sqrt(a * b))
        nf = NavigationFunction(world, goal, km)
        pieces.append((a, b, judge(nf, critical=sc.critical_at(km))))
    intervals: list[tuple[float, float]] = []
    for a, b, res in pieces:
        if not res.valid:
            continue
        if intervals and intervals[-1][1] == a:
            intervals[-1] = (intervals[-1][0], b)
        else:
            intervals.append((a, b))
    trans = sorted(sc.transitions, key=lambda t: t.k)
    failed = sum(b.failed for b in sc.branches)
    if failed:
        warnings.warn(
            f"valid_k_intervals: {failed} branch trace(s) failed; transitions "
            "on them may be missing",
            RuntimeWarning,
            stacklevel=3,
        )
    return KScan(
        intervals=intervals,
        transitions=trans,
        pieces=pieces,
        probes=sorted(sc.cache),
        uncertified=sorted(sc.uncertified),
        n_branches=len(sc.branches),
        complete=not failed,
    )
