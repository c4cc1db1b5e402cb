"""Exact certification of one linear step of the swarm, and its shortening.

Every robot moves on a straight line over the step, ``q_i(t) = p0_i + t
(p1_i - p0_i)``, ``t`` in [0, 1].  A step is certified when every robot path
stays in open free space and every link of G* holds for all ``t``
(:func:`topo.links_broken_during` semantics: range, workspace, line of sight).

Sound cheap filter: in one linear step no point of a link segment moves
farther than its faster robot does, and the link length changes by at most
``|dp_j - dp_i|``.  So a link whose range margin exceeds ``|dp_j - dp_i|``
and whose clearance exceeds ``max(|dp_i|, |dp_j|)`` holds throughout; only
the others go to the exact test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topo import SphereWorld, links_broken_during

from .geometry import path_hits

__all__ = ["StepCheck", "certify_step", "shorten_step", "MAX_HALVINGS"]

#: Halvings of a robot's step before it is set to zero.
MAX_HALVINGS = 30

_REL = 1e-9  # relative slack of the filter (it must never clear a failing link)


@dataclass(frozen=True)
class StepCheck:
    """Exact events of one proposed step.

    Attributes
    ----------
    link_t : ndarray (L,)
        First failure time in [0, 1] of each link, NaN where it holds.
    robot_t : ndarray (n,)
        First time each robot path touches a boundary, NaN where it does not.
    robot_obstacle : ndarray of int (n,)
        Obstacle touched (-1 the workspace, -2 none).
    exact : ndarray of bool (L,)
        Links the filter could not clear (sent to the exact test).
    """

    link_t: np.ndarray
    robot_t: np.ndarray
    robot_obstacle: np.ndarray
    exact: np.ndarray

    @property
    def ok(self) -> bool:
        """True when no link fails and no robot leaves free space."""
        return bool(np.all(np.isnan(self.link_t)) and np.all(np.isnan(self.robot_t)))


def _filter(p0, p1, links, rho, dist0, clear0) -> np.ndarray:
    """Links the cheap bound cannot clear, (L,) bool."""
    d = p1 - p0
    return _filter_of(d, np.hypot(d[:, 0], d[:, 1]), links, rho, dist0, clear0)


def _filter_of(d, step, links, rho, dist0, clear0, move=None) -> np.ndarray:
    """:func:`_filter` from the steps ``d = p1 - p0`` and their lengths.

    ``move``: ``maximum(step[i], step[j])`` per link (computed when missing).
    """
    i, j = links[:, 0], links[:, 1]
    w = d[j] - d[i]
    grow = np.hypot(w[:, 0], w[:, 1])
    if move is None:
        move = np.maximum(step[i], step[j])
    if len(links) <= 64:  # the same expressions in Python floats
        c0 = 1.0 + rho
        return np.array(
            [
                m > 0
                and not (
                    rho - dd > gr + _REL * (c0 + dd)
                    and cl > m + _REL * (1.0 + abs(cl) + m)
                )
                for gr, m, dd, cl in zip(
                    grow.tolist(),
                    move.tolist(),
                    dist0.tolist(),
                    clear0.tolist(),
                    strict=True,
                )
            ],
            bool,
        ).reshape(len(links))
    moving = move > 0
    slack = _REL * (1.0 + rho + dist0)
    range_ok = rho - dist0 > grow + slack
    los_ok = clear0 > move + _REL * (1.0 + np.abs(clear0) + move)
    return moving & ~(range_ok & los_ok)


def certify_step(
    world: SphereWorld,
    links: np.ndarray,
    rho_max: float,
    p0: np.ndarray,
    p1: np.ndarray,
    *,
    dist0: np.ndarray | None = None,
    clear0: np.ndarray | None = None,
    robot_clear0: np.ndarray | None = None,
    use_filter: bool = True,
    subset: np.ndarray | None = None,
) -> StepCheck:
    """Exact link and obstacle events of the step p0 -> p1 (both (n, 2)).

    Parameters
    ----------
    world : topo.SphereWorld
    links : ndarray of int, shape (L, 2)
    rho_max : float
    p0, p1 : ndarray, shape (n, 2)
    dist0, clear0 : ndarray (L,), optional
        Link lengths and clearances at ``p0`` (for the filter; computed when
        missing).  ``clear0`` may be a lower bound.
    robot_clear0 : ndarray (n,), optional
        Robot clearances at ``p0`` (a lower bound is enough).
    use_filter : bool
        False sends every link to :func:`topo.links_broken_during` (the
        benchmark's reference).
    subset : ndarray of bool (L,), optional
        Only these links are checked (the others are reported as holding).

    Returns
    -------
    StepCheck

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> p0 = np.array([[-3.0, 2], [3, 2]])
    >>> c = certify_step(w, np.array([[0, 1]]), 8.0, p0, p0 - [0, 2])
    >>> c.link_t.round(6).tolist(), c.ok
    ([0.5], False)
    >>> certify_step(w, np.array([[0, 1]]), 8.0, p0, p0 + [0, 1]).ok
    True
    """
    from .geometry import link_clearance

    links = np.asarray(links, dtype=int).reshape(-1, 2)
    L = len(links)
    i, j = links[:, 0], links[:, 1]
    robot_t, robot_k = path_hits(world, p0, p1, robot_clear0)
    link_t = np.full(L, np.nan)
    todo = np.ones(L, bool) if subset is None else np.asarray(subset, bool).copy()
    if use_filter and L:
        if dist0 is None:
            e = p0[j] - p0[i]
            dist0 = np.hypot(e[:, 0], e[:, 1])
        if clear0 is None:
            clear0 = link_clearance(world, p0[i], p0[j])
        todo &= _filter(p0, p1, links, rho_max, dist0, clear0)
    rows = np.flatnonzero(todo)
    if rows.size:
        a, b = links[rows, 0], links[rows, 1]
        link_t[rows] = links_broken_during(world, p0[a], p1[a], p0[b], p1[b], rho_max)
    return StepCheck(link_t, robot_t, robot_k, todo)


def shorten_step(
    world: SphereWorld,
    links: np.ndarray,
    rho_max: float,
    p0: np.ndarray,
    proposal: np.ndarray,
    *,
    protect_links: bool = True,
    use_filter: bool = True,
    dist0: np.ndarray | None = None,
    clear0: np.ndarray | None = None,
    robot_clear0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, StepCheck]:
    """Shorten robot steps by bisection until the step is certified.

    Each robot ``i`` moves ``p0_i + s_i (proposal_i - p0_i)``.  While the
    step fails, the scale ``s`` of every robot whose path leaves free space
    and (``protect_links``) of both robots of every failing link is halved,
    and only the links touching a changed robot are checked again; after
    :data:`MAX_HALVINGS` halvings a scale is set to 0.  A robot that does not
    move cannot leave free space and a link of two robots that do not move
    keeps its state, so this terminates with a certified step (when every
    link held at ``p0``).

    Returns
    -------
    p1 : ndarray (n, 2)
        The certified end positions.
    scale : ndarray (n,)
        Each robot's fraction of its proposed step (1.0 when not shortened).
    check : StepCheck
        The certificate of the full proposal (its exact events), for the
        caller's event log.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> p0 = np.array([[-3.0, 2], [3, 2]])
    >>> p1, s, first = shorten_step(w, np.array([[0, 1]]), 8.0, p0, p0 - [0, 2])
    >>> s.tolist(), first.link_t.round(3).tolist()
    ([0.5, 0.5], [0.5])
    """
    n = len(p0)
    links = np.asarray(links, dtype=int).reshape(-1, 2)
    d = proposal - p0
    scale = np.ones(n)
    if (
        use_filter
        and robot_clear0 is not None
        and dist0 is not None
        and clear0 is not None
    ):
        # fast path: the cheap bounds clear every robot path and every link
        step = np.hypot(d[:, 0], d[:, 1])
        if np.all(robot_clear0 > step * (1 + 1e-12)) and not np.any(
            _filter(p0, proposal, links, rho_max, dist0, clear0)
        ):
            nan_l, nan_n = np.full(len(links), np.nan), np.full(n, np.nan)
            empty = StepCheck(nan_l, nan_n, np.full(n, -2), np.zeros(len(links), bool))
            return proposal.copy(), scale, empty
    halvings = np.zeros(n, dtype=int)
    first = certify_step(
        world,
        links,
        rho_max,
        p0,
        proposal,
        dist0=dist0,
        clear0=clear0,
        robot_clear0=robot_clear0,
        use_filter=use_filter,
    )
    check = first
    for _ in range(MAX_HALVINGS + n + 1):
        bad = ~np.isnan(check.robot_t)
        if protect_links:
            lb = ~np.isnan(check.link_t)
            bad[links[lb, 0]] = True
            bad[links[lb, 1]] = True
        bad &= scale > 0
        if not np.any(bad):
            break
        halvings[bad] += 1
        scale[bad] = np.where(halvings[bad] > MAX_HALVINGS, 0.0, 0.5 * scale[bad])
        p1 = p0 + scale[:, None] * d
        touched = (
            bad[links[:, 0]] | bad[links[:, 1]] if len(links) else np.zeros(0, bool)
        )
        check = certify_step(
            world,
            links,
            rho_max,
            p0,
            p1,
            dist0=dist0,
            clear0=clear0,
            robot_clear0=robot_clear0,
            use_filter=use_filter,
            subset=touched if protect_links else np.zeros(len(links), bool),
        )
        # robots not halved keep their (certified) paths
        rt = np.where(bad, check.robot_t, np.nan)
        check = StepCheck(check.link_t, rt, check.robot_obstacle, check.exact)
    p1 = p0 + scale[:, None] * d
    p1[scale == 1.0] = proposal[scale == 1.0]
    return p1, scale, first
