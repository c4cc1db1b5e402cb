"""The simulation loop: certified steps, events and the outcome of a run."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from topo import PathError, SwarmlinkError, line_of_sight, same_side_links

from .certify import _filter_of, shorten_step
from .controller import Controller
from .result import Event, SimulationResult

__all__ = ["LinksBrokenAtStart", "run"]


class LinksBrokenAtStart(SwarmlinkError):
    """A link of G* does not hold at the start, so it cannot be kept.

    ``link`` is the ``(i, j)`` pair and ``reason`` says why (range, line of
    sight); the CLI reports it on one line with exit status 3.
    """

    def __init__(self, link: tuple[int, int], reason: str) -> None:
        self.link = link
        self.reason = reason
        super().__init__(
            f"link ({link[0]}, {link[1]}) does not hold at the start: {reason}"
        )


def _link_state(ctl: Controller, P: np.ndarray):
    """Lengths, signed clearances and whether each link holds, at P.

    Line of sight is read from the clearance where it is clearly positive or
    negative and decided by :func:`topo.line_of_sight` (exact) near 0.
    """
    links = ctl.links
    a, b = P[links[:, 0]], P[links[:, 1]]
    e = b - a
    dist = np.hypot(e[:, 0], e[:, 1])
    clear = ctl.link_clearance(P)
    holds = (dist <= ctl.rho_max) & (clear >= 0)
    near = np.flatnonzero(np.abs(clear) <= 1e-9 * (1.0 + ctl.world.boundary.radius))
    if near.size:
        los = np.atleast_1d(line_of_sight(ctl.world, a[near], b[near]))
        holds[near] = (dist[near] <= ctl.rho_max) & los
    return dist, clear, holds


class _LinkTracker:
    """Exact link lengths and clearances along a run, at O(L) per tick.

    Each link remembers its nearest obstacle and a lower bound of the
    clearance to every other obstacle (the second smallest clearance when
    last computed in full, minus the larger displacement of the link's
    robots at every step since: no point of a link moves farther).  The
    clearance to the remembered obstacle is computed every tick; while it
    does not exceed that bound it is the link's exact clearance (the same
    floating-point value as a full minimum), otherwise the link is computed
    in full again.
    """

    def __init__(self, ctl: Controller, P: np.ndarray) -> None:
        self.ctl = ctl
        w = ctl.world
        L = len(ctl.links)
        self.nearest = np.zeros(L, int)
        self.others = np.full(L, np.inf)
        self.clear = np.full(L, np.inf)
        self._ck = None  # centres and radii of the nearest obstacles
        if w.n_obstacles:
            self._full(P, np.arange(L))
        self._finish(P)
        self.min_clear = self.clear.copy()

    def _full(self, P: np.ndarray, rows: np.ndarray) -> None:
        w = self.ctl.world
        a, b = P[self.ctl.links[rows, 0]], P[self.ctl.links[rows, 1]]
        from .geometry import segment_point_distance

        d = segment_point_distance(a[:, None], b[:, None], w.centers[None])
        d -= w.radii[None]
        k = np.argmin(d, axis=1)
        r = np.arange(len(rows))
        self.nearest[rows] = k
        self._ck = None
        self.clear[rows] = d[r, k]
        if d.shape[1] > 1:
            d[r, k] = np.inf
            self.others[rows] = d.min(axis=1)

    def _finish(self, P: np.ndarray, a=None, b=None) -> None:
        ctl = self.ctl
        if a is None:
            a, b = P[ctl._l0], P[ctl._l1]
        e = b - a
        self.dist = np.hypot(e[:, 0], e[:, 1])
        holds = (self.dist <= ctl.rho_max) & (self.clear >= 0)
        tiny = (
            np.abs(self.clear) <= 1e-9 * (1.0 + ctl.world.boundary.radius)
        ).nonzero()[0]
        if tiny.size:
            los = np.atleast_1d(line_of_sight(ctl.world, a[tiny], b[tiny]))
            holds[tiny] = (self.dist[tiny] <= ctl.rho_max) & los
        self.holds = holds

    def update(self, P0: np.ndarray, P1: np.ndarray, step=None, move=None) -> None:
        """Advance to ``P1`` from ``P0``.

        ``step`` is ``|P1 - P0|`` per robot and ``move`` the larger step of
        each link's robots (computed when missing).
        """
        ctl, w = self.ctl, self.ctl.world
        l0, l1 = ctl._l0, ctl._l1
        a, b = P1[l0], P1[l1]
        if w.n_obstacles and len(l0):
            from .geometry import segment_point_distance

            if step is None:
                d = P1 - P0
                step = np.hypot(d[:, 0], d[:, 1])
            if move is None:
                move = np.maximum(step[l0], step[l1])
            self.others -= move * (1 + 1e-12) + 1e-15
            if self._ck is None:
                self._ck = w.centers[self.nearest], w.radii[self.nearest]
            if len(l0) <= _SMALL_LINKS:
                self.clear = _segment_point_distance_small(a, b, self._ck[0])
            else:
                self.clear = segment_point_distance(a, b, self._ck[0])
            self.clear -= self._ck[1]
            redo = (~(self.others > self.clear)).nonzero()[0]
            if redo.size:
                self._full(P1, redo)
        self._finish(P1, a, b)
        np.minimum(self.min_clear, self.clear, out=self.min_clear)


#: Links up to which the tracker's clearances are computed link by link.
_SMALL_LINKS = 64


def _segment_point_distance_small(a, b, p) -> np.ndarray:
    """:func:`.geometry.segment_point_distance` row by row in Python floats.

    The same float64 operations (``np.sum`` of two terms is their sum, up
    to the sign of a zero, which no later step can see: it only reaches
    ``hypot`` through an added or subtracted zero) and one ``numpy.hypot``
    call on the rows, as there: the same values.
    """
    x0, x1 = [], []
    for (ax, ay), (bx, by), (px, py) in zip(
        a.tolist(), b.tolist(), p.tolist(), strict=True
    ):
        dx, dy = bx - ax, by - ay
        dd = dx * dx + dy * dy
        w = (px - ax) * dx + (py - ay) * dy
        s = min(max(w / dd if dd > 0 else 0.0, 0.0), 1.0)
        x0.append(ax + s * dx - px)
        x1.append(ay + s * dy - py)
    return np.hypot(np.array(x0, float), np.array(x1, float))


def _robot_clearance(world, P: np.ndarray) -> np.ndarray:
    """A lower bound of each robot's clearance (for the path filter)."""
    c0, R = world.boundary.center, world.boundary.radius
    d = R - np.hypot(*(P - c0).T)
    if world.n_obstacles:
        x = P[:, None, :] - world.centers[None]
        d = np.minimum(
            d, (np.hypot(x[..., 0], x[..., 1]) - world.radii[None]).min(axis=1)
        )
    return d - 1e-12 * (1.0 + R + np.abs(c0).max())


