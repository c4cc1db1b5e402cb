"""Swept link checks: when does a link first fail during a linear motion step.

Both robots of a link move linearly over one step, ``q_i(t) = q_i0 + t (q_i1 -
q_i0)`` for ``t`` in [0, 1].  The link holds at ``t`` when the robots are in
range (``|q_j - q_i| <= rho_max``), both stay in the closed workspace disk and
the segment ``q_i(t) q_j(t)`` has line of sight (:func:`topo.line_of_sight`:
it meets no obstacle interior).  Event times are computed exactly from the
low-degree polynomials whose roots are the only instants at which the status
can change, then certified on the exact margin, never by sampling.
"""

from __future__ import annotations

import numpy as np

from ._segments import (
    cross2,
    near_pairs,
    polygon_interior_hit,
    polynomial_roots,
    quadratic_roots,
    segment_geometries,
    segment_point_distance,
)
from .links import _scalar_option, _segment_status
from .worlds import World, as_points

__all__ = ["link_broken_during", "links_broken_during", "EVENT_EPS"]

#: Relative tolerance of the swept disk test: a penetration shallower than
#: ``EVENT_EPS * (1 + R + |c|)`` (workspace radius R, centre c) during the step
#: counts as tangency.  The state at ``t = 0`` is judged exactly.
EVENT_EPS = 1e-12

_BISECT_STEPS = 60
_SNAP = 1e-9


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.sum(u * v, axis=-1)


def _range_and_workspace(world, P0, U, Q0, V, rho, alive) -> np.ndarray:
    """Earliest range or workspace failure in (0, 1) of links holding at 0.

    Each constraint is ``g(t) <= 0`` for a convex quadratic ``g`` (squared
    distance minus squared bound), so it holds on all of [0, 1] when it holds
    at both ends; otherwise it fails right after the larger root of ``g``.
    """
    out = np.full(len(P0), np.inf)
    c0, R = world.boundary.center, world.boundary.radius
    D0, W = Q0 - P0, V - U
    D1, P1, Q1 = D0 + W, P0 + U - c0, Q0 + V - c0
    for base, vel, end, bound in (
        (D0, W, D1, rho),
        (P0 - c0, U, P1, R),
        (Q0 - c0, V, Q1, R),
    ):
        rows = np.nonzero(alive & (np.hypot(end[:, 0], end[:, 1]) > bound))[0]
        if rows.size == 0:
            continue
        x, v = base[rows], vel[rows]
        a = _dot(v, v)  # > 0: the end point differs from the start point
        b = 2 * _dot(x, v)
        c = _dot(x, x) - bound * bound
        disc = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
        # stable larger root of a t^2 + b t + c
        with np.errstate(divide="ignore", invalid="ignore"):
            hi = np.where(b < 0, (-b + disc) / (2 * a), 2 * c / (-b - disc))
        # "+ 0.0" maps a -0.0 root (c == 0, b > 0) to +0.0
        hi = np.where(np.isfinite(hi), np.clip(hi, 0.0, 1.0), 0.0) + 0.0
        np.minimum.at(out, rows, hi)
    return out


def _first_failure(times: np.ndarray, fails) -> tuple[np.ndarray, ...]:
    """Given sorted sample ``times`` (K, S) and a predicate, bracket failures.

    Returns ``rows`` with a failing sample, ``(lo, hi)`` brackets between the
    last holding sample before the first failing one and that failing one, and
    whether ``lo`` is a candidate (even sample index, see :func:`_samples`).
    """
    bad = fails(times)
    has = np.any(bad, axis=1)
    rows = np.nonzero(has)[0]
    first = np.argmax(bad[rows], axis=1)
    prev = np.maximum(first - 1, 0)
    hi = times[rows, first]
    lo = times[rows, prev]
    return rows, np.stack([lo, hi], axis=1), prev % 2 == 0


