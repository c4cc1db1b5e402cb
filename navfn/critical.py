"""All critical points of a navigation function, with a certificate.

The critical points of phi are those of ``psi = k log gamma - log beta`` (phi
is increasing in psi), with the same Morse indices.  :func:`critical_points`
finds them by a subdivision into square cells that *proves* completeness
cell by cell (see Notes), and :func:`newton_refine` is the batched Newton helper it uses.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from topo.worlds import as_points

from . import _certify
from ._kernels import geometry, log_beta, psi_of
from .function import NavigationFunction

__all__ = [
    "CriticalPoint",
    "CertificationWarning",
    "CriticalPointSearch",
    "critical_points",
    "find_critical_points",
    "newton_refine",
    "morse_kind",
    "poincare_hopf_sum",
]

KINDS = ("minimum", "saddle", "maximum", "degenerate")
#: ``min |lambda| <= DEGENERATE_RTOL * max |lambda|`` counts as degenerate.
DEGENERATE_RTOL = 1e-9
#: Fallback Newton limits closer than this (relative to R0) are merged.
_DEDUPE_RTOL = 1e-8
#: Newton seeds taken from unresolved cells when the certificate gives up.
_MAX_FALLBACK_SEEDS = 4000


class CertificationWarning(UserWarning):
    """The subdivision certificate left cells unresolved (see the result)."""


@dataclass(frozen=True, eq=False)
class CriticalPoint:
    """A critical point of a navigation function.

    Attributes
    ----------
    position : ndarray, shape (2,)
        Location in world coordinates (Newton-refined to ~1e-12).
    kind : {"minimum", "saddle", "maximum", "degenerate"}
        Morse type.  ``"degenerate"`` when ``min |lambda| <= 1e-9 max |lambda|``.
    eigenvalues : ndarray, shape (2,)
        Ascending eigenvalues of **psi's** Hessian at ``position`` (phi's
        Hessian there is a positive multiple of it, so the signs - the Morse
        index - agree).  For the goal, where psi is ``-inf``, the eigenvalues
        of **phi's** Hessian, ``2 / beta(q_f)**(1/k)`` twice.
    obstacle : int or None
        Index of the obstacle the point belongs to: the obstacle with the
        smallest clearance ``|q - c_j| - r_j`` from it (for a saddle, the
        obstacle it sits behind as seen from the goal).  None for the goal
        and in a world without obstacles.
    is_goal : bool
        True only for the goal ``q_f`` (a minimum where psi is ``-inf``).
    """

    position: np.ndarray
    kind: str
    eigenvalues: np.ndarray
    obstacle: int | None
    is_goal: bool = False

    def __repr__(self) -> str:
        pos = np.round(self.position, 6).tolist()
        return (
            f"CriticalPoint(position={pos}, kind={self.kind!r}, "
            f"obstacle={self.obstacle}, is_goal={self.is_goal})"
        )

    def to_dict(self) -> dict:
        """JSON-ready form (the one serializer of a critical point).

        Keys ``position``, ``kind``, ``eigenvalues``, ``obstacle`` (int or
        None) and ``is_goal``.

        Examples
        --------
        >>> c = CriticalPoint(np.array([1.0, 2.0]), "saddle", np.array([-1.0, 2.0]), 0)
        >>> c.to_dict()  # doctest: +NORMALIZE_WHITESPACE
        {'position': [1.0, 2.0], 'kind': 'saddle', 'eigenvalues': [-1.0, 2.0],
         'obstacle': 0, 'is_goal': False}
        """
        return {
            "position": np.asarray(self.position, dtype=float).tolist(),
            "kind": self.kind,
            "eigenvalues": np.asarray(self.eigenvalues, dtype=float).tolist(),
            "obstacle": None if self.obstacle is None else int(self.obstacle),
            "is_goal": bool(self.is_goal),
        }


@dataclass(frozen=True)
class CriticalPointSearch:
    """Result of :func:`find_critical_points`.

    Attributes
    ----------
    points : list of CriticalPoint
        Goal first, then the others sorted by position.
    certified : bool
        True when every cell of the subdivision was resolved (the list is
        then proven complete, up to floating-point rounding in the bounds).
    n_cells, n_excluded, n_analytic, n_root_cells : int
        Cells visited; excluded by the gradient bound; inside an analytic
        region (goal disk, boundary collars, outside free space); resolved by
        the one-root test.
    unresolved : ndarray, shape (u, 3)
        Cells ``[x, y, half_width]`` (world coordinates) left open.
    """

    points: list[CriticalPoint]
    certified: bool
    n_cells: int
    n_excluded: int
    n_analytic: int
    n_root_cells: int
    unresolved: np.ndarray

    @property
    def index_sum(self) -> int:
        """``#min - #saddle + #max`` (Poincare-Hopf: ``1 - M``)."""
        return poincare_hopf_sum(self.points)

    @property
    def index(self) -> int:
        """The same as :attr:`index_sum` (the name :class:`ValidityResult` uses)."""
        return self.index_sum

    def to_dict(self) -> dict:
        """JSON-ready form: the points (:meth:`CriticalPoint.to_dict`) and the record.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> d = find_critical_points(NavigationFunction(w, [-5, 0], k=4)).to_dict()
        >>> d["certified"], d["index_sum"], [p["kind"] for p in d["points"]]
        (True, 0, ['minimum', 'saddle'])
        """
        return {
            "points": [p.to_dict() for p in self.points],
            "certified": bool(self.certified),
            "index_sum": int(self.index_sum),
            "n_cells": int(self.n_cells),
            "n_excluded": int(self.n_excluded),
            "n_analytic": int(self.n_analytic),
            "n_root_cells": int(self.n_root_cells),
            "unresolved": np.asarray(self.unresolved, dtype=float).tolist(),
        }


