"""Gradient flow of navigation functions: descent paths, batched.

:func:`flow_path` follows the pure gradient descent ``q' = -grad phi`` from a
start to the goal (or to the minimum it falls into).  It integrates the
normalised field ``-grad psi / |grad psi|`` (arclength parametrisation; psi =
k log gamma - log beta has the same flow lines as phi) with the batched
Dormand–Prince integrator (the tracer in ``navfn._tracer``).  :func:`flow_paths` does
the same for many starts, optionally each with its own function (same world,
different goal and ``k``), in one vectorized integrator call.

The psi kernel (private ``navfn._kernels``) takes per-point goals and ``k``
so that the fields of many robots are evaluated together; ``navfn.manifolds``
traces stable manifolds with the same tracer (ascent instead of descent).
:data:`END_REASONS` lists how a traced curve can end; :class:`FlowStatus`
has exactly those values.
"""

from __future__ import annotations

import numpy as np

from topo.errors import PathError

from . import _kernels as _k
from ._tracer import (
    END_REASONS,  # noqa: F401  (documented as navfn.flow.END_REASONS)
    FlowResult,
    FlowStatus,
    function_arrays,
    results,
    trace,
)

__all__ = ["FlowStatus", "FlowResult", "trace_flows", "flow_path", "flow_paths"]


def trace_flows(nfs, starts, tol: float = 1e-8, *, refine: int = 4) -> list[FlowResult]:
    """Descent curves of many starts, each with how it ended.

    One batched integration of the normalised descent field (see
    :func:`flow_path` for the end rules).

    Parameters
    ----------
    nfs : NavigationFunction, sequence of NavigationFunction or NavigationFunctions
        One function for all starts, or one per start (all in the same world;
        they may differ in goal and ``k``).
    starts : array_like, shape (n, 2) or (2,)
        Start points, strictly in free space.
    tol : float
        Integration tolerance (relative to the workspace radius ``R0``).  The
        goal (or a minimum) counts as reached within ``1e-2 sqrt(tol) R0``,
        where the rest of the path is straight to ``O(tol R0)``.
    refine : int
        Polyline points per integration step.

    Returns
    -------
    list of FlowResult
        One per start.  ``status`` is ``GOAL`` (the path ends with the goal
        exactly), ``MINIMUM`` (a spurious minimum, Newton-polished),
        ``SADDLE`` (the start lies on a saddle's stable manifold to about
        ``tol``, or is a saddle), ``BUDGET`` or ``FAILED``.  A start at its
        goal gives the one-point path ``[goal]`` with status ``GOAL``.

    Raises
    ------
    PathError
        When a start is not in free space.
    ValueError
        When the number of functions and starts differ.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> [r.status.value for r in trace_flows(nf, [[6, 0.5], [6, 0]])]
    ['goal', 'saddle']
    """
    pts = np.asarray(starts, dtype=float)
    if pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        if pts.size == 0:
            pts = pts.reshape(0, 2)
        else:
            raise ValueError(f"starts: expected shape (n, 2), got {pts.shape}")
    n = len(pts)
    if n == 0:
        return []
    world, goals, ks = function_arrays(nfs, n)
    free = world.contains(pts)
    if not np.all(free):
        i = int(np.flatnonzero(~free)[0])
        raise PathError(f"starts[{i}] = {pts[i].tolist()} is not in free space")
    paths: list = [None] * n
    codes = np.full(n, 1)
    at_goal = np.all(pts == goals, axis=1)
    for i in np.flatnonzero(at_goal):
        paths[i] = pts[i : i + 1].copy()
    todo = np.flatnonzero(~at_goal)
    if todo.size:
        traced, reason = trace(
            _k.geometry(world),
            pts[todo],
            goals[todo],
            ks[todo],
            False,
            tol,
            refine=refine,
        )
        for i, p in zip(todo, traced, strict=True):
            paths[i] = p
        codes[todo] = reason
    return results(paths, codes)


def flow_paths(nf, starts, tol: float = 1e-8, *, refine: int = 4) -> list[np.ndarray]:
    """Descent paths of many starts in one batched integration.

    The paths of :func:`trace_flows` (which also says how each ended).

    Parameters
    ----------
    nf, starts, tol, refine
        As ``nfs``, ``starts``, ``tol`` and ``refine`` of :func:`trace_flows`.

    Returns
    -------
    list of ndarray, each (N_i, 2)
        ``flow_path`` of each start.

    Raises
    ------
    PathError
        When a start is not in free space.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> [p[-1].tolist() for p in flow_paths(nf, [[6, 0.5], [0, 5]])]
    [[-5.0, 0.0], [-5.0, 0.0]]
    """
    pts = np.asarray(starts, dtype=float).reshape(-1, 2)
    return [r.path for r in trace_flows(nf, pts, tol, refine=refine)]


def flow_path(nf, q0, tol: float = 1e-8, *, refine: int = 4) -> np.ndarray:
    """The gradient-descent path of ``nf`` from ``q0`` as a polyline.

    Follows ``q' = -grad phi`` (the normalised descent field of psi, which has
    the same flow lines) until it reaches the goal, where the polyline ends
    with the goal point exactly, or falls into another local minimum (ends
    with the Newton-refined minimum).  A path that runs into a saddle (its
    start lies on that saddle's stable manifold, to about ``tol``) ends at the
    saddle, and a start at a critical point gives ``[q0, critical point]``.

    Parameters
    ----------
    nf : NavigationFunction
    q0 : array_like, shape (2,)
        Start, strictly in free space.
    tol : float
        Integration tolerance relative to the workspace radius.
    refine : int
        Polyline points per integration step.

    Returns
    -------
    ndarray, shape (N, 2)
        Starts at ``q0``.

    Raises
    ------
    PathError
        When ``q0`` is not in free space.

    See Also
    --------
    flow_paths : many starts (and functions) in one batched integration.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=4)
    >>> p = flow_path(nf, [0, 3])
    >>> p[0].tolist(), p[-1].tolist()
    ([0.0, 3.0], [-5.0, 0.0])
    """
    q = np.asarray(q0, dtype=float)
    if q.shape != (2,):
        raise ValueError(f"q0: expected shape (2,), got {q.shape}")
    return flow_paths(nf, q[None, :], tol, refine=refine)[0]
