"""Stable manifolds (separatrices) of a navigation function's saddles.

For the descent flow ``q' = -grad phi`` a saddle's stable manifold is the
curve of starts that flow *into* the saddle; it separates the starts that go
around an obstacle on one side from those going around the other side (the
paper's Remark 4.2).  It is tangent, at the saddle, to the Hessian eigenvector
of the positive eigenvalue and, run backwards, it is an ascent curve: it is
traced here by integrating the normalised ascent field ``grad psi / |grad
psi|`` (arclength) from ``saddle +- offset * v``.  Reverse time makes the
manifold *attracting*, so the tracing is well conditioned.  Each branch ends
where psi = +inf: on an obstacle or on the workspace boundary.

All branches of all saddles (and, with :func:`separatrices_many`, of many
functions sharing a world) are integrated together in one call of the batched
Dormand–Prince integrator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _kernels as _k
from ._tracer import function_arrays, results, trace
from .critical import critical_points

__all__ = [
    "SeparatrixCrossing",
    "stable_manifold",
    "separatrices",
    "separatrices_many",
    "trace_separatrices",
    "crosses_separatrix",
]


@dataclass(frozen=True, eq=False)
class SeparatrixCrossing:
    """A crossing of a segment with a branch of a saddle's stable manifold.

    Attributes
    ----------
    saddle : CriticalPoint or ndarray
        The saddle, as given by :func:`separatrices`.
    point : ndarray, shape (2,)
        The crossing point.
    branch : int
        0 for ``branch_a``, 1 for ``branch_b``.
    t : float
        Where the crossing lies on the segment, ``point = a + t (b - a)``.
    obstacle : int or None
        The obstacle the saddle belongs to (``saddle.obstacle``), else the
        obstacle on which one of its branches ends; None if unknown.
    """

    saddle: Any
    point: np.ndarray
    branch: int
    t: float
    obstacle: int | None

    def to_dict(self) -> dict:
        """JSON-ready form; ``saddle`` as :meth:`CriticalPoint.to_dict` or a position.

        Examples
        --------
        >>> c = SeparatrixCrossing([1.0, 0.0], np.array([2.0, 0.0]), 0, 0.5, 3)
        >>> c.to_dict()  # doctest: +NORMALIZE_WHITESPACE
        {'saddle': [1.0, 0.0], 'point': [2.0, 0.0], 'branch': 0, 't': 0.5,
         'obstacle': 3}
        """
        s = self.saddle
        return {
            "saddle": s.to_dict()
            if hasattr(s, "to_dict")
            else np.asarray(s, dtype=float).tolist(),
            "point": np.asarray(self.point, dtype=float).tolist(),
            "branch": int(self.branch),
            "t": float(self.t),
            "obstacle": None if self.obstacle is None else int(self.obstacle),
        }


def _saddle_frames(geo: _k.Geometry, pos, goals, ks, trusted):
    """Newton-polish saddles; return positions (rel. c0) and +eigvecs."""
    q = np.array(pos, dtype=float) - geo.c0
    # three Newton steps, each only where it is small (trusted near a root)
    q, _ = _k.newton(geo, q, goals, ks, 3, max_step=1e-6)
    s, _, _ = _k.newton_step(geo, q, goals, ks)
    w, v = np.linalg.eigh(_k.psi_hessian(geo, q, goals, ks))
    step = np.hypot(s[:, 0], s[:, 1])
    # positions of CriticalPoint saddles are trusted (refined by their
    # finder; a near-degenerate one may keep a visible Newton step)
    wrong = ~(w[:, 0] < 0) | ~(w[:, 1] > 0) | ~(trusted | (step < 1e-9 * geo.R0))
    if np.any(wrong):
        bad = int(np.flatnonzero(wrong)[0])
        raise ValueError(
            f"saddle {np.asarray(pos)[bad].tolist()} is not a saddle "
            f"(Hessian eigenvalues {w[bad].tolist()}, Newton step {step[bad]:.3g})"
        )
    vp = v[:, :, 1]
    big = np.argmax(np.abs(vp), axis=1)
    flip = vp[np.arange(len(vp)), big] < 0
    vp[flip] *= -1.0
    return q, vp


def _trace_saddles(geo, pos, goals, ks, tol, offset, refine, trusted):
    """Both branches of every saddle (rows of pos), one integrator call."""
    n = len(pos)
    if n == 0:
        return []
    q, v = _saddle_frames(geo, pos, goals, ks, trusted)
    clear = _k.clearance(geo, q)[0]
    if offset is None:
        # 1e-2 sqrt(tol) of the clearance, but far enough that the psi rise
        # lam/2 off**2 of the first step is resolved next to |psi| (large k)
        lam = np.linalg.eigvalsh(_k.psi_hessian(geo, q, goals, ks))[:, 1]
        psi = np.abs(_k.psi(geo, q, goals, ks))
        floor = 100 * np.sqrt(2 * np.finfo(float).eps * np.maximum(psi, 1) / lam)
        off = np.maximum(1e-2 * np.sqrt(tol) * clear, floor)
    else:
        off = np.full(n, float(offset))
    starts = np.concatenate([q + off[:, None] * v, q - off[:, None] * v])
    g2 = np.concatenate([goals, goals])
    k2 = np.concatenate([ks, ks])
    paths, codes = trace(
        geo,
        starts + geo.c0,
        g2 + geo.c0,
        k2,
        True,
        tol,
        refine=refine,
        check_start=False,
    )
    sad = q + geo.c0
    res = results([np.vstack([sad[i % n], p]) for i, p in enumerate(paths)], codes)
    return [(res[i], res[n + i]) for i in range(n)]


def _position(saddle) -> np.ndarray:
    p = np.asarray(getattr(saddle, "position", saddle), dtype=float)
    if p.shape != (2,):
        raise ValueError(f"saddle: expected a position (2,), got shape {p.shape}")
    return p


def stable_manifold(
    nf, saddle, tol: float = 1e-8, *, offset: float | None = None, refine: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """The two branches of a saddle's stable manifold for ``q' = -grad phi``.

    Parameters
    ----------
    nf : NavigationFunction
    saddle : CriticalPoint or array_like, shape (2,)
        A saddle of ``nf`` (a position is Newton-polished first).
    tol : float
        Accuracy of the branches relative to the workspace radius: halving
        ``tol`` and ``offset`` moves the end points by less than ``tol``.
    offset : float, optional
        Distance from the saddle of the two starts along the eigenvector;
        default ``1e-2 sqrt(tol)`` times the saddle's clearance, at least
        ``100 sqrt(2 eps max(|psi|, 1) / lambda_+)`` so that psi visibly rises
        on the first step even for large ``k``.
    refine : int
        Polyline points per integration step.

    Returns
    -------
    branch_a, branch_b : ndarray, shape (N, 2)
        Polylines from the saddle to the boundary point where each ends
        (radially projected onto that obstacle or the workspace boundary);
        ``branch_a`` leaves along ``+v``, the positive-eigenvalue eigenvector
        oriented so that its largest component is positive.

    Raises
    ------
    ValueError
        When ``saddle`` is not a saddle of ``nf``.

    Examples
    --------
    Goal left of a disk: the saddle is behind the disk, on the axis, and its
    stable manifold is the axis itself, from the disk to the workspace.

    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction, critical_points
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> s = [c for c in critical_points(nf) if c.kind == "saddle"][0]
    >>> a, b = stable_manifold(nf, s)
    >>> (a[-1].round(9) + 0).tolist(), (b[-1].round(9) + 0).tolist()
    ([10.0, 0.0], [4.0, 0.0])
    """
    p = _position(saddle)[None, :]
    world, goals, ks = function_arrays(nf, 1)
    trusted = np.array([getattr(saddle, "kind", None) == "saddle"])
    geo = _k.geometry(world)
    g = goals - geo.c0
    a, b = _trace_saddles(geo, p, g, ks, tol, offset, refine, trusted)[0]
    return a.path, b.path


def trace_separatrices(
    nfs,
    saddles: Sequence | None = None,
    tol: float = 1e-8,
    *,
    refine: int = 4,
) -> list[list[tuple]]:
    """Both stable-manifold branches of every saddle, each with how it ended.

    Functions sharing a world (they may differ in goal and ``k``) are traced
    in one batched integrator call per world.

    Parameters
    ----------
    nfs : sequence of NavigationFunction, or NavigationFunctions
    saddles : sequence of lists, optional
        Per function, its saddles (CriticalPoint or positions); by default
        those of :func:`navfn.critical_points`.
    tol, refine
        As in :func:`stable_manifold`.

    Returns
    -------
    list (per function) of lists of ``(saddle, branch_a, branch_b)``
        The branches are :class:`FlowResult` s whose ``path`` starts at the
        (polished) saddle, as in :func:`stable_manifold`; ``status`` is
        ``BOUNDARY`` for a branch that reached an obstacle or the workspace
        boundary, else ``MAXIMUM``, ``SADDLE``, ``BUDGET`` or ``FAILED``.

    Raises
    ------
    ValueError
        When a given saddle is not a saddle, or the list lengths differ.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> [(s, a, b)] = trace_separatrices([NavigationFunction(w, [-5, 0], k=4)])[0]
    >>> a.status.value, b.status.value
    ('boundary', 'boundary')
    """
    nfs = list(nfs)
    if saddles is None:
        saddles = [[c for c in critical_points(f) if c.kind == "saddle"] for f in nfs]
    saddles = [list(s) for s in saddles]
    if len(saddles) != len(nfs):
        raise ValueError(f"got {len(saddles)} saddle lists for {len(nfs)} functions")
    out: list[list[tuple]] = [[] for _ in nfs]
    groups: list[list[int]] = []
    for i, f in enumerate(nfs):
        for grp in groups:
            w = nfs[grp[0]].world
            if f.world is w or f.world == w:
                grp.append(i)
                break
        else:
            groups.append([i])
    for grp in groups:
        owner = [i for i in grp for _ in saddles[i]]
        if not owner:
            continue
        pos = np.array([_position(s) for i in grp for s in saddles[i]])
        world, goals, ks = function_arrays([nfs[i] for i in owner], len(owner))
        geo = _k.geometry(world)
        trusted = np.array(
            [getattr(s, "kind", None) == "saddle" for i in grp for s in saddles[i]]
        )
        g = goals - geo.c0
        br = _trace_saddles(geo, pos, g, ks, tol, None, refine, trusted)
        sad = [s for i in grp for s in saddles[i]]
        for i, s, (a, b) in zip(owner, sad, br, strict=True):
            out[i].append((s, a, b))
    return out


def separatrices_many(
    nfs,
    saddles: Sequence | None = None,
    tol: float = 1e-8,
    *,
    refine: int = 4,
) -> list[list[tuple]]:
    """:func:`separatrices` of many functions, integrated together.

    Functions sharing a world (they may differ in goal and ``k``) are traced
    in one batched integrator call per world; the polylines of
    :func:`trace_separatrices`.

    Parameters
    ----------
    nfs, saddles, tol, refine
        As in :func:`trace_separatrices`.

    Returns
    -------
    list (per function) of lists of ``(saddle, branch_a, branch_b)``

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-3, 3], 1)])
    >>> nfs = [NavigationFunction(w, g, k=5) for g in ([-5, 0], [0, -5])]
    >>> [len(s) for s in separatrices_many(nfs)]
    [2, 2]
    """
    res = trace_separatrices(nfs, saddles, tol, refine=refine)
    return [[(s, a.path, b.path) for s, a, b in per] for per in res]


def separatrices(nf, tol: float = 1e-8, *, refine: int = 4) -> list[tuple]:
    """Every saddle of ``nf`` with the two branches of its stable manifold.

    Parameters
    ----------
    nf : NavigationFunction
    tol, refine
        As in :func:`stable_manifold`.

    Returns
    -------
    list of ``(saddle, branch_a, branch_b)``
        ``saddle`` is a :class:`navfn.CriticalPoint` of kind ``"saddle"``;
        the branches are (N, 2) polylines as in :func:`stable_manifold`.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-3, 3], 1)])
    >>> seps = separatrices(NavigationFunction(w, [-5, 0], k=5))
    >>> len(seps), sorted(s.obstacle for s, _, _ in seps)
    (2, [0, 1])
    """
    return separatrices_many([nf], tol=tol, refine=refine)[0]


def _saddle_obstacle(geo: _k.Geometry, saddle, a, b) -> int | None:
    ob = getattr(saddle, "obstacle", None)
    if ob is not None:
        return int(ob)
    _, j = _k.clearance(geo, np.array([a[-1], b[-1]]) - geo.c0)
    js = [int(x) for x in j if x >= 0]
    return js[0] if js else None


def crosses_separatrix(nf, a, b, *, seps: list | None = None) -> list:
    """Every crossing of the segment a–b with a stable manifold of ``nf``.

    This is Remark 4.2's test: robots on either side of a saddle's stable
    manifold descend around opposite sides of its obstacle.

    Parameters
    ----------
    nf : NavigationFunction
    a, b : array_like, shape (2,)
        The segment's end points (closed segment).
    seps : list, optional
        Precomputed ``separatrices(nf)``.

    Returns
    -------
    list of SeparatrixCrossing
        Sorted along the segment; empty when there is none (also for a
        zero-length segment).

    Notes
    -----
    The branches are the polylines of :func:`separatrices`; the intersection
    with them is computed with floating-point orientation predicates
    (vectorized over all edges).  A polyline vertex on the segment counts with
    the half-open rule: the branch crosses when it passes from one side of
    the segment's line to the other, so a touch is no crossing, and neither
    is a segment lying along a branch (the overlap never changes sides).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> cr = crosses_separatrix(nf, [6, -1], [6, 1])
    >>> [(round(float(c.point[0]), 6), c.obstacle, c.t) for c in cr]
    [(6.0, 0, 0.5)]
    >>> crosses_separatrix(nf, [-6, -1], [-6, 1])
    []
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != (2,) or b.shape != (2,):
        raise ValueError("a, b: expected points of shape (2,)")
    if seps is None:
        seps = separatrices(nf)
    ab = b - a
    if not np.any(ab != 0) or not seps:
        return []
    geo = _k.geometry(nf.world)
    polys, sid, bid = [], [], []
    for i, (_, ba, bb) in enumerate(seps):
        for j, br in enumerate((ba, bb)):
            polys.append(np.asarray(br, dtype=float))
            sid.append(np.full(len(br) - 1, i))
            bid.append(np.full(len(br) - 1, j))
    start = np.concatenate([p[:-1] for p in polys])
    end = np.concatenate([p[1:] for p in polys])
    sid_e, bid_e = np.concatenate(sid), np.concatenate(bid)

    def orient(p):
        return ab[0] * (p[:, 1] - a[1]) - ab[1] * (p[:, 0] - a[0])

    o1, o2 = orient(start), orient(end)
    s1, s2 = o1 >= 0, o2 >= 0  # half-open: on the line counts as left
    e = end - start
    den = ab[0] * e[:, 1] - ab[1] * e[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((start[:, 0] - a[0]) * e[:, 1] - (start[:, 1] - a[1]) * e[:, 0]) / den
    hit = (s1 != s2) & (t >= 0) & (t <= 1)
    idx = np.flatnonzero(hit)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = o1[idx] / (o1[idx] - o2[idx])
    pts = start[idx] + e[idx] * lam[:, None]
    pts = np.where((o1[idx] == 0)[:, None], start[idx], pts)
    pts = np.where((o2[idx] == 0)[:, None], end[idx], pts)
    # A touch from the right at a vertex on the line hits both its edges.
    touch = np.zeros(len(idx), bool)
    if len(idx) > 1:
        same = (np.diff(idx) == 1) & (o2[idx[:-1]] == 0) & (o1[idx[1:]] == 0)
        same &= sid_e[idx[:-1]] == sid_e[idx[1:]]
        same &= bid_e[idx[:-1]] == bid_e[idx[1:]]
        touch[:-1] |= same
        touch[1:] |= same
    obst = [_saddle_obstacle(geo, s, ba, bb) for s, ba, bb in seps]
    out = [
        SeparatrixCrossing(
            saddle=seps[sid_e[i]][0],
            point=pts[m],
            branch=int(bid_e[i]),
            t=float(t[i]),
            obstacle=obst[sid_e[i]],
        )
        for m, i in enumerate(idx)
        if not touch[m]
    ]
    out.sort(key=lambda c: c.t)
    return out