def morse_kind(lo: float, hi: float) -> str:
    """The kind of a critical point from its ascending Hessian eigenvalues.

    ``"degenerate"`` when ``min |lambda| <= DEGENERATE_RTOL * max |lambda|``,
    else ``"minimum"``, ``"saddle"`` or ``"maximum"`` by the signs.

    Examples
    --------
    >>> morse_kind(-1.0, 2.0), morse_kind(1e-12, 2.0), morse_kind(-3.0, -1.0)
    ('saddle', 'degenerate', 'maximum')
    """
    amax = max(abs(lo), abs(hi))
    if min(abs(lo), abs(hi)) <= DEGENERATE_RTOL * amax:
        return "degenerate"
    if lo > 0:
        return "minimum"
    if hi < 0:
        return "maximum"
    return "saddle"


def poincare_hopf_sum(points: list[CriticalPoint]) -> int:
    """``#minimum - #saddle + #maximum`` over ``points`` (goal included)."""
    s = {"minimum": 1, "saddle": -1, "maximum": 1}
    return sum(s.get(p.kind, 0) for p in points)


def newton_refine(
    nf: NavigationFunction, points, tol: float = 1e-12, max_iter: int = 50
) -> tuple[np.ndarray, np.ndarray]:
    """Batched Newton iteration on ``grad psi = 0``.

    Every point takes full Newton steps ``-H^-1 grad psi`` (psi's analytic
    Hessian), shortened to half the current clearance so that iterates stay
    in free space.  Converges to minima, saddles and maxima alike.

    Parameters
    ----------
    nf : NavigationFunction
    points : array_like, shape (2,) or (N, 2)
        Start points in free space.
    tol : float
        A point has converged when its last step is below ``tol * R0``.
    max_iter : int
        Maximum number of Newton steps.

    Returns
    -------
    points : ndarray, shape (2,) or (N, 2)
        Final iterates (world coordinates).
    converged : bool or ndarray, shape (N,)
        False for points that did not converge, left free space, or hit a
        singular Hessian (their iterate is left where it stopped).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> p, ok = newton_refine(nf, [[5.0, 0.3]])
    >>> bool(ok[0]), p.round(6).tolist()  # the saddle behind the obstacle
    (True, [[5.567199, 0.0]])
    """
    pts, single = as_points(points)
    q, conv = _certify.newton(_psi(nf), pts - nf.c0, float(tol), int(max_iter))
    q = q + nf.c0
    return (q[0], bool(conv[0])) if single else (q, conv)


def _psi(nf: NavigationFunction):
    """The kernels' record of ``nf`` (from its public attributes)."""
    return psi_of(geometry(nf.world), nf.goal, nf.k)


