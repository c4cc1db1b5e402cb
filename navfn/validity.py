"""Is ``phi_k`` a navigation function?  Validity at one ``k`` and over ``k``.

* :func:`validity` checks one function from its critical points.
* :func:`k_bound` is the Koditschek–Rimon sufficient bound ``N(eps)``.
* :func:`valid_k_intervals` / :func:`k_transitions` find every ``k`` in a
  range where validity can change, by continuation of the critical points in
  ``k`` (see :mod:`navfn._continuation`), and the intervals where it holds.
* :func:`auto_k` picks the smallest ``k`` from which every ``k`` up to the
  bound is valid (:meth:`NavigationFunction.auto`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from topo.errors import ValidityError

from ._kbound import epsilons
from ._kscan import KScan, KTransition, _scan
from ._kscan import Scanner as Scanner  # old import path
from ._kscan import _check_range as _check_range  # old import path
from .critical import critical_points
from .function import NavigationFunction

__all__ = [
    "ValidityResult",
    "KTransition",
    "KScan",
    "validity",
    "k_bound",
    "k_transitions",
    "valid_k_intervals",
    "auto_k",
]


@dataclass
class ValidityResult:
    """Outcome of :func:`validity` (fields are fixed; see :func:`validity`)."""

    valid: bool
    k: float
    n_obstacles: int
    spurious_minima: list
    degenerate: list
    n_minima: int
    n_saddles: int
    n_maxima: int
    saddle_count_ok: bool
    index: int
    index_ok: bool
    critical_points: list = field(repr=False)

    def to_dict(self) -> dict:
        """JSON-ready summary (positions as lists)."""

        def pt(c):
            return {
                "position": np.asarray(c.position, dtype=float).tolist(),
                "kind": c.kind,
                "eigenvalues": np.asarray(c.eigenvalues, dtype=float).tolist(),
                "obstacle": None if c.obstacle is None else int(c.obstacle),
            }

        return {
            "valid": self.valid,
            "k": self.k,
            "n_obstacles": self.n_obstacles,
            "spurious_minima": [pt(c) for c in self.spurious_minima],
            "degenerate": [pt(c) for c in self.degenerate],
            "n_minima": self.n_minima,
            "n_saddles": self.n_saddles,
            "n_maxima": self.n_maxima,
            "saddle_count_ok": self.saddle_count_ok,
            "index": self.index,
            "index_ok": self.index_ok,
        }


def validity(nf: NavigationFunction, critical=None) -> ValidityResult:
    """Check that ``nf`` is a navigation function (Morse, unique minimum).

    Parameters
    ----------
    nf : NavigationFunction
    critical : list of CriticalPoint, optional
        Precomputed ``navfn.critical_points(nf)`` (goal included).

    Returns
    -------
    ValidityResult
        ``valid`` is true when there is no spurious minimum (a minimum other
        than the goal), no degenerate critical point, exactly ``M`` saddles
        (``M`` obstacles) and the Poincaré–Hopf index check
        ``#min - #saddle + #max == 1 - M`` holds (goal counted).  The result
        also lists ``spurious_minima``, ``degenerate``, the counts, ``index``
        and all ``critical_points``.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> res = validity(NavigationFunction(w, [-5, 0], k=4))
    >>> res.valid, res.n_saddles, res.index
    (True, 1, 0)
    >>> sorted(res.to_dict())[:3]
    ['degenerate', 'index', 'index_ok']
    """
    cps = list(critical_points(nf) if critical is None else critical)
    m = len(nf.radii)
    mins = [c for c in cps if c.kind == "minimum"]
    spurious = [c for c in mins if not c.is_goal]
    degen = [c for c in cps if c.kind == "degenerate"]
    n_s = sum(c.kind == "saddle" for c in cps)
    n_x = sum(c.kind == "maximum" for c in cps)
    index = len(mins) - n_s + n_x
    ok_s, ok_i = n_s == m, index == 1 - m
    return ValidityResult(
        valid=bool(not spurious and not degen and ok_s and ok_i),
        k=nf.k,
        n_obstacles=m,
        spurious_minima=spurious,
        degenerate=degen,
        n_minima=len(mins),
        n_saddles=n_s,
        n_maxima=n_x,
        saddle_count_ok=ok_s,
        index=index,
        index_ok=ok_i,
        critical_points=cps,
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
    world : topo.SphereWorld
    goal : array_like, shape (2,)
    k_lo, k_hi : float
        ``0 < k_lo < k_hi``.
    probe_ratio : float, optional
        Ratio between consecutive ``k`` where critical points are searched
        afresh to seed new branches (see :func:`valid_k_intervals`).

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
    return _scan(world, goal, k_lo, k_hi, probe_ratio, validity).transitions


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
    res = _scan(world, goal, k_lo, k_hi, probe_ratio, validity)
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
