"""Everything over ``k``: the sufficient bound, transitions, valid intervals.

* :func:`k_bound` is the Koditschek–Rimon sufficient bound ``N(eps)``.
* :func:`valid_k_intervals` / :func:`k_transitions` find every ``k`` in a
  range where validity can change, by continuation of the critical points in
  ``k`` (see :mod:`navfn._continuation`), and the intervals where it holds
  (:class:`KScan`, :class:`KTransition`).
* :func:`auto_k` picks the smallest ``k`` from which every ``k`` up to the
  bound is valid; :func:`auto_function` returns the function with that ``k``.

The check at one ``k`` is :func:`navfn.validity` (:mod:`navfn.check`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from topo.errors import ValidityError

from ._continuation import Split, polish_at_k, refine, slice_points, trace
from ._kbound import epsilons
from .check import validity
from .critical import (
    CertificationWarning,
    CriticalPoint,
    critical_points,
    morse_kind,
)
from .function import NavigationFunction

__all__ = [
    "KTransition",
    "KScan",
    "k_bound",
    "k_transitions",
    "valid_k_intervals",
    "auto_k",
    "auto_function",
]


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

    def to_dict(self) -> dict:
        """JSON-ready form: ``k``, ``position``, ``eigenvalues``, ``turning``.

        Examples
        --------
        >>> KTransition(2.5, np.zeros(2), np.array([0.0, 1.0]), True).to_dict()
        {'k': 2.5, 'position': [0.0, 0.0], 'eigenvalues': [0.0, 1.0], 'turning': True}
        """
        return {
            "k": float(self.k),
            "position": np.asarray(self.position, dtype=float).tolist(),
            "eigenvalues": np.asarray(self.eigenvalues, dtype=float).tolist(),
            "turning": bool(self.turning),
        }


class _Scanner:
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
                    cps.append(CriticalPoint(q, morse_kind(*ev.tolist()), ev, None))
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

    def to_dict(self) -> dict:
        """JSON-ready form; pieces as ``{"lo", "hi", "validity"}``.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> d = valid_k_intervals(w, [-5, 0], 1.0, 4.0, full=True).to_dict()
        >>> d["intervals"], d["transitions"], d["complete"]
        ([[1.0, 4.0]], [], True)
        """
        return {
            "intervals": [[float(a), float(b)] for a, b in self.intervals],
            "transitions": [t.to_dict() for t in self.transitions],
            "pieces": [
                {"lo": float(a), "hi": float(b), "validity": r.to_dict()}
                for a, b, r in self.pieces
            ],
            "probes": [float(k) for k in self.probes],
            "uncertified": [float(k) for k in self.uncertified],
            "n_branches": int(self.n_branches),
            "complete": bool(self.complete),
        }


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


def _scan(world, goal, k_lo, k_hi, probe_ratio) -> KScan:
    """Scan ``[k_lo, k_hi]`` and judge every piece with :func:`navfn.validity`."""
    k_lo, k_hi, pr = _check_range(k_lo, k_hi, probe_ratio)
    sc = _Scanner(world, goal, k_lo, k_hi, pr)
    sc.run()
    bp = sc.breakpoints()
    pieces = []
    for a, b in zip(bp[:-1], bp[1:], strict=False):
        km = float(np.sqrt(a * b))
        nf = NavigationFunction(world, goal, km)
        pieces.append((a, b, validity(nf, critical=sc.critical_at(km))))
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


def k_bound(world, goal) -> float:
    r"""Koditschek–Rimon sufficient bound: ``phi_k`` is valid for all ``k > N``.

    Parameters
    ----------
    world : topo.SphereWorld
    goal : array_like, shape (2,)

    Returns
    -------
    float
        ``N(eps) = (R0 + |q_f - c0|) * (Q_0 + sum_i Q_i)`` with
        ``Q_i = sqrt(eps_i + r_i**2) / eps_i`` and
        ``Q_0 = sqrt(R0**2 - eps_0) / eps_0``, for the largest widths ``eps``
        that pass the conditions below.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> round(k_bound(w, [-5, 0]), 3)
    21.166

    Notes
    -----
    This is the bound ``k >= N(eps)`` of Koditschek and Rimon's proof [1]_
    (Sect. 3; restated in [2]_, Sect. III), with explicit admissible
    neighbourhood widths in the manner of Filippidis and Kyriakopoulos [3]_,
    who make every ``eps`` a closed form of the geometry.  The conditions on
    ``eps`` used here are derived for psi and proved as follows; write
    ``B_i(eps_i) = {0 < beta_i < eps_i}`` and ``F_0`` for free space outside
    all of them.  At a critical point ``k grad(gamma)/gamma = grad(beta)/beta``.

    * In ``F_0`` this gives ``k = (sqrt(gamma)/2) |grad beta / beta| <=
      sqrt(gamma) sum_i Q_i < N`` because ``|grad beta_i| / beta_i`` decreases
      in ``beta_i >= eps_i``; so there is no critical point in ``F_0``.
    * In ``B_0`` (the annulus at the workspace boundary) the dot product with
      ``q - c0`` has a non-negative left side while the right side
      ``-2|q-c0|**2/beta_0 + sum_j 2 (q-c_j).(q-c0)/beta_j`` is negative when
      ``eps_0 sum_j (R0 + |c_j - c0|) / min beta_j < sqrt(R0**2 - eps_0)``:
      no critical point.
    * In ``B_i``, ``i >= 1``: with ``v`` normal and ``n`` along
      ``grad gamma``, psi's Hessian gives
      ``v'Hv = 2k/gamma - sum_j v' hess(beta_j) v / beta_j + sum_j a_j**2`` and
      ``n'Hn = -2k/gamma - ... + (n . grad beta_i / beta_i)**2``.  Bounding the
      other obstacles' terms by ``S`` (sum of ``max |grad beta_j| / beta_j``
      over ``B_i``), the angle between ``q - c_i`` and ``q - q_f`` by
      ``sin theta <= S eps_i / (2 r_i)`` and hence ``sqrt(gamma)`` from below
      by ``G_i``, one gets ``v'Hv < 0 < n'Hn`` (a non-degenerate saddle)
      under (C1) ``(2 rho + S eps)/G + eps (2/min beta_0 + 2 S**2) < 2`` and
      (C2) ``4 r_i**2 (1 - sigma**2) - eps (2 rho + S eps)/G - 2 eps -
      eps**2 P > 0`` (``rho = sqrt(eps + r_i**2)``, ``P = sum_j 2/min beta_j``).

    So for ``k > N`` the only critical points are the goal and one
    non-degenerate saddle per obstacle: a navigation function.  The bound is
    sufficient, not sharp; it grows like ``1/eps`` and is often in the
    hundreds for a few nearby obstacles.

    References
    ----------
    .. [1] D. E. Koditschek and E. Rimon, "Robot navigation functions on
       manifolds with boundary", Adv. Appl. Math. 11 (1990) 412-442,
       doi:10.1016/0196-8858(90)90017-S.
    .. [2] E. Rimon and D. E. Koditschek, "Exact robot navigation using
       artificial potential functions", IEEE Trans. Robot. Autom. 8(5)
       (1992) 501-518, doi:10.1109/70.163777.
    .. [3] I. Filippidis and K. J. Kyriakopoulos, "Adjustable navigation
       functions for unknown sphere worlds", IEEE CDC-ECC 2011, 4276-4281,
       doi:10.1109/CDC.2011.6160678.
    """
    nf = NavigationFunction(world, goal, 1.0)  # validates world and goal
    return epsilons(nf.centers, nf.radii, nf.c0, nf.R0, nf.goal)["k"]


def k_transitions(world, goal, k_lo: float, k_hi: float, *, probe_ratio=1.25):
    """Every degenerate critical point ``(q, k)`` with ``k_lo < k < k_hi``.

    Parameters
    ----------
    world, goal, k_lo, k_hi, probe_ratio
        As in :func:`valid_k_intervals`.

    Returns
    -------
    list of KTransition
        Sorted by ``k``; each located to about ``1e-10`` relative.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> k_transitions(w, [-5, 0], 1.0, 10.0)
    []
    """
    return _scan(world, goal, k_lo, k_hi, probe_ratio).transitions


def valid_k_intervals(
    world, goal, k_lo: float, k_hi: float, *, probe_ratio=1.25, full: bool = False
):
    """Intervals of ``k`` in ``[k_lo, k_hi]`` on which ``phi_k`` is valid.

    Validity is not monotone in ``k``.  It can change only where a critical
    point is degenerate, so the interval ends are the ``k`` of the
    :class:`KTransition` s (folds where a spurious minimum meets a saddle,
    or symmetric pitchforks), located by continuation, not by a scan step.

    Parameters
    ----------
    world : topo.SphereWorld
    goal : array_like, shape (2,)
    k_lo, k_hi : float
        ``0 < k_lo < k_hi``.
    probe_ratio : float, optional
        Critical points are also searched afresh (``navfn.critical_points``)
        at ``k`` spaced by this ratio and at every piece's midpoint; any
        point not on a traced branch seeds a new one.
    full : bool, optional
        Return a :class:`KScan` with the transitions, the pieces and their
        :class:`ValidityResult` instead of the list.

    Returns
    -------
    list of (float, float)
        Disjoint, sorted ``(lo, hi)``; ``lo`` and ``hi`` are ``k_lo``, ``k_hi``
        or transition values (accurate to about ``1e-10`` relative).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> valid_k_intervals(w, [-5, 0], 1.0, 50.0)
    [(1.0, 50.0)]

    Notes
    -----
    Algorithm (``u = log k``, all branches traced together, vectorized):

    1. Critical points at ``k_lo``, ``k_hi`` and the probes seed branches,
       each traced both ways by pseudo-arclength continuation in ``(q, u)``
       until it leaves ``[k_lo, k_hi]`` or closes.  The tangent is
       ``(-adj(H) dF/du, det H)``, so ``dk/ds`` and ``det H`` share a sign and
       folds are sign changes of ``det H`` along the branch, refined by
       Illinois' method on the branch to ``det H = 0``.
    2. Steps adapt so that the tangent turns by at most 0.12 rad and the
       corrector moves by at most 0.2 step, keeping consecutive folds apart.
    3. A branch that never meets a probe slice is a closed loop (isola)
       born and dying between two probes; the midpoint of every piece between
       transitions is a probe too, and the loop repeats until no probe finds
       a new point.  Points on traced branches that the global search misses
       are added when judging a piece.

    Not detected: a closed branch lying strictly between two consecutive
    probes (lower ``probe_ratio``), and a degenerate point where ``det H``
    touches 0 without changing sign (non-generic).
    """
    res = _scan(world, goal, k_lo, k_hi, probe_ratio)
    return res if full else res.intervals


def auto_k(world, goal, *, k_lo: float = 1.0, k_hi: float | None = None, **kw):
    """Smallest ``k`` from which every ``k`` up to the bound is valid.

    That is the lower end of the last interval of
    ``valid_k_intervals(world, goal, k_lo, k_hi)`` that reaches
    ``k_hi = k_bound(world, goal)`` (any ``k > k_hi`` is valid by the bound).
    A bound below ``k_lo`` is raised to ``1.001 k_lo``.

    Parameters
    ----------
    world : topo.SphereWorld
    goal : array_like, shape (2,)
    k_lo : float, optional
        Smallest ``k`` considered (default 1).
    k_hi : float, optional
        Upper end of the scan; default :func:`k_bound`.
    **kw
        Passed to :func:`valid_k_intervals` (``probe_ratio``).

    Returns
    -------
    float

    Raises
    ------
    ValidityError
        When ``k_hi`` itself is judged invalid (a numerical failure: the bound
        is proved sufficient).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> auto_k(w, [-5, 0])
    1.0
    """
    if k_hi is None:
        k_hi = k_bound(world, goal)
    k_hi = max(float(k_hi), float(k_lo) * 1.001)
    iv = valid_k_intervals(world, goal, k_lo, k_hi, **kw)
    if not iv or iv[-1][1] != k_hi:
        raise ValidityError(f"k = {k_hi:.6g} (the bound) was judged invalid")
    return float(iv[-1][0])


def auto_function(world, goal, **kwargs) -> NavigationFunction:
    """The function with the smallest ``k`` valid all the way to the bound.

    ``NavigationFunction(world, goal, auto_k(world, goal, **kwargs))``; see
    :func:`auto_k` (this replaces ``NavigationFunction.auto``).

    Parameters
    ----------
    world : topo.SphereWorld
    goal : array_like, shape (2,)
    **kwargs
        ``k_lo``, ``k_hi`` and ``probe_ratio`` for :func:`auto_k`.

    Returns
    -------
    NavigationFunction

    Raises
    ------
    ValidityError
        As :func:`auto_k`.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> auto_function(w, [-5, 0]).k
    1.0
    """
    return NavigationFunction(world, goal, auto_k(world, goal, **kwargs))