def _classify(nf: NavigationFunction, roots_c: np.ndarray) -> list[CriticalPoint]:
    """Goal plus the classified roots (distinct; centred coordinates in)."""
    ps = _psi(nf)
    out: list[CriticalPoint] = []
    # phi's Hessian at the goal is exactly 2 I / beta(q_f)**(1/k) (gamma = 0
    # there), so its eigenvalues need only log beta at one point.
    lb, _ = log_beta(ps.geo, ps.gc[None])
    lam = 2.0 * np.exp(-lb[0] / nf.k)
    out.append(
        CriticalPoint(
            position=nf.goal.copy(),
            kind="minimum",
            eigenvalues=np.array([lam, lam]),
            obstacle=None,
            is_goal=True,
        )
    )
    if not len(roots_c):
        return out
    roots = roots_c
    _, H, _, _ = _certify.grad_hess(ps, roots)
    ev = np.linalg.eigvalsh(H)
    pos = roots + nf.c0
    if len(nf.radii):
        cl = np.hypot(*(roots[:, None, :] - ps.cc[None]).transpose(2, 0, 1)) - nf.radii
        near = np.argmin(cl, axis=1)
    order = np.lexsort((pos[:, 1], pos[:, 0])).tolist()
    evl = ev.tolist()  # Python floats: cheaper scalar tests in the loop
    for i in order:
        out.append(
            CriticalPoint(
                position=pos[i],
                kind=morse_kind(*evl[i]),
                eigenvalues=ev[i],
                obstacle=int(near[i]) if len(nf.radii) else None,
            )
        )
    return out


def _dedupe(points: np.ndarray, tol: float) -> np.ndarray:
    """Representatives of clusters of points within ``tol`` of each other."""
    if len(points) < 2:
        return points
    order = np.lexsort((points[:, 1], points[:, 0]))
    p = points[order]
    if len(p) > 256:  # fallback seeds: many near-duplicates, no n x n matrix
        kept: list[np.ndarray] = []
        for x in p:
            if not kept or np.min(np.hypot(*(np.array(kept) - x).T)) > tol:
                kept.append(x)
        return np.array(kept)
    close = np.hypot(*(p[:, None, :] - p[None]).transpose(2, 0, 1)) <= tol
    rows = close.tolist()  # plain lists: the greedy loop is short
    keep: list[int] = []
    for i in range(len(p)):  # greedy over a few distinct critical points
        row = rows[i]
        if not any(row[j] for j in keep):
            keep.append(i)
    return p[keep]


def find_critical_points(
    nf: NavigationFunction,
    *,
    max_depth: int = 30,
    max_cells: int = 600_000,
    min_size: float = 1e-10,
) -> CriticalPointSearch:
    """All critical points of ``nf`` with the subdivision certificate's record.

    See :func:`critical_points` for the method.

    Parameters
    ----------
    nf : NavigationFunction
    max_depth : int
        Maximum number of subdivision passes (each splits a cell 3 x 3).
    max_cells : int
        Budget of cells visited.
    min_size : float
        Cells are not split below half-width ``min_size * R0``.

    Returns
    -------
    CriticalPointSearch

    Notes
    -----
    Cells left unresolved - near a degenerate critical point (a fold in k),
    next to a strongly anisotropic saddle in an extremely narrow gap,
    or when a limit is hit - are searched by Newton from their centres, so
    the list is still a best effort; ``certified`` is then False.  Giving up
    near a fold costs about 1 s.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-2, 4], 1)])
    >>> res = find_critical_points(NavigationFunction(w, [-5, -3], k=4))
    >>> res.certified, res.index_sum, [p.kind for p in res.points]
    (True, -1, ['minimum', 'saddle', 'saddle'])
    """
    ps = _psi(nf)
    cert = _certify.certify(
        ps, max_depth=max_depth, max_cells=max_cells, min_size=min_size
    )
    roots = cert.roots
    if not cert.certified:
        seeds = cert.unresolved[:, :2]
        if len(seeds) > _MAX_FALLBACK_SEEDS:  # clustered: a subsample will do
            pick = np.random.default_rng(0).choice(
                len(seeds), _MAX_FALLBACK_SEEDS, replace=False
            )
            seeds = seeds[pick]
        xs, ok = _certify.newton(ps, seeds, 1e-13, 50)
        # best effort: the Newton limits are merged by distance, and dropped
        # next to a certified root (certified roots are distinct, see
        # navfn._certify.subdivision.distinct)
        tol = _DEDUPE_RTOL * nf.R0
        xs = _dedupe(xs[ok], tol)
        if len(roots) and len(xs):
            d = np.hypot(*(xs[:, None, :] - roots[None]).transpose(2, 0, 1))
            xs = xs[d.min(axis=1) > tol]
        roots = np.vstack([roots, xs])
    points = _classify(nf, roots)
    certified = cert.certified
    expected = 1 - len(nf.radii)
    if certified and poincare_hopf_sum(points) != expected:
        # Cannot happen for a sound certificate; never report it as proven.
        warnings.warn(
            f"critical_points: certified list fails Poincare-Hopf "
            f"({poincare_hopf_sum(points)} != {expected}); marked uncertified",
            CertificationWarning,
            stacklevel=2,
        )
        certified = False
    return CriticalPointSearch(
        points=points,
        certified=certified,
        n_cells=cert.n_cells,
        n_excluded=cert.n_excluded,
        n_analytic=cert.n_analytic,
        n_root_cells=cert.n_root_cells,
        unresolved=np.c_[cert.unresolved[:, :2] + nf.c0, cert.unresolved[:, 2]],
    )