def _check_start(ctl: Controller, P: np.ndarray) -> None:
    dist, clear, holds = _link_state(ctl, P)
    for li in np.flatnonzero(~holds):
        reasons = []
        if dist[li] > ctl.rho_max:
            reasons.append(f"out of range ({dist[li]:.6g} > rho_max {ctl.rho_max:g})")
        if not (dist[li] > ctl.rho_max) or clear[li] < 0:
            reasons.append("no line of sight")
        i, j = (int(x) for x in ctl.links[li])
        raise LinksBrokenAtStart((i, j), ", ".join(reasons))


def _min_robot_distance(traj: np.ndarray) -> float:
    T, n = traj.shape[:2]
    if n < 2:
        return math.inf
    if n <= 64:
        best = math.inf
        iu = np.triu_indices(n, 1)
        for s in range(0, T, 2048):
            x = traj[s : s + 2048]
            d = x[:, :, None, :] - x[:, None, :, :]
            best = min(
                best, float(np.hypot(d[..., 0], d[..., 1])[:, iu[0], iu[1]].min())
            )
        return best
    return float(min(cKDTree(x).query(x, k=2)[0][:, 1].min() for x in traj))


def _same_side(ctl: Controller, traj: np.ndarray):
    links = [tuple(int(x) for x in e) for e in ctl.links]
    out: list[bool | None] = [None] * len(links)
    reasons: list[str | None] = [None] * len(links)
    if not links:
        return out, reasons
    good = []
    for name, q in (("start", traj[0]), ("end", traj[-1])):
        ok = np.atleast_1d(
            line_of_sight(ctl.world, q[ctl.links[:, 0]], q[ctl.links[:, 1]])
        )
        for li in np.flatnonzero(~ok):
            if reasons[li] is None:
                reasons[li] = f"link segment not in free space at the {name}"
    good = [li for li in range(len(links)) if reasons[li] is None]
    if good:
        try:
            ss = same_side_links(
                ctl.world, traj, [links[li] for li in good], check=False
            )
        except PathError as exc:  # pragma: no cover - trajectories are certified
            for li in good:
                reasons[li] = str(exc)
        else:
            for li, v in zip(good, ss.tolist(), strict=True):
                out[li] = bool(v)
    return out, reasons


