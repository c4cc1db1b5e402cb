"""The control law, one tick at a time: :class:`Controller`.

Per tick and robot ``i`` (Sects. IV-V of the paper):

* goal vector: the unit navigation-function direction (``-grad phi_i``);
* constraints: for each incident link of G* whose range or line-of-sight
  constraint is active, its constraint vector (margin mode:
  :func:`analysis.range_constraint` / :func:`analysis.los_constraint`;
  paper mode: the negative potential gradients, which only wake after a
  violation; the LOS potential uses the occlusion line remembered from the
  last tick at which line of sight held);
* composition: :func:`analysis.compose_directions` (cooperative, eqs.
  V.3/V.4), or the exact 2-D LP of eq. V.5 (one-sided);
* speed: ``min(max_speed, max_speed * d / (2 goal_tolerance), d / dt)``
  with ``d`` the distance to the goal: full speed far from the goal, a linear
  ramp inside ``2 goal_tolerance``, and never past the goal in one tick;
  zero once within ``goal_tolerance`` (the robot has reached its goal).
"""

from __future__ import annotations

import numpy as np

from topo import ScenarioError, SphereWorld, line_of_sight

from ..direction import _compose, _cone_core, _nonzero
from ..potentials import _los_pairs_disks
from .certify import StepCheck, certify_step
from .geometry import link_clearance
from .goals import GoalField

__all__ = ["Controller", "MODES", "COUPLINGS"]

MODES = ("margin", "paper")
COUPLINGS = ("cooperative", "one_sided")
_METHODS = ("paper", "goal_closest")
_SLACK = 1e-9  # links this far beyond the LOS margin are still examined
_SMALL_STACK = 64  # constraint rows up to which the stacks are built in Python


def _choice(value, name: str, choices) -> str:
    if value not in choices:
        raise ValueError(
            f"unknown {name} {value!r} (expected one of {', '.join(choices)})"
        )
    return value


def _scatter(group: np.ndarray, vec: np.ndarray, n: int):
    """Rows ``vec`` (K, 2) into stacks by ``group`` (K,): (n, P, 2), (n, P)."""
    order = np.argsort(group, kind="stable")
    group, vec = group[order], vec[order]
    count = np.bincount(group, minlength=n)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    rank = np.arange(len(group)) - start[group]
    width = int(count.max(initial=0))
    C = np.zeros((n, width, 2))
    M = np.zeros((n, width), bool)
    C[group, rank] = vec
    M[group, rank] = True
    return C, M


def sphere_world_of(scenario) -> SphereWorld:
    """The scenario's world as a SphereWorld, or the one-line refusal."""
    w = scenario.world
    if not isinstance(w, SphereWorld):
        k = int(w.polygon_index[0])
        raise ScenarioError(
            f"world.obstacles[{k}]",
            "polygon obstacle: simulation needs a sphere world",
        )
    return w