def critical_points(nf: NavigationFunction, **kwargs) -> list[CriticalPoint]:
    """All critical points of a navigation function, goal included.

    Parameters
    ----------
    nf : NavigationFunction
    **kwargs
        ``max_depth``, ``max_cells`` and ``min_size`` for
        :func:`find_critical_points`.

    Returns
    -------
    list of CriticalPoint
        The goal first (``is_goal=True``), then the other critical points
        sorted by position.  Their kinds satisfy Poincare-Hopf,
        ``#min - #saddle + #max = 1 - M``.

    Warns
    -----
    CertificationWarning
        When the certificate could not resolve every cell (the list is then
        a best effort; use :func:`find_critical_points` to see which cells).

    Notes
    -----
    This implements the **subdivision certificate**, not only the
    Poincare-Hopf check.  The workspace is covered by a tree of square cells
    (each split 3 x 3); each cell is resolved by one of

    1. an analytic test, pointwise on the cell's free points: the cell has
       no free point; or the goal term ``2k / |q - q_f|`` (near the goal) or
       the workspace term exceeds upper bounds on all other gradient terms;
       or, taking the nearest obstacle (or the workspace boundary) as the
       near term - purely radial about its centre - and the other boundary
       terms linearised at the cell centre with a Lipschitz error bound,
       the gradient's tangential or radial component about that centre
       cannot vanish.  This resolves cells next to (and crossing)
       boundaries and around the goal;
    2. exclusion by a second-order Taylor bound: the affine image
       ``grad psi(q) + H(q)(x - q)`` of the cell stays farther from 0 than
       ``K rho**2 / 2``, where ``K`` bounds psi's third derivative on the
       cell (closed-form bounds of each log term) and ``rho`` is the cell's
       half-diagonal;
    3. a one-root test (Kantorovich type): ``x*`` is two Newton steps from
       the cell centre, ``A = H(x*)^-1``, ``eta >= |A grad psi(x*)|`` and
       ``L`` bounds the Lipschitz constant of ``A D grad psi`` on the disc
       ``B(x*, s)`` that just contains the cell (preconditioned: third
       derivatives along ``H(x*)``'s eigenvectors, over its eigenvalues).
       If ``L eta <= 1/4`` and ``s + 2 eta < 2 (1 - 2 L eta) / L``, the
       disc holds exactly one critical point (within ``2 eta`` of ``x*``),
       so the cell holds it or none.

    Cells that pass none of these are split.  When every cell is resolved the
    returned list is *proven* to be all critical points (up to rounding: the
    bounds carry a 5% margin but no directed rounding).  Degenerate critical
    points (``det H = 0``) cannot pass test 3; their neighbourhood is split
    until the limits and a :class:`CertificationWarning` is issued.  The
    Poincare-Hopf count is an extra consistency check: a certified list that
    fails it (which a sound certificate cannot produce) is reported as
    uncertified, with a :class:`CertificationWarning`.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> cps = critical_points(NavigationFunction(w, [-5, 0], k=4))
    >>> [(p.kind, p.obstacle, p.is_goal) for p in cps]
    [('minimum', None, True), ('saddle', 0, False)]
    >>> (cps[1].position.round(4) + 0.0).tolist()
    [5.5672, 0.0]
    """
    res = find_critical_points(nf, **kwargs)
    if not res.certified:
        warnings.warn(
            f"critical_points: {len(res.unresolved)} cells unresolved; the list "
            "may be incomplete (degenerate critical point?)",
            CertificationWarning,
            stacklevel=2,
        )
    return res.points