class _Progress:
    def __init__(self, enabled: bool, total: float) -> None:
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover
                return
            self.bar = tqdm(
                total=total,
                unit="s",
                file=sys.stderr,
                leave=False,
                mininterval=0.5,
                delay=1.0,
            )
        self.shown = 0.0

    def update(self, t: float) -> None:
        if self.bar is not None and t - self.shown >= 0.5:
            self.bar.update(t - self.shown)
            self.shown = t

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(
    scenario,
    *,
    mode: str | None = None,
    method: str | None = None,
    coupling: str | None = None,
    dt: float | None = None,
    max_time: float | None = None,
    tol: float | None = None,
    progress: bool = False,
    use_filter: bool = True,
    max_steps: int | None = None,
) -> SimulationResult:
    """Simulate ``scenario``; see :func:`analysis.simulate`."""
    ctl = Controller(scenario, mode=mode, method=method, coupling=coupling)
    c = scenario.control
    dt = float(c.dt if dt is None else dt)
    max_time = float(c.max_time if max_time is None else max_time)
    tol = float(c.goal_tolerance if tol is None else tol)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive and finite, got {dt}")
    if not (math.isfinite(max_time) and max_time > 0):
        raise ValueError(f"max_time must be positive and finite, got {max_time}")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be positive and finite, got {tol}")
    if tol != c.goal_tolerance:
        ctl.control = type(c)(**{**_fields(c), "goal_tolerance": tol})
    world, links, rho = ctl.world, ctl.links, ctl.rho_max
    n, L = ctl.n, len(links)
    goals = ctl.goals
    margin_mode = ctl.mode == "margin"

    P = np.array(scenario.starts, dtype=float)
    _check_start(ctl, P)
    events: list[Event] = []
    traj = [P.copy()]
    times = [0.0]
    track = _LinkTracker(ctl, P)
    robot_near = 4 * (max(c.los_margin, c.max_speed * dt) + c.max_speed * dt)
    P_prev = P
    robot_clear = _robot_clearance(world, P)
    dist, clear, holds = track.dist, track.clear, track.holds
    min_range = rho - dist
    active_counts = np.zeros(L, np.int64)
    infeasible_counts = np.zeros(L, np.int64)  # joint: whole constraint set
    own_counts = np.zeros(L, np.int64)  # per link: goal + that link's own
    own = np.zeros((L, 2), bool)
    infeasible_robot = np.zeros(n, np.int64)
    shortened = 0
    prev_infeasible = np.zeros(n, bool)
    prev_collide = np.zeros(n, bool)
    # paper mode: link violation episodes
    lost_at = np.full(L, np.nan)
    lost_detail: list[dict | None] = [None] * L
    violation_time = np.zeros(L)
    max_excess = np.zeros(L)
    max_depth = np.zeros(L)
    episodes = np.zeros(L, np.int64)

    d_goal = np.hypot(*(P - goals).T)
    reached = d_goal <= tol
    for i in np.flatnonzero(reached):
        events.append(
            Event(0.0, "goal_reached", (int(i),), None, {"distance": float(d_goal[i])})
        )
    runmin = [float(d_goal.sum())]
    window = max(1, int(round(c.stall_window / dt)))
    n_steps = int(math.ceil(max_time / dt - 1e-9))
    if max_steps is not None:
        n_steps = min(n_steps, int(max_steps))
    outcome = "timeout"
    bar = _Progress(progress, max_time)
    ones, no_collide, no_links = np.ones(n), np.zeros(n, bool), np.zeros(L, bool)
    l0, l1 = ctl._l0, ctl._l1
    step = np.zeros(n)
    k = 0
    try:
        while True:
            t = k * dt
            if reached.all():
                outcome = "success"
                break
            if k >= n_steps:
                outcome = "timeout"
                events.append(Event(t, "timeout", (), None, {"max_time": max_time}))
                break
            if k > 0:
                # a lower bound: exact where it was last computed, minus the
                # distance moved since; exact again when it gets small
                # (``step``: |P - P_prev| per robot, from the last tick)
                robot_clear = robot_clear - step * (1 + 1e-12)
                redo = (~(robot_clear > robot_near)).nonzero()[0]
                if redo.size:
                    robot_clear[redo] = _robot_clearance(world, P[redo])
            V = ctl._step(
                P, dt, clear=clear, robot_clear=robot_clear, dist=dist, d_goal=d_goal
            )
            not_reached = ~reached
            if reached.any():
                V[reached] = 0.0
            infeasible = (ctl.dropped_goal | ctl.stopped) & not_reached
            infeasible_robot += infeasible
            act_link = ctl.active[:, 0] | ctl.active[:, 1]
            active_counts += act_link
            if L and infeasible.any():
                inf_link = (
                    infeasible[links[:, 0]] | infeasible[links[:, 1]]
                ) & act_link
                infeasible_counts += inf_link
                # the conjecture's per-link reading: the goal of a robot with
                # the constraints of this one link (batched, see
                # Controller.own_infeasible)
                own = ctl.own_infeasible(infeasible) & act_link[:, None]
                own_counts += own.any(axis=1)
            onset = infeasible & ~prev_infeasible
            for i in np.flatnonzero(onset) if onset.any() else ():
                dropped = ["goal", "constraints"] if ctl.stopped[i] else ["goal"]
                at0, at1 = (links[:, 0] == i, links[:, 1] == i) if L else ((), ())
                inc = np.flatnonzero((at0 | at1) & act_link) if L else []
                mine = (
                    np.flatnonzero((at0 & own[:, 0]) | (at1 & own[:, 1])) if L else []
                )
                events.append(
                    Event(
                        t,
                        "infeasible_direction",
                        (int(i),),
                        None,
                        {
                            "dropped": dropped,
                            "links": [[int(a), int(b)] for a, b in links[inc]],
                            "own_links": [[int(a), int(b)] for a, b in links[mine]],
                            "joint": len(mine) == 0,
                        },
                    )
                )
            prev_infeasible = infeasible
            proposal = P + dt * V
            dp = proposal - P
            step = np.hypot(dp[:, 0], dp[:, 1])
            move = np.maximum(step[l0], step[l1])
            # shorten_step's fast path (the cheap bounds clear every robot
            # path and every link), without building its empty certificate
            fast = (
                use_filter
                and (robot_clear > step * (1 + 1e-12)).all()
                and not _filter_of(dp, step, links, rho, dist, clear, move).any()
            )
            if fast:
                P1, scale, first = proposal, ones, None
                collide = no_collide
                onset = no_collide
            else:
                P1, scale, first = shorten_step(
                    world,
                    links,
                    rho,
                    P,
                    proposal,
                    protect_links=margin_mode,
                    use_filter=use_filter,
                    dist0=dist,
                    clear0=clear,
                    robot_clear0=robot_clear,
                )
                if scale.min(initial=1.0) < 1:
                    shortened += 1
                    dp = P1 - P
                    step = np.hypot(dp[:, 0], dp[:, 1])
                    move = np.maximum(step[l0], step[l1])
                collide = ~np.isnan(first.robot_t)
                onset = collide & ~prev_collide
            for i in (
                onset.nonzero()[0] if onset is not no_collide and onset.any() else ()
            ):
                ob = int(first.robot_obstacle[i])
                events.append(
                    Event(
                        t + float(first.robot_t[i]) * dt,
                        "collision",
                        (int(i),),
                        None,
                        {
                            "obstacle": "workspace" if ob == -1 else ob,
                            "shortened_to": float(scale[i]),
                        },
                    )
                )
            prev_collide = collide
            moved = (P1[:, 0] != P[:, 0]) | (P1[:, 1] != P[:, 1])
            if not (moved & not_reached).any():
                outcome = "blocked"
                why = {
                    "stopped": [int(i) for i in np.flatnonzero(ctl.stopped & ~reached)],
                    "shortened_to_zero": [
                        int(i)
                        for i in np.flatnonzero((scale == 0) & np.any(V != 0, axis=1))
                    ],
                    "zero_direction": [
                        int(i)
                        for i in np.flatnonzero(
                            ~reached & np.all(V == 0, axis=1) & ~ctl.stopped
                        )
                    ],
                }
                events.append(
                    Event(
                        t,
                        "blocked",
                        tuple(int(i) for i in np.flatnonzero(~reached)),
                        None,
                        why,
                    )
                )
                break
            if not margin_mode and L:
                # exact failures inside the step of links that held at its start
                if fast:
                    newly = no_links
                else:
                    check = ctl.certify(P, P1) if np.any(scale < 1) else first
                    newly = holds & ~np.isnan(check.link_t)
            P_prev, P = P, P1
            k += 1
            t1 = k * dt
            track.update(P_prev, P, step, move)
            dist, clear, holds1 = track.dist, track.clear, track.holds
            np.minimum(min_range, rho - dist, out=min_range)
            if not margin_mode and L:
                for li in newly.nonzero()[0] if newly.any() else ():
                    tl = t + float(check.link_t[li]) * dt
                    if clear[li] < 0:
                        # the occlusion line: the link's line at the exact
                        # instant line of sight was lost (tangent to the
                        # obstacle), not at the last tick
                        ts = float(check.link_t[li])
                        a, b = links[li]
                        ctl._set_occlusion(
                            li,
                            P_prev[a] + ts * (P[a] - P_prev[a]),
                            P_prev[b] + ts * (P[b] - P_prev[b]),
                        )
                    reason = []
                    if dist[li] > rho:
                        reason.append("range")
                    if not holds1[li] and dist[li] <= rho:
                        reason.append("line of sight")
                    det = {
                        "reason": ", ".join(reason)
                        or "transient (held again by the tick)",
                        "depth": 0.0,
                    }
                    lost_at[li] = tl
                    lost_detail[li] = det
                    episodes[li] += 1
                    events.append(
                        Event(
                            tl,
                            "link_lost",
                            tuple(int(x) for x in links[li]),
                            tuple(int(x) for x in links[li]),
                            det,
                        )
                    )
                viol = ~np.isnan(lost_at)
                if np.any(viol):
                    exc = np.maximum(dist - rho, 0.0)
                    dep = np.maximum(-clear, 0.0)
                    max_excess = np.where(viol, np.maximum(max_excess, exc), max_excess)
                    max_depth = np.where(viol, np.maximum(max_depth, dep), max_depth)
                    for li in np.flatnonzero(viol):
                        lost_detail[li]["depth"] = float(
                            max(lost_detail[li]["depth"], exc[li], dep[li])
                        )
                    back = viol & holds1
                    for li in np.flatnonzero(back):
                        violation_time[li] += t1 - lost_at[li]
                        lost_detail[li]["duration"] = t1 - lost_at[li]
                        events.append(
                            Event(
                                t1,
                                "link_restored",
                                tuple(int(x) for x in links[li]),
                                tuple(int(x) for x in links[li]),
                                {},
                            )
                        )
                        lost_at[li] = np.nan
                        lost_detail[li] = None
            holds = holds1
            traj.append(P)  # a new array every tick (never written to)
            times.append(t1)
            e = P - goals
            d_goal = np.hypot(e[:, 0], e[:, 1])
            now = (d_goal <= tol) & not_reached
            for i in now.nonzero()[0] if now.any() else ():
                events.append(
                    Event(
                        t1,
                        "goal_reached",
                        (int(i),),
                        None,
                        {"distance": float(d_goal[i])},
                    )
                )
            reached |= now
            runmin.append(min(runmin[-1], float(d_goal.sum())))
            if (
                k >= window
                and not reached.all()
                and runmin[k - window] - runmin[k] < tol
            ):
                outcome = "stalled"
                events.append(
                    Event(
                        t1,
                        "stalled",
                        tuple(int(i) for i in np.flatnonzero(~reached)),
                        None,
                        {
                            "window": c.stall_window,
                            "progress": runmin[k - window] - runmin[k],
                        },
                    )
                )
                break
            bar.update(t1)
    finally:
        bar.close()

    t_end = times[-1]
    for li in np.flatnonzero(~np.isnan(lost_at)):
        violation_time[li] += t_end - lost_at[li]
        lost_detail[li]["duration"] = t_end - lost_at[li]
    ever_lost = episodes > 0
    summary = None
    if np.any(ever_lost):
        outcome = "link_lost"
        deep = np.maximum(max_excess, max_depth)
        w = int(np.argmax(np.where(ever_lost, deep, -np.inf)))
        summary = {
            "links_lost": [[int(a), int(b)] for a, b in links[ever_lost]],
            "deepest_violation": {
                "link": [int(x) for x in links[w]],
                "depth": float(deep[w]),
                "kind": "range" if max_excess[w] >= max_depth[w] else "line of sight",
            },
            "time_in_violation": float(violation_time.sum()),
            "all_restored": bool(np.all(np.isnan(lost_at))),
            "per_link": [
                {
                    "link": [int(x) for x in links[li]],
                    "episodes": int(episodes[li]),
                    "time_in_violation": float(violation_time[li]),
                    "max_range_excess": float(max_excess[li]),
                    "max_los_depth": float(max_depth[li]),
                    "restored": bool(np.isnan(lost_at[li])),
                }
                for li in np.flatnonzero(ever_lost)
            ],
        }
    T = np.array(times)
    X = np.stack(traj)
    ss, reasons = _same_side(ctl, X)
    options: dict[str, Any] = {
        "mode": ctl.mode,
        "method": ctl.method,
        "coupling": ctl.coupling,
        "dt": dt,
        "max_time": max_time,
        "goal_tolerance": tol,
        "stall_window": c.stall_window,
        "alpha": c.alpha,
        "range_margin": c.range_margin,
        "los_margin": c.los_margin,
        "max_speed": c.max_speed,
        "rho_max": rho,
    }
    return SimulationResult(
        times=T,
        positions=X,
        events=sorted(events, key=lambda e: e.time),
        outcome=outcome,
        reached=np.hypot(*(P - goals).T) <= tol,
        links=[tuple(int(x) for x in e) for e in links],
        min_range_margin=min_range,
        min_los_margin=track.min_clear,
        active_counts=active_counts,
        infeasible_counts=infeasible_counts,
        own_infeasible_counts=own_counts,
        infeasible_per_robot=infeasible_robot,
        shortened_steps=shortened,
        same_side=ss,
        same_side_reasons=reasons,
        min_robot_distance=_min_robot_distance(X),
        options=options,
        link_lost_summary=summary,
    )


def _fields(c) -> dict[str, Any]:
    from dataclasses import fields

    return {f.name: getattr(c, f.name) for f in fields(c)}
