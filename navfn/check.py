"""The check at one ``k``: is ``phi_k`` a navigation function (:func:`validity`).

The checks over a range of ``k`` (transitions, intervals, ``auto_k``) are in
:mod:`navfn.k`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .critical import critical_points, poincare_hopf_sum
from .function import NavigationFunction

__all__ = ["ValidityResult", "validity"]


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

    @property
    def index_sum(self) -> int:
        """The same as :attr:`index` (the name :class:`CriticalPointSearch` uses)."""
        return self.index

    def to_dict(self) -> dict:
        """JSON-ready summary; points as :meth:`CriticalPoint.to_dict`.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> d = validity(NavigationFunction(w, [-5, 0], k=4)).to_dict()
        >>> d["valid"], d["index"], d["spurious_minima"]
        (True, 0, [])
        """

        def pt(c):
            return c.to_dict()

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
    index = poincare_hopf_sum(cps)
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
