"""Crossing words: the free-group word of a polyline, read off a cut system.

Orientation.  Crossing cut ``j`` (generator ``j``, obstacle ``j - 1``) from
its right side to its left side, looking along the cut direction ``d``,
appends ``+j``; the opposite crossing appends ``-j``.  So a counter-clockwise
loop around obstacle ``j - 1`` reads ``x_j``.

Half-open rule (degenerate input).  For each vertex ``q`` and cut ``j`` the
side is decided **once per vertex** by ``s = n . q`` against ``c_j = n . p_j``
(``n`` the left normal of ``d``): ``q`` is on the left iff ``s >= c_j``.  A
segment crosses cut ``j`` iff its endpoints are on different sides and the
crossing point lies on the ray (``d . q > d . p_j``).  Every vertex is
classified once, with the same floating-point value for both segments that
share it, so a vertex exactly on a cut is counted once (passing through),
not at all (touching from the left), or as a cancelling pair (touching from
the right); a segment running along a cut crosses nothing.  This equals
exact counting against the cut shifted infinitesimally to its right, which
is another valid cut system (the shifted ray still starts inside obstacle
``j`` and meets no other ray).  For the default vertical direction ``s`` is
``-x``, so the side test is exact; otherwise ``s`` carries one rounding per
vertex, i.e. the word is the exact word of a path perturbed by at most one
ulp, which is the same homotopy class for any path with positive clearance.
Crossing points are never near a ray's start, which lies strictly inside its
obstacle, so the ray test is robust.

Within a segment crossings are ordered along the segment: the cut lines are
parallel, so the order is that of ``c_j`` in the direction of travel (exact).
"""

from __future__ import annotations

import numpy as np

from .cuts import CutSystem, cut_system
from .errors import PathError
from .links import line_of_sight
from .words import Word, _reduce
from .worlds import Polygon, World

__all__ = ["crossing_word", "segment_crossings"]


