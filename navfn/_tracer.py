"""The batched tracer of psi-gradient curves and how each curve ends (private).

:func:`trace` integrates the normalised ascent or descent field of many
functions (a goal and ``k`` per curve, one world) in one call of the batched
Dormand–Prince integrator (:mod:`navfn._integrate`), with the end events of
:data:`END_REASONS`.  :mod:`navfn.flow` (descent paths) and
:mod:`navfn.manifolds` (stable manifolds, by ascent) are thin layers over it;
:class:`FlowStatus` and :class:`FlowResult` are public through
:mod:`navfn.flow`.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import _kernels as _k
from ._integrate import solve_batch
from .function import NavigationFunctions

__all__ = [
    "END_REASONS",
    "FlowStatus",
    "FlowResult",
    "results",
    "trace",
    "function_arrays",
]

TOL_FACTOR = 0.01
#: Rows x obstacles below which the field uses the difference form of grad psi.
SMALL_BATCH = 1500

#: End reasons of a traced curve, by code.
END_REASONS = {
    0: "boundary",
    1: "goal",
    2: "minimum",
    3: "maximum",
    4: "budget",
    5: "failed",
    6: "saddle",
}


class FlowStatus(enum.Enum):
    """How a traced gradient curve ended (the values of :data:`END_REASONS`).

    Descent curves (:func:`trace_flows`) end at the ``GOAL``, at a spurious
    ``MINIMUM`` or at a ``SADDLE`` they run into; ascent curves (the branches
    of :func:`navfn.trace_separatrices`) at a ``BOUNDARY`` (obstacle or
    workspace), a ``MAXIMUM`` or a ``SADDLE``.  ``BUDGET``: the arclength or
    step budget ran out first; ``FAILED``: the integrator could not continue
    (step size too small or a non-finite field).

    Examples
    --------
    >>> FlowStatus("goal") is FlowStatus.GOAL, FlowStatus.GOAL.value
    (True, 'goal')
    """

    BOUNDARY = "boundary"
    GOAL = "goal"
    MINIMUM = "minimum"
    MAXIMUM = "maximum"
    BUDGET = "budget"
    FAILED = "failed"
    SADDLE = "saddle"

    @classmethod
    def from_code(cls, code: int) -> FlowStatus:
        """The status of an end-reason code (a key of :data:`END_REASONS`).

        Examples
        --------
        >>> FlowStatus.from_code(1)
        <FlowStatus.GOAL: 'goal'>
        """
        return cls(END_REASONS[int(code)])


MESSAGES = {
    FlowStatus.BOUNDARY: "reached a boundary (end point projected onto it)",
    FlowStatus.GOAL: "reached the goal",
    FlowStatus.MINIMUM: "fell into a local minimum other than the goal",
    FlowStatus.MAXIMUM: "ended at a local maximum",
    FlowStatus.BUDGET: "arclength or step budget exhausted before an end",
    FlowStatus.FAILED: "integration failed (step size too small or non-finite field)",
    FlowStatus.SADDLE: "ran into a saddle (the start lies on its stable manifold)",
}


@dataclass(frozen=True, eq=False)
class FlowResult:
    """A traced gradient curve and how it ended.

    Attributes
    ----------
    path : ndarray, shape (N, 2)
        The polyline, from the start to the end point (the goal exactly, a
        Newton-polished critical point, a boundary point, or where the
        integration stopped).
    status : FlowStatus
        Why it ended.
    message : str
        The same in words.
    """

    path: np.ndarray
    status: FlowStatus
    message: str

    @property
    def end(self) -> np.ndarray:
        """The last point of :attr:`path`."""
        return self.path[-1]

    def to_dict(self) -> dict:
        """JSON-ready form: ``{"path": [[x, y], ...], "status", "message"}``.

        Examples
        --------
        >>> r = FlowResult(np.zeros((1, 2)), FlowStatus.GOAL, "reached the goal")
        >>> r.to_dict()
        {'path': [[0.0, 0.0]], 'status': 'goal', 'message': 'reached the goal'}
        """
        return {
            "path": np.asarray(self.path, dtype=float).tolist(),
            "status": self.status.value,
            "message": self.message,
        }


def results(paths, codes) -> list[FlowResult]:
    out = []
    for p, c in zip(paths, codes, strict=True):
        st = FlowStatus.from_code(c)
        out.append(FlowResult(p, st, MESSAGES[st]))
    return out


def polish(geo: _k.Geometry, q, goals, ks, iters: int = 4):
    """A few full Newton steps on grad psi (rows with a non-finite step stay)."""
    return _k.newton(geo, q, goals, ks, iters)[0]


def trace(
    geo: _k.Geometry,
    starts: np.ndarray,
    goals: np.ndarray,
    ks: np.ndarray,
    ascent: bool,
    tol: float,
    *,
    t_max: float | None = None,
    refine: int = 4,
    max_steps: int = 10_000,
    check_start: bool = True,
):
    """Trace normalised psi-gradient curves from ``starts`` (absolute coords).

    Ascent curves stop at a boundary (end point projected onto it); descent
    curves at the goal (end point = goal exactly).  Either stops at a local
    extremum of its own kind or at a saddle it runs into (end point = the
    Newton-polished critical point); a start at a critical point gives a
    two-point curve (unless ``check_start`` is false: starts next to a
    saddle on purpose, as for stable manifolds).  A start already within the
    stopping radius of the goal (descent, ``1e-2 sqrt(tol) R0``) or of a
    boundary (ascent) has arrived: its curve is the start and the goal (or
    the projection), one point if they coincide.  Returns the polylines
    (absolute coordinates) and an end-reason code array
    (:data:`END_REASONS`).
    """
    c0 = geo.c0
    y0 = np.asarray(starts, dtype=float) - c0
    gl = np.asarray(goals, dtype=float) - c0
    ks = np.asarray(ks, dtype=float)
    n = len(y0)
    scale = geo.R0
    sign = 1.0 if ascent else -1.0
    atol = TOL_FACTOR * tol * scale
    # Boundaries are approached along a smooth (radial) field: stop close.
    delta = max(1e-3 * tol, 1e-13) * scale
    # The goal and extrema are singular points of the normalised field, which
    # jitters there at the integrator's resolution (~atol): stop well before,
    # where the remaining path is straight to O(radius**2).
    rstop = 1e-2 * np.sqrt(tol) * scale
    # A curve that comes this close to a saddle lies on its stable manifold
    # to the integrator's resolution: it ends there.  (< rstop, so near the
    # goal, where the Newton step is the distance to the goal, the goal wins.)
    rsad = 10 * atol
    if t_max is None:
        t_max = 100.0 * scale

    def field(t, y, goal, k):
        # the difference form is faster for small batches
        g = _k.psi_gradient(geo, y, goal, k, fast=len(y) * geo.m >= SMALL_BATCH)
        nrm = np.hypot(g[:, 0], g[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            out = g * (sign / nrm)[:, None]
        return np.where((nrm > 0)[:, None], out, 0.0)

    def critical(y, goal, k):
        s, det, tr = _k.newton_step(geo, y, goal, k)
        own = (det > 0) & ((tr < 0) if ascent else (tr > 0))
        with np.errstate(invalid="ignore"):
            r = np.hypot(s[:, 0], s[:, 1])
        out = np.where(own, r - rstop, np.where(det < 0, r - rsad, 1.0))
        # Next to a boundary (or the goal) psi ~ -log(distance) has an
        # indefinite Hessian and a Newton step ~ the distance: not a saddle.
        away = _k.clearance(geo, y)[0] > 100 * rstop
        away &= np.hypot(y[:, 0] - goal[:, 0], y[:, 1] - goal[:, 1]) > 100 * rstop
        return np.where(np.isfinite(out) & away, out, 1.0), own

    def extremum(t, y, goal, k):
        return critical(y, goal, k)[0]

    extremum.terminal = True
    extremum.direction = -1

    def boundary(t, y, goal, k):
        return _k.clearance(geo, y)[0] - delta

    boundary.terminal = True
    boundary.direction = -1

    def at_goal(t, y, goal, k):
        return np.hypot(y[:, 0] - goal[:, 0], y[:, 1] - goal[:, 1]) - rstop

    at_goal.terminal = True
    at_goal.direction = -1

    first = boundary if ascent else at_goal
    reason = np.full(n, 4)
    paths: list[np.ndarray] = [y0[i : i + 1].copy() for i in range(n)]
    # A start already inside the stopping radius of the goal (descent) or of
    # a boundary (ascent) has arrived: the events fire only on crossing in.
    if ascent:
        arrived = boundary(0.0, y0, gl, ks) <= 0
        landing = _k.project(geo, y0[arrived])[0] if arrived.any() else None
    else:
        arrived = at_goal(0.0, y0, gl, ks) <= 0
        landing = gl[arrived]
    for j, i in enumerate(np.flatnonzero(arrived)):
        same = np.array_equal(y0[i], landing[j])
        paths[i] = y0[i : i + 1].copy() if same else np.vstack([y0[i], landing[j]])
    reason[arrived] = 0 if ascent else 1
    g0, own0 = np.ones(n), np.zeros(n, dtype=bool)
    if check_start and not arrived.all():
        rest = np.flatnonzero(~arrived)
        g0[rest], own0[rest] = critical(y0[rest], gl[rest], ks[rest])
    still = g0 < 0  # already at a critical point
    if np.any(still):
        ie = np.flatnonzero(still)
        q = polish(geo, y0[ie], gl[ie], ks[ie])
        for j, i in enumerate(ie):
            paths[i] = np.vstack([y0[i], q[j]])
        reason[ie] = np.where(own0[ie], 2 if not ascent else 3, 6)
    run = np.flatnonzero(~still & ~arrived)
    if run.size:
        res = solve_batch(
            field,
            (0.0, t_max),
            y0[run],
            args=(gl[run], ks[run]),
            events=[first, extremum],
            rtol=TOL_FACTOR * tol,
            atol=atol,
            max_step=0.1 * scale,
            max_steps=max_steps,
            refine=refine,
        )
        rr = np.full(run.size, 4)
        rr[res.status == -1] = 5
        hit_first = np.array([len(te[0]) > 0 for te in res.t_events], bool)
        hit_ext = np.array([len(te[1]) > 0 for te in res.t_events], bool)
        stopped = res.status == 1
        fin = res.y_final
        main = stopped & hit_first
        ext = stopped & hit_ext & ~hit_first
        rr[main] = 0 if ascent else 1
        extra = _k.project(geo, fin)[0] if ascent else gl[run].copy()
        if np.any(ext):
            ie = np.flatnonzero(ext)
            q = polish(geo, fin[ie], gl[run][ie], ks[run][ie])
            extra[ie] = q
            _, own = critical(q, gl[run][ie], ks[run][ie])
            rr[ie] = np.where(own, 3 if ascent else 2, 6)
        for j, i in enumerate(run):
            paths[i] = res.y[j]
            if main[j] or ext[j]:
                paths[i] = np.vstack([paths[i], extra[j]])
        reason[run] = rr
    return [p + c0 for p in paths], reason


def function_arrays(nf, n: int):
    """(world, goals (n, 2), ks (n,)) for one function or one per start."""
    if isinstance(nf, NavigationFunctions):
        if len(nf) != n:
            raise ValueError(f"got {len(nf)} functions for {n} starts")
        return nf.world, np.array(nf.goals), np.array(nf.ks)
    if isinstance(nf, Sequence):
        nfs = list(nf)
        if len(nfs) != n:
            raise ValueError(f"got {len(nfs)} functions for {n} starts")
        if not nfs:
            return None, np.zeros((0, 2)), np.zeros(0)
        w = nfs[0].world
        if any(f.world is not w and f.world != w for f in nfs):
            raise ValueError("all functions must share one world")
        goals = np.array([f.goal for f in nfs], dtype=float).reshape(-1, 2)
        ks = np.array([f.k for f in nfs], dtype=float)
        return w, goals, ks
    goals = np.broadcast_to(np.asarray(nf.goal, dtype=float), (n, 2))
    return nf.world, goals, np.full(n, float(nf.k))