class Controller:
    """The control law of a scenario, step by step (stateful).

    Parameters
    ----------
    scenario : analysis.Scenario
        Sphere world only.
    mode, method, coupling : str, optional
        Override ``scenario.control`` (None: take it from there).

    Attributes (after :meth:`step`)
    -------------------------------
    goal_directions : ndarray (n, 2)
        Unit navigation-function directions.
    active : ndarray of bool (L, 2)
        Per link: range constraint active, line-of-sight constraint active.
    dropped_goal, stopped : ndarray of bool (n,)
        No admissible direction with the goal (it was dropped) / none at all.
    at_goal : ndarray of bool (n,)
        Within ``goal_tolerance`` of the goal (velocity 0).
        :meth:`own_infeasible` tells, per link, whether a robot's goal with
        that one link's constraints was already infeasible.
    velocities : ndarray (n, 2)
        The last velocities returned.

    Raises
    ------
    topo.ScenarioError
        ``world.obstacles[i]: polygon obstacle: simulation needs a sphere world``.

    Examples
    --------
    >>> from analysis import Scenario
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 3], 1)])
    >>> s = Scenario(w, [[-5, 0], [-3, 0]], [[5, 0], [7, 0]], [(0, 1)], 3.0)
    >>> c = Controller(s)
    >>> v = c.step(s.starts, 0.01)
    >>> v.shape, bool(np.all(np.hypot(*v.T) <= 1.0 + 1e-12)), c.active.tolist()
    ((2, 2), True, [[False, False]])
    """

    def __init__(self, scenario, mode=None, method=None, coupling=None) -> None:
        ctl = scenario.control
        self.scenario = scenario
        self.world = sphere_world_of(scenario)
        self.mode = _choice(ctl.mode if mode is None else mode, "mode", MODES)
        self.method = _choice(
            ctl.method if method is None else method, "method", _METHODS
        )
        self.coupling = _choice(
            ctl.coupling if coupling is None else coupling, "coupling", COUPLINGS
        )
        self.control = ctl
        self.rho_max = float(scenario.rho_max)
        self.goals = np.array(scenario.goals, dtype=float)
        self.links = scenario.link_array
        self._l0 = np.ascontiguousarray(self.links[:, 0])
        self._l1 = np.ascontiguousarray(self.links[:, 1])
        self._centers = self.world.disk_centers
        self._radii = self.world.disk_radii
        self.n = len(self.goals)
        self._none = np.zeros(self.n, bool)
        self.field = GoalField(self.world, self.goals, scenario.robot_k)
        self._incidence()
        self.reset()

    # ------------------------------------------------------------ set-up
    def _incidence(self) -> None:
        """Slots of each link in its robots' constraint rows (vectorized)."""
        L, n = len(self.links), self.n
        ends = self.links.T.reshape(-1)  # robot of (link, end): i's then j's
        order = np.argsort(ends, kind="stable")
        deg = np.bincount(ends, minlength=n)
        start = np.concatenate([[0], np.cumsum(deg)[:-1]])
        slot = np.empty(2 * L, dtype=int)
        slot[order] = np.arange(2 * L) - start[ends[order]]
        self.slot_i, self.slot_j = slot[:L], slot[L:]
        self.max_degree = int(deg.max(initial=0))

    def reset(self) -> None:
        """Forget everything from earlier ticks."""
        L, n = len(self.links), self.n
        p = np.array(self.scenario.starts, float)
        self._ol_point = np.zeros((L, 2))
        self._ol_dir = np.zeros((L, 2))
        if L:  # the links' lines at the start (the first tick replaces them)
            from ..potentials import occlusion_line

            ol = occlusion_line(p[self.links[:, 0]], p[self.links[:, 1]])
            self._ol_point = np.array(ol.point, float).reshape(L, 2)
            self._ol_dir = np.array(ol.direction, float).reshape(L, 2)
        self.velocities = np.zeros((n, 2))
        self.goal_directions = np.zeros((n, 2))
        self.active = np.zeros((L, 2), bool)
        self.dropped_goal = np.zeros(n, bool)
        self.stopped = np.zeros(n, bool)
        self.at_goal = np.zeros(n, bool)
        self.ticks = 0
        self._robot_clear = None
        self._no_normals = None
        self._near_none = False
        z = np.zeros((0, 2))
        self._rows = (np.zeros(0, int), z, z.copy())
        self._ends = None
        self._goal_dropped = None

    # ------------------------------------------------------------- pieces
    def speeds(self, positions: np.ndarray, dt: float) -> np.ndarray:
        """Speed bound of each robot (see the module docstring), (n,)."""
        return self._speeds(np.hypot(*(positions - self.goals).T), dt)

    def _speeds(self, d: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`speeds` from the distances ``d`` to the goals."""
        c = self.control
        s = np.minimum(
            c.max_speed, np.minimum(c.max_speed * d / (2 * c.goal_tolerance), d / dt)
        )
        return np.where(d <= c.goal_tolerance, 0.0, s)

    def _constraints(
        self,
        P: np.ndarray,
        clear: np.ndarray | None = None,
        dist: np.ndarray | None = None,
    ):
        """Active link constraints at ``P``.

        Returns ``active`` (L, 2) (range, LOS per link) and the constraints
        as rows: ``link`` (K,), ``vi``, ``vj`` (K, 2) - robot ``links[link,
        0]`` wants ``u . vi >= 0``, robot ``links[link, 1]`` ``u . vj >= 0``.
        Margin mode: :func:`analysis.range_constraint` and every (link,
        obstacle) pair of :func:`analysis.los_constraint_pairs` within the
        margin (a link between two obstacles keeps both).  Paper mode: the
        negative gradients of the range and LOS potentials where non-zero.
        """
        from .. import potentials as pot

        L = len(self.links)
        qi, qj = P[self.links[:, 0]], P[self.links[:, 1]]
        active = np.zeros((L, 2), bool)
        if L == 0:
            z = np.zeros((0, 2))
            return active, np.zeros(0, int), z, z.copy()
        if self.mode == "margin":
            c = self.control
            # range (exactly analysis.range_constraint: active when d >=
            # rho_max - margin, v_i = q_j - q_i, v_j = q_i - q_j); ``dist``,
            # when given, is the links' exact length at P
            if dist is None:
                e = qj - qi
                dist = np.hypot(e[:, 0], e[:, 1])
            rows = (dist >= self.rho_max - float(c.range_margin)).nonzero()[0]
            if rows.size:
                ri, rj = qj[rows] - qi[rows], qi[rows] - qj[rows]
            else:
                ri = rj = np.zeros((0, 2))
            # LOS: only links whose clearance may be within the margin (no
            # (link, obstacle) pair is nearer than the link's clearance); the
            # pairs of analysis.los_constraint_pairs
            if clear is None:
                clear = link_clearance(self.world, qi, qj)
            near = (~(clear > c.los_margin + _SLACK)).nonzero()[0]
            if near.size:
                lk, _, _, li, lj = _los_pairs_disks(
                    qi[near],
                    qj[near],
                    self._centers,
                    self._radii,
                    float(c.los_margin),
                )
                lk = near[lk]
                active[lk, 1] = True
                active[rows, 0] = True
                link = np.concatenate([rows, lk])
                return (
                    active,
                    link,
                    np.concatenate([ri, li]),
                    np.concatenate([rj, lj]),
                )
            active[rows, 0] = True
            return active, rows, ri, rj
        has_los = np.atleast_1d(line_of_sight(self.world, qi, qj))
        now = pot.occlusion_line(qi, qj)
        self._ol_point = np.where(has_los[:, None], now.point, self._ol_point)
        self._ol_dir = np.where(has_los[:, None], now.direction, self._ol_dir)
        ol = pot.OcclusionLine(self._ol_point, self._ol_dir)
        gi, gj = pot.range_gradients(qi, qj, self.rho_max)
        hi, hj = pot.los_gradients(qi, qj, ol, has_los)
        gi, gj, hi, hj = (np.reshape(x, (L, 2)) for x in (gi, gj, hi, hj))
        active[:, 0] = np.any(gi != 0, axis=1) | np.any(gj != 0, axis=1)
        active[:, 1] = np.any(hi != 0, axis=1) | np.any(hj != 0, axis=1)
        r0, r1 = np.flatnonzero(active[:, 0]), np.flatnonzero(active[:, 1])
        link = np.concatenate([r0, r1])
        vi = -np.concatenate([gi[r0], hi[r1]])
        vj = -np.concatenate([gj[r0], hj[r1]])
        return active, link, vi + 0.0, vj + 0.0

    def _set_occlusion(self, link: int, qi: np.ndarray, qj: np.ndarray) -> None:
        """Paper mode: remember ``OL`` of ``link`` as the line through qi, qj.

        :meth:`step` alone keeps the line of the last tick with line of
        sight; the simulator, which knows the exact instant it was lost,
        sets it there.
        """
        from ..potentials import occlusion_line

        ol = occlusion_line(np.asarray(qi, float), np.asarray(qj, float))
        self._ol_point[link] = ol.point
        self._ol_dir[link] = ol.direction

    def _stack(self, link, vi, vj):
        """Scatter constraint rows into per-robot stacks (n, P, 2), (n, P)."""
        robot = np.concatenate([self.links[link, 0], self.links[link, 1]])
        return _scatter(robot, np.concatenate([vi, vj]), self.n)

    def _busy_stack(self, link, vi, vj):
        """:meth:`_stack` for the robots with a constraint only.

        Returns ``busy`` (B,) (the robots, ascending) and their rows of the
        stacks, ``C`` (B, P, 2) and ``M`` (B, P): the same rows and columns
        as ``_stack(...)[0][busy]``.  Also keeps ``robot`` and ``vec`` (the
        (link, end) rows, i's then j's) for :meth:`own_infeasible`.
        """
        robot = np.concatenate([self._l0[link], self._l1[link]])
        vec = np.concatenate([vi, vj])
        self._ends = (robot, vec)
        if len(robot) > _SMALL_STACK:
            C, M = _scatter(robot, vec, self.n)
            busy = M[:, 0].nonzero()[0]
            return busy, C[busy], M[busy]
        # rank of each row among its robot's rows, in order (what a stable
        # sort by robot gives), and the robots' compact row indices
        seen: dict[int, int] = {}
        rank = []
        for r in robot.tolist():
            k = seen.get(r, 0)
            rank.append(k)
            seen[r] = k + 1
        busy = np.array(sorted(seen), dtype=np.intp)
        compact = np.zeros(self.n, np.intp)
        compact[busy] = np.arange(len(busy))
        width = max(seen.values())
        C = np.zeros((len(busy), width, 2))
        M = np.zeros((len(busy), width), bool)
        row = compact[robot]
        C[row, rank] = vec
        M[row, rank] = True
        return busy, C, M

    def own_infeasible(self, robots) -> np.ndarray:
        """Per link and end: the goal with the link's own constraints infeasible.

        The conjecture is stated per link ("given any e_ij in G*, a feasible
        direction always exists"): Sect. V-C and Fig. 6 reason about the
        goal of one robot together with the range and line-of-sight
        constraints of one pair.  For each robot flagged in ``robots`` and
        each link incident to it with an active constraint at the last
        :meth:`step`, this decides whether that robot's goal direction plus
        the link's own constraint vectors for that robot (range and every
        LOS pair of the link) admit no feasible direction
        (:func:`analysis.feasible_directions` over (link, end) rows, one
        batched call).  Obstacle half-planes and the robot's other links
        are not part of the test; the coupling does not change it (one-sided
        coupling is tested on the same homogeneous vectors).

        Parameters
        ----------
        robots : array_like of bool, shape (n,)
            The robots to examine (the simulator passes those whose goal was
            dropped or that stopped).

        Returns
        -------
        ndarray of bool, shape (L, 2)
            ``out[l, e]``: robot ``links[l, e]`` is flagged and its goal plus
            link ``l``'s constraints for it are infeasible.

        Examples
        --------
        Range pulls robot 0 towards robot 1 (+x), the disk just below the
        link pushes it up (+y), and its goal lies down-left (Fig. 6's
        infeasible wedge):

        >>> from analysis import Scenario
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 20), [Disk([1.5, -1.03], 1)])
        >>> s = Scenario(w, [[0, 0], [2.95, 0]], [[-2, -2], [0.5, -2.5]], [(0, 1)], 3.0)
        >>> c = Controller(s)
        >>> _ = c.step(s.starts, 0.01)
        >>> c.active.tolist(), c.dropped_goal.tolist()
        ([[True, True]], [True, False])
        >>> c.own_infeasible(c.dropped_goal).tolist()
        [[True, False]]
        """
        sel = np.asarray(robots, bool).reshape(self.n)
        L = len(self.links)
        out = np.zeros((L, 2), bool)
        link = self._rows[0]
        if not len(link) or not sel.any():
            return out
        if self._ends is None:
            self._ends = (
                np.concatenate([self._l0[link], self._l1[link]]),
                np.concatenate(self._rows[1:]),
            )
        robot, vec = self._ends  # the (link, end) rows: i's then j's
        keep = sel[robot]
        if not keep.any():
            return out
        K = len(link)
        kk = keep.nonzero()[0]
        # flat index into (L, 2): 2 link + end
        key = 2 * np.concatenate([link, link])[kk] + (kk >= K)
        rows, inv = np.unique(key, return_inverse=True)
        inv, vec = inv.reshape(-1), vec[kk]
        if self._goal_dropped is not None:
            # a robot whose active constraints all come from one link: that
            # row holds the same vectors as the robot's composition (goal and
            # all its constraints), whose feasibility the composition found
            # (a function of the set of angles alone)
            rr = self.links.reshape(-1)[rows]
            single = np.bincount(rr, minlength=self.n)[rr] == 1
            out.reshape(-1)[rows[single & self._goal_dropped[rr]]] = True
            if single.all():
                return out
            sub = ~single[inv]
            inv = (np.cumsum(~single) - 1)[inv[sub]]
            vec, rows = vec[sub], rows[~single]
        C, M = _scatter(inv, vec, len(rows))
        # feasible_directions(V, mask, alpha, "paper") is NaN exactly where
        # the cone of the row is infeasible: only that part is computed
        m = len(rows)
        V = np.empty((m, 1 + C.shape[1], 2))
        V[:, 0] = self.goal_directions[self.links.reshape(-1)[rows]]
        V[:, 1:] = C
        mask = np.empty((m, 1 + C.shape[1]), bool)
        mask[:, 0] = True
        mask[:, 1:] = M
        ang = np.arctan2(V[..., 1], V[..., 0])
        feasible = _cone_core(ang, _nonzero(V, mask))[1]
        out.reshape(-1)[rows[~feasible]] = True
        return out

    def _obstacle_normals(self, P: np.ndarray):
        """Obstacle half-planes of the robots near an obstacle.

        :func:`analysis.obstacle_constraints` within ``max(los_margin,
        max_speed dt)`` of each robot.
        """
        from ..potentials import obstacle_constraints

        c = self.control
        margin = max(c.los_margin, c.max_speed * self._dt)
        rc = self._robot_clear
        near = np.arange(self.n) if rc is None else (~(rc > margin)).nonzero()[0]
        self._near_none = near.size == 0
        if near.size == 0:
            if self._no_normals is None:
                M = self.world.n_obstacles
                self._no_normals = (
                    np.zeros((self.n, M + 1, 2)),
                    np.zeros((self.n, M + 1), bool),
                )
            return self._no_normals
        M = self.world.n_obstacles
        N = np.zeros((self.n, M + 1, 2))
        mask = np.zeros((self.n, M + 1), bool)
        N[near], mask[near] = obstacle_constraints(self.world, P[near], margin)
        return N, mask

    # --------------------------------------------------------------- step
    def step(self, positions, dt: float) -> np.ndarray:
        """Velocities (n, 2) of one tick of length ``dt`` at ``positions``.

        Keeps the occlusion lines (paper mode) and the velocities; the tick's
        active constraints and drops are left in the attributes.

        Examples
        --------
        >>> from analysis import Scenario
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10))
        >>> s = Scenario(w, [[0, 0]], [[1, 0]], [], 3.0)
        >>> Controller(s).step([[0, 0]], 0.1).round(6).tolist()
        [[1.0, 0.0]]
        """
        return self._step(positions, dt)

    def _step(
        self, positions, dt: float, clear=None, robot_clear=None, dist=None, d_goal=None
    ) -> np.ndarray:
        """:meth:`step`, with what the caller already has at ``positions``.

        The simulator passes the link clearances ``clear`` (exact), the
        robot clearances ``robot_clear`` (lower bounds), the exact link
        lengths ``dist`` and the distances to the goals ``d_goal``
        (``hypot(*(positions - goals).T)``).
        """
        P = np.asarray(positions, dtype=float).reshape(self.n, 2)
        self._dt = float(dt)
        self._robot_clear = robot_clear
        G = self.field.direction(P)
        if not np.isfinite(G).all():  # only outside open free space
            G = np.nan_to_num(G)
        if d_goal is None:
            d_goal = np.hypot(*(P - self.goals).T)
        speed = self._speeds(d_goal, dt)
        self.at_goal = speed == 0
        active, link, vi, vj = self._constraints(P, clear, dist)
        self._rows = (link, vi, vj)
        self._ends = None
        self._goal_dropped = None  # cooperative: the composition's drops
        N, nmask = self._obstacle_normals(P)
        if self.coupling == "cooperative":
            # robots without an active link constraint follow their goal
            # (the composition of the goal alone is the unit goal): only the
            # others are composed
            U = G
            dropped = stopped = self._none
            if len(link):
                U = G.copy()
                dropped = np.zeros(self.n, bool)
                stopped = np.zeros(self.n, bool)
                busy, C, M = self._busy_stack(link, vi, vj)
                if self._near_none:
                    # no robot near an obstacle: no half-plane columns (the
                    # same rows as with all of them masked out)
                    Nb = np.zeros((len(busy), 0, 2))
                    nb = np.zeros((len(busy), 0), bool)
                else:
                    Nb, nb = N[busy], nmask[busy]
                U[busy], dropped[busy], stopped[busy] = _compose(
                    G[busy], C, M, Nb, nb, float(self.control.alpha), self.method
                )
                self._goal_dropped = dropped.copy()
            nrm = np.hypot(U[:, 0], U[:, 1])
            U = np.where(
                nrm[:, None] > 0, U / np.where(nrm > 0, nrm, 1.0)[:, None], 0.0
            )
            V = U * speed[:, None]
        else:
            from .lp import one_sided

            # the LP's velocity as it is: rescaling could break a half-plane
            V, dropped, stopped = one_sided(
                G, speed, self.links, link, vi, vj, N, nmask
            )
        V = V + 0.0  # no negative zeros
        self.goal_directions = G
        self.active = active
        if dropped is self._none:
            self.dropped_goal, self.stopped = self._none.copy(), self._none.copy()
        else:
            self.dropped_goal = dropped & ~self.at_goal
            self.stopped = stopped & ~self.at_goal
        self.velocities = V
        self.ticks += 1
        return V.copy()

    # ------------------------------------------------------------ certify
    def certify(self, p0, p1) -> StepCheck:
        """Exact link and obstacle events of a proposed linear step p0 -> p1.

        See :func:`analysis._sim.certify.certify_step`: per link the first
        failure time in [0, 1] (NaN: holds), per robot the first time its
        path touches a boundary.

        Examples
        --------
        >>> from analysis import Scenario
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
        >>> s = Scenario(w, [[-3, 2], [3, 2]], [[-3, -2], [3, -2]], [(0, 1)], 8.0)
        >>> c = Controller(s).certify(s.starts, s.starts - [0, 2])
        >>> c.link_t.round(6).tolist()
        [0.5]
        """
        p0 = np.asarray(p0, float).reshape(self.n, 2)
        p1 = np.asarray(p1, float).reshape(self.n, 2)
        return certify_step(self.world, self.links, self.rho_max, p0, p1)

    def link_clearance(self, positions) -> np.ndarray:
        """Signed clearance of every link segment at ``positions``, (L,)."""
        P = np.asarray(positions, float)
        return link_clearance(self.world, P[self.links[:, 0]], P[self.links[:, 1]])