def _bisect(lo: np.ndarray, hi: np.ndarray, fails) -> np.ndarray:
    """Vectorized bisection keeping ``fails(hi)`` true; returns ``hi``."""
    for _ in range(_BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        bad = fails(mid)
        hi = np.where(bad, mid, hi)
        lo = np.where(bad, lo, mid)
    return hi


def _bisect_and_snap(t, need, rows, br, cands, fails_at) -> None:
    """Refine the onsets ``t[need]`` in place: bisect, then snap to a candidate.

    For the pairs ``rows[need]`` the onset lies in the bracket ``br`` (last
    holding sample, first failing sample): bisect ``fails_at`` to ``2**-60``
    and take the latest candidate root (or 0) at most ``_SNAP`` before the
    bisected time, else the bisected time itself.
    """
    if not np.any(need):
        return
    sub = rows[need]
    tb = _bisect(br[need, 0], br[need, 1], lambda tt: fails_at(tt, sub))
    cr = np.concatenate([np.zeros((sub.size, 1)), cands[sub]], axis=1)
    ok = (cr >= br[need, :1]) & (cr <= tb[:, None])
    snap = np.max(np.where(ok, cr, -np.inf), axis=1)
    t[need] = np.where(tb - snap <= _SNAP, snap, tb)


def _samples(cands: np.ndarray) -> np.ndarray:
    """Sorted candidate times in [0, 1] with 0, 1 and all midpoints, (K, 2C+3)."""
    c = np.where((cands > 0) & (cands < 1), cands, 1.0)
    k = len(c)
    c = np.sort(np.concatenate([np.zeros((k, 1)), c, np.ones((k, 1))], axis=1), axis=1)
    mids = 0.5 * (c[:, 1:] + c[:, :-1])
    out = np.empty((k, 2 * c.shape[1] - 1))
    out[:, 0::2] = c
    out[:, 1::2] = mids
    return out


def _disk_events(world, P0, U, Q0, V, alive) -> np.ndarray:
    """Earliest LOS failure against disks for links that hold at t = 0."""
    L = len(P0)
    out = np.full(L, np.inf)
    m = len(world.disk_radii)
    idx = np.nonzero(alive)[0]
    if m == 0 or idx.size == 0:
        return out
    C, Rr = world.disk_centers, world.disk_radii
    eps = EVENT_EPS * (1 + world.boundary.radius + np.abs(world.boundary.center).max())
    move = np.maximum(np.hypot(*U.T), np.hypot(*V.T))
    # every point of the moving segment moves by at most max(|U|, |V|):
    # pairs with dist(c, seg(0)) - r > move + eps are safe throughout
    rows, ki, _ = near_pairs(P0[idx], Q0[idx], C, Rr, move[idx] + eps)
    li = idx[rows]
    d0 = segment_point_distance(P0[li], Q0[li], C[ki]) - Rr[ki]
    keep = d0 - move[li] <= eps
    li, ki = li[keep], ki[keep]
    if li.size == 0:
        return out
    p0, u, q0, v = P0[li], U[li], Q0[li], V[li]
    c, r = C[ki], Rr[ki]
    D0, W, E0, F0 = q0 - p0, v - u, c - p0, c - q0
    x0 = cross2(D0, E0)
    x1 = cross2(W, E0) - cross2(D0, u)
    x2 = -cross2(W, u)
    r2 = r * r
    quartic = np.stack(
        [
            x2 * x2,
            2 * x1 * x2,
            x1 * x1 + 2 * x0 * x2 - r2 * _dot(W, W),
            2 * x0 * x1 - r2 * 2 * _dot(D0, W),
            x0 * x0 - r2 * _dot(D0, D0),
        ],
        axis=1,
    )
    cands = np.concatenate(
        [
            polynomial_roots(quartic),
            quadratic_roots(_dot(u, u), -2 * _dot(E0, u), _dot(E0, E0) - r2),
            quadratic_roots(_dot(v, v), -2 * _dot(F0, v), _dot(F0, F0) - r2),
        ],
        axis=1,
    )

    def margin_at(t, sel=slice(None)):
        # t is (K, S) over all pairs, or (K',) over the pairs ``sel``
        pp, uu, qq, vv, cc, rr = p0[sel], u[sel], q0[sel], v[sel], c[sel], r[sel]
        if t.ndim == 2:
            pp, uu, qq, vv, cc = (x[:, None] for x in (pp, uu, qq, vv, cc))
            rr = rr[:, None]
        tt = t[..., None]
        return segment_point_distance(pp + tt * uu, qq + tt * vv, cc) - rr

    def fails_at(t, sel=slice(None)):
        return margin_at(t, sel) < -eps

    rows, br, lo_cand = _first_failure(_samples(cands), fails_at)
    if rows.size:
        # In exact arithmetic the onset is a candidate root and the first
        # failing sample is the midpoint right after it.  When the last
        # holding sample is a candidate that touches (|margin| <= eps) it is
        # the onset -- also for grazing entries, whose double roots are only
        # accurate to ~sqrt(machine eps).  Otherwise bisect where the margin
        # crosses -eps and snap to a candidate root within _SNAP before it.
        t = br[:, 0].copy()
        need = ~(lo_cand & (np.abs(margin_at(t, rows)) <= eps))
        _bisect_and_snap(t, need, rows, br, cands, fails_at)
        np.minimum.at(out, li[rows], t)
    return out


def _polygon_events(world, P0, U, Q0, V, alive) -> np.ndarray:
    """Earliest LOS failure against polygons for links that hold at t = 0."""
    out = np.full(len(P0), np.inf)
    for poly in world.polygons:
        verts = poly.vertices
        xmin, ymin = verts.min(axis=0)
        xmax, ymax = verts.max(axis=0)
        # the moving segment stays in the convex hull of its four endpoints
        ends = np.stack([P0, P0 + U, Q0, Q0 + V], axis=1)
        lo, hi = ends.min(axis=1), ends.max(axis=1)
        near = alive & (lo[:, 0] <= xmax) & (hi[:, 0] >= xmin)
        near &= (lo[:, 1] <= ymax) & (hi[:, 1] >= ymin)
        li = np.nonzero(near)[0]
        if li.size == 0:
            continue
        p0, u, q0, v = P0[li], U[li], Q0[li], V[li]
        D0, W = q0 - p0, v - u
        E = verts[None] - p0[:, None]  # (K, n, 2)
        # vertex on the moving line: cross(d(t), v - p(t)) = 0, a quadratic
        vq = quadratic_roots(
            -cross2(W, u)[:, None],
            cross2(W[:, None], E) - cross2(D0, u)[:, None],
            cross2(D0[:, None], E),
        ).reshape(len(li), -1)
        # an endpoint on an edge line: cross(e, p(t) - a) = 0, linear
        edges = np.roll(verts, -1, axis=0) - verts
        lin = []
        for pe, ue in ((p0, u), (q0, v)):
            num = cross2(edges[None], pe[:, None] - verts[None])
            den = cross2(edges[None], ue[:, None])
            with np.errstate(divide="ignore", invalid="ignore"):
                lin.append(
                    np.where(den != 0, -num / np.where(den != 0, den, 1), np.nan)
                )
        cands = np.concatenate([vq, *lin], axis=1)
        geom = poly.geometry

        def fails_at(t, sel=slice(None), p0=p0, u=u, q0=q0, v=v, geom=geom):
            tt = t[..., None]
            if t.ndim == 2:
                pa = (p0[sel][:, None] + tt * u[sel][:, None]).reshape(-1, 2)
                qa = (q0[sel][:, None] + tt * v[sel][:, None]).reshape(-1, 2)
            else:
                pa, qa = p0[sel] + tt * u[sel], q0[sel] + tt * v[sel]
            hit = polygon_interior_hit(segment_geometries(pa, qa), geom)
            return hit.reshape(t.shape)

        rows, br, lo_cand = _first_failure(_samples(cands), fails_at)
        if rows.size:
            # The predicate is exact and the failing set is open, and it can
            # only change at a candidate: when the last holding sample is a
            # candidate, that candidate is the onset.  Otherwise (a candidate
            # off by rounding) bisect and snap to a candidate within _SNAP
            # before the bisected time, as for disks.
            t = br[:, 0].copy()
            _bisect_and_snap(t, ~lo_cand, rows, br, cands, fails_at)
            np.minimum.at(out, li[rows], t + 0.0)
    return out


def links_broken_during(world: World, Qi0, Qi1, Qj0, Qj1, rho_max: float) -> np.ndarray:
    """First failure time of many links over one linear motion step.

    Parameters
    ----------
    world : World
    Qi0, Qi1 : array_like, shape (L, 2) or (2,)
        Start and end positions of each link's first robot.
    Qj0, Qj1 : array_like, shape (L, 2) or (2,)
        Start and end positions of each link's second robot; shapes broadcast.
    rho_max : float
        Communication range (positive scalar).

    Returns
    -------
    ndarray, shape (L,)
        For each link the infimum ``t*`` in [0, 1] of the times at which it
        fails (range, workspace or line of sight), NaN if it holds for all
        ``t`` in [0, 1].  ``0.0`` when it fails at ``t = 0`` (judged exactly
        like :func:`topo.comm_graph`) or immediately after.  Tangency and
        equality count as holding.

    Raises
    ------
    TypeError
        If ``rho_max`` is an array.
    ValueError
        If ``rho_max`` is not positive and finite, or an argument does not
        have shape (2,), (1, 2) or (L, 2) (the message names it).

    Notes
    -----
    Exact event computation.  Range and workspace failures are the larger
    roots of convex quadratics (closed form).  Against a disk (centre c,
    radius r) the status can change only at roots of ``|p(t)-c|^2 - r^2``,
    ``|q(t)-c|^2 - r^2`` (quadratics, closed form) and
    ``cross(q-p, c-p)^2 - r^2 |q-p|^2`` (a quartic; batched companion-matrix
    eigenvalues, near-real roots kept).  Against a polygon it can change only
    when a vertex crosses the moving segment's line (a quadratic) or an
    endpoint crosses an edge line (linear).  Between consecutive candidates the
    status is constant, so the exact margin is evaluated at every candidate
    and midpoint; the first failing interval is then refined by 60 bisection
    steps on the exact margin (disks) or exact GEOS predicate (polygons).

    Tolerance (disks): in exact arithmetic the onset is a candidate root
    ``c`` and the margin (segment distance minus radius) is negative on
    ``(c, c')`` for the next candidate ``c'``.  The result is that ``c`` when
    the margin there is within ``eps = EVENT_EPS * (1 + R + |c_0|)`` of 0;
    otherwise bisection (``2**-60``) finds where the margin first drops below
    ``-eps`` and the result is snapped to a candidate root within ``1e-9``
    before it.  Guarantee: the margin is ``>= -eps`` on ``[0, t*]`` and
    negative right after ``t*``.  A transversal crossing is located to about
    1e-15 (times the root's condition number), a grazing (tangential) entry
    -- a double root -- to about 1e-8.  Penetrations shallower than ``eps``
    count as tangency (so sliding along a tangent line holds despite
    rounding).  Polygon events use the exact GEOS predicate at floating-point
    positions, bisected to ``2**-60``; range and workspace events are
    closed-form quadratic roots (a convex constraint that holds at both ends
    of the step holds throughout).

    Cost: O(L M) for the safety prefilter (every point of the
    segment moves at most ``max(|U|, |V|)``), then work only for
    (link, obstacle) pairs that might fail.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> t = links_broken_during(w, [[-3, 2], [-3, 2]], [[-3, 0], [-3, 2]],
    ...                         [[3, 2], [3, 2]], [[3, 0], [3, 2]], 8.0)
    >>> np.round(t, 6).tolist()  # the segment reaches y = 1 at t = 0.5
    [0.5, nan]
    """
    rho = _scalar_option(rho_max, "rho_max")
    names = ("Qi0", "Qi1", "Qj0", "Qj1")
    arrs = [
        as_points(x, n)[0] for x, n in zip((Qi0, Qi1, Qj0, Qj1), names, strict=True)
    ]
    lengths = {len(a) for a in arrs} - {1}
    if len(lengths) > 1:  # name the first argument that disagrees
        L0 = next(len(a) for a in arrs if len(a) != 1)
        first = names[next(i for i, a in enumerate(arrs) if len(a) == L0)]
        bad = next(i for i, a in enumerate(arrs) if len(a) not in (1, L0))
        raise ValueError(
            f"{names[bad]}: expected shape (2,), (1, 2) or ({L0}, 2) like "
            f"{first}, got {np.shape(arrs[bad])}"
        )
    P0, P1, Q0, Q1 = np.broadcast_arrays(*arrs)
    P0, P1, Q0, Q1 = (np.array(x, dtype=float) for x in (P0, P1, Q0, Q1))
    U, V = P1 - P0, Q1 - Q0
    L = len(P0)
    if L == 0:
        return np.zeros(0)
    ok0, _ = _segment_status(world, P0, Q0, clearance=False)
    ok0 &= np.hypot(*(Q0 - P0).T) <= rho
    t = np.where(ok0, np.inf, 0.0)
    t = np.minimum(
        t, np.where(ok0, _range_and_workspace(world, P0, U, Q0, V, rho, ok0), 0)
    )
    t = np.minimum(t, _disk_events(world, P0, U, Q0, V, ok0))
    t = np.minimum(t, _polygon_events(world, P0, U, Q0, V, ok0))
    return np.where(np.isfinite(t), t, np.nan)


def link_broken_during(
    world: World, qi0, qi1, qj0, qj1, rho_max: float
) -> float | None:
    """First failure time of one link over one linear motion step, or None.

    Calls :func:`links_broken_during` on a single link (so the two agree);
    see there for the model, the policy and the tolerance.

    Parameters
    ----------
    world : World
    qi0, qi1 : array_like, shape (2,)
        Start and end of robot i.
    qj0, qj1 : array_like, shape (2,)
        Start and end of robot j.
    rho_max : float
        Communication range.

    Returns
    -------
    float or None
        The infimum of the failure times in [0, 1], or None if the link holds
        throughout the step.

    Examples
    --------
    >>> from topo import Disk, World
    >>> w = World(Disk([0, 0], 10))
    >>> link_broken_during(w, [0, 0], [0, 0], [1, 0], [5, 0], 3.0)  # out of range
    0.5
    >>> link_broken_during(w, [0, 0], [1, 0], [1, 0], [2, 0], 3.0) is None
    True
    """
    for name, x in zip(("qi0", "qi1", "qj0", "qj1"), (qi0, qi1, qj0, qj1), strict=True):
        if np.shape(x) != (2,):
            raise ValueError(f"{name}: expected shape (2,), got {np.shape(x)}")
    t = links_broken_during(world, qi0, qi1, qj0, qj1, rho_max)[0]
    return None if np.isnan(t) else float(t)