def as_path(path, name: str = "path") -> np.ndarray:
    """Validate a polyline: finite float array of shape (N, 2), N >= 1."""
    try:
        arr = np.asarray(path, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PathError(f"{name}: not a numeric array ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0:
        raise PathError(f"{name}: expected shape (N, 2) with N >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise PathError(f"{name}: coordinates must be finite")
    return arr


def _side_and_height(cuts: CutSystem, pts: np.ndarray):
    """Per-point ``s = n . q`` and ``t = d . q``, elementwise (deterministic)."""
    n, d = cuts.normal, cuts.direction
    s = pts[:, 0] * n[0] + pts[:, 1] * n[1]
    t = pts[:, 0] * d[0] + pts[:, 1] * d[1]
    return s, t


def _crossings_kernel(cuts: CutSystem, sa, sb, ta, tb):
    """Vectorized crossings of segments given per-endpoint ``s`` and ``t``.

    Returns ``(segment_index, letter)``, ordered by segment then along it.
    """
    c = cuts.sorted_offsets
    if len(c) == 0 or len(sa) == 0:
        return np.empty(0, dtype=np.intp), np.empty(0, dtype=np.int64)
    lo = np.minimum(sa, sb)
    hi = np.maximum(sa, sb)
    start = np.searchsorted(c, lo, side="right")
    end = np.searchsorted(c, hi, side="right")
    counts = end - start
    hit = np.flatnonzero(counts)
    if len(hit) == 0:
        return np.empty(0, dtype=np.intp), np.empty(0, dtype=np.int64)
    counts_h = counts[hit]
    seg = np.repeat(hit, counts_h)
    first = np.cumsum(counts_h) - counts_h
    k = np.arange(len(seg)) - np.repeat(first, counts_h)
    inc = sb[seg] > sa[seg]
    pos = np.where(inc, start[seg] + k, end[seg] - 1 - k)
    j = cuts.order[pos]
    frac = (c[pos] - sa[seg]) / (sb[seg] - sa[seg])
    t = ta[seg] + frac * (tb[seg] - ta[seg])
    on_ray = t > cuts.starts[j]
    seg, j, inc = seg[on_ray], j[on_ray], inc[on_ray]
    letters = np.where(inc, j + 1, -(j + 1)).astype(np.int64)
    return seg, letters


def segment_crossings(cuts: CutSystem, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Crossings of many independent segments ``a[k] -> b[k]`` with the cuts.

    Parameters
    ----------
    cuts : CutSystem
    a, b : array_like, shape (N, 2)

    Returns
    -------
    segment : ndarray of int
        Segment index of each crossing (non-decreasing).
    letters : ndarray of int
        The letter of each crossing, ordered along its segment.

    Examples
    --------
    >>> from topo import Disk, World, cut_system
    >>> w = World(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> seg, let = segment_crossings(cut_system(w), [[1, 2], [1, -2]], [[-1, 2], [-1, -2]])
    >>> seg.tolist(), let.tolist()
    ([0], [1])
    """
    pa = np.asarray(a, dtype=float).reshape(-1, 2)
    pb = np.asarray(b, dtype=float).reshape(-1, 2)
    sa, ta = _side_and_height(cuts, pa)
    sb, tb = _side_and_height(cuts, pb)
    return _crossings_kernel(cuts, sa, sb, ta, tb)


def _bounding_circles(world: World) -> tuple[np.ndarray, np.ndarray]:
    """Centre and radius of a disk containing each obstacle."""
    cs, rs = [], []
    for ob in world.obstacles:
        if isinstance(ob, Polygon):
            c = ob.vertices.mean(axis=0)
            cs.append(c)
            rs.append(float(np.max(np.hypot(*(ob.vertices - c).T))))
        else:
            cs.append(np.asarray(ob.center, dtype=float))
            rs.append(float(ob.radius))
    return np.array(cs, dtype=float).reshape(-1, 2), np.array(rs, dtype=float)


_GRID_BUDGET = 4 * 10**6  # cells x obstacles for the clearance grid
_PREFILTER_MIN = 256  # segments; shorter paths go straight to line_of_sight


def _clearance_grid(world: World):
    """Lower bounds of obstacle clearance on a uniform grid (cached on world).

    Cell ``(i, j)`` holds ``min_k dist(cell, c_k) - r_k`` over bounding
    circles ``(c_k, r_k)``: no point of the cell is closer to an obstacle.
    """
    cache = getattr(world, "_swarmlink_grid", None)
    if cache is not None:
        return cache
    centres, radii = _bounding_circles(world)
    c0, r0 = world.boundary.center, world.boundary.radius
    side = int(np.clip(np.sqrt(_GRID_BUDGET / max(len(radii), 1)), 8, 256))
    lo = c0 - r0
    cell = 2 * r0 / side
    g = (np.arange(side) + 0.5) * cell
    cx, cy = np.meshgrid(lo[0] + g, lo[1] + g, indexing="ij")
    bound = np.full((side, side), np.inf)
    half = cell / 2
    for k in range(len(radii)):
        dx = np.maximum(np.abs(cx - centres[k, 0]) - half, 0.0)
        dy = np.maximum(np.abs(cy - centres[k, 1]) - half, 0.0)
        np.minimum(bound, np.hypot(dx, dy) - radii[k], out=bound)
    cache = (lo, cell, side, bound)
    try:
        world._swarmlink_grid = cache  # type: ignore[attr-defined]
    except AttributeError:  # pragma: no cover
        pass
    return cache


def _surely_free(world: World, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Conservative prefilter: True only where segment a-b misses every obstacle.

    A segment with midpoint ``M`` and half-length ``h`` lies in the disk of
    radius ``h`` about ``M``.  It surely misses every obstacle when ``h`` is
    below the clearance lower bound of ``M``'s grid cell (bounding circles,
    see ``_clearance_grid``) minus a slack of 1e-9 of the workspace size (far
    above rounding), and both endpoints are inside the workspace by the same
    slack.  Segments that are not surely free go to the exact
    :func:`topo.line_of_sight`.
    """
    c0, r0 = world.boundary.center, world.boundary.radius
    slack = 1e-9 * (r0 + float(np.max(np.abs(c0))))  # >> rounding of cells
    rin2 = (r0 - slack) ** 2
    ax, ay = a[:, 0] - c0[0], a[:, 1] - c0[1]
    bx, by = b[:, 0] - c0[0], b[:, 1] - c0[1]
    ok = (ax * ax + ay * ay < rin2) & (bx * bx + by * by < rin2)
    if world.n_obstacles == 0:
        return ok
    lo, cell, side, bound = _clearance_grid(world)
    dx, dy = bx - ax, by - ay
    h2 = 0.25 * (dx * dx + dy * dy)
    i = np.floor((0.5 * (ax + bx) + (c0[0] - lo[0])) / cell)
    j = np.floor((0.5 * (ay + by) + (c0[1] - lo[1])) / cell)
    ok &= (i >= 0) & (i < side) & (j >= 0) & (j < side)
    lower = bound[
        np.where(ok, i, 0).astype(np.intp), np.where(ok, j, 0).astype(np.intp)
    ]
    lower = np.maximum(lower - slack, 0.0) / (1 + 1e-9)
    return ok & (h2 < lower * lower)


def segments_free(world: World, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact line of sight for many segments (grid prefilter, then exact)."""
    if len(a) >= _PREFILTER_MIN:
        ok = _surely_free(world, a, b)
    else:
        ok = np.zeros(len(a), dtype=bool)
    rest = np.flatnonzero(~ok)
    if len(rest):
        ok[rest] = np.atleast_1d(line_of_sight(world, a[rest], b[rest]))
    return ok


def _first_bad_segment(world: World, pts: np.ndarray) -> int | None:
    a, b = (pts, pts) if len(pts) == 1 else (pts[:-1], pts[1:])
    bad = np.flatnonzero(~segments_free(world, a, b))
    return int(bad[0]) if len(bad) else None


def check_free(world: World, pts: np.ndarray, name: str = "path") -> None:
    """Raise PathError naming the first segment of ``pts`` not in free space."""
    k = _first_bad_segment(world, pts)
    if k is not None:
        b = pts[min(k + 1, len(pts) - 1)]
        err = PathError(
            f"{name}: segment {k} ({pts[k].tolist()} -> {b.tolist()}) leaves free space"
        )
        err.segment = k  # type: ignore[attr-defined]
        raise err


def crossing_word(world: World, path, *, check: bool = True) -> Word:
    """The free-group word of a polyline in free space.

    Parameters
    ----------
    world : World
    path : array_like, shape (N, 2)
        Vertices of the polyline (N >= 1); consecutive vertices are joined by
        straight segments.
    check : bool
        Verify first that every segment is in free space
        (:func:`topo.line_of_sight`: tangency allowed).  Pass False only when
        the caller already guarantees it.

    Returns
    -------
    Word
        The reduced word of the crossings with :func:`topo.cut_system`
        (orientation and half-open rule: see :mod:`topo.crossing`).  For a
        closed polyline it is the loop's element of ``pi_1 = F_m``.

    Raises
    ------
    PathError
        If ``path`` is malformed, or a segment leaves free space: the message
        names the first bad segment ``k`` (from vertex ``k`` to ``k + 1``),
        also stored as the attribute ``segment``.

    Examples
    --------
    >>> from topo import Disk, World
    >>> w = World(Disk([0, 0], 10), [Disk([-3, 0], 1), Disk([3, 0], 1)])
    >>> square = [[-5, -2], [-1, -2], [-1, 2], [-5, 2], [-5, -2]]  # ccw around obstacle 0
    >>> crossing_word(w, square)
    Word([1])
    >>> crossing_word(w, square[::-1])
    Word([-1])
    >>> crossing_word(w, [[0, 0], [6, 0]])
    Traceback (most recent call last):
    ...
    topo.errors.PathError: path: segment 0 ([0.0, 0.0] -> [6.0, 0.0]) leaves free space
    """
    pts = as_path(path)
    if check:
        check_free(world, pts)
    cuts = cut_system(world)
    s, t = _side_and_height(cuts, pts)
    _, letters = _crossings_kernel(cuts, s[:-1], s[1:], t[:-1], t[1:])
    return Word._from_reduced(_reduce(letters.tolist()))
